#!/bin/bash
# IPPO seed 0 on the tollgate trained under the old episode end (tollgate-oldend.toml: configs/tollgate.toml
# + end_at_horizon = true), 150k env steps, binary 71cd75a, evaluated under the reference end (eval --end
# reference) and the old one: the counterpart of traco-oldend-s0.
cd /work/main
B=runs/bin/traco-sumo-71cd75a
D=runs/endprobe
echo "$(date -u +%T) start ippo oldend s0" >> $D/queue.log
$B train --config $D/tollgate-oldend.toml --algo ippo --steps 150000 --seed 0 --out $D/ippo-oldend-s0 > $D/train-ippo-s0.log 2>&1
$B eval --run $D/ippo-oldend-s0 --episodes 10 --end reference --out $D/eval-ippo-oldend-s0-150k-refend.json > $D/eval-ippo-refend.log 2>&1
$B eval --run $D/ippo-oldend-s0 --episodes 10 --out $D/eval-ippo-oldend-s0-150k-oldend.json > $D/eval-ippo-oldend.log 2>&1
echo "$(date -u +%T) done ippo oldend s0 rc=$?" >> $D/queue.log
