#!/bin/bash
# Copies the ablation's records (no checkpoints) from runs/int-vtot into this folder.
cd /work/main
S=runs/int-vtot; D=docs/results/2aafff0/int-vtot
cp $S/queue.log $S/eval-*.json $S/eval-*.log $S/train-*.log $D/ 2>/dev/null
for r in $S/*-s[0-9]; do
  [ -f $r/progress.csv ] || continue
  mkdir -p $D/$(basename $r); cp $r/config.toml $r/progress.csv $D/$(basename $r)/
done
