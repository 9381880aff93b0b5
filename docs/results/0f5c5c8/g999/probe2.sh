#!/bin/bash
# The probe's third seed (eq. 12 off, traco-vnorm-noascent-g999.toml), seed 2, 300k, alone on the machine.
cd /work/main
B=runs/bin/traco-sumo-g999
D=runs/g999
C=$D/traco-vnorm-noascent-g999.toml
echo "$(date -u +%T) start noascent s2" >> $D/queue.log
$B train --config $C --algo traco --steps 300000 --seed 2 --out $D/traco-noascent-g999-s2 > $D/train-noascent-s2.log 2>&1
$B eval --run $D/traco-noascent-g999-s2 --episodes 10 --out $D/eval-traco-noascent-g999-s2-300k.json > $D/eval-noascent-s2.log 2>&1
echo "$(date -u +%T) done noascent s2 rc=$?" >> $D/queue.log
