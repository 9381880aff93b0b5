#!/bin/bash
# TraCo's (A^D on the realised return, the intersection's config) and TraCo-nocaf's 300k
# protocol checkpoints (intersection, seeds 0-4) evaluated acting as in training
# (`eval --stochastic`: sampled actions, TraCo's order dropout as in training), beside their
# deterministic evaluations. From the root:
#   bash docs/results/3cce559/stochastic/run-traco.sh
cd /work/main
D=docs/results/3cce559/stochastic
for learner in traco-dret traco-nocaf; do
  for s in 0 1 2 3 4; do
    case $learner-$s in
      traco-dret-[0-3]) run=runs/int-dret/traco-dret-s$s;;
      traco-nocaf-[0-3]) run=runs/int-oldend/traco-nocaf-s$s;;
      *-4) run=runs/int-seed4/$learner-s4;;
    esac
    ck=$run/checkpoints/iter-000600.ckpt
    env -u OPENBLAS_CORETYPE nice -n 5 runs/bin/traco-sumo-3cce559 eval --run $run --checkpoint $ck --episodes 10 --stochastic \
      --out $D/eval-$learner-s$s-300k-stochastic.json > $D/eval-$learner-s$s-300k-stochastic.log 2>&1
    echo "$(date +%H:%M:%S) $learner seed $s rc=$?"
  done
done
