#!/usr/bin/env python3
"""manager_table.py LOG...: one row per `examples/junction_manager` log (10 episodes each): success
and safety mean ± std over the episodes, crashes / spawned, truncated."""
import re, statistics as st, sys
print("| log | success (mean ± std over episodes) | safety | crashes / spawned | truncated / spawned |")
print("|---|---|---|---|---|")
for path in sys.argv[1:]:
    rows = [l for l in open(path) if l.startswith("seed")]
    val = lambda key, l: float(re.search(key + r" ([\d.]+)", l).group(1))
    su = [val("success", l) for l in rows]; sa = [val("safety", l) for l in rows]
    spawned = sum(val("spawned", l) for l in rows)
    print(f"| {path.split('/')[-1]} | {st.mean(su):.3f} ± {st.pstdev(su):.3f} | {st.mean(sa):.3f} | "
          f"{sum(val('crashes', l) for l in rows) / spawned:.2f} | {sum(val('truncated', l) for l in rows) / spawned:.2f} |")
