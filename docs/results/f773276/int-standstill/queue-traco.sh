#!/bin/bash
# TraCo and TraCo-nocaf with the junction standstill penalty, seeds 0-4 (RULE-traco.md). From the root:
#   nohup bash docs/results/f773276/int-standstill/queue-traco.sh > runs/int-standstill-traco.out 2>&1 &
cd /work/main
R=runs/int-standstill-traco
mkdir -p $R; [ -f $R/jobs.txt ] || cp docs/results/f773276/int-standstill/jobs-traco.txt $R/jobs.txt
exec bash tools/lane_queue.sh runs/bin/traco-sumo-f773276 $R
