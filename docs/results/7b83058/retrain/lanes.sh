#!/bin/bash
# Replaces queue.sh after its first cell had started (12:12:52; queue.sh was stopped at 12:20 so that
# two cells run at once): lane A finishes IPPO s0 (waits for its training), then IPPO s1, s2 and
# TraCo-nocaf s2; lane B runs TraCo-nocaf s0 and s1. Same commands as queue.sh.
cd /work/main
B=runs/bin/traco-sumo-mh
ev() {
  $B eval --run runs/mh-train/intersection-$1-s$2 --episodes 10 --out runs/mh-train/eval-$1-s$2-300k.json > runs/mh-train/eval-$1-s$2.log 2>&1
  echo "$(date -u +%T) done $1 s$2 rc=$?" >> runs/mh-train/queue.log
}
run() { # algo seed
  echo "$(date -u +%T) start $1 s$2" >> runs/mh-train/queue.log
  $B train --config runs/mh-train/intersection-$1.toml --algo $1 --steps 300000 --seed $2 --out runs/mh-train/intersection-$1-s$2 > runs/mh-train/train-$1-s$2.log 2>&1
  ev $1 $2
}
(
  while pgrep -f "intersection-ippo.toml --algo ippo --steps 300000 --seed 0" > /dev/null; do sleep 10; done
  ev ippo 0; run ippo 1; run ippo 2; run traco-nocaf 2
) &
( run traco-nocaf 0; run traco-nocaf 1 ) &
wait
