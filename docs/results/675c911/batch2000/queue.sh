#!/bin/bash
# IPPO on the intersection with train_batch 2000 (CoPO torch IPPO) (one line changed from the 4d88aba grid's cell config), 300k steps, seeds 0 and 1 side by side.
cd /work/main
B=runs/bin/traco-sumo-675c911
for s in 0 1; do
  ( $B train --config runs/b2000/ippo-b2000.toml --algo ippo --steps 300000 --seed $s --out runs/b2000/ippo-b2000-s$s > runs/b2000/train-s$s.log 2>&1 && \
    $B eval --run runs/b2000/ippo-b2000-s$s --episodes 10 --out runs/b2000/eval-ippo-b2000-s$s-300k.json > runs/b2000/eval-s$s.log 2>&1; echo "seed $s done rc=$? $(date -u +%H:%M:%S)" >> runs/b2000/queue.log ) &
done
echo "started $(date -u +%H:%M:%S)" >> runs/b2000/queue.log
wait
