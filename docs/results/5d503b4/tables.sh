#!/bin/bash
# Prints the tables of docs/results.md, section "Commit 5d503b4": the gamma 0.999 intersection comparison
# with seeds 0-2 (docs/results/0f5c5c8/g999, docs/results/7b83058/gamma999) and seeds 3-4 (seeds34/), and
# the alpha-4 probe (alpha4/). Run from the repository's root.
R=docs/results
python3 $R/tables.py \
  "TraCo, team_value_norm=$R/0f5c5c8/g999/eval-traco-g999-s*-300k.json;$R/5d503b4/seeds34/eval-traco-g999-s*-300k.json" \
  "TraCo-nocaf=$R/0f5c5c8/g999/eval-traco-nocaf-g999-s*-300k.json;$R/5d503b4/seeds34/eval-traco-nocaf-g999-s*-300k.json" \
  "IPPO=$R/7b83058/gamma999/eval-ippo-g999-s*-300k.json;$R/5d503b4/seeds34/eval-ippo-g999-s*-300k.json" \
  "TraCo, eq. 12 off (0f5c5c8)=$R/0f5c5c8/g999/eval-traco-noascent-g999-s*-300k.json" \
  "TraCo, alpha 4, eq. 12 off=$R/5d503b4/alpha4/eval-traco-alpha4-s*-300k.json"
echo
echo "| eval file | success | spawned | crashes | out of road |"
echo "|---|---|---|---|---|"
for f in $R/0f5c5c8/g999/eval-traco*-300k.json $R/7b83058/gamma999/eval-ippo-g999-s*-300k.json $R/5d503b4/seeds34/eval-*.json $R/5d503b4/alpha4/eval-*.json; do
  python3 -c "
import json; r = json.load(open('$f'))['results'][0]
print('| %s | %.3f | %d | %d | %d |' % ('$f'.split('/')[-1], r['success_rate']['mean'], r['spawned'], r['crashes'], r['out_of_road']))"
done
