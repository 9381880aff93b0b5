#!/bin/bash
# IPPO's 300k protocol checkpoints on the intersection, stochastic (this folder) against
# deterministic (the protocol's committed evaluations), seeds 0-4. From the root.
R=docs/results
python3 $R/tables.py \
  "IPPO, acting as in training (eval --stochastic)=$R/3cce559/stochastic/eval-ippo-s[0-4]-300k-stochastic.json" \
  "IPPO, the policy mean (the protocol)=$R/606da6a/int-oldend/eval-ippo-s[0-2]-300k.json;$R/606da6a/int-dret/eval-ippo-s3-300k.json;$R/606da6a/int-seed4/eval-ippo-s4-300k.json"
