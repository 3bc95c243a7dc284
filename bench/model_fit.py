#!/usr/bin/env python3
"""Calibration of the continuum model by the model itself.

usage: model_fit.py GRANFLOW MODEL.ini PARTICLE_RUN [--cell C] [--evals N]
           [--check RUN]... [--held GAMMA:PERIOD:RUN]... [--set section.key=value]...
           [--free KEY=START]... [--fixed KEY]... [--cycles N] [--skip N]

Runs `granflow hydro MODEL.ini --compare PARTICLE_RUN` (2 driven cycles on
cells of C, default 5, after --skip N driven cycles that are not recorded:
the start-up from the settled bed, default 0) inside a Nelder-Mead search over p0, rho_c, c, eta0,
zeta0 and the Navier slip length (wall_bc = navier), from MODEL.ini's
values (--set hydro.KEY=V of a searched key starts it at V; --free adds a [hydro] key to the search from START, e.g.
rho_onset=0.74 or wall_friction=0.5; --fixed takes one out of it, at its
value in MODEL.ini or --set), minimising the misfit to the particle fields: the sum of the
squared relative L2 errors, each over its target (frames: vx 0.5, vy 0.5,
phi 0.1; cycle averages: 0.3, 0.3, 0.1). Prints the start and the best
point with their errors, then the best point against each --check run
(other seeds of the same drive: not fitted) and each --held run (another
drive, GAMMA and PERIOD set on the model: not fitted). Exit 0; 2 on bad
arguments; 1 when a model run fails at the start.
"""
import json, math, subprocess, sys

KEYS = ['p0', 'rho_c', 'c', 'eta0', 'zeta0', 'slip_length']
FIXED = {}
CYCLES = [2]
SKIP = [0]
TARGET = {'frames': (0.5, 0.5, 0.1), 'cycle_average': (0.3, 0.3, 0.1)}


def die(msg):
    sys.stderr.write('model_fit.py: %s\n' % msg)
    sys.exit(2)


def read_hydro(path):
    vals, sec = {}, None
    for line in open(path):
        t = line.split(';')[0].strip()
        if t.startswith('['):
            sec = t.strip('[]')
        elif sec == 'hydro' and '=' in t:
            k, v = (x.strip() for x in t.split('=', 1))
            vals[k] = v
    return vals


def free_keys():
    return [k for k in KEYS if k not in FIXED]


def to_x(p):
    """the search's coordinates: logs, and rho_c in (0.5, 1) by its logit"""
    return [math.log((p[k] - 0.5) / (1.0 - p[k] + 1e-9)) if k == 'rho_c' else math.log(max(p[k], 1e-6))
            for k in free_keys()]


def to_p(x):
    p = dict(FIXED)
    for k, v in zip(free_keys(), x):
        p[k] = 0.5 + 0.5 / (1.0 + math.exp(-v)) if k == 'rho_c' else math.exp(v)
    return p


def run(gf, ini, ref, p, cell, sets, drive=None):
    cmd = [gf, 'hydro', ini, '--set', 'run.cycles=%d' % CYCLES[0], '--set', 'grid.cell=%g' % cell, '--set', 'hydro.wall_bc=navier',
           '--skip-cycles', str(SKIP[0]), '--quiet', '--compare', ref]
    for k in KEYS:
        cmd += ['--set', 'hydro.%s=%.9g' % (k, p[k])]
    if drive:
        cmd += ['--set', 'drive.gamma=%g' % drive[0], '--set', 'drive.period=%g' % drive[1]]
    for s in sets:
        cmd += ['--set', s]
    q = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if q.returncode != 0:
        return None
    c = json.loads(q.stdout.strip().splitlines()[-1]).get('compare')
    if not c:
        return None
    return {'frames': tuple(c['mean'][k] for k in ('vx', 'vy', 'phi')),
            'cycle_average': tuple(c['cycle_average'][k] for k in ('vx', 'vy', 'phi'))}


def cost(e):
    if e is None or any(not math.isfinite(v) for w in e.values() for v in w):
        return float('inf')
    return sum((v / t) ** 2 for w in TARGET for v, t in zip(e[w], TARGET[w]))


