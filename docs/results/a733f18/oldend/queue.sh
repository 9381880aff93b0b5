#!/bin/bash
# Issue 11: the tollgate trained under the old episode end (end_at_horizon = true) and evaluated under the
# reference's (eval --end reference), 300k env steps, last checkpoint, 10 held-out episodes; the 150k checkpoint
# (iteration 300) is evaluated too. Seeds 1 and 2 of TraCo, seeds 0-2 of IPPO. Lane = $1.
cd /work/main
B=runs/bin/traco-sumo-$(git rev-parse --short HEAD)
D=runs/oldend
C=$D/tollgate-oldend.toml
run() {  # algo seed
  local R=$D/$1-s$2
  echo "$(date -u +%T) start $1 s$2" >> $D/queue.log
  $B train --config $C --algo $1 --steps 300000 --seed $2 --out $R > $D/train-$1-s$2.log 2>&1
  echo "$(date -u +%T) done $1 s$2 rc=$?" >> $D/queue.log
  $B eval --run $R --episodes 10 --end reference --out $D/eval-$1-s$2-300k-refend.json > $D/eval-$1-s$2-300k.log 2>&1
  $B eval --run $R --episodes 10 --end reference --checkpoint $R/checkpoints/iter-000300.ckpt --out $D/eval-$1-s$2-150k-refend.json > $D/eval-$1-s$2-150k.log 2>&1
  echo "$(date -u +%T) eval $1 s$2 rc=$?" >> $D/queue.log
}
case $1 in
  a) run traco 1; run ippo 0; run ippo 2 ;;
  b) run traco 2; run ippo 1 ;;
esac
echo "$(date -u +%T) lane $1 finished" >> $D/queue.log
