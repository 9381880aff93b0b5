#!/bin/bash
# Issue 11, intersection: TraCo with traco.caf_outcome = "domain-return" (A^D = the domain's realised
# lambda-return - Q_tot of the null order), otherwise the config of the 5-seed comparison
# (docs/results/5d503b4/seeds34/traco-vnorm-g999.toml + one line), seeds 0-2, 300k env steps, last
# checkpoint on the 10 held-out episodes (seeds 1000000-1000009); binary 71cd75a (fcc56e9 plus the team_q_agreement column). Each lane first waits
# for a tollgate training of runs/toll-ref (binary 9cc4ae5) to end and evaluates it. Lane 2: the same
# change on the tollgate (configs/tollgate.toml + the line, tollgate-traco-dret.toml), seed 0, a probe of
# 150k env steps (what fits in the session). Seed 0 on the intersection starts at once, as a third process.
cd /work/main
B=runs/bin/traco-sumo-71cd75a
D=runs/dret
T=runs/toll-ref
wait_for() { until grep -q "done $1 s0" $T/queue.log; do sleep 30; done; }
toll_eval() {
  runs/bin/traco-sumo-9cc4ae5 eval --run $T/$1-s0 --episodes 10 --out $T/eval-$1-s0-300k.json > $T/eval-$1-s0.log 2>&1
  echo "$(date -u +%T) eval $1 s0 rc=$?" >> $T/queue.log
}
one() { # seed
  echo "$(date -u +%T) start dret s$1" >> $D/queue.log
  $B train --config $D/traco-dret-g999.toml --algo traco --steps 300000 --seed $1 --out $D/traco-dret-s$1 > $D/train-s$1.log 2>&1
  $B eval --run $D/traco-dret-s$1 --episodes 10 --out $D/eval-traco-dret-s$1-300k.json > $D/eval-s$1.log 2>&1
  echo "$(date -u +%T) done dret s$1 rc=$?" >> $D/queue.log
}
toll() { # seed
  echo "$(date -u +%T) start toll-dret s$1" >> $D/queue.log
  $B train --config $D/tollgate-traco-dret.toml --algo traco --steps 150000 --seed $1 --out $D/toll-traco-dret-s$1 > $D/train-toll-s$1.log 2>&1
  $B eval --run $D/toll-traco-dret-s$1 --episodes 10 --out $D/eval-toll-traco-dret-s$1-150k.json > $D/eval-toll-s$1.log 2>&1
  echo "$(date -u +%T) done toll-dret s$1 rc=$?" >> $D/queue.log
}
( one 0 ) &
( wait_for traco-nocaf; toll_eval traco-nocaf; one 1 ) &
( wait_for traco; toll_eval traco; toll 0 ) &
wait
echo "$(date -u +%T) queue done" >> $D/queue.log
