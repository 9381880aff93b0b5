#!/bin/bash
# After queue4.sh's lane e (pid $1: IPPO seed 1): the batch probe, TraCo seed 0 on the tollgate under the
# reference's end with the batch counted in agent-steps (tollgate-agentbatch.toml), 150k env steps, evaluated
# at its last checkpoint (the reference's end, which it trained with).
cd /work/main
B=runs/bin/traco-sumo-a733f18
D=runs/oldend
while kill -0 $1 2>/dev/null; do sleep 20; done
R=$D/traco-agentbatch-s0
echo "$(date -u +%T) start traco agentbatch s0" >> $D/queue.log
$B train --config $D/tollgate-agentbatch.toml --algo traco --steps 150000 --seed 0 --out $R > $D/train-traco-agentbatch-s0.log 2>&1
echo "$(date -u +%T) done traco agentbatch s0 rc=$?" >> $D/queue.log
$B eval --run $R --episodes 10 --out $D/eval-traco-agentbatch-s0-150k.json > $D/eval-traco-agentbatch-s0-150k.log 2>&1
echo "$(date -u +%T) eval traco agentbatch s0 rc=$?" >> $D/queue.log
