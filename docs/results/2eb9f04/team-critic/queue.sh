#!/bin/bash
# Probe: does the dueling Q_tot (traco.q_dueling) make A^D depend on the action? Intersection,
# TraCo, seed 0, 30k env steps, plain against dueling, commit 6e46f17's binary, at nice 10
# beside the tollgate runs. The number looked at: progress.csv's team_advantage_scale.
cd /work/main
B=runs/bin/traco-sumo-6e46f17
for v in plain dueling; do
  echo "$(date -u +%FT%TZ) start $v" >> runs/dueling/queue.log
  $B train --config runs/dueling/intersection-$v.toml --algo traco --steps 30000 --seed 0 --out runs/dueling/$v-s0 > runs/dueling/$v-s0.log 2>&1
  echo "$(date -u +%FT%TZ) trained $v rc=$?" >> runs/dueling/queue.log
done
