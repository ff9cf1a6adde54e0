#!/usr/bin/python3
"""Figures of the convergence study (the paper's Fig. 5) from hbvs_study CSVs.

    scripts/plot_study.py OUT.png spatial.csv [illumination.csv]

One panel per CSV: convergence [%] against the noise step, one curve per method."""
import csv
import os
import sys
from collections import defaultdict

os.environ.setdefault('MPLCONFIGDIR', '/tmp/hbvs-mpl')
import matplotlib  # noqa: E402
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402


def load(path):
    ok, n = defaultdict(lambda: defaultdict(int)), defaultdict(lambda: defaultdict(int))
    illum = {}
    with open(path) as f:
        for row in csv.DictReader(f):
            m, s = row['method'], int(row['step'])
            ok[m][s] += int(row['converged'])
            n[m][s] += 1
            illum[s] = float(row['illumination'])
    return ok, n, illum


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    out, inputs = sys.argv[1], sys.argv[2:]
    fig, axes = plt.subplots(1, len(inputs), figsize=(6.5 * len(inputs), 4.5), squeeze=False)
    titles = ['(a) increasing spatial noise', '(b) spatial noise and decreasing illumination']
    for ax, path, title in zip(axes[0], inputs, titles):
        ok, n, illum = load(path)
        for m in ['intensity', 'hs_synth', 'hs', 'hog', 'photometric']:
            if m not in n:
                continue
            steps = sorted(n[m])
            ax.plot(steps, [100.0 * ok[m][s] / n[m][s] for s in steps], marker='o', label=m)
        ax.set_xlabel('noise step' + ('' if min(illum.values()) == 1.0 else ' (illumination %d%% -> %d%%)' % (
            100 * illum[min(illum)], 100 * illum[max(illum)])))
        ax.set_ylabel('convergence [%]')
        ax.set_ylim(-5, 105)
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    print('wrote', out)
    return 0


if __name__ == '__main__':
    sys.exit(main())
