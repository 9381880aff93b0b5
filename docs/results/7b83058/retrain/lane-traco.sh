#!/bin/bash
# Lane C (started 12:23 beside lanes A and B): the grid's TraCo cell ([64, 64]), seeds 0, 1, 2 in turn,
# same commands as queue.sh.
cd /work/main
B=runs/bin/traco-sumo-mh
for s in 0 1 2; do
  echo "$(date -u +%T) start traco s$s" >> runs/mh-train/queue.log
  $B train --config runs/mh-train/intersection-traco.toml --algo traco --steps 300000 --seed $s --out runs/mh-train/intersection-traco-s$s > runs/mh-train/train-traco-s$s.log 2>&1
  $B eval --run runs/mh-train/intersection-traco-s$s --episodes 10 --out runs/mh-train/eval-traco-s$s-300k.json > runs/mh-train/eval-traco-s$s.log 2>&1
  echo "$(date -u +%T) done traco s$s rc=$?" >> runs/mh-train/queue.log
done
