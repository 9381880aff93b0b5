#!/bin/bash
# 14:21 UTC: TraCo-nocaf seed 1 (lane b) runs at 130 env steps/s, faster than expected, so TraCo-nocaf seed 2 starts
# after all, after queue9.sh (pid $1, TraCo seed 0's evaluations); the host's OPENBLAS_CORETYPE=Haswell as the others.
cd /work/main
B=runs/bin/traco-sumo-a733f18
D=runs/oldend
C=$D/tollgate-oldend.toml
while kill -0 $1 2>/dev/null; do sleep 10; done
R=$D/traco-nocaf-s2
echo "$(date -u +%T) start traco-nocaf s2 (OPENBLAS_CORETYPE=$OPENBLAS_CORETYPE)" >> $D/queue.log
$B train --config $C --algo traco-nocaf --steps 300000 --seed 2 --out $R > $D/train-traco-nocaf-s2.log 2>&1
echo "$(date -u +%T) done traco-nocaf s2 rc=$?" >> $D/queue.log
$B eval --run $R --episodes 10 --end reference --out $D/eval-traco-nocaf-s2-300k-refend.json > $D/eval-traco-nocaf-s2-300k.log 2>&1
$B eval --run $R --episodes 10 --end reference --checkpoint $R/checkpoints/iter-000300.ckpt --out $D/eval-traco-nocaf-s2-150k-refend.json > $D/eval-traco-nocaf-s2-150k.log 2>&1
echo "$(date -u +%T) eval traco-nocaf s2 rc=$?" >> $D/queue.log
