#!/bin/bash
# Replaces queue3.sh (killed at 03:47 UTC before it did anything): evaluate traco-s2 and
# traco-nocaf-s0 when their trainings (3525 / 3526) end; start the grid
# traco-vnorm-intersection (3 cells, nice 10) once the 30k vnorm probe is done; when both
# evaluations are done, a quiet window for the benchmarks (every other training stopped with
# SIGSTOP meanwhile, trainers first, then their SUMOs). TraCo-nocaf seeds 1 and 2 wait for the
# next session.
cd /work/main
B=runs/bin/traco-sumo
log() { echo "$(date -u +%FT%TZ) $*" >> runs/w256/queue.log; }
evaluate() {
  $B eval --run runs/w256/$1 --episodes 10 --out runs/w256/eval-$1-300k.json > runs/w256/eval-$1.log 2>&1
  log "evaluated $1 rc=$?"
}
( while kill -0 3525 2>/dev/null; do sleep 15; done; log "trained traco-s2 (pid 3525 gone)"; evaluate traco-s2 ) &
E1=$!
( while kill -0 3526 2>/dev/null; do sleep 15; done; log "trained traco-nocaf-s0 (pid 3526 gone)"; evaluate traco-nocaf-s0 ) &
E2=$!
(
  while pgrep -f 'intersection-vnorm.toml' > /dev/null; do sleep 15; done
  log "start grid traco-vnorm-intersection (runs/vnorm-int, --jobs 3, nice 10)"
  nice -n 10 runs/bin/traco-sumo-2eb9f04 experiment run configs/experiments/traco-vnorm-intersection.toml --jobs 3 --out runs/vnorm-int > runs/vnorm-int.log 2>&1
  log "grid traco-vnorm-intersection ended rc=$?"
) &
wait $E1 $E2
T="$(pgrep -f 'traco-sumo-65e4f9b train') $(pgrep -f 'train .*runs/vnorm-int')"
S=$(for t in $T; do pgrep -P $t sumo; done)
kill -STOP $T; sleep 1; kill -STOP $S
log "bench window: stopped trainers $T, sumos $S; load $(cut -d' ' -f1-3 /proc/loadavg)"
sleep 30
log "bench window: load $(cut -d' ' -f1-3 /proc/loadavg)"
runs/w256/bench.sh >> runs/w256/bench.out 2>&1
kill -CONT $S; sleep 1; kill -CONT $T
log "bench window over: trainings continued"
wait
