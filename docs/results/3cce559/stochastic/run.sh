#!/bin/bash
# IPPO's 300k protocol checkpoints (intersection, seeds 0-4) evaluated acting as in training
# (`eval --stochastic`), beside their deterministic evaluations. From the root:
#   bash docs/results/3cce559/stochastic/run.sh
cd /work/main
D=docs/results/3cce559/stochastic
for s in 0 1 2 3 4; do
  case $s in [012]) run=runs/int-oldend/ippo-s$s;; 3) run=runs/int-dret/ippo-s3;; 4) run=runs/int-seed4/ippo-s4;; esac
  ck=$run/checkpoints/iter-000600.ckpt
  env -u OPENBLAS_CORETYPE nice -n 5 runs/bin/traco-sumo-3cce559 eval --run $run --checkpoint $ck --episodes 10 --stochastic \
    --out $D/eval-ippo-s$s-300k-stochastic.json > $D/eval-ippo-s$s-300k-stochastic.log 2>&1
  echo "$(date +%H:%M:%S) seed $s rc=$?"
done
