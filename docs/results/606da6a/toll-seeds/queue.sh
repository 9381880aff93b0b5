#!/bin/bash
# Issue 11: more tollgate seeds of TraCo and TraCo-nocaf under a733f18/oldend's protocol
# (same binary, config and kernel as seeds 0-2). Two lanes pull jobs from jobs.txt (flock),
# each only once the intersection queue (runs/int-oldend/jobs.txt) is empty and fewer than
# two of its trainings or evaluations are running.
cd /work/main
B=runs/bin/traco-sumo-a733f18
C=docs/results/a733f18/oldend/tollgate-oldend.toml
R=runs/toll-seeds
Q=$R/jobs.txt
log() { echo "$(date +%H:%M:%S) $*" >> $R/queue.log; }
busy() { pgrep -f "traco-sumo-606da6a (train|eval)" | wc -l; }
lane() {
  while [ -s runs/int-oldend/jobs.txt ] || [ "$(busy)" -ge "$1" ]; do sleep 20; done
  while true; do
    job=$(flock $Q.lock bash -c "head -1 $Q; sed -i 1d $Q")
    [ -z "$job" ] && break
    set -- $job; algo=$1; seed=$2; run=$R/$algo-s$seed
    log "lane $L start $algo s$seed"
    OPENBLAS_CORETYPE=Haswell $B train --config $C --algo $algo --steps 300000 --seed $seed --out $run > $R/train-$algo-s$seed.log 2>&1
    log "lane $L done $algo s$seed rc=$?"
    OPENBLAS_CORETYPE=Haswell $B eval --run $run --episodes 10 --out $R/eval-$algo-s$seed-300k.json > $R/eval-$algo-s$seed-300k.log 2>&1
    OPENBLAS_CORETYPE=Haswell $B eval --run $run --episodes 10 --checkpoint $run/checkpoints/iter-000300.ckpt --out $R/eval-$algo-s$seed-150k.json > $R/eval-$algo-s$seed-150k.log 2>&1
    log "lane $L evaluated $algo s$seed"
  done
  log "lane $L empty"
}
# Lane a starts when at most one intersection job runs, lane b when none does.
L=a lane 2 &
sleep 30
L=b lane 1 &
wait
log "queue done"
