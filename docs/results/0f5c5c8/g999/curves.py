#!/usr/bin/env python3
"""Training curves of run folders per BUCKET env steps, from progress.csv, as a markdown table:
success / safety (episode-weighted means over the rows in which episodes ended) / V_tot explained
variance / counterfactual scale (team_advantage_scale) / KL (means over the rows).

    python3 curves.py BUCKET RUN...
"""
import csv, sys

bucket, runs = int(sys.argv[1]), sys.argv[2:]
data = {r: list(csv.DictReader(open(f"{r}/progress.csv"))) for r in runs}


def cell(rows, first_episodes):
    before, ep = first_episodes, {"success_rate": [0.0, 0], "safety": [0.0, 0]}
    for x in rows:
        k = max(0, int(x["episodes"]) - before)
        before = max(before, int(x["episodes"]))
        for key in ep:
            if k and x[key] not in ("",):
                ep[key][0] += float(x[key]) * k
                ep[key][1] += k

    def avg(key, fmt):
        xs = [float(x[key]) for x in rows if x.get(key, "") not in ("", "nan")]
        return format(sum(xs) / len(xs), fmt) if xs else "-"

    e = lambda key: f"{ep[key][0] / ep[key][1]:.3f}" if ep[key][1] else "-"
    return " / ".join([e("success_rate"), e("safety"), avg("team_explained_variance", ".2f"),
                       avg("team_advantage_scale", ".3f"), avg("kl", ".3f")])


print("| env steps | " + " | ".join(r.rstrip("/").split("/")[-1] for r in runs) + " |")
print("|---" * (len(runs) + 1) + "|")
top = max(int(rows[-1]["env_steps"]) for rows in data.values())
for b in range(0, top, bucket):
    cells = []
    for r in runs:
        rows = data[r]
        inside = [x for x in rows if b <= int(x["env_steps"]) < b + bucket]
        earlier = [int(x["episodes"]) for x in rows if int(x["env_steps"]) < b]
        cells.append(cell(inside, max(earlier, default=0)) if inside else "-")
    print(f"| {b} | " + " | ".join(cells) + " |")
