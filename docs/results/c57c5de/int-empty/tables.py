#!/usr/bin/env python3
"""RULE.md's reading, from the committed eval JSONs only: TraCo with the empty-domain null order
and no order dropout (traco-empty), TraCo-nocaf without dropout (nocaf-nodrop), against the
protocol's runs of the same seeds on the same net (docs/results/f35c7ef/int-uturn/). Run from
the repository's root: python3 docs/results/c57c5de/int-empty/tables.py"""
import os, statistics, sys

sys.path.insert(0, "docs/results")
from protocol import R, fmt, read, target_verdict  # noqa: E402

H = f"{R}/c57c5de/int-empty"
P = f"{R}/f35c7ef/int-uturn"
ROWS = [
    ("TraCo, empty-domain null order, no dropout", H, "traco-empty"),
    ("TraCo-nocaf, no dropout", H, "nocaf-nodrop"),
    ("TraCo (the protocol: zero null order, dropout 0.1)", P, "traco-dret"),
    ("TraCo-nocaf (the protocol: dropout 0.1)", P, "traco-nocaf"),
    ("IPPO (the protocol)", P, "ippo"),
]


def path(folder, name, seed, at):
    return f"{folder}/eval-{name}-s{seed}-{at}.json"


done = {n: [s for s in range(5) if os.path.exists(path(f, n, s, "300k"))] for _, f, n in ROWS}
seeds = [s for s in range(5) if s in done["traco-empty"] and s in done["nocaf-nodrop"]]
print("Seeds done:", ", ".join(f"{n} {done[n]}" for _, _, n in ROWS[:2]))
print(f"\nIntersection (new net), 10 held-out episodes, seeds {seeds}:\n")
print("| learner | checkpoint | success (mean ± std over seeds) | per seed | unfinished / spawned | crashed / spawned |")
print("|---|---|---|---|---|---|")
success = {}
for label, folder, name in ROWS:
    for at in ["300k", "150k"]:
        rows = [read(path(folder, name, s, at)) for s in seeds if os.path.exists(path(folder, name, s, at))]
        if not rows or len(rows) < len(seeds):
            continue
        if at == "300k":
            success[name] = [r[0] for r in rows]
        spawned = max(sum(r[3] for r in rows), 1)
        print(f"| {label} | {at} | {fmt([r[0] for r in rows])} | {', '.join(f'{r[0]:.3f}' for r in rows)} | "
              f"{sum(r[1] for r in rows) / spawned:.2f} | {sum(r[2] for r in rows) / spawned:.2f} |")
for label, folder, name in ROWS[2:]:
    all5 = [read(path(folder, name, s, "300k"))[0] for s in range(5)]
    print(f"| {label}, seeds 0-4 | 300k | {fmt(all5)} | {', '.join(f'{x:.3f}' for x in all5)} | | |")
if len(seeds) < 2:
    print("\nFewer than 2 seeds done for both arms: no reading (RULE.md).")
    raise SystemExit


def against(a, b):
    x, y = success[a], success[b]
    up = sum(p > q for p, q in zip(x, y))
    down = sum(p < q for p, q in zip(x, y))
    return statistics.mean(x), statistics.mean(y), up, down, len(x)


print(f"\nRULE.md's reading (300k, seeds {seeds}):")
m, o, up, down, k = against("nocaf-nodrop", "traco-nocaf")
word = "helps" if up == k else "hurts" if down == k else "no effect shown"
print(f"1. TraCo-nocaf without dropout against with it: {m:.3f} against {o:.3f}, above in {up} of {k}: dropping dropout {word}")
others = [("ippo", "IPPO"), ("nocaf-nodrop", "its ablation (TraCo-nocaf, no dropout)")]
for other, label in others:
    m, o, up, _, k = against("traco-empty", other)
    print(f"2. TraCo (empty-domain) against {label}: {m:.3f} against {o:.3f}, above in {up} of {k}")
# RULE.md: settled only if above in every paired seed (no exception at three seeds).
verdict = target_verdict([(success["traco-empty"], success[o]) for o, _ in others], 0)
print(f"   issue 11's intersection target with this TraCo: {verdict}"
      f"{' (to be run at seeds 3-4)' if verdict == 'settled' else ''}")
m, o, up, _, k = against("traco-empty", "traco-dret")
adopt = m > o and up >= 2
print(f"3. against the protocol's TraCo: {m:.3f} against {o:.3f}, above in {up} of {k}: "
      f"{'the intersection config takes both keys' if adopt else 'the config stays'}")
