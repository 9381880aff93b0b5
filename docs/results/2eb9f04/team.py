"""Team-critic diagnostics of TraCo runs per BUCKET env steps, from progress.csv:
success / V_tot explained variance / Q_tot explained variance / counterfactual scale.

    python3 team.py BUCKET RUN...
"""
import csv, sys

bucket = int(sys.argv[1])
runs = sys.argv[2:]
data = {r: list(csv.DictReader(open(f'{r}/progress.csv'))) for r in runs}
# Success is a mean over the rows in which an episode ended (the `episodes` column grew): a
# row without one logs 0 (every other row of a 500-step-batch run); tables printed before this
# comment was added (2026-12-22) averaged those rows in, which halved the column.
for rows in data.values():
    before = 0
    for x in rows:
        if int(x['episodes']) <= before:
            x['success_rate'] = ''
        before = max(before, int(x['episodes']))
print('| env steps | ' + ' | '.join(r.rstrip('/').split('/')[-1] for r in runs) + ' |')
print('|---' * (len(runs) + 1) + '|')
top = max(int(rows[-1]['env_steps']) for rows in data.values())

def mean(rows, key):
    xs = [float(x[key]) for x in rows if x.get(key, '') not in ('', 'nan')]
    return sum(xs) / len(xs) if xs else float('nan')

for b in range(0, top, bucket):
    cells = []
    for r in runs:
        rows = [x for x in data[r] if b <= int(x['env_steps']) < b + bucket]
        if not rows:
            cells.append('-')
            continue
        cells.append(' / '.join([f"{mean(rows, 'success_rate'):.3f}", f"{mean(rows, 'team_explained_variance'):.2f}",
                                 f"{mean(rows, 'q_explained_variance'):.2f}", f"{mean(rows, 'team_advantage_scale'):.4f}"]))
    print(f'| {b} | ' + ' | '.join(cells) + ' |')
