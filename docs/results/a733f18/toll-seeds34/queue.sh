#!/bin/bash
# Issue 11, tollgate: seeds 3 and 4 of TraCo and TraCo-nocaf, the same training as seeds 0-2 in
# ../oldend/ (binary a733f18, tollgate-oldend.toml, 300k env steps, the host's OPENBLAS_CORETYPE=Haswell),
# evaluated the same way (the reference's end, last and 150k checkpoints, 10 held-out episodes).
# Nothing is decided by these runs but issue 11's tollgate target, read over every finished seed.
# Each lane starts once a lane of the intersection queue (runs/int-dret) is empty; two lanes pull
# jobs in order from jobs.txt (flock).
cd /work/main
B=runs/bin/traco-sumo-a733f18
C=docs/results/a733f18/oldend/tollgate-oldend.toml
R=runs/toll-seeds
Q=$R/jobs.txt
log() { echo "$(date +%H:%M:%S) $*" >> $R/queue.log; }
lane() {
  until [ "$(grep -c empty runs/int-dret/queue.log 2>/dev/null)" -ge $1 ]; do sleep 20; done
  while true; do
    job=$(flock $Q.lock bash -c "head -1 $Q; sed -i 1d $Q")
    [ -z "$job" ] && break
    set -- $job; algo=$1; seed=$2; run=$R/$algo-s$seed
    log "lane $L start $algo s$seed (OPENBLAS_CORETYPE=$OPENBLAS_CORETYPE)"
    $B train --config $C --algo $algo --steps 300000 --seed $seed --out $run > $R/train-$algo-s$seed.log 2>&1
    log "lane $L done $algo s$seed rc=$?"
    $B eval --run $run --episodes 10 --end reference --out $R/eval-$algo-s$seed-300k-refend.json > $R/eval-$algo-s$seed-300k.log 2>&1
    $B eval --run $run --episodes 10 --end reference --checkpoint $run/checkpoints/iter-000300.ckpt --out $R/eval-$algo-s$seed-150k-refend.json > $R/eval-$algo-s$seed-150k.log 2>&1
    log "lane $L evaluated $algo s$seed"
  done
  log "lane $L empty"
}
L=a lane 1 &
L=b lane 2 &
wait
log "queue done"
