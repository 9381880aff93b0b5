#!/usr/bin/env python3
"""manager_crashes.py FILE: the crashes `JM_CRASHES=1 examples/junction_manager` printed, by where:
inside the junction, a pair of links of the same or of different arms (link numbers modulo 5 of the
junction's internal lanes: 0 right, 1 straight, 3 left, 4 the keyhole U-turn), or on an edge."""
import collections, re, sys
kinds = collections.Counter()
for line in open(sys.argv[1]):
    m = re.match(r"crash \S+ on (\S+): nearest \S+ on (\S+),", line)
    if not m:
        continue
    links = [re.match(r":c_(\d+)_\d", lane) for lane in m.groups()]
    if all(links):
        a, b = (int(l.group(1)) for l in links)
        kinds[("junction", "same arm" if a // 5 == b // 5 else "other arms", tuple(sorted((a % 5, b % 5))))] += 1
    else:
        kinds[("edge", m.group(1).rsplit("_", 1)[0])] += 1
for k, n in kinds.most_common():
    print(n, k)
