"""Shared by the intersection protocol's table scripts: where the committed 300k evaluation of a
learner's seed lies (the keyhole net's protocol, docs/results.md "seed 4 of the intersection's
three learners"), and reading and formatting an eval JSON."""
import json, statistics

R = "docs/results"
LEARNERS = [("TraCo", "traco-dret"), ("TraCo-nocaf", "traco-nocaf"), ("IPPO", "ippo")]


def protocol_300k(name, seed):
    """The committed 300k evaluation of NAME's seed on the keyhole net (the protocol's folders)."""
    if seed == 4:
        return f"{R}/606da6a/int-seed4/eval-{name}-s4-300k.json"
    if name == "traco-dret" or (name == "ippo" and seed == 3):
        return f"{R}/606da6a/int-dret/eval-{name}-s{seed}-300k.json"
    return f"{R}/606da6a/int-oldend/eval-{name}-s{seed}-300k.json"


def read(path):
    """Success (mean over episodes), unfinished, crashed and spawned cars of an eval JSON."""
    r = json.load(open(path))["results"][0]
    return r["success_rate"]["mean"], r["truncated"], r["crashes"], r["spawned"]


def fmt(values):
    if len(values) == 1:
        return f"{values[0]:.3f}"
    return f"{statistics.mean(values):.3f} ± {statistics.stdev(values):.3f}"


def target_verdict(pairs, exceptions):
    """Issue 11's target over PAIRS of (TraCo's successes, another learner's) in seed order:
    "settled" if TraCo's mean is above each other's and TraCo is above in all but at most
    EXCEPTIONS paired seeds of each, "met in the mean only" if only the means are above, else
    "missed"."""
    means = all(statistics.mean(t) > statistics.mean(o) for t, o in pairs)
    paired = all(sum(x > y for x, y in zip(t, o)) >= len(t) - exceptions for t, o in pairs)
    return ("settled" if paired else "met in the mean only") if means else "missed"


def print_traco_verdict(success, where):
    """Issue 11's target as the rules read it: TraCo's mean success above each other learner's,
    "settled" if TraCo is above in all but at most one paired seed. SUCCESS maps a learner's
    name to its successes in seed order (the same seeds for all); WHERE says which runs."""
    t = success["traco-dret"]
    for label, name in LEARNERS[1:]:
        o = success[name]
        up = sum(x > y for x, y in zip(t, o))
        print(f"- TraCo against {label} {where}: {statistics.mean(t):.3f} against {statistics.mean(o):.3f}, above in {up} of {len(t)}")
    verdict = target_verdict([(t, success[name]) for _, name in LEARNERS[1:]], 1)
    print(f"- issue 11's intersection target {where}: {verdict}")
