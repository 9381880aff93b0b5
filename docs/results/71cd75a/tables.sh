#!/bin/bash
# Prints the tables of docs/results.md, section "Commit 71cd75a": TraCo with A^D on the realised domain
# return (dret/) beside the 5-seed intersection comparison of "Commit 5d503b4", and the tollgate under the
# reference's episode end (toll-ref/, toll-baselines/, dret/, endprobe/). Run from the repository's root.
R=docs/results
S=$R/71cd75a
echo "Intersection (300k, last checkpoint, 10 held-out episodes):"; echo
python3 $R/tables.py \
  "TraCo, A^D on the realised domain return=$S/dret/eval-traco-dret-s*-300k.json" \
  "TraCo (paper's A^D)=$R/0f5c5c8/g999/eval-traco-g999-s*-300k.json;$R/5d503b4/seeds34/eval-traco-g999-s*-300k.json" \
  "TraCo-nocaf=$R/0f5c5c8/g999/eval-traco-nocaf-g999-s*-300k.json;$R/5d503b4/seeds34/eval-traco-nocaf-g999-s*-300k.json" \
  "IPPO=$R/7b83058/gamma999/eval-ippo-g999-s*-300k.json;$R/5d503b4/seeds34/eval-ippo-g999-s*-300k.json"
echo
echo "Tollgate (10 held-out episodes, evaluated under the reference end unless the row says otherwise; 150k and 300k checkpoints):"; echo
python3 $R/tables.py \
  "TraCo s0, 300k=$S/toll-ref/eval-traco-s0-300k.json" \
  "TraCo-nocaf s0, 300k=$S/toll-ref/eval-traco-nocaf-s0-300k.json" \
  "IPPO, 300k=$S/toll-ref/eval-ippo-s*-300k.json" \
  "TraCo s0, 150k=$S/toll-ref/eval-traco-s0-150k.json" \
  "TraCo-nocaf s0, 150k=$S/toll-ref/eval-traco-nocaf-s0-150k.json" \
  "TraCo dret s0, 150k=$S/dret/eval-toll-traco-dret-s0-150k.json" \
  "TraCo trained under the old end s0, 150k=$S/endprobe/eval-traco-oldend-s0-150k-refend.json" \
  "IPPO trained under the old end s0, 150k=$S/endprobe/eval-ippo-oldend-s0-150k-refend.json" \
  "TraCo trained under the old end s0, 150k, old-end evaluation=$S/endprobe/eval-traco-oldend-s0-150k-oldend.json" \
  "IPPO trained under the old end s0, 150k, old-end evaluation=$S/endprobe/eval-ippo-oldend-s0-150k-oldend.json" \
  "random=$S/toll-baselines/eval-tollgate-random.json" \
  "idle=$S/toll-baselines/eval-tollgate-idle.json" \
  "cruise:4=$S/toll-baselines/eval-tollgate-cruise-4.json" \
  "yield:4=$S/toll-baselines/eval-tollgate-yield-4.json"
echo
echo "| eval file | success | spawned | crashes | out of road | truncated |"
echo "|---|---|---|---|---|---|"
for f in $S/*/eval-*.json; do
  python3 -c "
import json; r = json.load(open('$f'))['results'][0]
print('| %s | %.3f | %d | %d | %d | %d |' % ('$f'.split('/', 3)[-1], r['success_rate']['mean'], r['spawned'], r['crashes'], r['out_of_road'], r.get('truncated', 0)))"
done
