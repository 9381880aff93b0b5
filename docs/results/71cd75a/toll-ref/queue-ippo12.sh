#!/bin/bash
# IPPO seeds 1 and 2 on the tollgate under the reference's end (as queue-ippo.sh's seed 0): seed 1 when
# the end-rule probe has ended, seed 2 when seed 0 has.
cd /work/main
B=runs/bin/traco-sumo-71cd75a
D=runs/toll-ref
one() {
  echo "$(date -u +%T) start ippo s$1" >> $D/queue.log
  $B train --net tollgate --algo ippo --steps 300000 --seed $1 --out $D/ippo-s$1 > $D/train-ippo-s$1.log 2>&1
  $B eval --run $D/ippo-s$1 --episodes 10 --out $D/eval-ippo-s$1-300k.json > $D/eval-ippo-s$1.log 2>&1
  echo "$(date -u +%T) done ippo s$1 rc=$?" >> $D/queue.log
}
( until grep -q "done oldend s0" runs/endprobe/queue.log; do sleep 20; done; one 1 ) &
( until grep -q "done ippo s0" $D/queue.log; do sleep 20; done; one 2 ) &
wait
