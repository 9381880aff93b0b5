#!/bin/bash
# Width runs on the tollgate at [256, 256], session of 2026-12-22 02:30 UTC: TraCo seed 2 and
# TraCo-nocaf seeds 0-2 (two workers). job: NAME ALGO SEED; a job whose folder has a
# checkpoint resumes it.
cd /work/main
B=runs/bin/traco-sumo
run_job() {
  name=$1; algo=$2; seed=$3
  d=runs/w256/$name
  echo "$(date -u +%FT%TZ) start $name" >> runs/w256/queue.log
  if [ -d $d/checkpoints ] && [ -n "$(ls $d/checkpoints 2>/dev/null)" ]; then
    $B train --resume $d --steps 300000 >> runs/w256/$name.log 2>&1
  else
    $B train --config runs/w256/tollgate-w256-$algo.toml --algo $algo --steps 300000 --seed $seed --out $d > runs/w256/$name.log 2>&1
  fi
  echo "$(date -u +%FT%TZ) trained $name rc=$?" >> runs/w256/queue.log
  $B eval --run $d --episodes 10 --out runs/w256/eval-$name-300k.json > runs/w256/eval-$name.log 2>&1
  echo "$(date -u +%FT%TZ) evaluated $name rc=$?" >> runs/w256/queue.log
}
worker() { while [ $# -gt 0 ]; do run_job $1 $2 $3; shift 3; done; }
worker traco-s2 traco 2  traco-nocaf-s1 traco-nocaf 1 &
worker traco-nocaf-s0 traco-nocaf 0  traco-nocaf-s2 traco-nocaf 2 &
wait
echo "$(date -u +%FT%TZ) all done (queue2)" >> runs/w256/queue.log
