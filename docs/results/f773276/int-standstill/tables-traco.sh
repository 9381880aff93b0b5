#!/bin/bash
# Prints TraCo and TraCo-nocaf on the intersection with and without the junction standstill
# penalty, over the seeds their penalty runs finished (RULE-traco.md), the paired verdict of
# RULE.md's test, and the unfinished and crashed shares per seed. Run from the repository's root.
R=docs/results
T=$R/f773276/int-standstill/traco
O=$R/606da6a/int-oldend
P=$R/606da6a/int-dret
S=$R/606da6a/int-seed4
# The protocol's files without the penalty: NAME (traco, traco-nocaf), SEED, CHECKPOINT.
without() {
  case $1-$2 in
    traco-[0-3]) echo "$P/eval-traco-dret-s$2-$3.json";;
    traco-4) echo "$S/eval-traco-dret-s4-$3.json";;
    traco-nocaf-[0-3]) echo "$O/eval-traco-nocaf-s$2-$3.json";;
    traco-nocaf-4) echo "$S/eval-traco-nocaf-s4-$3.json";;
  esac
}
for name in traco traco-nocaf; do
  for ck in 300k 150k; do
    seeds=$(ls $T/eval-$name-s[0-9]-$ck.json 2>/dev/null | sed 's/.*-s\([0-9]\)-.*/\1/' | tr '\n' ' ')
    [ -z "$seeds" ] && { echo "$name: no $ck evaluation yet"; continue; }
    list=""; for s in $seeds; do list="$list;$(without $name $s $ck)"; done
    echo "Intersection, $name, $ck checkpoint, 10 held-out episodes, seeds $seeds:"; echo
    python3 $R/tables.py \
      "$name, junction standstill penalty 0.01=$(ls $T/eval-$name-s[0-9]-$ck.json | tr '\n' ';' | sed 's/;$//')" \
      "$name, the reference's reward (same seeds)=${list#;}"
    echo
  done
done
# The target read among the penalty arms (RULE-traco.md), on the seeds both TraCo arms finished.
seeds=$(for s in 0 1 2 3 4; do [ -f $T/eval-traco-s$s-300k.json ] && [ -f $T/eval-traco-nocaf-s$s-300k.json ] && echo -n "$s"; done)
if [ -n "$seeds" ]; then
  echo "The penalty arms, 300k, seeds $(echo $seeds | sed 's/./& /g'):"; echo
  python3 $R/tables.py \
    "TraCo, penalty=$T/eval-traco-s[$seeds]-300k.json" \
    "TraCo-nocaf, penalty=$T/eval-traco-nocaf-s[$seeds]-300k.json" \
    "IPPO, penalty=$R/f773276/int-standstill/eval-ippo-s[$seeds]-300k.json"
  echo
fi
echo "Per seed, 300k: success, unfinished / spawned, crashed / spawned (with | without), and RULE.md's test:"
for name in traco traco-nocaf; do
  for f in $T/eval-$name-s[0-9]-300k.json; do
    [ -f "$f" ] || continue
    s=$(echo "$f" | sed 's/.*-s\([0-9]\)-300k.json/\1/')
    echo "$name $s $f $(without $name $s 300k)"
  done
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
