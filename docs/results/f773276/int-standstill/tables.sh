#!/bin/bash
# Prints IPPO on the intersection with and without the junction standstill penalty, over the
# seeds the penalty run finished (RULE.md), then the unfinished and crashed shares per seed.
# Run from the repository's root.
R=docs/results
F=$R/f773276/int-standstill
O=$R/606da6a/int-oldend
P=$R/606da6a/int-dret
S=$R/606da6a/int-seed4
without() { case $1 in [012]) echo "$O/eval-ippo-s$1-$2.json";; 3) echo "$P/eval-ippo-s3-$2.json";; 4) echo "$S/eval-ippo-s4-$2.json";; esac; }
for ck in 300k 150k; do
  seeds=$(ls $F/eval-ippo-s*-$ck.json 2>/dev/null | sed 's/.*-s\([0-9]\)-.*/\1/' | tr '\n' ' ')
  [ -z "$seeds" ] && { echo "no $ck evaluation yet"; continue; }
  list=""; for s in $seeds; do list="$list;$(without $s $ck)"; done
  echo "Intersection, IPPO, $ck checkpoint, 10 held-out episodes, seeds $seeds:"; echo
  python3 $R/tables.py \
    "IPPO, junction standstill penalty 0.01=$(ls $F/eval-ippo-s*-$ck.json | tr '\n' ';' | sed 's/;$//')" \
    "IPPO, the reference's reward (same seeds)=${list#;}"
  echo
done
echo "Per seed, 300k: success, unfinished / spawned, crashed / spawned (with | without):"
python3 - "$F" "$O" "$P" "$S" <<'PY'
import glob, json, sys
F, O, P, S = sys.argv[1:]
def shares(f):
    r = json.load(open(f))["results"][0]
    sp = sum(e["spawned"] for e in r["per_episode"])
    return r["success_rate"]["mean"], r["truncated"] / sp, r["crashes"] / sp
other = {0: f"{O}/eval-ippo-s0-300k.json", 1: f"{O}/eval-ippo-s1-300k.json", 2: f"{O}/eval-ippo-s2-300k.json",
         3: f"{P}/eval-ippo-s3-300k.json", 4: f"{S}/eval-ippo-s4-300k.json"}
for f in sorted(glob.glob(f"{F}/eval-ippo-s*-300k.json")):
    s = int(f.split("-s")[-1][0])
    a, b = shares(f), shares(other[s])
    print(f"seed {s}: {a[0]:.3f} {a[1]:.2f} {a[2]:.2f} | {b[0]:.3f} {b[1]:.2f} {b[2]:.2f}")
PY
