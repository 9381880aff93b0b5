#!/bin/bash
# Resume of queue.sh's two trainings in the session of 2026-12-24 04:4x UTC (same binary 9cc4ae5).
cd /work/main
B=runs/bin/traco-sumo-9cc4ae5
D=runs/toll-ref
for a in traco traco-nocaf; do
  ( echo "$(date -u +%T) resume $a s0" >> $D/queue.log
    $B train --resume $D/$a-s0 --steps 300000 >> $D/train-$a-s0.log 2>&1
    echo "$(date -u +%T) done $a s0 rc=$?" >> $D/queue.log ) &
done
wait
