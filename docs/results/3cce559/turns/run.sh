#!/bin/bash
# Outcomes per manoeuvre (right, straight, left, U-turn) of three protocol checkpoints on the
# intersection (300k, one per learner: IPPO seed 3, TraCo seed 2, TraCo-nocaf seed 3; the
# keyhole U-turn net), 3 exported episodes each (held-out seeds 1000000-1000002, the reference's
# end, deterministic policy). From /work/main:
#   bash docs/results/3cce559/turns/run.sh
T=docs/results/3cce559/turns
mkdir -p /tmp/turns
for r in int-dret/ippo-s3 int-dret/traco-dret-s2 int-oldend/traco-nocaf-s3; do
  n=$(echo $r | tr / -)
  env -u OPENBLAS_CORETYPE nice -n 5 runs/bin/traco-sumo-3cce559 export-fcd --run runs/$r \
    --checkpoint runs/$r/checkpoints/iter-000600.ckpt --episodes 3 --out /tmp/turns/$n.fcd.xml
  python3 $T/turns.py /tmp/turns/$n.fcd.xml /tmp/turns/$n.outcomes.csv > $T/turns-$n.txt
done
