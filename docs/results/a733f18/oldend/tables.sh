#!/bin/bash
# Prints the tables of docs/results.md, section "Commit a733f18": the tollgate trained under the old episode
# end (end_at_horizon = true) and evaluated under the reference's (eval --end reference), beside the runs
# trained under the reference's end (docs/results/71cd75a/toll-ref) and the baselines. Run from the root.
R=docs/results
S=$R/a733f18/oldend
T=$R/71cd75a
echo "Tollgate, 300k env steps, last checkpoint, 10 held-out episodes, evaluated under the reference's end:"; echo
python3 $R/tables.py \
  "TraCo, trained under the old end=$S/eval-traco-s*-300k-refend.json" \
  "TraCo-nocaf, trained under the old end=$S/eval-traco-nocaf-s*-300k-refend.json" \
  "IPPO, trained under the old end=$S/eval-ippo-s*-300k-refend.json" \
  "TraCo, trained under the reference's end=$T/toll-ref/eval-traco-s0-300k.json" \
  "TraCo-nocaf, trained under the reference's end=$T/toll-ref/eval-traco-nocaf-s0-300k.json" \
  "IPPO, trained under the reference's end=$T/toll-ref/eval-ippo-s*-300k.json" \
  "random=$T/toll-baselines/eval-tollgate-random.json" \
  "idle=$T/toll-baselines/eval-tollgate-idle.json" \
  "cruise:4=$T/toll-baselines/eval-tollgate-cruise-4.json" \
  "yield:4=$T/toll-baselines/eval-tollgate-yield-4.json"
echo
echo "The same runs' 150k checkpoints (iteration 300), evaluated under the reference's end:"; echo
python3 $R/tables.py \
  "TraCo, trained under the old end=$S/eval-traco-s*-150k-refend.json" \
  "TraCo-nocaf, trained under the old end=$S/eval-traco-nocaf-s*-150k-refend.json" \
  "IPPO, trained under the old end=$S/eval-ippo-s*-150k-refend.json"
echo
echo "TraCo seeds 1 and 2 (old-end training) along the run, under the reference's end (success, then safety):"; echo
python3 - "$S" <<'PY'
import json, sys
S = sys.argv[1]
ks = [50, 100, 150, 200, 250, 300]
print("| seed | " + " | ".join(f"{k}k" for k in ks) + " |")
print("|---|" + "---|" * len(ks))
for s in (1, 2):
    cells = []
    for k in ks:
        try:
            r = json.load(open(f"{S}/eval-traco-s{s}-{k}k-refend.json"))["results"][0]
            cells.append(f"{r['success_rate']['mean']:.3f} / {r['safety']['mean']:.2f}")
        except FileNotFoundError:
            cells.append("-")
    print(f"| {s} | " + " | ".join(cells) + " |")
PY
echo
