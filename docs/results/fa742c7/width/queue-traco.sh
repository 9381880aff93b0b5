#!/bin/bash
# The TraCo half of the width runs, after worker 1 of queue.sh was stopped (so that seed 1
# starts now, beside the others): eval of seed 0 when its training ends; seed 1 from scratch.
cd /work/main
B=runs/bin/traco-sumo
(
  while kill -0 23473 2>/dev/null; do sleep 20; done
  echo "$(date -u +%FT%TZ) trained traco-s0 (pid 23473 gone)" >> runs/w256/queue.log
  $B eval --run runs/w256/traco-s0 --episodes 10 --out runs/w256/eval-traco-s0-300k.json > runs/w256/eval-traco-s0.log 2>&1
  echo "$(date -u +%FT%TZ) evaluated traco-s0 rc=$?" >> runs/w256/queue.log
) &
echo "$(date -u +%FT%TZ) start traco-s1" >> runs/w256/queue.log
$B train --config runs/w256/tollgate-w256-traco.toml --algo traco --steps 300000 --seed 1 --out runs/w256/traco-s1 > runs/w256/traco-s1.log 2>&1
echo "$(date -u +%FT%TZ) trained traco-s1 rc=$?" >> runs/w256/queue.log
$B eval --run runs/w256/traco-s1 --episodes 10 --out runs/w256/eval-traco-s1-300k.json > runs/w256/eval-traco-s1.log 2>&1
echo "$(date -u +%FT%TZ) evaluated traco-s1 rc=$?" >> runs/w256/queue.log
wait
