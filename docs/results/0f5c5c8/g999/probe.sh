#!/bin/bash
# After queue.sh, lane by lane: TraCo with team_value_norm and eq. 12 off (traco-vnorm-noascent-g999.toml), seeds 0
# and 1 side by side, 300k env steps, last checkpoint on the same 10 held-out episodes.
cd /work/main
B=runs/bin/traco-sumo-g999
D=runs/g999
C=$D/traco-vnorm-noascent-g999.toml
# Each seed starts when one lane of queue.sh has ended (lane B ends with nocaf s2, lane A with nocaf s1).
for s in 0 1; do
  ( last=$([ $s = 0 ] && echo "done traco-nocaf s2" || echo "done traco-nocaf s1")
    until grep -q "$last" $D/queue.log; do sleep 20; done
    echo "$(date -u +%T) start noascent s$s" >> $D/queue.log
    $B train --config $C --algo traco --steps 300000 --seed $s --out $D/traco-noascent-g999-s$s > $D/train-noascent-s$s.log 2>&1
    $B eval --run $D/traco-noascent-g999-s$s --episodes 10 --out $D/eval-traco-noascent-g999-s$s-300k.json > $D/eval-noascent-s$s.log 2>&1
    echo "$(date -u +%T) done noascent s$s rc=$?" >> $D/queue.log ) &
done
wait
echo "$(date -u +%T) probe done" >> $D/queue.log
