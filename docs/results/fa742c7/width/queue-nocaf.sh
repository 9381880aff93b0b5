#!/bin/bash
# Tollgate, [256, 256], TraCo-nocaf seeds 1 and 2 (the ablation's missing seeds), side by side;
# each evaluated on the held-out seeds when its training ends. Binary: HEAD 271149b.
cd /work/main
B=runs/bin/traco-sumo-271149b
one() {
  s=$1
  echo "$(date -u +%FT%TZ) start traco-nocaf-s$s" >> runs/w256/queue.log
  $B train --config runs/w256/tollgate-w256-traco-nocaf.toml --algo traco-nocaf --steps 300000 --seed $s --out runs/w256/traco-nocaf-s$s > runs/w256/traco-nocaf-s$s.log 2>&1
  echo "$(date -u +%FT%TZ) trained traco-nocaf-s$s rc=$?" >> runs/w256/queue.log
  $B eval --run runs/w256/traco-nocaf-s$s --episodes 10 --out runs/w256/eval-traco-nocaf-s$s-300k.json > runs/w256/eval-traco-nocaf-s$s.log 2>&1
  echo "$(date -u +%FT%TZ) evaluated traco-nocaf-s$s rc=$?" >> runs/w256/queue.log
}
one 1 &
one 2 &
wait
