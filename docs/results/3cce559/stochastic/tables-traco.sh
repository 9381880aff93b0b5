#!/bin/bash
# TraCo's (A^D on the realised return) and TraCo-nocaf's 300k protocol checkpoints on the
# intersection, stochastic (this folder, run-traco.sh) against deterministic (the protocol's
# committed evaluations), seeds 0-4; IPPO's two rows (run.sh) beside. From the root.
R=docs/results
S=$R/3cce559/stochastic
python3 $R/tables.py \
  "TraCo, acting as in training (eval --stochastic)=$S/eval-traco-dret-s[0-4]-300k-stochastic.json" \
  "TraCo, the policy mean (the protocol)=$R/606da6a/int-dret/eval-traco-dret-s[0-3]-300k.json;$R/606da6a/int-seed4/eval-traco-dret-s4-300k.json" \
  "TraCo-nocaf, acting as in training (eval --stochastic)=$S/eval-traco-nocaf-s[0-4]-300k-stochastic.json" \
  "TraCo-nocaf, the policy mean (the protocol)=$R/606da6a/int-oldend/eval-traco-nocaf-s[0-3]-300k.json;$R/606da6a/int-seed4/eval-traco-nocaf-s4-300k.json" \
  "IPPO, acting as in training (eval --stochastic)=$S/eval-ippo-s[0-4]-300k-stochastic.json" \
  "IPPO, the policy mean (the protocol)=$R/606da6a/int-oldend/eval-ippo-s[0-2]-300k.json;$R/606da6a/int-dret/eval-ippo-s3-300k.json;$R/606da6a/int-seed4/eval-ippo-s4-300k.json"
