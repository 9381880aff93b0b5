#!/usr/bin/env python3
"""Prints the seed-0 table of the stopped traco-vs-ippo grid from the files beside this script."""
import glob, json, os
here = os.path.dirname(os.path.abspath(__file__))
print("| policy | checkpoint | success | safety | efficiency |")
print("|---|---|---|---|---|")
for f in sorted(glob.glob(os.path.join(here, "traco-vs-ippo", "*", "eval-*-s1000000.json"))):
    cell = os.path.basename(os.path.dirname(f)).replace("intersection-", "")
    what = os.path.basename(f)[len("eval-"):-len("-s1000000.json")]
    r = json.load(open(f))["results"][0]
    print(f"| {cell} | {what} | {r['success_rate']['mean']:.3f} | {r['safety']['mean']:.3f} | {r['efficiency']['mean']:.4f} |")
