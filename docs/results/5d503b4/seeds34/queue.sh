#!/bin/bash
# Seeds 3 and 4 of the gamma 0.999 intersection comparison (TraCo with team_value_norm, TraCo-nocaf,
# IPPO; the configs of docs/results/0f5c5c8/g999 and docs/results/7b83058/gamma999 unchanged),
# 300k env steps each, last checkpoint evaluated on the same 10 held-out episodes (seeds
# 1000000-1000009); binary 5d503b4 (its Adam is bit-equal to the earlier one, tested); two lanes.
cd /work/main
B=runs/bin/traco-sumo-5d503b4
D=runs/seeds34
one() { # algo config seed
  echo "$(date -u +%T) start $1 s$3" >> $D/queue.log
  $B train --config $2 --algo $1 --steps 300000 --seed $3 --out $D/$1-g999-s$3 > $D/train-$1-s$3.log 2>&1
  $B eval --run $D/$1-g999-s$3 --episodes 10 --out $D/eval-$1-g999-s$3-300k.json > $D/eval-$1-s$3.log 2>&1
  echo "$(date -u +%T) done $1 s$3 rc=$?" >> $D/queue.log
}
T=$D/traco-vnorm-g999.toml
I=$D/ippo-g999.toml
( one traco $T 3; one ippo $I 3; one traco-nocaf $T 4 ) &
( one traco-nocaf $T 3; one traco $T 4; one ippo $I 4 ) &
wait
echo "$(date -u +%T) queue done" >> $D/queue.log
