#!/bin/bash
# TraCo (team_value_norm on) and TraCo-nocaf on the intersection at gamma 0.999 (the 4d88aba grid's
# TraCo cell config, two lines changed: traco-vnorm-g999.toml), seeds 0-2, 300k env steps each, last
# checkpoint evaluated on 10 held-out episodes (seeds 1000000-1000009); two lanes side by side on the
# 2 cores. Compared with IPPO gamma 0.999 at 300k (docs/results/7b83058/gamma999: the same config
# without the team line, same seeds).
cd /work/main
B=runs/bin/traco-sumo-g999
D=runs/g999
C=$D/traco-vnorm-g999.toml
one() { # algo config seed
  echo "$(date -u +%T) start $1 s$3" >> $D/queue.log
  $B train --config $2 --algo $1 --steps 300000 --seed $3 --out $D/$1-g999-s$3 > $D/train-$1-s$3.log 2>&1
  $B eval --run $D/$1-g999-s$3 --episodes 10 --out $D/eval-$1-g999-s$3-300k.json > $D/eval-$1-s$3.log 2>&1
  echo "$(date -u +%T) done $1 s$3 rc=$?" >> $D/queue.log
}
( one traco $C 0; one traco $C 2; one traco-nocaf $C 1 ) &
( one traco $C 1; one traco-nocaf $C 0; one traco-nocaf $C 2 ) &
wait
echo "$(date -u +%T) queue done" >> $D/queue.log
