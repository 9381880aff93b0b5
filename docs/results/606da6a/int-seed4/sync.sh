#!/bin/bash
# Copies the seed-4 records (no checkpoints) from runs/int-seed4 into this folder.
cd /work/main && bash tools/sync_records.sh runs/int-seed4 docs/results/606da6a/int-seed4
