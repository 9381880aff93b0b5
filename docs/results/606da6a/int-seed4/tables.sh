#!/bin/bash
# Prints the intersection's comparison over seeds 0-4 (RULE.md): seeds 0-3 from int-dret/ and
# int-oldend/ (IPPO seed 3 from int-dret/), seed 4 from this folder. Run from the repository's root.
R=docs/results
S=$R/606da6a/int-seed4
P=$R/606da6a/int-dret
O=$R/606da6a/int-oldend
echo "Intersection, trained under the old end, 300k env steps, last checkpoint, 10 held-out episodes, seeds 0-4:"; echo
python3 $R/tables.py \
  "TraCo (A^D on the realised return)=$P/eval-traco-dret-s[0-3]-300k.json;$S/eval-traco-dret-s4-300k.json" \
  "TraCo-nocaf=$O/eval-traco-nocaf-s[0-3]-300k.json;$S/eval-traco-nocaf-s4-300k.json" \
  "IPPO=$O/eval-ippo-s[0-2]-300k.json;$P/eval-ippo-s3-300k.json;$S/eval-ippo-s4-300k.json"
echo
echo "The 150k checkpoints (iteration 300), seeds 0-4:"; echo
python3 $R/tables.py \
  "TraCo (A^D on the realised return)=$P/eval-traco-dret-s[0-3]-150k.json;$S/eval-traco-dret-s4-150k.json" \
  "TraCo-nocaf=$O/eval-traco-nocaf-s[0-3]-150k.json;$S/eval-traco-nocaf-s4-150k.json" \
  "IPPO=$O/eval-ippo-s[0-2]-150k.json;$P/eval-ippo-s3-150k.json;$S/eval-ippo-s4-150k.json"
