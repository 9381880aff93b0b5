"""Where the unfinished cars of an exported episode stand, and from when.

    python3 standstill.py TRACE.fcd.xml TRACE.outcomes.csv

For each car whose outcome is `horizon` (still driving at the end): its share of records below
0.5 m/s, the lane it stood on most, its last lane and position, and the first time from which it
never again exceeded 0.5 m/s. Then the counts inside the junction (internal lanes, ':' ids) and
on the approaches.
"""
import collections
import csv
import sys
import xml.etree.ElementTree as ET

fcd, outcomes = sys.argv[1], sys.argv[2]
out = {r["vehicle_id"]: r for r in csv.DictReader(open(outcomes))}
tr = collections.defaultdict(list)
for _, el in ET.iterparse(fcd):
    if el.tag == "timestep":
        t = float(el.get("time"))
        for v in el.findall("vehicle"):
            tr[v.get("id")].append((t, float(v.get("speed")), v.get("lane"), float(v.get("pos"))))
        el.clear()
print("outcomes:", dict(collections.Counter(r["outcome"] for r in out.values())))
stuck = [k for k, r in out.items() if r["outcome"] == "horizon"]
inside = 0
since = []
for k in sorted(stuck):
    s = tr[k]
    slow = sum(1 for x in s if x[1] < 0.5) / len(s)
    moving = [x[0] for x in s if x[1] >= 0.5]
    still_from = moving[-1] if moving else s[0][0]
    since.append(still_from)
    lane = collections.Counter(x[2] for x in s if x[1] < 0.5).most_common(1)[0][0]
    inside += lane.startswith(":")
    print(f"{k}: below 0.5 m/s {slow:.2f} of its records, standing on {lane}, last {s[-1][2]} at "
          f"{s[-1][3]:.1f} m, never faster than 0.5 m/s after t = {still_from:.1f} s")
if not stuck:
    sys.exit("0 unfinished cars")
print(f"{len(stuck)} unfinished cars: {inside} standing inside the junction, {len(stuck) - inside} "
      f"on approaches or exits; standing for good from t = {min(since):.1f}-{max(since):.1f} s "
      f"(median {sorted(since)[len(since) // 2]:.1f} s)")
