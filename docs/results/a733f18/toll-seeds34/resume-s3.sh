#!/bin/bash
# TraCo seed 3 resumed in the session of 2026-12-24 22:03 UTC (its first session ended at 285.5k env steps), then its last checkpoint evaluated as the lane would have.
cd /work/main
B=runs/bin/traco-sumo-a733f18; R=runs/toll-seeds; run=$R/traco-s3
log() { echo "$(date +%H:%M:%S) $*" >> $R/queue.log; }
log "resume traco s3 from its last checkpoint (iteration 570, 285k; the session of its start ended at 286k) (OPENBLAS_CORETYPE=$OPENBLAS_CORETYPE)"
$B train --resume $run >> $R/train-traco-s3.log 2>&1
log "done traco s3 (resumed) rc=$?"
$B eval --run $run --episodes 10 --end reference --out $R/eval-traco-s3-300k-refend.json > $R/eval-traco-s3-300k.log 2>&1
log "evaluated traco s3 300k"
