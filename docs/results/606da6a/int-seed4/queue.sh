#!/bin/bash
# Seed 4 of the intersection's three learners (RULE.md), two at a time (tools/lane_queue.sh),
# started once the ablation queue runs/int-vtot is done.
# Start from the repository's root: nohup bash docs/results/606da6a/int-seed4/queue.sh &
cd /work/main
until grep -q "queue done" runs/int-vtot/queue.log 2>/dev/null; do sleep 20; done
R=runs/int-seed4
mkdir -p $R; [ -f $R/jobs.txt ] || cp docs/results/606da6a/int-seed4/jobs.txt $R/jobs.txt
exec bash tools/lane_queue.sh runs/bin/traco-sumo-606da6a $R
