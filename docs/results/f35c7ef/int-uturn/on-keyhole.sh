#!/bin/bash
# The other way round from zero-shot.sh: the new net's retrained 300k checkpoints evaluated,
# unchanged, on the keyhole net, with `eval --run RUN --net NET` (binary 9cf9e2d, the first
# with it; same 10 held-out episodes). Runs of this host only (learner:seed). From the root:
#   bash docs/results/f35c7ef/int-uturn/on-keyhole.sh traco-dret:2 traco-nocaf:2 ...
cd /work/main
D=docs/results/f35c7ef/int-uturn/on-keyhole
K=docs/results/nets/intersection-keyhole/intersection.net.xml
mkdir -p $D
for spec in "$@"; do
  IFS=: read name s <<< "$spec"; run=runs/int-uturn/$name-s$s
  env -u OPENBLAS_CORETYPE runs/bin/traco-sumo-9cf9e2d eval --run $run --net $K --episodes 10 \
    --out $D/eval-$name-s$s-300k.json > $D/eval-$name-s$s-300k.log 2>&1
  echo "$(date +%H:%M:%S) $name seed $s rc=$?"
done
