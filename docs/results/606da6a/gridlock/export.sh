#!/bin/bash
# Issue 11: is the intersection's gridlock TraCo's? For every run of the intersection's 300k
# protocol (old end, seeds 0-4) whose last checkpoint left at least 20% of its spawned cars
# unfinished in its evaluation, export the evaluation episode with the most unfinished cars and
# say where they stand (../int-seed4/anatomy/standstill.py). From the repository's root:
#   bash docs/results/606da6a/gridlock/export.sh
cd /work/main
D=docs/results/606da6a/gridlock
# RUN:NAME:BINARY (the ablation's configs need the binary that added `caf_baseline`).
for spec in int-oldend/ippo-s0:ippo-s0:606da6a int-oldend/traco-nocaf-s0:traco-nocaf-s0:606da6a \
            int-oldend/traco-s3:traco-qtot-s3:606da6a int-dret/traco-dret-s1:traco-s1:606da6a \
            int-vtot/traco-vtot-s1:traco-vtot-s1:48dedbb int-vtot/traco-vtot-s3:traco-vtot-s3:48dedbb; do
  IFS=: read rel name bin <<< "$spec"; run=runs/$rel; B=runs/bin/traco-sumo-$bin
  [ -f $D/$name-*-standstill.txt ] && grep -q unfinished $D/$name-*-standstill.txt && { echo "$name: done"; continue; }
  eval_json=runs/$(dirname $rel)/eval-$(basename $rel)-300k.json
  seed=$(python3 -c "import json,sys; e=json.load(open('$eval_json'))['results'][0]['per_episode']; print(max(e, key=lambda x: x['truncated'])['seed'])")
  env -u OPENBLAS_CORETYPE nice -n 19 $B export-fcd --run $run --seed $seed --out /tmp/gridlock-$name.fcd.xml --outcomes $D/$name-s$seed.outcomes.csv > /dev/null 2> $D/$name-s$seed.export.log
  python3 docs/results/606da6a/int-seed4/anatomy/standstill.py /tmp/gridlock-$name.fcd.xml $D/$name-s$seed.outcomes.csv > $D/$name-s$seed-standstill.txt 2>&1
  echo "$name seed $seed: $(tail -1 $D/$name-s$seed-standstill.txt)"
done
