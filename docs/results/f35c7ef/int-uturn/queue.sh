#!/bin/bash
# The intersection's protocol on the net with the U-turn at the junction's mouth (RULE.md): TraCo,
# TraCo-nocaf and IPPO, seeds 0-4, 300k env steps, two at a time (tools/lane_queue.sh).
# Start from the repository's root: nohup bash docs/results/f35c7ef/int-uturn/queue.sh > runs/int-uturn.out 2>&1 &
cd /work/main
R=runs/int-uturn
mkdir -p $R; [ -f $R/jobs.txt ] || cp docs/results/f35c7ef/int-uturn/jobs.txt $R/jobs.txt
exec bash tools/lane_queue.sh runs/bin/traco-sumo-f35c7ef $R
