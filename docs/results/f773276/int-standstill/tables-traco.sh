#!/bin/bash
# Prints TraCo and TraCo-nocaf on the intersection with and without the junction standstill
# penalty (RULE-traco.md; tables.sh), then the penalty arms side by side on the seeds both TraCo
# arms finished (the rule's target read). Run from the repository's root.
R=docs/results
T=$R/f773276/int-standstill/traco
bash $R/f773276/int-standstill/tables.sh traco traco-nocaf
seeds=$(for s in 0 1 2 3 4; do [ -f $T/eval-traco-s$s-300k.json ] && [ -f $T/eval-traco-nocaf-s$s-300k.json ] && echo -n "$s"; done)
[ -z "$seeds" ] && exit 0
echo; echo "The penalty arms, 300k, seeds $(echo $seeds | sed 's/./& /g'):"; echo
python3 $R/tables.py \
  "TraCo, penalty=$T/eval-traco-s[$seeds]-300k.json" \
  "TraCo-nocaf, penalty=$T/eval-traco-nocaf-s[$seeds]-300k.json" \
  "IPPO, penalty=$R/f773276/int-standstill/eval-ippo-s[$seeds]-300k.json"
