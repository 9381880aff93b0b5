#!/bin/bash
# Two training lanes pulling jobs in order from a jobs file (flock), for result folders:
#   bash tools/lane_queue.sh BINARY RUNS_DIR
# RUNS_DIR/jobs.txt holds one job per line, "NAME ALGO SEED CONFIG [EVAL FLAGS...]"; each job
# trains `BINARY train --config CONFIG --algo ALGO --steps $STEPS (300000) --seed SEED --out
# RUNS_DIR/NAME-sSEED`, then evaluates its last checkpoint and its 150k one (iteration 300)
# with 10 held-out episodes into RUNS_DIR/eval-NAME-sSEED-{300k,150k}.json. Lines may be added
# to or removed from jobs.txt while it runs (under `flock RUNS_DIR/jobs.txt.lock`). Every start,
# end and evaluation is a line in RUNS_DIR/queue.log. `env -u OPENBLAS_CORETYPE` unless
# KEEP_CORETYPE=1 (OpenBLAS then picks its own kernel).
set -u
B=$1; R=$2; STEPS=${STEPS:-300000}
Q=$R/jobs.txt
. "$(dirname "$0")/queue_common.sh"
lane() {
  while true; do
    job=$(flock "$Q.lock" bash -c "head -1 '$Q'; sed -i 1d '$Q'")
    [ -z "$job" ] && break
    set -- $job; name=$1; algo=$2; seed=$3; config=$4; shift 4
    run=$R/$name-s$seed
    log "lane $L start $name s$seed"
    run_env "$B" train --config "$config" --algo "$algo" --steps "$STEPS" --seed "$seed" --out "$run" > "$R/train-$name-s$seed.log" 2>&1
    log "lane $L done $name s$seed rc=$?"
    run_env "$B" eval --run "$run" --episodes 10 "$@" --out "$R/eval-$name-s$seed-300k.json" > "$R/eval-$name-s$seed-300k.log" 2>&1
    run_env "$B" eval --run "$run" --episodes 10 "$@" --checkpoint "$run/checkpoints/iter-000300.ckpt" --out "$R/eval-$name-s$seed-150k.json" > "$R/eval-$name-s$seed-150k.log" 2>&1
    log "lane $L evaluated $name s$seed"
  done
  log "lane $L empty"
}
L=a lane &
sleep 5
L=b lane &
wait
log "queue done"
