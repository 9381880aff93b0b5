#!/bin/bash
# The quiet-window benchmarks of 2026-12-22 (commit 6e46f17's binaries): learn_update at
# [256, 256] with the coordinator and team critic at [256, 256] (unset) and [64, 64], IPPO
# beside; two rounds interleaved; then bench train on the [256, 256] tollgate policies.
cd /work/main
L=runs/bin/learn_update-6e46f17
echo "== $(date -u +%FT%TZ) load $(cut -d' ' -f1-3 /proc/loadavg); $(grep -m1 'model name' /proc/cpuinfo)"
for round in 1 2; do
  $L ippo 256 5 1
  $L traco 256 5 1
  $L traco 256 5 1 64
  $L ippo 64 5 1
  $L traco 64 5 1
done
echo "== $(date -u +%FT%TZ) load $(cut -d' ' -f1-3 /proc/loadavg)"
runs/bin/traco-sumo-6e46f17 bench train --net tollgate --algos ippo,traco --checkpoint runs/w256/ippo-s1/checkpoints/last.ckpt --checkpoint runs/w256/traco-s1/checkpoints/last.ckpt --steps 3000
echo "== $(date -u +%FT%TZ) done"
