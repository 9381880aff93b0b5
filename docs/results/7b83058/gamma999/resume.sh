#!/bin/bash
# After queue.sh: gamma 0.999 seed 0 continued from 150k to 300k env steps (train --resume), to see
# whether the careful policy it learned (safety 0.72, many cars at their step limit) learns to take
# turns with more steps. The 150k evaluation is kept; the 300k one is a new file.
cd /work/main
B=runs/bin/traco-sumo-mh
while pgrep -f "runs/gamma999/queue.sh" > /dev/null; do sleep 20; done
echo "$(date -u +%T) resume g999 s0 to 300k" >> runs/gamma999/queue.log
$B train --resume runs/gamma999/ippo-g999-s0 --steps 300000 > runs/gamma999/train-s0-resume.log 2>&1
$B eval --run runs/gamma999/ippo-g999-s0 --episodes 10 --out runs/gamma999/eval-ippo-g999-s0-300k.json > runs/gamma999/eval-s0-300k.log 2>&1
echo "$(date -u +%T) done g999 s0 300k rc=$?" >> runs/gamma999/queue.log
