#!/bin/bash
# Re-evaluation under the reference's end of episode (agents on the road at the horizon drive
# on until they finish or reach their 1000 steps): the same checkpoints and held-out seeds
# (1000000-1000009, deterministic, last checkpoint) as their committed evaluations.
cd /work/main
B=runs/bin/traco-sumo-mh
ev() { # run out
  $B eval --run $1 --episodes 10 --out runs/mh/$2.json > runs/mh/$2.log 2>&1; echo "$(date -u +%T) $2 rc=$?" >> runs/mh/queue.log
}
for b in cruise:4 yield:4 yield:8 random; do
  n=$(echo $b | tr ':' '-')
  $B eval --net sumo_nets/intersection.net.xml --baseline $b --episodes 10 --out runs/mh/eval-$n.json > runs/mh/eval-$n.log 2>&1; echo "$(date -u +%T) $n rc=$?" >> runs/mh/queue.log
done
for s in 0 1; do ev runs/b2000/ippo-b2000-s$s eval-ippo-b2000-s$s; done
for s in 0 1; do ev runs/gamma/ippo-g995-s$s eval-ippo-g995-s$s; done
for s in 0 1; do ev runs/lf/ippo-lf2-s$s eval-ippo-lf2-s$s; done
for s in 0 1 2; do ev runs/w256-int/runs/intersection-traco-s$s eval-traco-w256-s$s; done
echo "$(date -u +%T) done" >> runs/mh/queue.log
