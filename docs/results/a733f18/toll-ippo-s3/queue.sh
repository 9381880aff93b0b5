#!/bin/bash
# IPPO's tollgate seed 3 (README.md), started once the ablation queue runs/int-vtot is done.
# Start from the repository's root: nohup bash docs/results/a733f18/toll-ippo-s3/queue.sh &
cd /work/main
until grep -q "queue done" runs/int-vtot/queue.log 2>/dev/null; do sleep 20; done
R=runs/toll-ippo
mkdir -p $R; [ -f $R/jobs.txt ] || cp docs/results/a733f18/toll-ippo-s3/jobs.txt $R/jobs.txt
KEEP_CORETYPE=1 exec bash tools/lane_queue.sh runs/bin/traco-sumo-a733f18 $R
