#!/bin/bash
# Prints the tables of docs/results.md, section "Commit 606da6a": the intersection trained under the old
# episode end (end_at_horizon = true, int-oldend/) beside the same learners and seeds trained under the
# reference's end (docs/results/0f5c5c8/g999, 7b83058/gamma999, 5d503b4/seeds34) and the scripted
# baselines. Run from the repository's root.
R=docs/results
S=$R/606da6a/int-oldend
echo "Intersection, 300k env steps, last checkpoint, 10 held-out episodes, seeds 0-2 (the rule's):"; echo
python3 $R/tables.py \
  "TraCo, trained under the old end=$S/eval-traco-s[0-2]-300k.json" \
  "TraCo-nocaf, trained under the old end=$S/eval-traco-nocaf-s[0-2]-300k.json" \
  "IPPO, trained under the old end=$S/eval-ippo-s[0-2]-300k.json" \
  "TraCo, trained under the reference's end=$R/0f5c5c8/g999/eval-traco-g999-s[0-2]-300k.json" \
  "TraCo-nocaf, trained under the reference's end=$R/0f5c5c8/g999/eval-traco-nocaf-g999-s[0-2]-300k.json" \
  "IPPO, trained under the reference's end=$R/7b83058/gamma999/eval-ippo-g999-s[0-2]-300k.json" \
  "random=$R/7b83058/episode-end/eval-random.json" \
  "idle=$R/0f5c5c8/g999/eval-idle.json" \
  "cruise:4=$R/7b83058/episode-end/eval-cruise-4.json" \
  "yield:4=$R/7b83058/episode-end/eval-yield-4.json"
echo
echo "Intersection, every seed run (old end: seeds 0-3 of TraCo and TraCo-nocaf; reference's end: seeds 0-4):"; echo
python3 $R/tables.py \
  "TraCo, trained under the old end=$S/eval-traco-s*-300k.json" \
  "TraCo-nocaf, trained under the old end=$S/eval-traco-nocaf-s*-300k.json" \
  "IPPO, trained under the old end=$S/eval-ippo-s*-300k.json" \
  "TraCo, trained under the reference's end=$R/0f5c5c8/g999/eval-traco-g999-s*-300k.json;$R/5d503b4/seeds34/eval-traco-g999-s*-300k.json" \
  "TraCo-nocaf, trained under the reference's end=$R/0f5c5c8/g999/eval-traco-nocaf-g999-s*-300k.json;$R/5d503b4/seeds34/eval-traco-nocaf-g999-s*-300k.json" \
  "IPPO, trained under the reference's end=$R/7b83058/gamma999/eval-ippo-g999-s*-300k.json;$R/5d503b4/seeds34/eval-ippo-g999-s*-300k.json"
echo
echo "Intersection, the same old-end runs' 150k checkpoints (iteration 300):"; echo
python3 $R/tables.py \
  "TraCo, trained under the old end=$S/eval-traco-s*-150k.json" \
  "TraCo-nocaf, trained under the old end=$S/eval-traco-nocaf-s*-150k.json" \
  "IPPO, trained under the old end=$S/eval-ippo-s*-150k.json"

