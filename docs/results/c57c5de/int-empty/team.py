#!/usr/bin/env python3
"""The counterfactual term's size and the training success over 150k-300k env steps, per seed,
for the empty-domain TraCo and the protocol's TraCo (progress.csv means over the rows that have
the value; success over the rows in which an episode ended). From the root:
python3 docs/results/c57c5de/int-empty/team.py"""
import csv, statistics

ARMS = [("TraCo, empty-domain null order", "docs/results/c57c5de/int-empty/traco-empty"),
        ("TraCo, the protocol", "docs/results/f35c7ef/int-uturn/traco-dret"),
        ("TraCo-nocaf, no dropout", "docs/results/c57c5de/int-empty/nocaf-nodrop"),
        ("TraCo-nocaf, the protocol", "docs/results/f35c7ef/int-uturn/traco-nocaf"),
        ("IPPO, the protocol", "docs/results/f35c7ef/int-uturn/ippo")]
print("| arm | seed | team_advantage_scale | team_advantage_agreement | training success |")
print("|---|---|---|---|---|")
for label, stem in ARMS:
    for s in range(3):
        rows = [r for r in csv.DictReader(open(f"{stem}-s{s}/progress.csv")) if 150000 <= int(r["env_steps"])]
        def m(c):
            v = [float(r[c]) for r in rows if r.get(c, "") != ""]
            return f"{statistics.mean(v):.3f}" if v else "-"
        print(f"| {label} | {s} | {m('team_advantage_scale')} | {m('team_advantage_agreement')} | {m('success_rate')} |")
