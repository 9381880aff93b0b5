#!/bin/bash
# Copies a queue's records, no checkpoints, from its runs folder into a results folder:
#   bash tools/sync_records.sh RUNS_DIR RESULTS_DIR
# queue.log, eval-*.json/.log, train-*.log, and each run's config.toml and progress.csv.
S=$1; D=$2
mkdir -p "$D"
cp "$S"/queue.log "$S"/eval-*.json "$S"/eval-*.log "$S"/train-*.log "$D"/ 2>/dev/null
for r in "$S"/*-s[0-9]*; do
  [ -f "$r/progress.csv" ] || continue
  mkdir -p "$D/$(basename "$r")"; cp "$r/config.toml" "$r/progress.csv" "$D/$(basename "$r")/"
done
