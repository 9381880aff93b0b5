#!/bin/bash
# IPPO [256, 256] seed 0 without overlapped sampling, beside TraCo seed 1 (one free core).
cd /work/main
B=runs/bin/traco-sumo
echo "$(date -u +%FT%TZ) start ippo-sync-s0" >> runs/w256/queue.log
$B train --config runs/w256/tollgate-w256-ippo-sync.toml --algo ippo --steps 300000 --seed 0 --out runs/w256/ippo-sync-s0 > runs/w256/ippo-sync-s0.log 2>&1
echo "$(date -u +%FT%TZ) trained ippo-sync-s0 rc=$?" >> runs/w256/queue.log
$B eval --run runs/w256/ippo-sync-s0 --episodes 10 --out runs/w256/eval-ippo-sync-s0-300k.json > runs/w256/eval-ippo-sync-s0.log 2>&1
echo "$(date -u +%FT%TZ) evaluated ippo-sync-s0 rc=$?" >> runs/w256/queue.log
