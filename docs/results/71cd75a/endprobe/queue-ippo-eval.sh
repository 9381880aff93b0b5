#!/bin/bash
# The evaluations of queue-ippo.sh's run (its queue was replaced once the training had started, for a binary
# with eval --end: 210afe1; the training itself is 71cd75a's).
cd /work/main
B=runs/bin/traco-sumo-210afe1
D=runs/endprobe
while kill -0 30999 2>/dev/null; do sleep 10; done
echo "$(date -u +%T) done ippo oldend s0 training" >> $D/queue.log
$B eval --run $D/ippo-oldend-s0 --episodes 10 --end reference --out $D/eval-ippo-oldend-s0-150k-refend.json > $D/eval-ippo-refend.log 2>&1
$B eval --run $D/ippo-oldend-s0 --episodes 10 --out $D/eval-ippo-oldend-s0-150k-oldend.json > $D/eval-ippo-oldend.log 2>&1
echo "$(date -u +%T) eval ippo oldend s0 rc=$?" >> $D/queue.log
