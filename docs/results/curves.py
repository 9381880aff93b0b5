#!/usr/bin/env python3
"""curves.py RUN...: training success per 20k environment steps (episodes weighted by how many
ended in each iteration) and the mean policy entropy, from each run folder's progress.csv"""
import csv, sys
for run in sys.argv[1:]:
    rows = list(csv.DictReader(open(run + "/progress.csv")))
    out = []; before = 0; bucket = {}
    for r in rows:
        e = int(r["episodes"]); k = max(0, e - before); before = max(before, e)
        b = int(r["env_steps"]) // 20000
        s = bucket.setdefault(b, [0.0, 0, 0.0, 0])
        s[0] += float(r["success_rate"] or 0) * k; s[1] += k; s[2] += float(r["entropy"]); s[3] += 1
    print(run.split("/")[-1].ljust(32), " ".join(f"{(v[0]/v[1] if v[1] else 0):.2f}" for b, v in sorted(bucket.items())))
    print("  entropy".ljust(32), " ".join(f"{v[2]/v[3]:.1f}" for b, v in sorted(bucket.items())))
