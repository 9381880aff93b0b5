#!/bin/bash
# Session 2026-12-24: the tollgate's missing seeds under the old-end training (tollgate-oldend.toml), binary a733f18
# as the other seeds, evaluated under the reference's end at 300k (last checkpoint) and 150k (iteration 300).
# Lane a: TraCo seed 0, then TraCo-nocaf seed 2. Lane b: TraCo-nocaf seeds 0 and 1.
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
run() {  # algo seed
  echo "$(date -u +%T) start $1 s$2" >> $D/queue.log
  $B train --config $C --algo $1 --steps 300000 --seed $2 --out $D/$1-s$2 > $D/train-$1-s$2.log 2>&1
  echo "$(date -u +%T) done $1 s$2 rc=$?" >> $D/queue.log
  evals $1 $2
}
case $1 in
  a) run traco 0; run traco-nocaf 2 ;;
  b) run traco-nocaf 0; run traco-nocaf 1 ;;
esac
echo "$(date -u +%T) lane $1 finished" >> $D/queue.log
