#!/bin/bash
# The empty domain's frequency on the intersection (lone.py), in one evaluation episode of the
# protocol's TraCo seed 2 (runs/int-uturn/traco-dret-s2, not committed; 2026-12-25 15:05 UTC,
# nice 19 beside the two trainings of queue.sh). From the root: bash docs/results/c57c5de/int-empty/lone.sh
env -u OPENBLAS_CORETYPE nice -n 19 target/release/traco-sumo export-fcd --run runs/int-uturn/traco-dret-s2 --seed 1000000 --out /tmp/tr2.fcd.xml > /dev/null
python3 docs/results/c57c5de/int-empty/lone.py /tmp/tr2.fcd.xml > docs/results/c57c5de/int-empty/lone.txt
