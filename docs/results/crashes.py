#!/usr/bin/env python3
"""crashes.py TRACE OUTCOMES: where crashes happen (approach lane, junction, exit) and against
what (the nearest car at the crash step: same direction, crossing or opposite; standing or
moving), from a trace and outcome file written by `traco-sumo export-fcd`"""
import csv, sys, math, xml.etree.ElementTree as ET
from collections import Counter
trace, outc = sys.argv[1], sys.argv[2]
out = {r["vehicle_id"]: r for r in csv.DictReader(open(outc))}
frames = {}
for ev, el in ET.iterparse(trace):
    if el.tag == "timestep":
        t = round(float(el.get("time")), 1)
        frames[t] = {v.get("id"): (float(v.get("x")), float(v.get("y")), float(v.get("angle")), float(v.get("speed")), v.get("lane")) for v in el}
        el.clear()
place = Counter(); partner = Counter(); speeds = []; ang = Counter()
for vid, r in out.items():
    if r["outcome"] != "crash": continue
    t = round(int(r["end_step"]) * 0.1, 1)
    f = frames.get(t)
    if not f or vid not in f: continue
    # Speeds from the step before: a car stands still from its crash step on.
    before = frames.get(round(t - 0.1, 1), {})
    x, y, a, _, lane = f[vid]
    s = before.get(vid, f[vid])[3]
    kind = "junction" if lane.startswith(":") else ("in" if "_in" in lane else "out")
    place[kind] += 1; speeds.append(s)
    best = None
    for o, (ox, oy, oa, os_, ol) in f.items():
        if o == vid: continue
        d = math.hypot(ox - x, oy - y)
        if best is None or d < best[0]: best = (d, o, oa, os_)
    if best:
        d, o, oa, _ = best
        os_ = before.get(o, f[o])[3]
        dang = abs((oa - a + 180) % 360 - 180)
        rel = "same dir" if dang < 30 else ("opposite" if dang > 150 else "crossing")
        still = "other standing" if os_ < 0.5 else "other moving"
        partner[(rel, still)] += 1
        ang[kind + " " + rel] += 1
n = len(speeds)
print("crashes", n, "places", dict(place))
print("speed the step before the crash: mean %.1f, p50 %.1f m/s, share under 1 m/s %.2f" % (sum(speeds)/n, sorted(speeds)[n//2], sum(s < 1 for s in speeds)/n))
print("partners", dict(partner))
print("place x relation", dict(ang))
