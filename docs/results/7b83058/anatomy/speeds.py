#!/usr/bin/env python3
"""speeds.py TRACE OUTCOMES: how a policy drives, from `traco-sumo export-fcd` files: the share of
agent-steps braking / holding / accelerating (speed change per 0.1 s step) and the speed at which
cars enter the junction, by outcome."""
import collections, csv, sys, xml.etree.ElementTree as ET
trace, outc = sys.argv[1], sys.argv[2]
out = {r["vehicle_id"]: r for r in csv.DictReader(open(outc))}
prev, acc, n = {}, collections.Counter(), 0
entry = collections.defaultdict(list)
for ev, el in ET.iterparse(trace):
    if el.tag != "timestep":
        continue
    for v in el:
        i, s, lane = v.get("id"), float(v.get("speed")), v.get("lane")
        if i in prev:
            a = (s - prev[i][0]) / 0.1
            acc["brake < -2 m/s2" if a < -2 else "brake" if a < -0.3 else "hold" if a < 0.3 else "accelerate"] += 1
            n += 1
            if lane.startswith(":") and not prev[i][1].startswith(":"):
                entry[out.get(i, {}).get("outcome", "?")].append(s)
        prev[i] = (s, lane)
    el.clear()
print("share of agent-steps:", {k: round(c / n, 3) for k, c in sorted(acc.items())})
for k, v in sorted(entry.items()):
    v.sort()
    print(f"{k}: {len(v)} cars, junction entry speed p10 / p50 / p90 {v[len(v) // 10]:.1f} / {v[len(v) // 2]:.1f} / {v[9 * len(v) // 10]:.1f} m/s")
