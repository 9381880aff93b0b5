#!/bin/bash
# Copies the runs' records (no checkpoints) from runs/toll-s4 into this folder.
cd /work/main && bash tools/sync_records.sh runs/toll-s4 docs/results/a733f18/toll-s4
