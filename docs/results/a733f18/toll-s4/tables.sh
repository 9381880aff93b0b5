#!/bin/bash
# Prints the tollgate's tables over every seed (RULE.md): seeds 0-2 from ../oldend, 3 from
# ../toll-seeds34, 4 from this folder (the same training and evaluation). Run from the root.
# SEEDS=0-3 leaves seed 4 out (../toll-seeds34/tables.sh). IPPO_SEEDS, IPPO_300K and IPPO_150K
# add IPPO's later seeds (../toll-ippo-s3/tables.sh).
R=docs/results
F=$R/a733f18/toll-s4
S=$R/a733f18/toll-seeds34
O=$R/a733f18/oldend
T=$R/71cd75a
SEEDS=${SEEDS:-0-4}
four() { [ "$SEEDS" = 0-4 ] && echo ";$F/$1"; }
echo "Tollgate, trained under the old end, 300k env steps, last checkpoint, 10 held-out episodes, the reference's end, seeds $SEEDS (IPPO ${IPPO_SEEDS:-0-2}):"; echo
python3 $R/tables.py \
  "TraCo=$O/eval-traco-s*-300k-refend.json;$S/eval-traco-s*-300k-refend.json$(four eval-traco-s4-300k.json)" \
  "TraCo-nocaf=$O/eval-traco-nocaf-s*-300k-refend.json;$S/eval-traco-nocaf-s*-300k-refend.json$(four eval-traco-nocaf-s4-300k.json)" \
  "IPPO=$O/eval-ippo-s*-300k-refend.json${IPPO_300K:+;$IPPO_300K}" \
  "random=$T/toll-baselines/eval-tollgate-random.json" \
  "idle=$T/toll-baselines/eval-tollgate-idle.json" \
  "cruise:4=$T/toll-baselines/eval-tollgate-cruise-4.json" \
  "yield:4=$T/toll-baselines/eval-tollgate-yield-4.json"
echo
echo "The 150k checkpoints (iteration 300):"; echo
python3 $R/tables.py \
  "TraCo=$O/eval-traco-s*-150k-refend.json;$S/eval-traco-s*-150k-refend.json$(four eval-traco-s4-150k.json)" \
  "TraCo-nocaf=$O/eval-traco-nocaf-s*-150k-refend.json;$S/eval-traco-nocaf-s*-150k-refend.json$(four eval-traco-nocaf-s4-150k.json)" \
  "IPPO=$O/eval-ippo-s*-150k-refend.json${IPPO_150K:+;$IPPO_150K}"
