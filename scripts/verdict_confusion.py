#!/usr/bin/env python3
"""The verdict's confusion matrix from hbvs_study CSVs (--csv): the outcome at the end of each run against
the ground truth (at the goal: within 1 mm / 0.1 deg at the end).

    scripts/verdict_confusion.py [--label NAME] a.csv [b.csv ...]

Prints one Markdown row per file: runs, runs at the goal (less the faults: a colour feature on a gray
texture rightly says it sees nothing, at the goal too), how many of those were called converged (or
at_goal with delta within the tolerance), false successes (converged away from the goal, or at_goal
farther than its delta; a converged run also at the frame of its verdict, `verdict_*`, where the CSV has
them), the median number of frames from the run entering the tolerance for good to its verdict (columns
`entered` and `verdict_at`, where the CSV has them), and the outcomes of the runs at and away from the
goal. Reads the columns by
name, so it reads the CSVs of the verdict's predecessor too (outcome, final_translation_mm,
final_rotation_deg; delta_mm / delta_deg where present).
"""
import csv
import os
import sys

TOL_MM, TOL_DEG = 1.0, 0.1


def score(path):
    n = at = called = false = 0
    outcomes_at, outcomes_away = {}, {}
    lags = []
    with open(path) as f:
        for r in csv.DictReader(f):
            n += 1
            o = r['outcome']
            t, d = float(r['final_translation_mm']), float(r['final_rotation_deg'])
            within = o != 'diverged' and t <= TOL_MM and d <= TOL_DEG
            dm = float(r.get('delta_mm') or 0.0)
            dd = float(r.get('delta_deg') or 0.0)
            says = o == 'converged' or (o == 'at_goal' and dm <= TOL_MM and dd <= TOL_DEG)
            at += within and o != 'fault'  # a feature with nothing to see is rightly a fault
            called += within and says
            # a converged run goes on until its twist settles: the verdict is judged where it was given too
            vt = float(r.get('verdict_translation_mm') or t)
            vd = float(r.get('verdict_rotation_deg') or d)
            false += (says and not within) or (o == 'at_goal' and (t > max(TOL_MM, dm) or d > max(TOL_DEG, dd))) or \
                (o == 'converged' and (vt > TOL_MM or vd > TOL_DEG))
            verdict_at = int(r.get('verdict_at') or r['iterations'])
            if within and says and 'entered' in r and int(r['entered']) >= 0:
                lags.append(verdict_at - int(r['entered']))
            bucket = outcomes_at if within else outcomes_away
            bucket[o] = bucket.get(o, 0) + 1
    lags.sort()
    lag = '%d' % lags[len(lags) // 2] if lags else '-'
    return n, at, called, false, outcomes_at, outcomes_away, lag


def show(d):
    return ', '.join('%s %d' % (k, v) for k, v in sorted(d.items(), key=lambda kv: -kv[1])) or '-'


def main(argv):
    label = None
    if len(argv) > 2 and argv[1] == '--label':
        label, argv = argv[2], argv[:1] + argv[3:]
    if len(argv) < 2:
        print(__doc__)
        return 2
    print('| %s | runs | at the goal | called so | false successes | frames to the verdict | outcomes at the goal |'
          ' outcomes elsewhere |' % (label or 'protocol'))
    print('|---|---|---|---|---|---|---|---|')
    for p in argv[1:]:
        n, at, called, false, oa, ow, lag = score(p)
        name = os.path.splitext(os.path.basename(p))[0]
        share = '%d (%.0f %%)' % (called, 100.0 * called / at) if at else '0'
        print('| %s | %d | %d | %s | %d | %s | %s | %s |' % (name, n, at, share, false, lag, show(oa), show(ow)))
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
