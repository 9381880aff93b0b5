#!/usr/bin/env python3
"""Prints the width / overlap table of docs/results.md from the run files beside this script.

For each run folder (config.toml, progress.csv, eval-last-s1000000.json): network width,
overlap, seed, evaluation success / safety (10 held-out episodes, deterministic, last
checkpoint), the training wall clock summed from progress.csv (each row's env steps over its
steps/s), and success per hour of training. Then mean +- std over seeds per variant.
Usage: python3 docs/results/78a1907/widths.py
"""
import csv, json, os, re, statistics, sys

here = os.path.dirname(os.path.abspath(__file__))
rows = []
for name in sorted(os.listdir(here)):
    run = os.path.join(here, name)
    ev = os.path.join(run, "eval-last-s1000000.json")
    if not (name.startswith("ippo-w") and os.path.isfile(ev)):
        continue
    cfg = open(os.path.join(run, "config.toml")).read()
    hidden = re.search(r"^hidden = (\[.*\])", cfg, re.M).group(1)
    overlap = re.search(r"^overlap = (\w+)", cfg, re.M).group(1)
    seed = int(re.search(r"^seed = (\d+)", cfg, re.M).group(1))
    hours, prev, steps = 0.0, 0, 0
    with open(os.path.join(run, "progress.csv")) as f:
        for r in csv.DictReader(f):
            steps = int(r["env_steps"])
            sps = float(r["steps_per_second"])
            hours += (steps - prev) / sps / 3600.0
            prev = steps
    res = json.load(open(ev))["results"][0]
    rows.append((hidden, overlap, seed, steps, res["success_rate"]["mean"], res["safety"]["mean"], hours))

print("| width | overlap | seed | env steps | success | safety | training hours | success per hour |")
print("|---|---|---|---|---|---|---|---|")
for h, o, s, n, succ, safe, hrs in rows:
    print(f"| {h} | {o} | {s} | {n} | {succ:.3f} | {safe:.3f} | {hrs:.3f} | {succ / hrs:.2f} |")
print()
print("| width | overlap | seeds | success mean ± std | training hours mean |")
print("|---|---|---|---|---|")
groups = {}
for h, o, s, n, succ, safe, hrs in rows:
    groups.setdefault((h, o), []).append((succ, hrs))
for (h, o), v in groups.items():
    succ = [x for x, _ in v]
    std = statistics.stdev(succ) if len(succ) > 1 else float("nan")
    print(f"| {h} | {o} | {len(v)} | {statistics.mean(succ):.3f} ± {std:.3f} | {statistics.mean(y for _, y in v):.3f} |")
