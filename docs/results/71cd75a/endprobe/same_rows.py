#!/usr/bin/env python3
"""Compares two progress.csv files row by row: python3 same_rows.py A/progress.csv B/progress.csv."""
import csv, sys
a = list(csv.reader(open(sys.argv[1])))[1:]
b = list(csv.reader(open(sys.argv[2])))[1:]
n = min(len(a), len(b))
# columns compared: env_steps, agent_steps, episodes, mean_reward .. explained_variance (not the
# per-episode means, whose empty/0 cells changed format, nor steps_per_second), the team columns.
cols = [1, 2, 3] + list(range(7, 17)) + list(range(18, 22))
diff = [i for i in range(n) if any(a[i][c] != b[i][c] for c in cols)]
print(f"{n} rows compared, {len(diff)} differ" + (f"; first at iteration {a[diff[0]][0]}" if diff else ""))
