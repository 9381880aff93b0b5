#!/bin/bash
# Copies the 1 M runs' records (no checkpoints) from runs/int-1m into this folder (RULE.md).
cd /work/main && bash tools/sync_records.sh runs/int-1m docs/results/606da6a/int-1m
