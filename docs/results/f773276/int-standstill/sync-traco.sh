#!/bin/bash
# Copies the TraCo and TraCo-nocaf penalty runs' records (no checkpoints) from
# runs/int-standstill-traco into traco/ here (RULE-traco.md).
cd /work/main && bash tools/sync_records.sh runs/int-standstill-traco docs/results/f773276/int-standstill/traco
