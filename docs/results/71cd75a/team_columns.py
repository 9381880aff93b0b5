#!/usr/bin/env python3
"""Means of progress.csv columns over spans of env steps: python3 team_columns.py SPAN RUN/progress.csv.
Success is averaged over the rows in which an episode ended (empty cells skipped), every other
column over the rows that have it (commit 71cd75a adds team_q_agreement; older rows show -)."""
import csv, sys
size=int(sys.argv[1]); path=sys.argv[2]
rows=list(csv.DictReader(open(path)))
cols=['success_rate','mean_reward','entropy','kl','explained_variance','team_explained_variance','q_explained_variance','team_advantage_scale','team_advantage_corr','team_advantage_agreement','team_advantage_at_failures','team_q_agreement']
b={}
for r in rows:
    b.setdefault(int(r['env_steps'])//size*size,[]).append(r)
print('steps | '+' | '.join(c.replace('team_advantage','A').replace('explained_variance','ev') for c in cols))
for k,rs in sorted(b.items()):
    out=[]
    for c in cols:
        v=[float(r[c]) for r in rs if r.get(c) not in (None,'')]
        out.append('%.3f'%(sum(v)/len(v)) if v else '-')
    print(k,'|',' | '.join(out))
