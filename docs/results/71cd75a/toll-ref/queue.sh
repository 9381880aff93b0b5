#!/bin/bash
# Issue 11 on the tollgate under the reference's episode end: TraCo and TraCo-nocaf seed 0, 300k env
# steps, the tollgate's own config (configs/tollgate.toml: [256, 256], gamma 0.99), binary 9cc4ae5.
# Started at the end of the 2026-12-24 session; resume in the next with
#   runs/bin/traco-sumo-9cc4ae5 train --resume runs/toll-ref/traco-s0 --steps 300000
cd /work/main
B=runs/bin/traco-sumo-9cc4ae5
D=runs/toll-ref
for a in traco traco-nocaf; do
  ( echo "$(date -u +%T) start $a s0" >> $D/queue.log
    $B train --net tollgate --algo $a --steps 300000 --seed 0 --out $D/$a-s0 > $D/train-$a-s0.log 2>&1
    echo "$(date -u +%T) done $a s0 rc=$?" >> $D/queue.log ) &
done
wait
