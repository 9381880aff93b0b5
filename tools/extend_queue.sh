#!/bin/bash
# Two lanes continuing finished runs to more environment steps, for result folders, and
# restartable across sessions:
#   STEPS=1000000 EVAL_ITERS="1000 1500" bash tools/extend_queue.sh BINARY RUNS_DIR
# RUNS_DIR/jobs.txt holds one job per line, "NAME SOURCE_RUN [EVAL FLAGS...]", and is only read.
# A job copies SOURCE_RUN (checkpoints included) to RUNS_DIR/NAME once, continues the copy with
# `BINARY train --resume RUNS_DIR/NAME --steps $STEPS` from its last checkpoint (the source run
# is never written), then evaluates the last checkpoint and each iteration of EVAL_ITERS with 10
# held-out episodes into RUNS_DIR/eval-NAME-{last,iter-N}.json, and marks RUNS_DIR/NAME.done.
# A lane claims a job with RUNS_DIR/NAME.claim (under flock); claims without .done are dropped
# when the queue starts, so a job cut by a session's end is resumed by running this again.
# Every copy, start (with the iteration it starts at: above the source's, a resumed job), end
# and evaluation is a line in RUNS_DIR/queue.log. `env -u OPENBLAS_CORETYPE`
# unless KEEP_CORETYPE=1 (OpenBLAS then picks its own kernel).
set -u
B=$1; R=$2; STEPS=${STEPS:-1000000}; EVAL_ITERS=${EVAL_ITERS:-}
Q=$R/jobs.txt
. "$(dirname "$0")/queue_common.sh"
claim() {
  flock "$Q.lock" bash -c '
    while read -r name rest; do
      [ -z "$name" ] && continue
      [ -e "'"$R"'/$name.claim" ] && continue
      touch "'"$R"'/$name.claim"; echo "$name $rest"; break
    done < "'"$Q"'"'
}
lane() {
  while true; do
    job=$(claim)
    [ -z "$job" ] && break
    set -- $job; name=$1; src=$2; shift 2
    run=$R/$name
    if [ ! -d "$run" ]; then
      [ -f "$src/checkpoints/last.ckpt" ] || { log "lane $L skip $name: no $src/checkpoints/last.ckpt"; continue; }
      # A copy cut by a session's end is redone, not copied into.
      rm -rf "$run.copy"
      cp -r "$src" "$run.copy" && rm -f "$run.copy/train.lock" && mv "$run.copy" "$run" || { log "lane $L copy of $src failed"; continue; }
      log "lane $L copied $src to $run"
    fi
    log "lane $L start $name at iteration $(($(wc -l < "$run/progress.csv") - 1)) (resume to $STEPS)"
    run_env "$B" train --resume "$run" --steps "$STEPS" >> "$R/train-$name.log" 2>&1
    rc=$?
    log "lane $L done $name rc=$rc"
    [ $rc = 0 ] || continue
    failed=0
    run_env "$B" eval --run "$run" --episodes 10 "$@" --out "$R/eval-$name-last.json" > "$R/eval-$name-last.log" 2>&1 || failed=1
    for it in $EVAL_ITERS; do
      ck=$(printf "%s/checkpoints/iter-%06d.ckpt" "$run" "$it")
      run_env "$B" eval --run "$run" --episodes 10 "$@" --checkpoint "$ck" --out "$R/eval-$name-iter-$it.json" > "$R/eval-$name-iter-$it.log" 2>&1 || failed=1
    done
    # Only a job whose every evaluation succeeded is done; the others run again at the next start.
    [ $failed = 0 ] || { log "lane $L evaluation of $name failed"; continue; }
    touch "$R/$name.done"
    log "lane $L evaluated $name"
  done
  log "lane $L empty"
}
for c in "$R"/*.claim; do
  [ -e "$c" ] || continue
  [ -e "${c%.claim}.done" ] || rm -f "$c"
done
L=a lane &
sleep 5
L=b lane &
wait
log "queue done"
