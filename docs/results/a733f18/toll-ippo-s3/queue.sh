#!/bin/bash
# IPPO's tollgate seed 3 (README.md); it starts at once (it waited on this session's ablation queue
# when it was written, and was stopped before it began: README.md).
# Start from the repository's root: nohup bash docs/results/a733f18/toll-ippo-s3/queue.sh &
cd /work/main
R=runs/toll-ippo
mkdir -p $R; [ -f $R/jobs.txt ] || cp docs/results/a733f18/toll-ippo-s3/jobs.txt $R/jobs.txt
KEEP_CORETYPE=1 exec bash tools/lane_queue.sh runs/bin/traco-sumo-a733f18 $R
