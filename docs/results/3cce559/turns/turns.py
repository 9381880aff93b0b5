#!/usr/bin/env python3
"""turns.py TRACE OUTCOMES: outcomes per manoeuvre on the intersection (right, straight, left,
U-turn), from a trace and outcome file written by `traco-sumo export-fcd`.

A car's manoeuvre is the junction link it drove on (`:c_N_*`, N modulo 5: 0 right, 1 straight,
3 left, 4 the keyhole U-turn; the generated net's numbering); a car that never reached the
junction is "before the junction". For every crash it also names the manoeuvre of the nearest
other car at the crash step (the partner)."""
import csv, math, sys, xml.etree.ElementTree as ET
from collections import Counter, defaultdict

KIND = {0: "right", 1: "straight", 3: "left", 4: "U-turn"}
trace, outc = sys.argv[1], sys.argv[2]
out = {r["vehicle_id"]: r for r in csv.DictReader(open(outc))}
turn = {}
pos_at = defaultdict(dict)  # time -> id -> (x, y)
def crash_time(r):
    # The trace's time runs on over episodes; end_step counts the episode's steps.
    return round(float(r["first_time"]) + (int(r["end_step"]) - int(r["spawn_step"])) * 0.1, 1)


crash_t = {crash_time(r) for r in out.values() if r["outcome"] == "crash"}
for ev, el in ET.iterparse(trace):
    if el.tag != "timestep":
        continue
    t = round(float(el.get("time")), 1)
    for v in el:
        vid, lane = v.get("id"), v.get("lane") or ""
        if lane.startswith(":c_") and vid not in turn:
            n = int(lane[3:].split("_")[0])
            turn[vid] = KIND.get(n % 5, "other")
        if t in crash_t:
            pos_at[t][vid] = (float(v.get("x")), float(v.get("y")))
    el.clear()

def kind(vid):
    return turn.get(vid, "before the junction")

table = defaultdict(Counter)
pairs = Counter()
for vid, r in out.items():
    table[kind(vid)][r["outcome"]] += 1
    if r["outcome"] != "crash":
        continue
    t = crash_time(r)
    f = pos_at.get(t, {})
    if vid not in f:
        continue
    x, y = f[vid]
    others = [(math.hypot(ox - x, oy - y), o) for o, (ox, oy) in f.items() if o != vid]
    if others:
        pairs[tuple(sorted((kind(vid), kind(min(others)[1]))))] += 1

outcomes = sorted({o for c in table.values() for o in c})
print("| manoeuvre | cars | " + " | ".join(outcomes) + " | success share |")
print("|---|---|" + "---|" * len(outcomes) + "---|")
for k in ["right", "straight", "left", "U-turn", "other", "before the junction"]:
    c = table.get(k)
    if not c:
        continue
    n = sum(c.values())
    print(f"| {k} | {n} | " + " | ".join(str(c[o]) for o in outcomes) + f" | {c['success'] / n:.2f} |")
n = sum(sum(c.values()) for c in table.values())
print(f"\n{n} cars; crashes by the manoeuvres of the crashed car and its nearest other car:")
for p, c in pairs.most_common():
    print(f"  {c:4d}  {p[0]} + {p[1]}")
