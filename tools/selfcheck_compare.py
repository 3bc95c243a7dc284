#!/usr/bin/env python3
"""Compares outputs of granflow_selfcheck (tests/selfcheck.c).

usage: selfcheck_compare.py REFERENCE.txt OTHER.txt [--names A B]
       selfcheck_compare.py --spread REFERENCE.txt RUN.txt...

Every figure line is `stage.figure RULE VALUE [# comment]`; the reference's
rule decides (tests/selfcheck.c explains the rules):
  exact    the values must be the same text (the same bits)
  rel=TOL  |a - b| <= TOL max(|a|, |b|), values i:<integer> or
           d:<the 16 hex digits of a double's bits>
  note     a difference is reported, never a failure
A NaN or an infinity in one output and not the same bits in the other is
outside every tolerance. All outputs must hold the same figures in the same order.

The first form prints one row per stage (figures, bitwise identical, largest
relative deviation) and every difference. --spread takes many runs against
one reference (the stand-in C library's runs, tools/cross.sh tolerances)
and prints, for every figure with a tolerance, the largest deviation over
the runs and how many times it fits in the tolerance. Exits 1 when a run
breaks a rule, 2 on unreadable input.
"""
import math
import struct
import sys


def parse(path):
    rows = []
    try:
        with open(path) as f:
            for no, line in enumerate(f, 1):
                line = line.split('#', 1)[0].strip()
                if not line:
                    continue
                parts = line.split()
                if len(parts) != 3 or '.' not in parts[0]:
                    print(f'{path}:{no}: not a figure line: {line!r}', file=sys.stderr)
                    sys.exit(2)
                rows.append((parts[0], parts[1], parts[2]))
    except OSError as e:
        print(f'selfcheck_compare: {e}', file=sys.stderr)
        sys.exit(2)
    if not rows:
        print(f'{path}: no figures', file=sys.stderr)
        sys.exit(2)
    return rows


def number(text):
    """The value of i:<decimal> or d:<bits of a double in hex>; None for a
    hash (x:...) or anything else."""
    try:
        if text.startswith('i:'):
            return float(int(text[2:], 10))
        if text.startswith('d:') and len(text) == 18:
            return struct.unpack('<d', int(text[2:], 16).to_bytes(8, 'little'))[0]
    except ValueError:
        pass
    return None


def compare(ref, oth, names):
    """One entry per figure: (key, rule, same, deviation or None, verdict)
    with verdict 'ok', 'note' or 'fail'; None when the figures differ."""
    if [r[0] for r in ref] != [o[0] for o in oth]:
        return None
    out = []
    for (key, rule, va), (_, _, vb) in zip(ref, oth):
        if va == vb:
            out.append((key, rule, True, 0.0, 'ok', ''))
            continue
        a, b = number(va), number(vb)
        dev = None
        if a is not None and b is not None:
            if not (math.isfinite(a) and math.isfinite(b)):
                # different bits and one a NaN or an infinity: no tolerance
                # holds it (NaN compares false with everything, and the
                # relative deviation came out 0 or NaN, within any tolerance)
                dev = math.inf
            else:
                scale = max(abs(a), abs(b))
                dev = abs(a - b) / scale if scale > 0 else 0.0
        what = f'{key}: {names[0]} {va}, {names[1]} {vb}' + (f' (relative {dev:.3g})' if dev is not None else '')
        if rule == 'note':
            out.append((key, rule, False, dev, 'note', what))
        elif rule.startswith('rel='):
            if dev is None or dev > float(rule[4:]):
                out.append((key, rule, False, dev, 'fail', f'{what} exceeds {rule}'))
            else:
                out.append((key, rule, False, dev, 'note', f'{what} within {rule}'))
        else:
            out.append((key, rule, False, dev, 'fail', f'{what}, must be {rule}'))
    return out


def figures_differ(ref, oth, names):
    a, b = [r[0] for r in ref], [o[0] for o in oth]
    print(f'selfcheck: the figures differ: only in {names[0]}: {sorted(set(a) - set(b))}, '
          f'only in {names[1]}: {sorted(set(b) - set(a))}' + (' (or their order)' if set(a) == set(b) else ''))


def pair(argv):
    names = ['reference', 'other']
    args = argv
    if '--names' in argv:
        i = argv.index('--names')
        names, args = argv[i + 1:i + 3], argv[:i] + argv[i + 3:]
    if len(args) != 2 or len(names) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    ref, oth = parse(args[0]), parse(args[1])
    res = compare(ref, oth, names)
    if res is None:
        figures_differ(ref, oth, names)
        return 1
    stages = {}
    for key, rule, same, dev, verdict, what in res:
        st = stages.setdefault(key.split('.', 1)[0], {'n': 0, 'same': 0, 'dev': 0.0})
        st['n'] += 1
        st['same'] += same
        if dev is not None:
            st['dev'] = max(st['dev'], dev)
    print(f'selfcheck: {names[1]} against {names[0]}')
    print(f'  {"stage":<12} {"figures":>7} {"bitwise":>7} {"largest relative deviation":>27}')
    total = same = 0
    worst = 0.0
    for name, st in stages.items():
        print(f'  {name:<12} {st["n"]:>7} {st["same"]:>7} {st["dev"]:>27.3g}')
        total += st['n']
        same += st['same']
        worst = max(worst, st['dev'])
    print(f'  {"all":<12} {total:>7} {same:>7} {worst:>27.3g}')
    for r in res:
        if r[4] == 'note':
            print(f'  note: {r[5]}')
    failed = [r for r in res if r[4] == 'fail']
    for r in failed:
        print(f'  FAIL: {r[5]}')
    if failed:
        print(f'selfcheck: {names[1]} disagrees with {names[0]} on {len(failed)} figures')
        return 1
    print('selfcheck: ' + ('bitwise identical' if same == total else 'agree within the stated tolerances'))
    return 0


def spread(args):
    if len(args) < 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    ref = parse(args[0])
    worst = {}
    changed = {}
    failed = []
    for path in args[1:]:
        oth = parse(path)
        res = compare(ref, oth, ['reference', path])
        if res is None:
            figures_differ(ref, oth, ['reference', path])
            return 1
        for key, rule, same, dev, verdict, what in res:
            changed[key] = changed.get(key, 0) + (not same)
            if dev is not None:
                worst[key] = max(worst.get(key, 0.0), dev)
            if verdict == 'fail':
                failed.append(what)
    print(f'selfcheck: {len(args) - 1} runs against the reference')
    print(f'  {"figure":<26} {"rule":<10} {"changed":>7} {"largest":>10} {"tolerance/largest":>17}')
    for key, rule, _ in ref:
        if rule == 'note' or (rule == 'exact' and not changed[key]):
            continue
        w = worst.get(key, 0.0)
        margin = ''
        if rule.startswith('rel='):
            margin = f'{float(rule[4:]) / w:.3g}' if w > 0 else 'inf'
        print(f'  {key:<26} {rule:<10} {changed[key]:>7} {w:>10.3g} {margin:>17}')
    exact = [k for k, r, _ in ref if r == 'exact']
    print(f'  exact figures unchanged in every run: {sum(1 for k in exact if not changed[k])} of {len(exact)}')
    for f in failed:
        print(f'  FAIL: {f}')
    return 1 if failed else 0


def main(argv):
    if argv[1:2] == ['--spread']:
        return spread(argv[2:])
    return pair(argv[1:])


if __name__ == '__main__':
    sys.exit(main(sys.argv))
