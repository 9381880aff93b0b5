#!/bin/bash
# The scripted baselines on the new intersection net, the protocol's 10 held-out episodes
# (seeds 1000000-1000009, the reference's end), with the protocol's binary. From the root:
#   bash docs/results/f35c7ef/int-uturn/baselines.sh random idle cruise:4
cd /work/main
D=docs/results/f35c7ef/int-uturn/baselines
mkdir -p $D
for b in "$@"; do
  f=${b//:/-}
  env -u OPENBLAS_CORETYPE nice -n 5 runs/bin/traco-sumo-f35c7ef eval --net sumo_nets/intersection.net.xml \
    --baseline $b --episodes 10 --out $D/eval-$f.json > $D/eval-$f.log 2>&1
  echo "$(date +%H:%M:%S) $b rc=$?"
done
