#!/bin/bash
# Copies the runs' records (no checkpoints) from runs/int-standstill into this folder.
cd /work/main && bash tools/sync_records.sh runs/int-standstill docs/results/f773276/int-standstill
