#!/bin/bash
# Issue 11 ablation: TraCo on the intersection with A^D = G_tot - V_tot (caf_baseline = "v-tot"), no
# counterfactual, seeds 0-3 (RULE.md), two at a time (tools/lane_queue.sh).
# Start from the repository's root: nohup bash docs/results/2aafff0/int-vtot/queue.sh &
cd /work/main
B=runs/bin/traco-sumo-48dedbb
R=runs/int-vtot
# A new machine has no runs/bin: build the binary from a tree whose code is 48dedbb's, or refuse.
if [ ! -x $B ]; then
  git diff --quiet 48dedbb HEAD -- src benches Cargo.toml Cargo.lock configs/intersection.toml configs/scenarios || { echo "the code differs from 48dedbb: check it out to build its binary" >&2; exit 1; }
  cargo build --release && mkdir -p runs/bin && cp target/release/traco-sumo $B || exit 1
fi
mkdir -p $R; [ -f $R/jobs.txt ] || cp docs/results/2aafff0/int-vtot/jobs.txt $R/jobs.txt
exec bash tools/lane_queue.sh $B $R
