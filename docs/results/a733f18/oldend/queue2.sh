#!/bin/bash
# Added at 09:55 once the speed (about 120 env steps/s per lane) was known. Lane c: after queue.sh's lane a
# (pid $2), TraCo-nocaf seed 0. Lane d: after lane b (pid $2), TraCo seed 0 and TraCo-nocaf seed 1.
cd /work/main
B=runs/bin/traco-sumo-a733f18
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
while kill -0 $2 2>/dev/null; do sleep 30; done
case $1 in
  c) run traco-nocaf 0 ;;
  d) run traco 0; run traco-nocaf 1 ;;
esac
echo "$(date -u +%T) lane $1 finished" >> $D/queue.log
