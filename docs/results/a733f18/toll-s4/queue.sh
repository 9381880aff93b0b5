#!/bin/bash
# Tollgate seed 4 of TraCo and TraCo-nocaf, seed 3 of IPPO (RULE.md). From the repository's root:
#   nohup bash docs/results/a733f18/toll-s4/queue.sh > runs/toll-s4.out 2>&1 &
cd /work/main
R=runs/toll-s4
mkdir -p $R; [ -f $R/jobs.txt ] || cp docs/results/a733f18/toll-s4/jobs.txt $R/jobs.txt
exec bash tools/lane_queue.sh runs/bin/traco-sumo-a733f18 $R
