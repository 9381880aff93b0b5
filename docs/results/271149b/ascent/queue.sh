#!/bin/bash
# Tollgate, [256, 256], 150k env steps: does TraCo's lead over TraCo-nocaf on the tollgate come
# from eq. 12's ascent? Two probes against TraCo (3 seeds) and TraCo-nocaf (3 seeds):
#   noascent:    TraCo with order_ascent_coef = 0 (A^D on, eq. 12 off)
#   ascent-only: TraCo with alpha = 1e-9 (Q_tot and eq. 12 on, A^D adds nothing)
# Slot 1 (after TraCo-nocaf seed 1 ends): noascent s0, then noascent s1.
# Slot 2 (after TraCo-nocaf seed 2 ends): ascent-only s0 (a second seed does not fit in the session).
cd /work/main
B=runs/bin/traco-sumo-271149b
run() {
  v=$1; s=$2
  echo "$(date -u +%FT%TZ) start traco-$v-s$s" >> runs/ascent/queue.log
  $B train --config runs/ascent/tollgate-w256-traco-$v.toml --algo traco --steps 150000 --seed $s --out runs/ascent/traco-$v-s$s > runs/ascent/traco-$v-s$s.log 2>&1
  echo "$(date -u +%FT%TZ) trained traco-$v-s$s rc=$?" >> runs/ascent/queue.log
  $B eval --run runs/ascent/traco-$v-s$s --episodes 10 --out runs/ascent/eval-traco-$v-s$s-150k.json > runs/ascent/eval-traco-$v-s$s.log 2>&1
  echo "$(date -u +%FT%TZ) evaluated traco-$v-s$s rc=$?" >> runs/ascent/queue.log
}
wait_for() {
  after=$1
  while [ ! -e runs/w256/traco-nocaf-s$after/checkpoints/last.ckpt ] || pgrep -f "train --config runs/w256/tollgate-w256-traco-nocaf.toml --algo traco-nocaf --steps 300000 --seed $after" >/dev/null; do sleep 30; done
}
(wait_for 1; run noascent 0; run noascent 1) &
(wait_for 2; run ascent-only 0) &
wait
