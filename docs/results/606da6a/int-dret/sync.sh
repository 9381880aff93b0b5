#!/bin/bash
# Copies the realised-return probe's records (no checkpoints) from runs/int-dret into this folder.
cd /work/main
S=runs/int-dret; D=docs/results/606da6a/int-dret
cp $S/queue.log $S/eval-*.json $S/eval-*.log $S/train-*.log $D/ 2>/dev/null
for r in $S/*-s[0-9]; do
  [ -f $r/progress.csv ] || continue
  mkdir -p $D/$(basename $r); cp $r/config.toml $r/progress.csv $D/$(basename $r)/
done
