#!/usr/bin/env python3
"""The intersection's protocol retrained on the net with the U-turn at the junction's mouth
(RULE.md), from the committed eval JSONs only: per learner, over the seeds finished for all three
learners, the new net's 300k and 150k evaluations, the keyhole net's protocol runs of the same
seeds and their checkpoints evaluated unchanged on the new net (zero-shot/); the unfinished and
crashed shares of the spawned cars (pooled over the seeds); and RULE.md's reading once three
seeds are done. Run from the repository's root: python3 docs/results/f35c7ef/int-uturn/tables.py"""
import os, statistics, sys

sys.path.insert(0, "docs/results")
from protocol import LEARNERS, R, fmt, print_traco_verdict, protocol_300k, read  # noqa: E402

H = f"{R}/f35c7ef/int-uturn"


ARMS = [
    ("new net, 300k", lambda n, s: f"{H}/eval-{n}-s{s}-300k.json"),
    ("new net, 150k", lambda n, s: f"{H}/eval-{n}-s{s}-150k.json"),
    ("keyhole net, 300k", protocol_300k),
    ("keyhole net's 300k checkpoint on the new net", lambda n, s: f"{H}/zero-shot/eval-{n}-s{s}-300k.json"),
]


new = ARMS[0][1]
done = {n: [s for s in range(5) if os.path.exists(new(n, s))] for _, n in LEARNERS}
seeds = [s for s in range(5) if all(s in done[n] for _, n in LEARNERS)]
print("Seeds done on the new net per learner:", ", ".join(f"{l} {done[n]}" for l, n in LEARNERS))
shown = seeds if len(seeds) >= 3 else sorted(set(s for v in done.values() for s in v))
if len(seeds) >= 5:
    label = ""
elif len(seeds) >= 3:
    label = " (interim: RULE.md reads the verdict at five seeds)"
else:
    label = " (partial: fewer than 3 seeds done for all three learners, no reading)"
print(f"\nIntersection, 10 held-out episodes, seeds {shown}{label}:\n")
print("| learner | net and checkpoint | success (mean ± std over seeds) | per seed | unfinished / spawned | crashed / spawned |")
print("|---|---|---|---|---|---|")
table = {}
for l, n in LEARNERS:
    own = [s for s in shown if s in done[n]]
    if not own:
        continue
    for arm, path in ARMS:
        rows = [read(path(n, s)) for s in own if os.path.exists(path(n, s))]
        if len(rows) < len(own):
            continue
        table[(n, arm)] = [r[0] for r in rows]
        spawned = max(sum(r[3] for r in rows), 1)
        print(f"| {l} (seeds {own}) | {arm} | {fmt([r[0] for r in rows])} | {', '.join(f'{r[0]:.3f}' for r in rows)} | "
              f"{sum(r[1] for r in rows) / spawned:.2f} | {sum(r[2] for r in rows) / spawned:.2f} |")
if len(seeds) < 3:
    raise SystemExit
print(f"\nRULE.md's reading (new net, 300k){label}:")
print_traco_verdict({n: table[(n, "new net, 300k")] for _, n in LEARNERS}, "on the new net")
for l, n in LEARNERS:
    a, b = table[(n, "new net, 300k")], table[(n, "keyhole net, 300k")]
    print(f"- {l}: new net {statistics.mean(a):.3f} against keyhole net {statistics.mean(b):.3f}, "
          f"above in {sum(x > y for x, y in zip(a, b))} of {len(a)}")
