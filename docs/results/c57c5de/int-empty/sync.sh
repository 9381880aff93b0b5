#!/bin/bash
# Copies the runs' records (no checkpoints) from runs/int-empty into this folder.
cd /work/main && bash tools/sync_records.sh runs/int-empty docs/results/c57c5de/int-empty
