#!/bin/bash
# Replaces queue7.sh at 13:40 UTC, before it started anything: the second runs keep the host's OPENBLAS_CORETYPE=Haswell
# after all. With it, TraCo-nocaf seeds 1 and 2 are fa742c7's TraCo-nocaf trainings bit for bit (seed 0's rows already
# are), as TraCo's and IPPO's seeds are, so the three algorithms are compared on the very trainings of fa742c7 and no
# seed is drawn again with another kernel's rounding. After each first run (pid $2), its evaluations, then the lane's
# TraCo-nocaf seed. Lane a: after TraCo seed 0, TraCo-nocaf seed 2; lane b: after TraCo-nocaf seed 0, seed 1.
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
  echo "$(date -u +%T) start $1 s$2 (OPENBLAS_CORETYPE=$OPENBLAS_CORETYPE)" >> $D/queue.log
  $B train --config $C --algo $1 --steps 300000 --seed $2 --out $D/$1-s$2 > $D/train-$1-s$2.log 2>&1
  echo "$(date -u +%T) done $1 s$2 rc=$?" >> $D/queue.log
  evals $1 $2
}
while kill -0 $2 2>/dev/null; do sleep 20; done
case $1 in
  a) echo "$(date -u +%T) done traco s0 (pid $2 gone)" >> $D/queue.log; evals traco 0; run traco-nocaf 2 ;;
  b) echo "$(date -u +%T) done traco-nocaf s0 (pid $2 gone)" >> $D/queue.log; evals traco-nocaf 0; run traco-nocaf 1 ;;
esac
echo "$(date -u +%T) lane $1 finished" >> $D/queue.log
