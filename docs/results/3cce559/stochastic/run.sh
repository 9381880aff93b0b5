#!/bin/bash
# The keyhole net's 300k protocol checkpoints (intersection, seeds 0-4) evaluated acting as in
# training (`eval --stochastic`), beside their deterministic evaluations; LEARNERS default to
# ippo (run-traco.sh passes traco-dret traco-nocaf). From the root:
#   bash docs/results/3cce559/stochastic/run.sh [LEARNERS...]
cd /work/main
. docs/results/protocol_runs.sh
D=docs/results/3cce559/stochastic
for learner in "${@:-ippo}"; do
  for s in 0 1 2 3 4; do
    run=$(protocol_run $learner $s) || exit 1
    env -u OPENBLAS_CORETYPE nice -n 5 runs/bin/traco-sumo-3cce559 eval --run $run --checkpoint $run/checkpoints/iter-000600.ckpt --episodes 10 --stochastic \
      --out $D/eval-$learner-s$s-300k-stochastic.json > $D/eval-$learner-s$s-300k-stochastic.log 2>&1
    echo "$(date +%H:%M:%S) $learner seed $s rc=$?"
  done
done
