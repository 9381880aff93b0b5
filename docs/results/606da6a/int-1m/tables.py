#!/usr/bin/env python3
"""The intersection's protocol runs continued to 1 M env steps (RULE.md), from the committed
eval JSONs only: per learner and checkpoint (300k from the protocol's folders, 500k, 750k and 1 M
from this one) the mean ± std over the seeds that reached 1 M for all three learners, the
unfinished and crashed shares of the spawned cars (pooled over those seeds), and RULE.md's two readings.
Run from the repository's root: python3 docs/results/606da6a/int-1m/tables.py"""
import os, statistics, sys

sys.path.insert(0, "docs/results")
from protocol import LEARNERS, R, fmt, print_traco_verdict, protocol_300k, read  # noqa: E402

H = f"{R}/606da6a/int-1m"


def at(name, seed, ck):
    if ck == "300k":
        return protocol_300k(name, seed)
    suffix = {"500k": "iter-1000", "750k": "iter-1500", "1M": "last"}[ck]
    return f"{H}/eval-{name}-s{seed}-{suffix}.json"


seeds = [s for s in range(5) if all(os.path.exists(at(n, s, "1M")) for _, n in LEARNERS)]
partial = {n: [s for s in range(5) if os.path.exists(at(n, s, "1M"))] for _, n in LEARNERS}
print("Seeds at 1 M per learner:", ", ".join(f"{l} {partial[n]}" for l, n in LEARNERS))
if not seeds:
    print("No seed has reached 1 M for all three learners yet.")
    raise SystemExit
label = "" if len(seeds) >= 3 else " (partial: fewer than 3 seeds, no reading)"
print(f"\nIntersection, the protocol's runs continued, 10 held-out episodes, seeds {seeds}{label}:\n")
print("| learner | env steps | success (mean ± std over seeds) | per seed | unfinished / spawned | crashed / spawned |")
print("|---|---|---|---|---|---|")
table = {}
for l, n in LEARNERS:
    for ck in ["300k", "500k", "750k", "1M"]:
        rows = [read(at(n, s, ck)) for s in seeds if os.path.exists(at(n, s, ck))]
        if len(rows) < len(seeds):
            continue
        table[(n, ck)] = [r[0] for r in rows]
        spawned = max(sum(r[3] for r in rows), 1)  # shares pooled over the seeds' spawned cars
        print(f"| {l} | {ck} | {fmt([r[0] for r in rows])} | {', '.join(f'{r[0]:.3f}' for r in rows)} | "
              f"{sum(r[1] for r in rows) / spawned:.2f} | {sum(r[2] for r in rows) / spawned:.2f} |")
if len(seeds) < 3:
    raise SystemExit
print("\nRULE.md's readings:")
for l, n in LEARNERS:
    a, b = table[(n, "1M")], table[(n, "300k")]
    up = sum(x > y for x, y in zip(a, b))
    helps = statistics.mean(a) > statistics.mean(b) and up >= len(a) - 1
    print(f"- {l}: 1 M {statistics.mean(a):.3f} against 300k {statistics.mean(b):.3f}, above in {up} of {len(a)}: "
          f"training longer {'helps' if helps else 'does not help by the rule'}")
print_traco_verdict({n: table[(n, "1M")] for _, n in LEARNERS}, "at 1 M")
