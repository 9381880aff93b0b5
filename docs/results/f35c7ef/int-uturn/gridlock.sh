#!/bin/bash
# The new net's gridlocks, as ../../606da6a/gridlock/ looked at the keyhole net's: for each
# retrained run (learner and seed given) whose last checkpoint left at least 20% of its
# spawned cars unfinished, export the evaluation episode with the most unfinished cars and
# say where they stand (../../606da6a/int-seed4/anatomy/standstill.py). From the root:
#   bash docs/results/f35c7ef/int-uturn/gridlock.sh traco-dret:3
cd /work/main
D=docs/results/f35c7ef/int-uturn/gridlock
mkdir -p $D
for spec in "$@"; do
  IFS=: read name s <<< "$spec"; run=runs/int-uturn/$name-s$s
  eval_json=docs/results/f35c7ef/int-uturn/eval-$name-s$s-300k.json
  read share seed <<< $(python3 -c "
import json; r=json.load(open('$eval_json'))['results'][0]; e=r['per_episode']
print(round(sum(x['truncated'] for x in e)/r['spawned'], 2), max(e, key=lambda x: x['truncated'])['seed'])")
  echo "$name seed $s: unfinished $share of the spawned"
  python3 -c "import sys; sys.exit(0 if $share >= 0.2 else 1)" || continue
  [ -d $run/checkpoints ] || { echo "  $run is not on this host: not exported"; continue; }
  env -u OPENBLAS_CORETYPE nice -n 19 runs/bin/traco-sumo-f35c7ef export-fcd --run $run --seed $seed --out /tmp/gridlock-$name-s$s.fcd.xml \
    --outcomes $D/$name-s$s-e$seed.outcomes.csv > /dev/null 2> $D/$name-s$s-e$seed.export.log
  python3 docs/results/606da6a/int-seed4/anatomy/standstill.py /tmp/gridlock-$name-s$s.fcd.xml $D/$name-s$s-e$seed.outcomes.csv > $D/$name-s$s-e$seed-standstill.txt 2>&1
  echo "$name seed $s episode $seed: $(tail -1 $D/$name-s$s-e$seed-standstill.txt)"
done
