#!/bin/bash
# Evaluation curve of the TraCo seeds 1 and 2 (old-end training): the checkpoints at 50k, 100k, 200k, 250k env
# steps (iterations 100, 200, 400, 500), under the reference's end, 10 held-out episodes; 150k and 300k are queue.sh's.
cd /work/main
B=runs/bin/traco-sumo-a733f18
D=runs/oldend
for s in 1 2; do for it in 100 200 400 500; do
  k=$((it / 2))
  $B eval --run $D/traco-s$s --episodes 10 --end reference --checkpoint $D/traco-s$s/checkpoints/iter-000$it.ckpt --out $D/eval-traco-s$s-${k}k-refend.json > $D/eval-traco-s$s-${k}k.log 2>&1
  echo "$(date -u +%T) curve eval traco s$s ${k}k rc=$?" >> $D/queue.log
done; done
