#!/usr/bin/env python3
"""chain.py TRACE OUTCOMES: for each crash in a `traco-sumo export-fcd` episode, whether the nearest
car at the crash step was moving, standing after a crash of its own (delay_done keeps a crashed
car standing 25 steps), or standing without having crashed."""
import collections, csv, math, sys, xml.etree.ElementTree as ET
out = {r["vehicle_id"]: r for r in csv.DictReader(open(sys.argv[2]))}
frames = {}
for ev, el in ET.iterparse(sys.argv[1]):
    if el.tag == "timestep":
        frames[round(float(el.get("time")), 1)] = {v.get("id"): (float(v.get("x")), float(v.get("y")), float(v.get("speed"))) for v in el}
        el.clear()
kinds = collections.Counter()
for vid, r in out.items():
    if r["outcome"] != "crash":
        continue
    t = round(int(r["end_step"]) * 0.1, 1)
    f = frames.get(t)
    if not f or vid not in f:
        continue
    x, y, _ = f[vid]
    others = [(math.hypot(ox - x, oy - y), o) for o, (ox, oy, _) in f.items() if o != vid]
    if not others:
        continue
    o = min(others)[1]
    speed = frames.get(round(t - 0.1, 1), {}).get(o, f[o])[2]
    ro = out.get(o)
    if speed >= 0.5:
        kinds["partner moving"] += 1
    elif ro and ro["outcome"] == "crash" and int(ro["end_step"]) < int(r["end_step"]):
        kinds["partner standing after its own crash"] += 1
    else:
        kinds["partner standing, not crashed"] += 1
print(dict(kinds))
