#!/bin/bash
# TraCo at [256, 256] with the coordinator and team critic at [64, 64] (traco.coordinator_hidden,
# traco.team_hidden; commit 65e4f9b's binary), seed 0, at nice 10 beside queue2.sh.
cd /work/main
B=runs/bin/traco-sumo-65e4f9b
name=traco-team64-s0; d=runs/w256/$name
echo "$(date -u +%FT%TZ) start $name" >> runs/w256/queue.log
if [ -n "$(ls $d/checkpoints 2>/dev/null)" ]; then
  $B train --resume $d --steps 300000 >> runs/w256/$name.log 2>&1
else
  $B train --config runs/w256/tollgate-w256-traco-team64.toml --algo traco --steps 300000 --seed 0 --out $d > runs/w256/$name.log 2>&1
fi
echo "$(date -u +%FT%TZ) trained $name rc=$?" >> runs/w256/queue.log
$B eval --run $d --episodes 10 --out runs/w256/eval-$name-300k.json > runs/w256/eval-$name.log 2>&1
echo "$(date -u +%FT%TZ) evaluated $name rc=$?" >> runs/w256/queue.log
