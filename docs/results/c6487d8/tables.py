#!/usr/bin/env python3
"""Prints the tables of docs/results.md's section for commit c6487d8 from the eval JSON files
in this folder (nothing typed by hand): python3 docs/results/c6487d8/tables.py"""
import glob, json, os, statistics

HERE = os.path.dirname(os.path.abspath(__file__))


def result(path):
    r = json.load(open(path))["results"][0]
    return r


def row_of(r):
    return (r["success_rate"]["mean"], r["safety"]["mean"], r["efficiency"]["mean"],
            r["spawned"], r["crashes"], r["out_of_road"])


def fmt_seeds(values):
    m = statistics.mean(values)
    s = statistics.stdev(values) if len(values) > 1 else 0.0
    return f"{m:.3f} ± {s:.3f}" if len(values) > 1 else f"{m:.3f}"


def best_file(run):
    files = [f for f in glob.glob(f"{run}/eval-iter-*.json")]
    return files[0] if files else None


def section(scenario, runs, baselines):
    print(f"\n#### {scenario}\n")
    print("| policy | seeds | success (mean ± std over seeds) | safety | efficiency | spawned | crashes | out of road | per seed (success) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label, files in runs:
        rows = [row_of(result(f)) for f in files]
        if not rows:
            continue
        succ = [r[0] for r in rows]
        print(f"| {label} | {len(rows)} | {fmt_seeds(succ)} | {fmt_seeds([r[1] for r in rows])} | "
              f"{fmt_seeds([r[2] for r in rows])} | {sum(r[3] for r in rows)} | {sum(r[4] for r in rows)} | "
              f"{sum(r[5] for r in rows)} | {', '.join(f'{s:.3f}' for s in succ)} |")
    for b in baselines:
        f = f"{HERE}/baselines/{scenario}-{b}.json"
        if os.path.exists(f):
            r = result(f)
            print(f"| `{b.replace('-', ':')}` baseline | - | {r['success_rate']['mean']:.3f} ± {r['success_rate']['std']:.3f} (episodes) | "
                  f"{r['safety']['mean']:.3f} | {r['efficiency']['mean']:.4f} | {r['spawned']} | {r['crashes']} | {r['out_of_road']} | |")


def runs_of(pattern):
    return sorted(d for d in glob.glob(f"{HERE}/{pattern}") if os.path.isdir(d))


for scenario in ["intersection", "bottleneck", "tollgate", "parking"]:
    entries = []
    for algo in ["ippo", "ippo-ent01", "traco", "traco-nocaf"]:
        dirs = runs_of(f"{scenario}-{algo}-s[0-9]")
        if not dirs:
            continue
        last = [f"{d}/eval-last-s1000000.json" for d in dirs if os.path.exists(f"{d}/eval-last-s1000000.json")]
        best = [best_file(d) for d in dirs if best_file(d)]
        steps = sorted({int(open(f"{d}/progress.csv").read().split()[-1].split(",")[1]) for d in dirs})
        k = "/".join(f"{x // 1000}k" for x in steps)
        entries.append((f"{algo}, last checkpoint ({k} steps)", last))
        entries.append((f"{algo}, best by training log", best))
    section(scenario, entries, ["random", "idle", "cruise-4"])
