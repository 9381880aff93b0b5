#!/bin/bash
# IPPO on the intersection with the previous lidar scan in the observation ([env] lidar_frames = 2),
# the 4d88aba grid's IPPO cell config otherwise; 150k env steps, seeds 0 and 1 side by side.
cd /work/main
B=runs/bin/traco-sumo-lf
for s in 0 1; do
  ( $B train --config runs/lf/ippo-lf2.toml --algo ippo --steps 150000 --seed $s --out runs/lf/ippo-lf2-s$s > runs/lf/train-s$s.log 2>&1 && \
    $B eval --run runs/lf/ippo-lf2-s$s --episodes 10 --out runs/lf/eval-ippo-lf2-s$s-150k.json > runs/lf/eval-s$s.log 2>&1; echo "seed $s done rc=$? $(date -u +%H:%M:%S)" >> runs/lf/queue.log ) &
done
echo "started $(date -u +%H:%M:%S)" >> runs/lf/queue.log
wait
