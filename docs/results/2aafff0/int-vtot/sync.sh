#!/bin/bash
# Copies the ablation's records (no checkpoints) from runs/int-vtot into this folder.
cd /work/main && bash tools/sync_records.sh runs/int-vtot docs/results/2aafff0/int-vtot
