"""Unfinished, crashed and successful shares of the spawned cars, per seed, for the intersection's
300k protocol runs (old end, last checkpoint, 10 held-out episodes), from the committed eval files.

    python3 docs/results/606da6a/gridlock/shares.py

A seed "gridlocks" here when at least 20% of its spawned cars are unfinished (truncated) over its
10 episodes; export.sh looks at one such episode per seed.
"""
import glob
import json
import re

R = "docs/results"
ARMS = [
    ("IPPO", [f"{R}/606da6a/int-oldend/eval-ippo-s[012]-300k.json",
              f"{R}/606da6a/int-dret/eval-ippo-s3-300k.json",
              f"{R}/606da6a/int-seed4/eval-ippo-s4-300k.json"]),
    ("TraCo-nocaf", [f"{R}/606da6a/int-oldend/eval-traco-nocaf-s[0-3]-300k.json",
                     f"{R}/606da6a/int-seed4/eval-traco-nocaf-s4-300k.json"]),
    ("TraCo, A^D on the realised return (config)", [f"{R}/606da6a/int-dret/eval-traco-dret-s[0-3]-300k.json",
                                        f"{R}/606da6a/int-seed4/eval-traco-dret-s4-300k.json"]),
    ("TraCo, the paper's A^D", [f"{R}/606da6a/int-oldend/eval-traco-s[0-3]-300k.json"]),
    ("TraCo, A^D on G_tot - V_tot (ablation)", [f"{R}/2aafff0/int-vtot/eval-traco-vtot-s[0-3]-300k.json"]),
]
summary = {True: [], False: []}
print("| arm | seed | success | unfinished / spawned | crashed / spawned | gridlock (>= 20% unfinished) |")
print("|---|---|---|---|---|---|")
for arm, patterns in ARMS:
    files = sorted((f for p in patterns for f in glob.glob(p)), key=lambda f: re.search(r"-s(\d)-300k", f).group(1))
    locked = 0
    for f in files:
        seed = re.search(r"-s(\d)-300k", f).group(1)
        result = json.load(open(f))["results"][0]
        eps = result["per_episode"]
        spawned = sum(e["spawned"] for e in eps)
        success = result["success_rate"]["mean"]
        unfinished = sum(e["truncated"] for e in eps) / spawned
        crashed = sum(e["crashes"] for e in eps) / spawned
        locked += unfinished >= 0.2
        summary[unfinished >= 0.2].append(success)
        print(f"| {arm} | {seed} | {success:.3f} | {unfinished:.2f} | {crashed:.2f} | {'yes' if unfinished >= 0.2 else ''} |")
    print(f"| {arm}: seeds that gridlock | | | | | {locked} of {len(files)} |")
for k, label in [(True, "gridlock"), (False, "no gridlock")]:
    v = summary[k]
    print(f"{label}: {len(v)} runs, success {sum(v) / len(v):.3f} (from {min(v):.3f} to {max(v):.3f})")
