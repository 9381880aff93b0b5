#!/bin/bash
# RULE.md's runs: TraCo with the empty-domain null order and TraCo-nocaf without dropout, seeds
# 0-2, 300k env steps, two at a time (tools/lane_queue.sh).
# Start from the repository's root: nohup bash docs/results/c57c5de/int-empty/queue.sh > runs/int-empty.out 2>&1 &
cd /work/main
R=runs/int-empty
mkdir -p $R; [ -f $R/jobs.txt ] || cp docs/results/c57c5de/int-empty/jobs.txt $R/jobs.txt
exec bash tools/lane_queue.sh runs/bin/traco-sumo-c57c5de $R
