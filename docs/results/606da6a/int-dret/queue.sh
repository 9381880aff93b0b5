#!/bin/bash
# Issue 11 probe: TraCo with A^D on the realised domain return, intersection, old end. Two lanes pull jobs in order
# from jobs.txt (flock); each job trains, then evaluates its last and 150k checkpoints.
cd /work/main
B=runs/bin/traco-sumo-606da6a
CD=docs/results/606da6a/int-dret/intersection-oldend-dret.toml; CO=docs/results/606da6a/int-oldend/intersection-oldend.toml
R=runs/int-dret
Q=$R/jobs.txt
log() { echo "$(date +%H:%M:%S) $*" >> $R/queue.log; }
lane() {
  while true; do
    job=$(flock $Q.lock bash -c "head -1 $Q; sed -i 1d $Q")
    [ -z "$job" ] && break
    set -- $job; name=$1; algo=$2; seed=$3; C=$CO; [ $name = traco-dret ] && C=$CD; run=$R/$name-s$seed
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
