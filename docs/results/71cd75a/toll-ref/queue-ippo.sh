#!/bin/bash
# The tollgate under the reference's end, IPPO seed 0 (configs/tollgate.toml: [256, 256], gamma 0.99),
# 300k env steps, binary 71cd75a (IPPO's code is 9cc4ae5's), last checkpoint on the 10 held-out
# episodes; starts when runs/dret's tollgate probe has ended.
cd /work/main
B=runs/bin/traco-sumo-71cd75a
D=runs/toll-ref
until grep -q "done toll-dret s0" runs/dret/queue.log; do sleep 20; done
echo "$(date -u +%T) start ippo s0" >> $D/queue.log
$B train --net tollgate --algo ippo --steps 300000 --seed 0 --out $D/ippo-s0 > $D/train-ippo-s0.log 2>&1
$B eval --run $D/ippo-s0 --episodes 10 --out $D/eval-ippo-s0-300k.json > $D/eval-ippo-s0.log 2>&1
echo "$(date -u +%T) done ippo s0 rc=$?" >> $D/queue.log
