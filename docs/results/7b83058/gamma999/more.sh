#!/bin/bash
# After gamma 0.999 seed 0 reached 0.488 at 300k (13:13): seed 1 continued from 150k to 300k and
# seed 2 trained to 300k, side by side; then each evaluated (last checkpoint, 10 held-out episodes).
# Also finishes lane C's TraCo s0 (its script was stopped at 13:16): waits for its training, evaluates it.
cd /work/main
B=runs/bin/traco-sumo-mh
(
  echo "$(date -u +%T) resume g999 s1 to 300k" >> runs/gamma999/queue.log
  $B train --resume runs/gamma999/ippo-g999-s1 --steps 300000 > runs/gamma999/train-s1-resume.log 2>&1
  $B eval --run runs/gamma999/ippo-g999-s1 --episodes 10 --out runs/gamma999/eval-ippo-g999-s1-300k.json > runs/gamma999/eval-s1-300k.log 2>&1
  echo "$(date -u +%T) done g999 s1 300k rc=$?" >> runs/gamma999/queue.log
) &
(
  echo "$(date -u +%T) start g999 s2 (300k)" >> runs/gamma999/queue.log
  $B train --config runs/gamma999/ippo-g999.toml --algo ippo --steps 300000 --seed 2 --out runs/gamma999/ippo-g999-s2 > runs/gamma999/train-s2.log 2>&1
  $B eval --run runs/gamma999/ippo-g999-s2 --episodes 10 --out runs/gamma999/eval-ippo-g999-s2-300k.json > runs/gamma999/eval-s2-300k.log 2>&1
  echo "$(date -u +%T) done g999 s2 300k rc=$?" >> runs/gamma999/queue.log
) &
(
  while pgrep -f "intersection-traco.toml --algo traco --steps 300000 --seed 0" > /dev/null; do sleep 10; done
  $B eval --run runs/mh-train/intersection-traco-s0 --episodes 10 --out runs/mh-train/eval-traco-s0-300k.json > runs/mh-train/eval-traco-s0.log 2>&1
  echo "$(date -u +%T) done traco s0 rc=$?" >> runs/mh-train/queue.log
) &
wait
