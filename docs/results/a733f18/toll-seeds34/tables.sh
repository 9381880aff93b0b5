#!/bin/bash
# Prints the tollgate's tables over seeds 0-3 (the seed-3 section's): ../toll-s4/tables.sh without
# seed 4 (the same training and evaluation). Run from the root.
SEEDS=0-3 exec bash docs/results/a733f18/toll-s4/tables.sh
