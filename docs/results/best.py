#!/usr/bin/env python3
"""best.py RUN [EVERY]: the checkpoint of the training-log rule (same as src/experiment/training_log.rs):
the highest mean training success over 5 consecutive episodes, then the first numbered
checkpoint at or after the iteration its last episode ended in."""
import csv, sys, math
run=sys.argv[1]; every=int(sys.argv[2]) if len(sys.argv)>2 else 10
rows=list(csv.DictReader(open(run+'/progress.csv')))
eps=[]; before=0
for r in rows:
    e=int(r['episodes']); k=max(0,e-before); before=max(before,e)
    eps += [(int(r['iteration']), float(r['success_rate'] or 0))]*k
w=min(5,len(eps)); best=None
for end in range(w,len(eps)+1):
    m=sum(x[1] for x in eps[end-w:end])/w
    if best is None or m>best[0]+1e-12: best=(m,eps[end-1][0])
at=math.ceil(best[1]/every)*every
print(f"{run}/checkpoints/iter-{at:06d}.ckpt window_mean={best[0]:.3f} window_end_iter={best[1]}")
