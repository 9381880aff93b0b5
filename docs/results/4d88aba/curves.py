#!/usr/bin/env python3
"""Training curves side by side: per bucket of env steps, each run's mean training success,
safety and reward per agent-step (progress.csv), and where logged the counterfactual term's
scale (team_advantage_scale).  Success and safety are means over the rows in which an episode
ended (the `episodes` column grew): a row without one logs 0 for both, and with batches shorter
than the horizon (500 env steps against 1000) that is every other row.  Tables printed before this
sentence was added (2026-12-22) averaged those rows in, which halved the two columns of
500-step runs.  With --entropy, the policy entropy replaces success and safety
(entropy / reward per agent-step [/ scale]).  Usage: curves.py [--entropy] BUCKET RUN [RUN ...]"""
import csv
import sys


def buckets(path, size):
    out = {}
    before = 0
    for r in csv.DictReader(open(path)):
        r["_ended"] = int(r["episodes"]) > before
        before = max(before, int(r["episodes"]))
        out.setdefault(int(r["env_steps"]) // size, []).append(r)
    return out


def cell(rows):
    if not rows:
        return "-"
    m = lambda c: sum(float(x[c]) for x in rows) / len(rows)
    ended = [x for x in rows if x["_ended"]]
    e = lambda c: f"{sum(float(x[c]) for x in ended) / len(ended):.3f}" if ended else "-"
    if ENTROPY:
        s = f"{m('entropy'):.2f} / {m('mean_reward'):.3f}"
    else:
        s = f"{e('success_rate')} / {e('safety')} / {m('mean_reward'):.3f}"
    scale = [float(x["team_advantage_scale"]) for x in rows if x.get("team_advantage_scale")]
    if scale:
        s += f" / {sum(scale) / len(scale):.3f}"
    return s


args = sys.argv[1:]
ENTROPY = args[:1] == ["--entropy"]
if ENTROPY:
    args = args[1:]
size = int(args[0])
runs = args[1:]
data = [buckets(f"{r}/progress.csv", size) for r in runs]
print("| env steps | " + " | ".join(r.rstrip("/").split("/")[-1] for r in runs) + " |")
print("|---" * (len(runs) + 1) + "|")
for k in sorted(set().union(*data)):
    print(f"| {k * size} | " + " | ".join(cell(d.get(k)) for d in data) + " |")
