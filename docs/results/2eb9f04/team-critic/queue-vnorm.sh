#!/bin/bash
# Probe 2: the team critic's explained variance is about 0 for the first 40-80k steps on the
# intersection (plain-s0 here, and the noascent runs of 4d88aba); with traco.team_value_norm?
# Intersection, TraCo, seed 0, 30k env steps, commit 2eb9f04's binary, nice 10.
cd /work/main
B=runs/bin/traco-sumo-2eb9f04
v=vnorm
echo "$(date -u +%FT%TZ) start $v" >> runs/dueling/queue.log
$B train --config runs/dueling/intersection-$v.toml --algo traco --steps 30000 --seed 0 --out runs/dueling/$v-s0 > runs/dueling/$v-s0.log 2>&1
echo "$(date -u +%FT%TZ) trained $v rc=$?" >> runs/dueling/queue.log
