#!/bin/bash
# Prints the tables of the ablation (RULE.md): TraCo with A^D = G_tot - V_tot against the realised-return
# TraCo with the null-order baseline (docs/results/606da6a/int-dret), TraCo-nocaf and IPPO (int-oldend, int-dret).
R=docs/results
S=docs/results/2aafff0/int-vtot
P=$R/606da6a/int-dret
O=$R/606da6a/int-oldend
echo "Intersection, trained under the old end, 300k env steps, last checkpoint, 10 held-out episodes:"; echo
python3 $R/tables.py \
  "TraCo, A^D on G_tot - V_tot (no counterfactual)=$S/eval-traco-vtot-s*-300k.json" \
  "TraCo, A^D on G_tot - Q_tot(null order)=$P/eval-traco-dret-s*-300k.json" \
  "TraCo-nocaf=$O/eval-traco-nocaf-s[0-3]-300k.json" \
  "IPPO=$O/eval-ippo-s[0-2]-300k.json;$P/eval-ippo-s3-300k.json"
echo
echo "The 150k checkpoints (iteration 300):"; echo
python3 $R/tables.py \
  "TraCo, A^D on G_tot - V_tot (no counterfactual)=$S/eval-traco-vtot-s*-150k.json" \
  "TraCo, A^D on G_tot - Q_tot(null order)=$P/eval-traco-dret-s*-150k.json"
