#!/bin/bash
# Replaces queue6.sh's second runs at 13:32 UTC, when this host was found to set OPENBLAS_CORETYPE=Haswell for every
# process (OpenBLAS alone picks Cooperlake here, 1.4x faster updates; docs/benchmarks.md): the first runs (pid $2)
# go on as they are; after each, its evaluations as queue6.sh would, then the lane's TraCo-nocaf seed with the
# variable unset (OpenBLAS's own Cooperlake kernels), same binary and config. Lane a: after TraCo seed 0,
# TraCo-nocaf seed 2; lane b: after TraCo-nocaf seed 0, TraCo-nocaf seed 1.
cd /work/main
B=runs/bin/traco-sumo-a733f18
D=runs/oldend
C=$D/tollgate-oldend.toml
evals() {  # algo seed
  local R=$D/$1-s$2
  $B eval --run $R --episodes 10 --end reference --out $D/eval-$1-s$2-300k-refend.json > $D/eval-$1-s$2-300k.log 2>&1
  $B eval --run $R --episodes 10 --end reference --checkpoint $R/checkpoints/iter-000300.ckpt --out $D/eval-$1-s$2-150k-refend.json > $D/eval-$1-s$2-150k.log 2>&1
  echo "$(date -u +%T) eval $1 s$2 rc=$?" >> $D/queue.log
}
run() {  # algo seed, OpenBLAS's own kernel
  echo "$(date -u +%T) start $1 s$2 (OPENBLAS_CORETYPE unset)" >> $D/queue.log
  env -u OPENBLAS_CORETYPE $B train --config $C --algo $1 --steps 300000 --seed $2 --out $D/$1-s$2 > $D/train-$1-s$2.log 2>&1
  echo "$(date -u +%T) done $1 s$2 rc=$?" >> $D/queue.log
  evals $1 $2
}
while kill -0 $2 2>/dev/null; do sleep 20; done
case $1 in
  a) echo "$(date -u +%T) done traco s0 (pid $2 gone)" >> $D/queue.log; evals traco 0; run traco-nocaf 2 ;;
  b) echo "$(date -u +%T) done traco-nocaf s0 (pid $2 gone)" >> $D/queue.log; evals traco-nocaf 0; run traco-nocaf 1 ;;
esac
echo "$(date -u +%T) lane $1 finished" >> $D/queue.log
