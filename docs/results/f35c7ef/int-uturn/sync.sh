#!/bin/bash
# Copies the runs' records (no checkpoints) from runs/int-uturn into this folder.
cd /work/main && bash tools/sync_records.sh runs/int-uturn docs/results/f35c7ef/int-uturn
