#!/bin/bash
# Replaces queue.sh's lane b at 11:00 (two earlier replacement scripts were stopped before they started a run), when the speed (60 env steps/s per TraCo lane) showed that a third TraCo run of 300k would not end in this session: IPPO seed 1 after TraCo seed 2; TraCo seed 0 and TraCo-nocaf are left for a later session.
# Lane e: after the TraCo seed-2 training (pid $2), its evaluations, then IPPO seed 1.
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
while kill -0 $2 2>/dev/null; do sleep 20; done
case $1 in
  e) echo "$(date -u +%T) done traco s2 (pid $2 gone)" >> $D/queue.log; evals traco 2; run ippo 1 ;;
esac
echo "$(date -u +%T) lane $1 finished" >> $D/queue.log
