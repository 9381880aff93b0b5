#!/bin/bash
# Copies IPPO seeds 3 and 4's records (no checkpoints) from runs/toll-ippo into this folder.
cd /work/main && bash tools/sync_records.sh runs/toll-ippo docs/results/a733f18/toll-ippo-s3
