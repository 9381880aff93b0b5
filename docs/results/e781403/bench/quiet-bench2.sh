#!/bin/bash
# Pauses the two trainings (and their SUMO processes), measures OpenBLAS's own pick (Cooperlake) beside SkylakeX and Haswell, resumes them.
P="24960 24961 24966 24967"
trap 'kill -CONT $P' EXIT
kill -STOP $P
sleep 3
cd /work/main
L=target/release/deps/learn_update-60df28dafd8c8778
echo "== $(date -u +%T) load: $(cat /proc/loadavg)"
for round in 1 2; do for k in Haswell SkylakeX Cooperlake; do
  OPENBLAS_CORETYPE=$k $L ippo 256 5 1 2>&1 | tail -1
  OPENBLAS_CORETYPE=$k $L traco 256 5 1 64 2>&1 | tail -1
done; done
echo "== $(date -u +%T) load: $(cat /proc/loadavg)"
