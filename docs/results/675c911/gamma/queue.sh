#!/bin/bash
# IPPO on the intersection with gamma 0.995 (one line changed from the 4d88aba grid's cell config), 150k steps, seeds 0 and 1 side by side.
cd /work/main
B=runs/bin/traco-sumo-675c911
for s in 0 1; do
  ( $B train --config runs/gamma/ippo-g995.toml --algo ippo --steps 150000 --seed $s --out runs/gamma/ippo-g995-s$s > runs/gamma/train-s$s.log 2>&1 && \
    $B eval --run runs/gamma/ippo-g995-s$s --episodes 10 --out runs/gamma/eval-ippo-g995-s$s-150k.json > runs/gamma/eval-s$s.log 2>&1; echo "seed $s done rc=$? $(date -u +%H:%M:%S)" >> runs/gamma/queue.log ) &
done
echo "started $(date -u +%H:%M:%S)" >> runs/gamma/queue.log
wait
