#!/bin/bash
# Copies the tollgate seeds' records (no checkpoints) from runs/toll-seeds into this folder.
cd /work/main && bash tools/sync_records.sh runs/toll-seeds docs/results/a733f18/toll-seeds34
