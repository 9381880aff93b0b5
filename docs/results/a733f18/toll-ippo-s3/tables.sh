#!/bin/bash
# The tollgate's tables over seeds 0-4 of all three learners: ../toll-s4/tables.sh's files, with
# IPPO's seeds 3 and 4 from this folder (the same training and evaluation). Run from the root.
R=docs/results
F=$R/a733f18/toll-s4
S=$R/a733f18/toll-seeds34
O=$R/a733f18/oldend
I=$R/a733f18/toll-ippo-s3
T=$R/71cd75a
echo "Tollgate, trained under the old end, 300k env steps, last checkpoint, 10 held-out episodes, the reference's end, seeds 0-4:"; echo
python3 $R/tables.py \
  "TraCo=$O/eval-traco-s*-300k-refend.json;$S/eval-traco-s*-300k-refend.json;$F/eval-traco-s4-300k.json" \
  "TraCo-nocaf=$O/eval-traco-nocaf-s*-300k-refend.json;$S/eval-traco-nocaf-s*-300k-refend.json;$F/eval-traco-nocaf-s4-300k.json" \
  "IPPO=$O/eval-ippo-s*-300k-refend.json;$I/eval-ippo-s*-300k.json" \
  "random=$T/toll-baselines/eval-tollgate-random.json" \
  "idle=$T/toll-baselines/eval-tollgate-idle.json" \
  "cruise:4=$T/toll-baselines/eval-tollgate-cruise-4.json" \
  "yield:4=$T/toll-baselines/eval-tollgate-yield-4.json"
echo
echo "The 150k checkpoints (iteration 300):"; echo
python3 $R/tables.py \
  "TraCo=$O/eval-traco-s*-150k-refend.json;$S/eval-traco-s*-150k-refend.json;$F/eval-traco-s4-150k.json" \
  "TraCo-nocaf=$O/eval-traco-nocaf-s*-150k-refend.json;$S/eval-traco-nocaf-s*-150k-refend.json;$F/eval-traco-nocaf-s4-150k.json" \
  "IPPO=$O/eval-ippo-s*-150k-refend.json;$I/eval-ippo-s*-150k.json"
