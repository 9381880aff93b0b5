#!/bin/bash
# TraCo on the intersection with gamma 0.999 (the 4d88aba TraCo cell config, one line changed), seeds 0
# and 1 side by side, 200k env steps (what fits before the session ends), 7b83058's binary; against
# IPPO gamma 0.999's 200k checkpoints (iter-000400) of the same seeds.
cd /work/main
B=runs/bin/traco-sumo-mh
for s in 0 1; do
  ( echo "$(date -u +%T) start traco g999 s$s" >> runs/traco999/queue.log
    $B train --config runs/traco999/traco-g999.toml --algo traco --steps 200000 --seed $s --out runs/traco999/traco-g999-s$s > runs/traco999/train-s$s.log 2>&1
    $B eval --run runs/traco999/traco-g999-s$s --episodes 10 --out runs/traco999/eval-traco-g999-s$s-200k.json > runs/traco999/eval-s$s.log 2>&1
    echo "$(date -u +%T) done traco g999 s$s rc=$?" >> runs/traco999/queue.log ) &
done
wait
