#!/bin/bash
# The tollgate's tables over seeds 0-4 of all three learners: ../toll-s4/tables.sh with IPPO's
# seeds 3 and 4 from this folder (the same training and evaluation). Run from the root.
I=docs/results/a733f18/toll-ippo-s3
IPPO_SEEDS=0-4 IPPO_300K="$I/eval-ippo-s*-300k.json" IPPO_150K="$I/eval-ippo-s*-150k.json" \
  exec bash docs/results/a733f18/toll-s4/tables.sh
