#!/bin/bash
# The keyhole net's 300k protocol checkpoints (intersection, seeds 0-4; docs/results.md, "seed 4
# of the intersection's three learners") evaluated, unchanged, on the net with the U-turn at the
# junction's mouth: binary 3cce559, the same 10 held-out episodes; only the net differs. `eval`
# takes no --net with --run, so each run's config.toml and checkpoint are copied to
# runs/uturn-zero/ with the net path pointed at sumo_nets/intersection.net.xml. From the root:
#   bash docs/results/f35c7ef/int-uturn/zero-shot.sh ippo traco-dret traco-nocaf
# (Run on 2026-12-25 from a worktree of commit 0861c6e, whose sumo_nets/intersection.net.xml is
# byte-identical to f35c7ef's.)
# (Since commit 24c84f5, `eval --run RUN --net NET` does this without copies: the run's
# config with another net, its report named eval-last-on-<net>-s<seed>.json.)
cd /work/main
. docs/results/protocol_runs.sh
D=docs/results/f35c7ef/int-uturn/zero-shot
mkdir -p $D
for learner in "$@"; do
  for s in 0 1 2 3 4; do
    run=$(protocol_run $learner $s) || exit 1
    copy=runs/uturn-zero/$learner-s$s
    mkdir -p $copy/checkpoints
    cp $run/checkpoints/iter-000600.ckpt $copy/checkpoints/
    sed "s|^net = \".*\"|net = \"/work/main/sumo_nets/intersection.net.xml\"|" $run/config.toml > $copy/config.toml
    grep -q '^net = "/work/main/sumo_nets/' $copy/config.toml || { echo "net path not replaced in $copy"; exit 1; }
    env -u OPENBLAS_CORETYPE nice -n 5 runs/bin/traco-sumo-3cce559 eval --run $copy --checkpoint $copy/checkpoints/iter-000600.ckpt \
      --episodes 10 --out $D/eval-$learner-s$s-300k.json > $D/eval-$learner-s$s-300k.log 2>&1
    echo "$(date +%H:%M:%S) $learner seed $s rc=$?"
  done
done
