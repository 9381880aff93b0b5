#!/bin/bash
# Width runs on the tollgate at [256, 256]: two workers, each a list of jobs.
# job: NAME ALGO SEED [resume]
cd /work/main
B=runs/bin/traco-sumo
run_job() {
  name=$1; algo=$2; seed=$3; mode=$4
  d=runs/w256/$name
  echo "$(date -u +%FT%TZ) start $name" >> runs/w256/queue.log
  if [ "$mode" = resume ]; then
    $B train --resume $d --steps 300000 >> runs/w256/$name.log 2>&1
  else
    $B train --config runs/w256/tollgate-w256-$algo.toml --algo $algo --steps 300000 --seed $seed --out $d > runs/w256/$name.log 2>&1
  fi
  echo "$(date -u +%FT%TZ) trained $name rc=$?" >> runs/w256/queue.log
  $B eval --run $d --episodes 10 --out runs/w256/eval-$name-300k.json > runs/w256/eval-$name.log 2>&1
  echo "$(date -u +%FT%TZ) evaluated $name rc=$?" >> runs/w256/queue.log
}
worker() { while [ $# -gt 0 ]; do run_job $1 $2 $3 $4; shift 4; done; }
worker traco-s0 traco 0 resume  traco-s1 traco 1 new &
worker ippo-s0 ippo 0 new  ippo-s1 ippo 1 new  ippo-s2 ippo 2 new &
wait
echo "$(date -u +%FT%TZ) all done" >> runs/w256/queue.log
