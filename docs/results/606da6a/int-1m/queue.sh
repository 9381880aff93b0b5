#!/bin/bash
# The intersection's 300k protocol runs continued to 1 M env steps (RULE.md), two at a time,
# restartable: run it again in a later session and a job cut by the session's end resumes.
# Start from the repository's root: nohup bash docs/results/606da6a/int-1m/queue.sh > runs/int-1m.out 2>&1 &
cd /work/main
R=runs/int-1m
mkdir -p $R; cp docs/results/606da6a/int-1m/jobs.txt $R/jobs.txt
STEPS=1000000 EVAL_ITERS="1000 1500" exec bash tools/extend_queue.sh runs/bin/traco-sumo-606da6a $R
