#!/usr/bin/env bash
# Waits for the small grid, then runs the IPPO width / overlap runs two at a time.
while pgrep -f "experiment run configs/experiments/small.toml" > /dev/null; do sleep 20; done
cd /work/main/runs/w
printf '%s\n' "ippo-w256 0" "ippo-w256-sync 0" "ippo-w64 0" "ippo-w128 0" "ippo-w256 1" "ippo-w64 1" "ippo-w128 1" \
  | xargs -P 2 -L 1 bash -c './job.sh $0 $1 100000 ippo'
echo "queue done $(date -u +%H:%M)" >> done.txt
