#!/usr/bin/env python3
"""What a run's training batches held, from progress.csv: python3 batches.py RUN [RUN ...].
Per run: env steps per ended episode (last row's env_steps / episodes), and the agent-steps
per iteration (difference of agent_steps between rows): median, 10th percentile, how many
iterations had fewer than 2,000, and the total."""
import csv, statistics, sys

print("| run | env steps per episode | agent-steps per batch: median | p10 | batches < 2,000 | total agent-steps |")
print("|---|---|---|---|---|---|")
for run in sys.argv[1:]:
    rows = list(csv.DictReader(open(f"{run}/progress.csv")))
    a = [int(r["agent_steps"]) for r in rows]
    d = [a[0]] + [y - x for x, y in zip(a, a[1:])]
    s = sorted(d)
    last = rows[-1]
    per_episode = int(last["env_steps"]) / max(int(last["episodes"]), 1)
    print(f"| {run} | {per_episode:.0f} | {statistics.median(d):.0f} | {s[len(s) // 10]} | "
          f"{sum(x < 2000 for x in d)} of {len(d)} | {a[-1]:,} |")
