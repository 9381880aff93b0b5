#!/bin/bash
# Probes on the intersection (IPPO, 150k env steps, the reference's episode end, 7b83058's binary),
# one at a time on the core the retrain lanes free (starts when fewer than 3 trainings run):
# 1. gamma 0.999 (the 4d88aba IPPO cell config, one line changed), seeds 0 and 1: is the
#    discount what makes rushing pay (a success 150 steps away is worth 0.22 at gamma 0.99)?
# 2. runs/density/queue.sh's probe: 10 agents instead of 30, seed 0.
cd /work/main
B=runs/bin/traco-sumo-mh
slot() { while [ "$(pgrep -fc 'traco-sumo-mh train')" -ge 3 ]; do sleep 20; done; }
for s in 0 1; do
  slot
  echo "$(date -u +%T) start g999 s$s" >> runs/gamma999/queue.log
  $B train --config runs/gamma999/ippo-g999.toml --algo ippo --steps 150000 --seed $s --out runs/gamma999/ippo-g999-s$s > runs/gamma999/train-s$s.log 2>&1
  $B eval --run runs/gamma999/ippo-g999-s$s --episodes 10 --out runs/gamma999/eval-ippo-g999-s$s-150k.json > runs/gamma999/eval-s$s.log 2>&1
  echo "$(date -u +%T) done g999 s$s rc=$?" >> runs/gamma999/queue.log
done
slot
sed -i 's/^while \[/# (queued by runs\/gamma999\/queue.sh) while [/' runs/density/queue.sh
bash runs/density/queue.sh
