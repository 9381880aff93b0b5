#!/bin/bash
# TraCo's (A^D on the realised return, the intersection's config) and TraCo-nocaf's 300k
# protocol checkpoints acting as in training (TraCo's order dropout as in training). From the root:
#   bash docs/results/3cce559/stochastic/run-traco.sh
exec bash /work/main/docs/results/3cce559/stochastic/run.sh traco-dret traco-nocaf
