#!/usr/bin/env python3
"""The 1D hydrodynamic column against the particles' tapping (issue 24).

usage: taps_column.py GRANFLOW OUT DIR [--train G,G] [--test G,G] [--label L] [--taps N]

DIR is a campaign of bench/taps_campaign.sh. For every Gamma the seeds' mean
packing fraction tap by tap (over the first N taps, default 100, which the
particles' relaxation and plateau fill; the column's cost grows with its
viscosity, that is with the taps) is fitted with the
reduced equation of the column,
    d delta/dt = -r exp(-c / delta),  delta = 1 - phi / rho_c,  t in taps,
from the settled start (delta0 = 1 - phi_settled / rho_c at t = 0, the seeds'
mean phi_settled), by least squares over rho_c, c and r. Its exact solution
is the quadrature r t / c = F(s) - F(s0), F(s) = Ei(s) - e^s / s, s = c / delta
(include/granflow/compaction.h). The parameters of the --train Gammas
(default 1.4 and 2.7) are interpolated linearly in Gamma (rho_c, ln c, ln r)
to the --test Gammas (default 1.8 and 2.3), which no fit has seen; then
`granflow fit column` runs the hydrodynamic column (gf_hydro, 1D) with each
Gamma's parameters, fitted (train) or interpolated (test), from the same
start, and its bulk density is compared with the particles' mean curve:
rms over the taps, beside the noise floor (the rms standard error of the
seeds' mean) and two baselines: the reduced equation fitted to the curve
itself (the best this law can do) and the particle curve of the nearest
training Gamma (what one would guess without the model). The cost of the
column a tap against a particle tap (CPU seconds of the child processes).
Writes OUT/LABEL/column.md and column.json, OUT/LABEL/column.svg, and the
column's curves OUT/LABEL/column_G<Gamma>.csv; prints the table.
Exit 0; 2 on bad arguments; 1 when a run fails.
"""
import json, math, os, resource, subprocess, sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import taps_analysis as ta  # noqa: E402

EULER = 0.5772156649015329


def ei(x):
    """The exponential integral Ei(x) for x > 0 (the series; every term positive)."""
    s, term, k = 0.0, 1.0, 1
    while True:
        term *= x / k
        add = term / k
        s += add
        if add < 1e-17 * s or k > 2000:
            break
        k += 1
    return EULER + math.log(x) + s


def big_f(s):
    return ei(s) - math.exp(s) / s


def ode_curve(rho_c, c, r, phi0, taps):
    """phi after taps 1..taps of the reduced equation from phi0 at t = 0."""
    d0 = 1.0 - phi0 / rho_c
    if not (d0 > 0 and c > 0 and r > 0):
        return None
    s0 = c / d0
    if s0 > 600:
        return None
    f0 = big_f(s0)
    # t(s) on a grid from s0 until it passes the last tap, then s(t) by
    # interpolation in ln t (t(s) grows monotonically)
    grid, s = [], s0
    ds = max(1e-4, 0.002 * s0)
    while True:
        s += ds
        t = (c / r) * (big_f(s) - f0)
        grid.append((t, s))
        if t > taps or s > 700:
            break
        ds *= 1.03
    out, j = [], 0
    for k in range(1, taps + 1):
        while j < len(grid) - 1 and grid[j][0] < k:
            j += 1
        if j == 0:
            t1, s1 = 0.0, s0
        else:
            t1, s1 = grid[j - 1]
        t2, s2 = grid[j]
        sk = s2 if t2 <= k else s1 + (s2 - s1) * (k - t1) / (t2 - t1) if t2 > t1 else s2
        out.append(rho_c * (1.0 - c / sk))
    return out


def rms(a, b):
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)) / len(a))


