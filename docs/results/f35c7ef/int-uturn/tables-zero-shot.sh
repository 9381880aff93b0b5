#!/bin/bash
# The keyhole net's 300k protocol checkpoints on the new net (zero-shot/) against their committed
# evaluations on the keyhole net, seeds 0-4. From the root.
R=docs/results
Z=$R/f35c7ef/int-uturn/zero-shot
python3 $R/tables.py \
  "TraCo, trained on the keyhole net, evaluated on the new net=$Z/eval-traco-dret-s[0-4]-300k.json" \
  "TraCo, on the keyhole net (the protocol)=$R/606da6a/int-dret/eval-traco-dret-s[0-3]-300k.json;$R/606da6a/int-seed4/eval-traco-dret-s4-300k.json" \
  "TraCo-nocaf, trained on the keyhole net, evaluated on the new net=$Z/eval-traco-nocaf-s[0-4]-300k.json" \
  "TraCo-nocaf, on the keyhole net (the protocol)=$R/606da6a/int-oldend/eval-traco-nocaf-s[0-3]-300k.json;$R/606da6a/int-seed4/eval-traco-nocaf-s4-300k.json" \
  "IPPO, trained on the keyhole net, evaluated on the new net=$Z/eval-ippo-s[0-4]-300k.json" \
  "IPPO, on the keyhole net (the protocol)=$R/606da6a/int-oldend/eval-ippo-s[0-2]-300k.json;$R/606da6a/int-dret/eval-ippo-s3-300k.json;$R/606da6a/int-seed4/eval-ippo-s4-300k.json"
