#!/usr/bin/env python3
"""Prints one markdown row per eval JSON given (or found under the folders given): policy,
success / safety / efficiency as mean ± std over the episodes, and the counts.
Usage: python3 docs/results/4d88aba/table.py docs/results/4d88aba/yield docs/results/4d88aba/crash"""
import glob
import json
import os
import sys

files = []
for a in sys.argv[1:]:
    files += sorted(glob.glob(os.path.join(a, "*.json"))) if os.path.isdir(a) else [a]
print("| file | policy | success | safety | efficiency | spawned | successes | crashes | out of road | truncated |")
print("|---|---|---|---|---|---|---|---|---|---|")
for f in files:
    j = json.load(open(f))
    r = j["results"][0] if isinstance(j["results"], list) else j["results"]
    ms = lambda k: f"{r[k]['mean']:.3f} ± {r[k]['std']:.3f}"
    print(f"| {os.path.basename(f)} | {r['policy']} | {ms('success_rate')} | {ms('safety')} | "
          f"{r['efficiency']['mean']:.4f} | {r['spawned']} | {r['successes']} | {r['crashes']} | "
          f"{r['out_of_road']} | {r['truncated']} |")
