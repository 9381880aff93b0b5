#!/bin/bash
# Prints the tables of docs/results.md for the realised-return probe (int-dret/): TraCo with A^D on
# the domain's realised return beside TraCo with the paper's A^D, TraCo-nocaf and IPPO, all trained
# under the old end (int-oldend/ and, for IPPO seed 3, int-dret/), and the scripted baselines.
# Run from the repository's root.
R=docs/results
S=$R/606da6a/int-dret
O=$R/606da6a/int-oldend
echo "Intersection, trained under the old end, 300k env steps, last checkpoint, 10 held-out episodes, seeds 0-2:"; echo
python3 $R/tables.py \
  "TraCo, A^D on the realised domain return=$S/eval-traco-dret-s[0-2]-300k.json" \
  "TraCo, the paper's A^D=$O/eval-traco-s[0-2]-300k.json" \
  "TraCo-nocaf=$O/eval-traco-nocaf-s[0-2]-300k.json" \
  "IPPO=$O/eval-ippo-s[0-2]-300k.json" \
  "random=$R/7b83058/episode-end/eval-random.json" \
  "idle=$R/0f5c5c8/g999/eval-idle.json" \
  "cruise:4=$R/7b83058/episode-end/eval-cruise-4.json" \
  "yield:4=$R/7b83058/episode-end/eval-yield-4.json"
echo
echo "The same, seeds 0-3 (IPPO's seed 3 trained here):"; echo
python3 $R/tables.py \
  "TraCo, A^D on the realised domain return=$S/eval-traco-dret-s[0-3]-300k.json" \
  "TraCo, the paper's A^D=$O/eval-traco-s[0-3]-300k.json" \
  "TraCo-nocaf=$O/eval-traco-nocaf-s[0-3]-300k.json" \
  "IPPO=$O/eval-ippo-s[0-2]-300k.json;$S/eval-ippo-s3-300k.json"
echo
echo "The 150k checkpoints (iteration 300):"; echo
python3 $R/tables.py \
  "TraCo, A^D on the realised domain return=$S/eval-traco-dret-s*-150k.json" \
  "TraCo, the paper's A^D=$O/eval-traco-s*-150k.json" \
  "TraCo-nocaf=$O/eval-traco-nocaf-s*-150k.json" \
  "IPPO=$O/eval-ippo-s*-150k.json;$S/eval-ippo-s3-150k.json"