def fit_ode(t, phi, phi0):
    """Nelder-Mead over (rho_c, ln c, ln r) from a few starts; returns (rms, rho_c, c, r)."""
    n = len(phi)
    late = sum(phi[-max(1, n // 10):]) / max(1, n // 10)

    def cost(p):
        rc, lc, lr = p
        if not (phi0 < rc < 1.0) or lc > 3 or lc < -12 or lr > 8 or lr < -25:
            return 1e9
        cur = ode_curve(rc, math.exp(lc), math.exp(lr), phi0, n)
        return 1e9 if cur is None else rms(cur, phi)
    best = None
    for rc0 in (late + 0.002, late + 0.01, late + 0.03):
        for lc0 in (math.log(0.02), math.log(0.1)):
            p = ta.nelder_mead(cost, [rc0, lc0, math.log(0.05)], [0.004, 0.5, 1.0], 300)
            v = cost(p)
            if best is None or v < best[0]:
                best = (v, p)
    v, (rc, lc, lr) = best
    return v, rc, math.exp(lc), math.exp(lr)


def child_cpu():
    u = resource.getrusage(resource.RUSAGE_CHILDREN)
    return u.ru_utime + u.ru_stime


def main(argv):
    if len(argv) < 3 or argv[0] in ('-h', '--help'):
        sys.stdout.write(__doc__)
        return 0 if argv and argv[0] in ('-h', '--help') else 2
    gf, out, d = argv[0], argv[1], argv[2]
    train, test, label = ['1.4', '2.7'], ['1.8', '2.3'], os.path.basename(os.path.normpath(d))
    ntaps = 100
    k = 3
    while k < len(argv):
        if argv[k] in ('--train', '--test', '--label', '--taps') and k + 1 < len(argv):
            v = argv[k + 1]
            if argv[k] == '--label':
                label = v
            elif argv[k] == '--taps':
                if not v.isdigit() or int(v) < 10:
                    ta.die("--taps '%s': accepted: a whole number >= 10" % v)
                ntaps = int(v)
            else:
                (train if argv[k] == '--train' else test)[:] = v.split(',')
            k += 2
        else:
            ta.die("'%s': accepted: --train G,G --test G,G --label L" % argv[k])
    if not os.path.isdir(d):
        ta.die("'%s': no such directory" % d)
    od = os.path.join(out, label)
    os.makedirs(od, exist_ok=True)
    curves, runs = {}, ta.find_runs(d)
    for gam in train + test:
        if gam not in runs:
            ta.die('%s: no runs at Gamma %s' % (d, gam), 1)
        L = ta.load_gamma(runs[gam], ntaps)
        n, ns = L['n'], len(L['data'])
        floor = math.sqrt(sum((x or 0.0) ** 2 for x in L['se']) / n / ns)
        curves[gam] = {'mean': L['mean'], 'n': n, 'seeds': ns, 'floor': floor, 'phi0': L['phi0']}
    params = {}
    for gam in train + test:
        c = curves[gam]
        v, rc, cc, r = fit_ode(None, c['mean'], c['phi0'])
        params[gam] = {'rho_c': rc, 'c': cc, 'r': r, 'rms_self': v}
    g0, g1 = float(train[0]), float(train[-1])
    p0, p1 = params[train[0]], params[train[-1]]
    rows, res = [], {}
    for gam in train + test:
        c = curves[gam]
        if gam in train:
            use = params[gam]
        else:
            w = (float(gam) - g0) / (g1 - g0)
            use = {'rho_c': p0['rho_c'] + w * (p1['rho_c'] - p0['rho_c']),
                   'c': math.exp(math.log(p0['c']) + w * (math.log(p1['c']) - math.log(p0['c']))),
                   'r': math.exp(math.log(p0['r']) + w * (math.log(p1['r']) - math.log(p0['r'])))}
        cpath = os.path.join(od, 'column_G%s.csv' % gam)
        cpu = child_cpu()
        cmd = [gf, 'fit', 'column', '--rho-c', repr(use['rho_c']), '--c', repr(use['c']), '--rate', repr(use['r']),
               '--phi0', repr(c['phi0']), '--taps', str(c['n']), '--out', cpath]
        pr = subprocess.run(cmd, stderr=subprocess.PIPE, universal_newlines=True)
        if pr.returncode != 0:
            ta.die('%s failed: %s' % (' '.join(cmd), pr.stderr.strip()), 1)
        cpu = child_cpu() - cpu
        col = ta.read_taps(cpath)[1]
        ode = ode_curve(use['rho_c'], use['c'], use['r'], c['phi0'], c['n'])
        near = min(train, key=lambda t: abs(float(t) - float(gam)))
        base = curves[near]['mean'][:c['n']]
        res[gam] = {'role': 'train' if gam in train else 'held out', 'params': use, 'fit_self': params[gam],
                    'rms_column': rms(col, c['mean']), 'rms_ode': rms(ode, c['mean']), 'rms_self': params[gam]['rms_self'],
                    'rms_nearest_train': rms(base, c['mean']) if near != gam else None, 'floor': c['floor'],
                    'column_cpu_s': cpu, 'taps': c['n'], 'phi0': c['phi0'], 'stderr': pr.stderr.strip()}
        rows.append('| %s | %s | %.4f | %.4f | %.3g | %.3g | %.4f | %.4f | %.4f | %s | %.4f | %.1f |' % (
            gam, res[gam]['role'], c['phi0'], use['rho_c'], use['c'], use['r'], res[gam]['rms_column'],
            res[gam]['rms_ode'], params[gam]['rms_self'],
            '-' if res[gam]['rms_nearest_train'] is None else '%.4f' % res[gam]['rms_nearest_train'], c['floor'], cpu))
        res[gam]['column'] = col
        res[gam]['particles'] = c['mean']
    md = ['## The 1D column against the particles (%s)' % label, '',
          'Reduced equation d delta/dt = -r exp(-c/delta), delta = 1 - phi/rho_c, t in taps, fitted to the seeds\' mean '
          'curve from the settled start; trained at Gamma %s, interpolated (rho_c, ln c, ln r linear in Gamma) to the '
          'held-out %s. rms: over taps 1..N of the bulk packing fraction against the particles\' mean; floor: the rms '
          'standard error of that mean.' % (' and '.join(train), ' and '.join(test)), '',
          '| Gamma | role | phi0 | rho_c | c | r per tap | rms column | rms reduced eq. | rms eq. fitted to itself | '
          'rms nearest trained curve | floor | column CPU s |', '|---|---|---|---|---|---|---|---|---|---|---|---|'] + rows
    open(os.path.join(od, 'column.md'), 'w').write('\n'.join(md) + '\n')
    json.dump({g: {k: v for k, v in r.items() if k not in ('column', 'particles')} for g, r in res.items()},
              open(os.path.join(od, 'column.json'), 'w'), indent=1)
    svg(os.path.join(od, 'column.svg'), 'Tapping: the 1D hydrodynamic column against the particles (%s)' % label, res)
    sys.stdout.write('\n'.join(md) + '\n')
    return 0


def svg(path, title, res):
    curves = []
    for gam in sorted(res, key=float):
        r = res[gam]
        t = list(range(1, len(r['particles']) + 1))
        curves.append((gam, ta.log_bins(t, r['particles']), None, None, None, ta.log_bins(t, r['column'])))
    # reuse the tapping plot: the particles solid, the column dashed
    ta.svg_curves(path, title, curves, max(len(r['particles']) for r in res.values()),
                  legend=[('#888', 'the 1D column, dotted in the same colour:', 1, '2 2', None),
                          ('#888', 'fitted at the lowest and highest Gamma,', 0, '', None),
                          ('#888', 'interpolated to those between (held out)', 0, '', None)])


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
