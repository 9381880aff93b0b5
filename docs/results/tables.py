#!/usr/bin/env python3
"""Prints a results table per scenario from the eval JSON files of run folders (nothing typed
by hand): python3 docs/results/tables.py FOLDER [FOLDER ...]; or one row per
'LABEL=GLOB' argument (mean ± std over the matching eval JSON files, listed in seed order; GLOB
may be several patterns joined by ';', e.g. seeds of one method evaluated in two folders).

A run folder is FOLDER/<scenario>-<algo>-s<seed>/ with its eval-last-s1000000.json and at
most one eval-iter-*.json (the checkpoint the training-log rule picked); baselines are
FOLDER/baselines/<scenario>-<name>.json. Mean and std are over seeds (one value per seed:
its mean over the evaluation episodes); a baseline shows its mean and std over episodes."""
import glob, json, os, re, statistics, sys

ROWS = [a for a in sys.argv[1:] if "=" in a]
FOLDERS = [os.path.abspath(f) for f in sys.argv[1:] if "=" not in f]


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
        for f in [f"{h}/baselines/{scenario}-{b}.json" for h in FOLDERS]:
            if not os.path.exists(f):
                continue
            r = result(f)
            print(f"| `{b.replace('-', ':')}` baseline | - | {r['success_rate']['mean']:.3f} ± {r['success_rate']['std']:.3f} (episodes) | "
                  f"{r['safety']['mean']:.3f} | {r['efficiency']['mean']:.4f} | {r['spawned']} | {r['crashes']} | {r['out_of_road']} | |")


def runs_of(pattern):
    return sorted(d for h in FOLDERS for d in glob.glob(f"{h}/{pattern}") if os.path.isdir(d))


def seed_order(path):
    """Files by training seed (the `-sN` of the file name), then by path: a row whose GLOB joins
    folders lists its per-file values in seed order, not in the folders' path order."""
    m = re.search(r"-s(\d+)(?:-|\.json$)", os.path.basename(path))
    return (int(m.group(1)) if m else 1 << 30, path)


def rows_table(rows):
    """`python3 tables.py 'LABEL=GLOB' ...`: one row per label, mean ± std over the files."""
    print("| try | files (seeds) | success (mean ± std over seeds) | safety | crashes / spawned | per file (success) |")
    print("|---|---|---|---|---|---|")
    for arg in rows:
        label, pattern = arg.split("=", 1)
        files = sorted({f for p in pattern.split(";") for f in glob.glob(p)}, key=seed_order)
        rs = [row_of(result(f)) for f in files]
        if not rs:
            print(f"| {label} | 0 | - | - | - | |")
            continue
        print(f"| {label} | {len(rs)} | {fmt_seeds([r[0] for r in rs])} | {fmt_seeds([r[1] for r in rs])} | "
              f"{sum(r[4] for r in rs) / sum(r[3] for r in rs):.2f} | {', '.join(f'{r[0]:.3f}' for r in rs)} |")


if ROWS:
    rows_table(ROWS)
    sys.exit(0)

for scenario in ["intersection", "bottleneck", "tollgate", "parking"]:
    entries = []
    for algo in ["ippo", "traco", "traco-nocaf"]:
        dirs = runs_of(f"{scenario}-{algo}-s[0-9]")
        if not dirs:
            continue
        last = [f"{d}/eval-last-s1000000.json" for d in dirs if os.path.exists(f"{d}/eval-last-s1000000.json")]
        best = [best_file(d) for d in dirs if best_file(d)]
        steps = sorted({int(open(f"{d}/progress.csv").read().split()[-1].split(",")[1]) for d in dirs})
        k = "/".join(f"{x // 1000}k" for x in steps)
        entries.append((f"{algo}, last checkpoint ({k} steps)", last))
        entries.append((f"{algo}, best by training log", best))
        at100k = [f"{d}/eval-100k-s1000000.json" for d in dirs if os.path.exists(f"{d}/eval-100k-s1000000.json")]
        entries.append((f"{algo}, checkpoint at 100k steps", at100k))
    section(scenario, entries, ["random", "idle", "cruise-4"])
