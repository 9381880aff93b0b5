#!/bin/bash
# Seed 4 of the intersection's three learners (RULE.md), two at a time (tools/lane_queue.sh),
# started beside the ablation queue runs/int-vtot (see RULE.md's last paragraph).
# Start from the repository's root: nohup bash docs/results/606da6a/int-seed4/queue.sh &
cd /work/main
R=runs/int-seed4
mkdir -p $R; [ -f $R/jobs.txt ] || cp docs/results/606da6a/int-seed4/jobs.txt $R/jobs.txt
exec bash tools/lane_queue.sh runs/bin/traco-sumo-606da6a $R
