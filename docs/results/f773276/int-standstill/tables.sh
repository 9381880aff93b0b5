#!/bin/bash
# Prints learners on the intersection with and without the junction standstill penalty, over the
# seeds their penalty runs finished (RULE.md; RULE-traco.md), then per seed the unfinished and
# crashed shares and RULE.md's paired test. Run from the repository's root:
#   bash docs/results/f773276/int-standstill/tables.sh [LEARNER...]   (ippo, traco, traco-nocaf; default ippo)
R=docs/results
F=$R/f773276/int-standstill
O=$R/606da6a/int-oldend
P=$R/606da6a/int-dret
S=$R/606da6a/int-seed4
[ $# = 0 ] && set -- ippo
label() { case $1 in ippo) echo IPPO;; traco) echo TraCo;; traco-nocaf) echo TraCo-nocaf;; esac; }
# The penalty runs' file of LEARNER, SEED, CHECKPOINT (IPPO's here, TraCo's arms in traco/).
with() { case $1 in ippo) echo "$F/eval-ippo-s$2-$3.json";; *) echo "$F/traco/eval-$1-s$2-$3.json";; esac; }
# The protocol's file without the penalty.
without() {
  case $1-$2 in
    ippo-[012]) echo "$O/eval-ippo-s$2-$3.json";;
    ippo-3) echo "$P/eval-ippo-s3-$3.json";;
    traco-[0-3]) echo "$P/eval-traco-dret-s$2-$3.json";;
    traco-nocaf-[0-3]) echo "$O/eval-traco-nocaf-s$2-$3.json";;
    *-4) echo "$S/eval-$1-s4-$3.json" | sed 's/eval-traco-s4/eval-traco-dret-s4/';;
  esac
}
finished() { for s in 0 1 2 3 4; do [ -f "$(with $1 $s $2)" ] && echo -n "$s "; done; }
for name in "$@"; do
  for ck in 300k 150k; do
    seeds=$(finished $name $ck)
    [ -z "$seeds" ] && { echo "no $ck evaluation of $name yet"; continue; }
    mine=""; theirs=""
    for s in $seeds; do mine="$mine;$(with $name $s $ck)"; theirs="$theirs;$(without $name $s $ck)"; done
    echo "Intersection, $(label $name), $ck checkpoint, 10 held-out episodes, seeds $seeds:"; echo
    python3 $R/tables.py \
      "$(label $name), junction standstill penalty 0.01=${mine#;}" \
      "$(label $name), the reference's reward (same seeds)=${theirs#;}"
    echo
  done
done
echo "Per seed, 300k: success, unfinished / spawned, crashed / spawned (with | without), and RULE.md's test:"
for name in "$@"; do
  for s in $(finished $name 300k); do echo "$(label $name) $s $(with $name $s 300k) $(without $name $s 300k)"; done
done | python3 -c '
import json, sys
def shares(f):
    r = json.load(open(f))["results"][0]
    sp = sum(e["spawned"] for e in r["per_episode"])
    return r["success_rate"]["mean"], r["truncated"] / sp, r["crashes"] / sp
rows = {}
for line in sys.stdin:
    name, s, a, b = line.split()
    a, b = shares(a), shares(b)
    print(f"{name} seed {s}: {a[0]:.3f} {a[1]:.2f} {a[2]:.2f} | {b[0]:.3f} {b[1]:.2f} {b[2]:.2f}")
    rows.setdefault(name, []).append((a[0], b[0]))
for name, pairs in rows.items():
    n = len(pairs); up = sum(a > b for a, b in pairs)
    ma = sum(a for a, _ in pairs) / n; mb = sum(b for _, b in pairs) / n
    helps = "yes" if ma > mb and up >= n - 1 else "no"
    label = "partial" if n < 5 else "seeds 0-4"
    print(f"{name} ({label}, {n} seeds): mean {ma:.3f} with, {mb:.3f} without; above in {up} of {n}; helps: {helps}")
'
