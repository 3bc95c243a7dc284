#!/usr/bin/env python3
"""Compares the outputs of granflow_selfcheck (tests/selfcheck.c) on two targets.

usage: selfcheck_compare.py REFERENCE.txt OTHER.txt [--names A B]

Every figure line is `stage.figure RULE VALUE [# comment]`; the reference's
rule decides (tests/selfcheck.c explains the rules):
  exact    the values must be the same text (the same bits)
  rel=TOL  |a - b| <= TOL max(|a|, |b|), values parsed as C99 hex floats
           or integers
  note     a difference is reported, never a failure
Both outputs must hold the same figures in the same order. Prints one row
per stage (figures, bitwise identical, largest relative deviation) and
every difference; exits 1 on a failure, 2 on unreadable input.
"""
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
                    sys.exit(f'{path}:{no}: not a figure line: {line!r}')
                rows.append((parts[0], parts[1], parts[2]))
    except OSError as e:
        sys.exit(f'selfcheck_compare: {e}')
    if not rows:
        sys.exit(f'{path}: no figures')
    return rows


def number(text):
    """A hex float (%a) or a decimal integer of at most 15 digits; None for
    anything else (the 16 hex digits of a hash)."""
    try:
        if 'p' in text:
            return float.fromhex(text)
        if len(text.lstrip('-')) <= 15:
            return float(int(text, 10))
    except ValueError:
        pass
    return None


def main(argv):
    args = argv[1:]
    names = ['reference', 'other']
    if '--names' in argv:
        i = argv.index('--names')
        names = argv[i + 1:i + 3]
        args = argv[1:i]
    if len(args) != 2 or len(names) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    ref, oth = parse(args[0]), parse(args[1])
    if [r[0] for r in ref] != [o[0] for o in oth]:
        a, b = {r[0] for r in ref}, {o[0] for o in oth}
        print(f'selfcheck: the figures differ: only in {names[0]}: {sorted(a - b)}, '
              f'only in {names[1]}: {sorted(b - a)} (or the order)')
        return 1
    stages = {}
    failed = []
    notes = []
    for (key, rule, va), (_, _, vb) in zip(ref, oth):
        st = stages.setdefault(key.split('.', 1)[0], {'n': 0, 'same': 0, 'dev': 0.0})
        st['n'] += 1
        if va == vb:
            st['same'] += 1
            continue
        a, b = number(va), number(vb)
        dev = None
        if a is not None and b is not None:
            scale = max(abs(a), abs(b))
            dev = abs(a - b) / scale if scale > 0 else 0.0
            st['dev'] = max(st['dev'], dev)
        what = f'{key}: {names[0]} {va}, {names[1]} {vb}' + (f' (relative {dev:.3g})' if dev is not None else '')
        if rule == 'note':
            notes.append(what)
        elif rule.startswith('rel='):
            tol = float(rule[4:])
            if dev is None or dev > tol:
                failed.append(f'{what} exceeds {rule}')
            else:
                notes.append(f'{what} within {rule}')
        else:
            failed.append(f'{what}, must be {rule}')
    print(f'selfcheck: {names[1]} against {names[0]}')
    print(f'  {"stage":<8} {"figures":>7} {"bitwise":>7} {"largest relative deviation":>27}')
    total = same = 0
    worst = 0.0
    for name, st in stages.items():
        print(f'  {name:<8} {st["n"]:>7} {st["same"]:>7} {st["dev"]:>27.3g}')
        total += st['n']
        same += st['same']
        worst = max(worst, st['dev'])
    print(f'  {"all":<8} {total:>7} {same:>7} {worst:>27.3g}')
    for n in notes:
        print(f'  note: {n}')
    for f in failed:
        print(f'  FAIL: {f}')
    if failed:
        print(f'selfcheck: {names[1]} disagrees with {names[0]} on {len(failed)} figures')
        return 1
    print('selfcheck: ' + ('bitwise identical' if same == total else 'agree within the stated tolerances'))
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