def nelder_mead(f, x0, step, evals):
    n = len(x0)
    pts = [list(x0)] + [[x0[j] + (step if j == i else 0.0) for j in range(n)] for i in range(n)]
    val = [f(p) for p in pts]
    used = n + 1
    while used < evals:
        order = sorted(range(n + 1), key=lambda i: val[i])
        pts, val = [pts[i] for i in order], [val[i] for i in order]
        cen = [sum(p[j] for p in pts[:-1]) / n for j in range(n)]
        xr = [cen[j] + (cen[j] - pts[-1][j]) for j in range(n)]
        fr = f(xr); used += 1
        if fr < val[0]:
            xe = [cen[j] + 2.0 * (cen[j] - pts[-1][j]) for j in range(n)]
            fe = f(xe); used += 1
            pts[-1], val[-1] = (xe, fe) if fe < fr else (xr, fr)
        elif fr < val[-2]:
            pts[-1], val[-1] = xr, fr
        else:
            xc = [cen[j] + 0.5 * (pts[-1][j] - cen[j]) for j in range(n)]
            fc = f(xc); used += 1
            if fc < val[-1]:
                pts[-1], val[-1] = xc, fc
            else:
                for i in range(1, n + 1):
                    pts[i] = [pts[0][j] + 0.5 * (pts[i][j] - pts[0][j]) for j in range(n)]
                    val[i] = f(pts[i]); used += 1
    i = min(range(n + 1), key=lambda k: val[k])
    return pts[i], val[i], used


def fmt(e):
    return 'frames %.3f %.3f %.3f | cycle avg %.3f %.3f %.3f' % (e['frames'] + e['cycle_average']) if e else 'failed'


def main(a):
    if len(a) < 3 or a[0] in ('-h', '--help'):
        sys.stdout.write(__doc__)
        sys.exit(0 if a[:1] in (['-h'], ['--help']) else 2)
    gf, ini, ref = a[:3]
    cell, evals, checks, held, sets, extra, fixed = 5.0, 150, [], [], [], {}, []
    i = 3
    while i < len(a):
        k = a[i]
        v = a[i + 1] if i + 1 < len(a) else die('%s needs a value' % k)
        if k == '--cell': cell = float(v)
        elif k == '--evals': evals = int(v)
        elif k == '--check': checks.append(v)
        elif k == '--held':
            g, t, r = v.split(':', 2)
            held.append((float(g), float(t), r))
        elif k == '--set': sets.append(v)
        elif k == '--free':
            key, start = v.split('=', 1)
            KEYS.append(key)
            extra[key] = float(start)
        elif k == '--fixed': fixed.append(v)
        elif k == '--cycles': CYCLES[0] = int(v)
        elif k == '--skip': SKIP[0] = int(v)
        else: die("unknown option '%s' (accepted: --cell, --evals, --check, --held, --set, --free, --fixed, --cycles, --skip)" % k)
        i += 2
    h = read_hydro(ini)
    starts = [v for v in sets if v.startswith('hydro.') and v[6:].split('=', 1)[0] in KEYS]
    for v in starts:   # a searched key's --set is its start, not a setting that would pin it
        h[v[6:].split('=', 1)[0]] = v.split('=', 1)[1]
    sets[:] = [v for v in sets if v not in starts]
    p0 = {k: extra[k] if k in extra else float(h.get(k, h.get('eta0') if k == 'zeta0' else 1.0)) for k in KEYS}
    p0['rho_c'] = min(p0['rho_c'], 0.999)
    for k in fixed:
        FIXED[k] = p0[k]
    e0 = run(gf, ini, ref, p0, cell, sets)
    if e0 is None:
        sys.stderr.write('model_fit.py: the model at its start fails\n')
        sys.exit(1)
    print('start  %s  cost %.2f  %s' % (' '.join('%s=%.4g' % (k, p0[k]) for k in KEYS), cost(e0), fmt(e0)))
    best, fb, used = nelder_mead(lambda x: cost(run(gf, ini, ref, to_p(x), cell, sets)), to_x(p0), 0.5, evals)
    pb = to_p(best)
    eb = run(gf, ini, ref, pb, cell, sets)
    print('best   %s  cost %.2f  %s  (%d model runs)' % (' '.join('%s=%.4g' % (k, pb[k]) for k in KEYS), fb, fmt(eb), used))
    for r in checks:
        print('check  %s: start %s; best %s' % (r, fmt(run(gf, ini, r, p0, cell, sets)), fmt(run(gf, ini, r, pb, cell, sets))))
    for g, t, r in held:
        print('held   Gamma %g period %g %s: start %s; best %s' % (
            g, t, r, fmt(run(gf, ini, r, p0, cell, sets, (g, t))), fmt(run(gf, ini, r, pb, cell, sets, (g, t)))))


if __name__ == '__main__':
    main(sys.argv[1:])
