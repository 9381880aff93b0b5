#!/bin/bash
# TraCo with alpha 4 and eq. 12 off on the intersection at gamma 0.999, seeds 0-2, 300k env steps,
# last checkpoint on the 10 held-out episodes; each starts when fewer than 3 trainings run (beside
# runs/seeds34/queue.sh's lanes). Binary 5d503b4.
cd /work/main
B=runs/bin/traco-sumo-5d503b4
D=runs/alpha4
C=$D/traco-alpha4-noascent-g999.toml
slot() { while [ "$(pgrep -fc 'traco-sumo-5d503b4 train')" -ge 3 ]; do sleep 20; done; }
for s in 0 1 2; do
  slot
  echo "$(date -u +%T) start alpha4 s$s" >> $D/queue.log
  (
    $B train --config $C --algo traco --steps 300000 --seed $s --out $D/traco-alpha4-s$s > $D/train-s$s.log 2>&1
    $B eval --run $D/traco-alpha4-s$s --episodes 10 --out $D/eval-traco-alpha4-s$s-300k.json > $D/eval-s$s.log 2>&1
    echo "$(date -u +%T) done alpha4 s$s rc=$?" >> $D/queue.log
  ) &
  sleep 60
done
wait
echo "$(date -u +%T) queue done" >> $D/queue.log
