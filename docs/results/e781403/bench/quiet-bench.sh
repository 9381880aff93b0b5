#!/bin/bash
# Pauses the two trainings (and their SUMO processes), measures the OpenBLAS kernels in a quiet machine, resumes them.
P="24960 24961 24966 24967"
trap 'kill -CONT $P' EXIT
kill -STOP $P
sleep 3
cd /work/main
L=target/release/deps/learn_update-60df28dafd8c8778
echo "== $(date -u +%T) load: $(cat /proc/loadavg)"
for round in 1 2; do for k in Haswell SkylakeX; do
  OPENBLAS_CORETYPE=$k $L ippo 256 5 1 2>&1 | tail -1
  OPENBLAS_CORETYPE=$k $L traco 256 5 1 2>&1 | tail -1
  OPENBLAS_CORETYPE=$k $L traco 256 5 1 64 2>&1 | tail -1
done; done
echo "== $(date -u +%T) load: $(cat /proc/loadavg)"
for k in Haswell SkylakeX; do
  echo "-- bench train, OPENBLAS_CORETYPE=$k"
  OPENBLAS_CORETYPE=$k target/release/traco-sumo bench train --algos ippo,traco --net tollgate --steps 2000 \
    --checkpoint runs/oldend/ippo-s1/checkpoints/last.ckpt --checkpoint runs/oldend/traco-s1/checkpoints/last.ckpt 2>&1 | grep -v "^iteration"
done
echo "== $(date -u +%T) load: $(cat /proc/loadavg)"
