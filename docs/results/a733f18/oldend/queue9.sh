#!/bin/bash
# Replaces queue8.sh's lane a at 14:11 UTC: after TraCo seed 0 (pid $1), its evaluations only. TraCo-nocaf seed 2 is
# left for the next session: started now it would not end in this one, and it would slow TraCo-nocaf seed 1 (lane b),
# which can end alone.
cd /work/main
B=runs/bin/traco-sumo-a733f18
D=runs/oldend
while kill -0 $1 2>/dev/null; do sleep 20; done
echo "$(date -u +%T) done traco s0 (pid $1 gone)" >> $D/queue.log
R=$D/traco-s0
$B eval --run $R --episodes 10 --end reference --out $D/eval-traco-s0-300k-refend.json > $D/eval-traco-s0-300k.log 2>&1
$B eval --run $R --episodes 10 --end reference --checkpoint $R/checkpoints/iter-000300.ckpt --out $D/eval-traco-s0-150k-refend.json > $D/eval-traco-s0-150k.log 2>&1
echo "$(date -u +%T) eval traco s0 rc=$?" >> $D/queue.log
echo "$(date -u +%T) lane a finished" >> $D/queue.log
