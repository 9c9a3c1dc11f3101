#!/usr/bin/env python3
"""The tables of BENCHMARKS.md from the runs of run.sh: per configuration and set, problems
solved and the IPC quality score (best value of any configuration over this one's, summed),
each configuration's best plan judged by `hpom validate` and, where VAL is built, by VAL.

usage: score.py CONFIG...   (reads $RESULTS/CONFIG/SET/pNN/, default target/side-by-side)
env: BENCH, HPOM, VAL (VAL's Validate binary), RESULTS, PER_PROBLEM=1 (a line per problem)
"""
import glob, json, os, re, subprocess, sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..', '..'))
BENCH = os.environ.get('BENCH') or os.environ.get('HPOM_BENCHMARKS') or os.path.join(ROOT, '..', 'shared', 'benchmarks')
HPOM = os.environ.get('HPOM', os.path.join(ROOT, 'target', 'release', 'hpom'))
VAL = os.environ.get('VAL', '')
RESULTS = os.environ.get('RESULTS', os.path.join(ROOT, 'target', 'side-by-side'))
CACHE = os.path.join(RESULTS, 'values.json')


def load_cache():
    return json.load(open(CACHE)) if os.path.exists(CACHE) else {}


def ours(cache, d, p, plan):
    """The plan's value by `hpom validate`, or None when it is not valid."""
    key = plan + ':' + str(os.path.getmtime(plan))
    if key not in cache:
        r = subprocess.run([HPOM, 'validate', d, p, plan], capture_output=True, text=True)
        m = re.search(r'Value: ([-0-9.e+]+)', r.stdout)
        cache[key] = float(m.group(1)) if (r.returncode == 0 and m) else None
    return cache[key]


def vals(cache, d, p, plan):
    """VAL's verdict [valid, value] at the IPC's tolerance, or None without VAL."""
    if not VAL or not os.path.exists(VAL):
        return None
    key = 'VAL:' + plan + ':' + str(os.path.getmtime(plan))
    if key not in cache:
        r = subprocess.run([VAL, '-t', '0.001', d, p, plan], capture_output=True, text=True, timeout=120)
        m = re.search(r'^Value: ([-0-9.e+]+)', r.stdout, re.M)
        cache[key] = ['Plan valid' in r.stdout, float(m.group(1)) if m else None]
    return cache[key]


def plans(dirp):
    """A run's plan files; LPG-td's, with its stray `)` after a duration mended."""
    out = []
    for f in glob.glob(dirp + '/plan.*') + glob.glob(dirp + '/plan_*.SOL'):
        if f.endswith('.fixed'):
            continue
        if f.endswith('.SOL'):
            g = f + '.fixed'
            if not os.path.exists(g) or os.path.getmtime(g) < os.path.getmtime(f):
                open(g, 'w').write(re.sub(r'(\[[0-9.]+\])\)', r'\1', open(f).read()))
            f = g
        if os.path.getsize(f) > 0:
            out.append(f)
    return out


def files(st, i):
    p = f'{st}/p{i:02d}.pddl'
    for d in (f'{st}/domain-p{i:02d}.pddl', f'{st}/p{i:02d}-domain.pddl'):
        if os.path.exists(d):
            return d, p
    return f'{st}/domain.pddl', p


def main(cfgs):
    cache = load_cache()
    sets = sorted(glob.glob(BENCH + '/ipc-200*/*'))
    best = {}
    for st in sets:
        s = os.path.basename(os.path.dirname(st)) + '/' + os.path.basename(st)
        for i in range(1, 11):
            d, p = files(st, i)
            for c in cfgs:
                b = None
                for f in plans(f'{RESULTS}/{c}/{s}/p{i:02d}'):
                    v = ours(cache, d, p, f)
                    if v is not None and (b is None or v < b[0]):
                        b = (v, f)
                best[(s, i, c)] = (b[0], b[1], vals(cache, d, p, b[1])) if b else None
    json.dump(cache, open(CACHE, 'w'))
    totals = {c: [0, 0.0] for c in cfgs}
    checked = {'plans': 0, 'val_invalid': 0, 'val_differs': 0, 'val_missing': 0}
    print('| set | ' + ' | '.join(cfgs) + ' |')
    print('|---|' + '---|' * len(cfgs))
    lines = []
    for st in sets:
        s = os.path.basename(os.path.dirname(st)) + '/' + os.path.basename(st)
        agg = {c: [0, 0.0] for c in cfgs}
        for i in range(1, 11):
            row = {c: best[(s, i, c)] for c in cfgs}
            lines.append(f'{s} p{i:02d} ' + ' '.join(f'{c}={row[c][0] if row[c] else None}' for c in cfgs))
            found = [b[0] for b in row.values() if b]
            if not found:
                continue
            ref = min(found)
            for c, b in row.items():
                if not b:
                    continue
                checked['plans'] += 1
                if b[2] is None:
                    checked['val_missing'] += 1
                elif not b[2][0]:
                    checked['val_invalid'] += 1
                    print('VAL INVALID', c, s, i, b[1], file=sys.stderr)
                elif b[2][1] is not None and abs(b[2][1] - b[0]) > 1e-3 * max(1, abs(b[0])):
                    checked['val_differs'] += 1
                    print('VAL DIFFERS', c, s, i, b[0], b[2][1], file=sys.stderr)
                agg[c][0] += 1
                agg[c][1] += ref / b[0] if b[0] > 0 else 1.0
        print(f'| {s} | ' + ' | '.join(f'{agg[c][0]}/10 {agg[c][1]:.2f}' for c in cfgs) + ' |')
        for c in cfgs:
            totals[c][0] += agg[c][0]
            totals[c][1] += agg[c][1]
    print('| **total** | ' + ' | '.join(f'**{totals[c][0]} {totals[c][1]:.1f}**' for c in cfgs) + ' |')
    print(checked)
    if os.environ.get('PER_PROBLEM'):
        print('\n'.join(lines))


if __name__ == '__main__':
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
