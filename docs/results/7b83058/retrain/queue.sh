#!/bin/bash
# The 4d88aba grid's intersection cells (IPPO, then TraCo-nocaf; [64, 64], 300k env steps) retrained
# with the reference's episode end (agents on the road at the horizon drive on), one after another on
# one core; last checkpoint, 10 held-out episodes (seeds 1000000-1000009), deterministic.
cd /work/main
B=runs/bin/traco-sumo-mh
run() { # algo seed
  echo "$(date -u +%T) start $1 s$2" >> runs/mh-train/queue.log
  $B train --config runs/mh-train/intersection-$1.toml --algo $1 --steps 300000 --seed $2 --out runs/mh-train/intersection-$1-s$2 > runs/mh-train/train-$1-s$2.log 2>&1
  $B eval --run runs/mh-train/intersection-$1-s$2 --episodes 10 --out runs/mh-train/eval-$1-s$2-300k.json > runs/mh-train/eval-$1-s$2.log 2>&1
  echo "$(date -u +%T) done $1 s$2 rc=$?" >> runs/mh-train/queue.log
}
for s in 0 1 2; do run ippo $s; done
for s in 0 1 2; do run traco-nocaf $s; done
