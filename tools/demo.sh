#!/usr/bin/env bash
# `make demo`: train TraCo briefly on the bundled toll plaza, evaluate it, export one episode
# as an FCD trace written by SUMO, summarise the trace, and print a short summary: what was
# trained, the evaluation line, where the pictures are. Progress shows on stderr while it
# runs; each command's full output (the trace's per-vehicle table included) goes to
# $DEMO/logs/, and DEMO_VERBOSE=1 prints it as well.
set -euo pipefail

BIN=${BIN:-./target/release/traco-sumo}
DEMO=${DEMO:-runs/demo}
STEPS=${DEMO_STEPS:-2000}
VERBOSE=${DEMO_VERBOSE:-0}
LOGS="$DEMO/logs"

# step NAME COMMAND...: runs COMMAND with its stdout in $LOGS/NAME.txt.
step() {
  local name=$1
  shift
  local log="$LOGS/$name.txt"
  echo "demo: $name" >&2
  if [ "$VERBOSE" = 1 ]; then
    "$@" | tee "$log"
  elif ! "$@" >"$log"; then
    echo "demo: '$*' failed; its output ($log):" >&2
    cat "$log" >&2
    return 1
  fi
}

rm -rf "$DEMO"
mkdir -p "$LOGS"
step train "$BIN" train --net tollgate --algo traco --steps "$STEPS" --out "$DEMO"
step eval "$BIN" eval --run "$DEMO" --episodes 1
step export-fcd "$BIN" export-fcd --run "$DEMO" --out "$DEMO/demo.fcd.xml" --episodes 1
step fcd-summary "$BIN" fcd-summary "$DEMO/demo.fcd.xml" --out "$DEMO/fcd"

trained=$(grep '^run ' "$LOGS/train.txt" | sed 's/^run [^:]*: //')
# key SECTION NAME: a value of the run's resolved config.
key() { awk -F' = ' -v sec="[$1]" -v k="$2" '/^\[/ { s = $0 } s == sec && $1 == k { print $2 }' "$DEMO/config.toml"; }
# The eval table: its header and the policy's row.
eval_lines=$(grep -B1 '^traco ' "$LOGS/eval.txt" || cat "$LOGS/eval.txt")

cat <<SUMMARY

traco-sumo demo
  trained   TraCo on the toll plaza (tollgate, $(key env agents) agents) for $STEPS env steps, seed $(key learn seed):
            $trained
            (a short run: the policy barely learns; the point is the pipeline)
  eval      1 episode, deterministic policy ($DEMO/eval-last-s1000000.json):
$(sed 's/^/            /' <<<"$eval_lines")
  pictures  $DEMO/learning_curve.png      learning curve
            $DEMO/fcd/trajectories.png    trajectories of the exported episode
            $DEMO/fcd/time_space.png      time-space diagram of its busiest road
  trace     $DEMO/demo.fcd.xml (outcome per car: $DEMO/demo.outcomes.csv,
            per-vehicle table: $DEMO/fcd/summary.csv)
  replay    $BIN replay --run $DEMO   (sumo-gui; headless: xvfb-run -a ... --record DIR)
  logs      $LOGS/ (DEMO_VERBOSE=1 prints every command's output)
SUMMARY
