#!/bin/bash
# Issue 11 probe: TraCo (the paper's A^D form, default) on the tollgate trained under the old episode end
# (end_at_horizon = true; one line over configs/tollgate.toml), seed 0, 150k env steps, binary 71cd75a,
# against docs/results/fa742c7/width/traco-s0 (old end, same config otherwise) and runs/toll-ref/traco-s0
# (reference end). Replaces lane 1 of runs/dret/queue.sh (its dret s1): first waits for the tollgate
# TraCo-nocaf training to end and evaluates it.
cd /work/main
B=runs/bin/traco-sumo-71cd75a
D=runs/endprobe
T=runs/toll-ref
until grep -q "done traco-nocaf s0" $T/queue.log; do sleep 30; done
runs/bin/traco-sumo-9cc4ae5 eval --run $T/traco-nocaf-s0 --episodes 10 --out $T/eval-traco-nocaf-s0-300k.json > $T/eval-traco-nocaf-s0.log 2>&1
echo "$(date -u +%T) eval traco-nocaf s0 rc=$?" >> $T/queue.log
echo "$(date -u +%T) start oldend s0" >> $D/queue.log
$B train --config $D/tollgate-traco-oldend.toml --algo traco --steps 150000 --seed 0 --out $D/traco-oldend-s0 > $D/train-s0.log 2>&1
echo "$(date -u +%T) done oldend s0 rc=$?" >> $D/queue.log
