#!/bin/bash
# IPPO on the intersection with the junction standstill penalty, seeds 0-4 (RULE.md). From the root:
#   nohup bash docs/results/f773276/int-standstill/queue.sh > runs/int-standstill.out 2>&1 &
cd /work/main
R=runs/int-standstill
mkdir -p $R; [ -f $R/jobs.txt ] || cp docs/results/f773276/int-standstill/jobs.txt $R/jobs.txt
exec bash tools/lane_queue.sh runs/bin/traco-sumo-f773276 $R
