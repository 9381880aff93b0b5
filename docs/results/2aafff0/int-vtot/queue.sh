#!/bin/bash
# Issue 11 ablation: TraCo on the intersection with A^D = G_tot - V_tot (caf_baseline = "v-tot"), no
# counterfactual, seeds 0-3 (RULE.md). Two lanes pull jobs in order from jobs.txt (flock); each job
# trains, then evaluates its last and 150k checkpoints. Start: nohup bash docs/results/2aafff0/int-vtot/queue.sh &
cd /work/main
B=runs/bin/traco-sumo-2aafff0
C=docs/results/2aafff0/int-vtot/intersection-vtot.toml
R=runs/int-vtot
# A new machine has no runs/bin: build the binary from a tree whose code is 2aafff0's, or refuse.
if [ ! -x $B ]; then
  git diff --quiet 2aafff0 HEAD -- src benches Cargo.toml Cargo.lock configs/intersection.toml configs/scenarios || { echo "the code differs from 2aafff0: check it out to build its binary" >&2; exit 1; }
  cargo build --release && mkdir -p runs/bin && cp target/release/traco-sumo $B || exit 1
fi
mkdir -p $R; [ -f $R/jobs.txt ] || cp docs/results/2aafff0/int-vtot/jobs.txt $R/jobs.txt
Q=$R/jobs.txt
log() { echo "$(date +%H:%M:%S) $*" >> $R/queue.log; }
lane() {
  while true; do
    job=$(flock $Q.lock bash -c "head -1 $Q; sed -i 1d $Q")
    [ -z "$job" ] && break
    set -- $job; name=$1; algo=$2; seed=$3; run=$R/$name-s$seed
    log "lane $L start $name s$seed"
    env -u OPENBLAS_CORETYPE $B train --config $C --algo $algo --steps 300000 --seed $seed --out $run > $R/train-$name-s$seed.log 2>&1
    log "lane $L done $name s$seed rc=$?"
    env -u OPENBLAS_CORETYPE $B eval --run $run --episodes 10 --out $R/eval-$name-s$seed-300k.json > $R/eval-$name-s$seed-300k.log 2>&1
    env -u OPENBLAS_CORETYPE $B eval --run $run --episodes 10 --checkpoint $run/checkpoints/iter-000300.ckpt --out $R/eval-$name-s$seed-150k.json > $R/eval-$name-s$seed-150k.log 2>&1
    log "lane $L evaluated $name s$seed"
  done
  log "lane $L empty"
}
L=a lane &
sleep 5
L=b lane &
wait
log "queue done"
