#!/bin/bash
# The new diagnostics (team_advantage_agreement, team_advantage_at_failures) on two short TraCo runs,
# seed 0, 60k env steps, binary 6ca023c: alpha 0.5 with eq. 12 (traco-vnorm-g999.toml) and alpha 4
# without it (traco-alpha4-noascent-g999.toml); beside the last seed runs of runs/seeds34.
cd /work/main
B=runs/bin/traco-sumo-6ca023c
D=runs/failprobe
echo "$(date -u +%T) start" >> $D/probe.log
$B train --config runs/seeds34/traco-vnorm-g999.toml --algo traco --steps 60000 --seed 0 --out $D/traco-s0 > $D/train-traco-s0.log 2>&1 &
$B train --config runs/alpha4/traco-alpha4-noascent-g999.toml --algo traco --steps 60000 --seed 0 --out $D/alpha4-s0 > $D/train-alpha4-s0.log 2>&1 &
wait
echo "$(date -u +%T) done" >> $D/probe.log
