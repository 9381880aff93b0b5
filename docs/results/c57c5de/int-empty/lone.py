#!/usr/bin/env python3
"""How often an agent of an exported episode has no other vehicle within 40 m (the empty domain
whose order is the null order of `traco.null_order = "empty-domain"`): the share of vehicle-steps
by neighbour count (10 = 10 or more). Usage: python3 lone.py FCD.xml"""
import collections, math, sys
import xml.etree.ElementTree as ET

n, counts = 0, collections.Counter()
for _, el in ET.iterparse(sys.argv[1]):
    if el.tag == "timestep":
        vs = [(float(v.get("x")), float(v.get("y"))) for v in el.findall("vehicle")]
        for i, (x, y) in enumerate(vs):
            k = sum(1 for j, (a, b) in enumerate(vs) if j != i and math.hypot(a - x, b - y) <= 40)
            n += 1
            counts[min(k, 10)] += 1
        el.clear()
print(f"{n} vehicle-steps; share by neighbours within 40 m:", {k: round(v / n, 3) for k, v in sorted(counts.items())})
