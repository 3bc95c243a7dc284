#!/usr/bin/env python3
"""Fits and pictures of the tapping campaigns (issue 24).

usage: taps_analysis.py GRANFLOW OUT DIR:LABEL [DIR:LABEL ...] [--from T] [--onset-from T]

DIR holds a campaign of bench/taps_campaign.sh: taps_G<Gamma>_s<seed>.csv
(tap,phi) and .json (the run's summary). For every campaign and Gamma:
  mean       the seeds' mean packing fraction tap by tap, over the taps every
             seed ran (OUT/LABEL/taps_G<Gamma>_mean.csv), with the seeds'
             standard error
  knight     Knight's law rho_c - A / (1 + B ln(1 + t / tau)) fitted to the
             mean (every tap) and to each seed (the seeds' spread of each
             parameter), `granflow fit knight`
  loglaw     rho_c - c / ln(K t) fitted to the mean from tap T (--from,
             default 10), `granflow fit loglaw --knight`: its c beside
             Knight's A / B (the identity c = A / B), its 1 / K beside
             Knight's tau and the late-time tau = exp(1/B)... (granflow fit's
             mapping)
  long       the same two fits on the longest run (seed 1), when it is
             longer than the mean
  onset      `granflow fit onset` over the Gammas' means (the log law fitted
             from --onset-from, default 100): the density where the data come
             within 0.5 % of the late-time law, against Gamma
Writes OUT/LABEL/table.md (the tables), OUT/LABEL/curves.svg (packing fraction
against taps on a log axis: each Gamma's mean, log-binned, the seeds' band,
Knight's fit), OUT/LABEL/onset.svg and the fits' JSON, and prints the tables.
Exit 0; 2 on bad arguments; 1 when a fit command fails.
"""
import csv, glob, json, math, os, re, subprocess, sys

PERCENT = 0.5   # the onset: the relaxation within this % of its steady state
COLOURS = {'1.4': '#1f77b4', '1.8': '#2ca02c', '2.3': '#ff7f0e', '2.7': '#d62728'}


def die(msg, code=2):
    sys.stderr.write('taps_analysis.py: %s\n' % msg)
    sys.exit(code)


def read_taps(path):
    t, p = [], []
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        if head[:2] != ['tap', 'phi']:
            die('%s: header %s, expected tap,phi' % (path, head), 1)
        for row in r:
            t.append(int(row[0]))
            p.append(float(row[1]))
    return t, p


def write_taps(path, t, p):
    with open(path, 'w') as f:
        f.write('tap,phi\n')
        for a, b in zip(t, p):
            f.write('%d,%.8g\n' % (a, b))


def fit(gf, law, path, extra=()):
    cmd = [gf, 'fit', law, path] + list(extra)
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True)
    # a fit the data do not determine exits 1 with its JSON (status
    # undetermined or no_trend): kept, and its status shown
    try:
        j = json.loads(r.stdout)
    except ValueError:
        j = None
    if r.returncode not in (0, 1) or j is None:
        die('%s failed (%d): %s' % (' '.join(cmd), r.returncode, r.stderr.strip()), 1)
    return j


def g(v, f='%.4g'):
    return '-' if v is None or (isinstance(v, float) and not math.isfinite(v)) else f % v


def pm(v, s, f='%.4g'):
    if v is None:
        return '-'
    return (f % v) + ('' if s is None else ' +- ' + (f % s))


def spread(vals):
    vals = [v for v in vals if v is not None and math.isfinite(v)]
    if len(vals) < 2:
        return None
    m = sum(vals) / len(vals)
    return math.sqrt(sum((v - m) ** 2 for v in vals) / (len(vals) - 1))


def nelder_mead(f, x0, step, iters):
    n = len(x0)
    pts = [list(x0)] + [[x0[j] + (step[j] if j == i else 0.0) for j in range(n)] for i in range(n)]
    vals = [f(p) for p in pts]
    for _ in range(iters):
        order = sorted(range(n + 1), key=lambda i: vals[i])
        pts, vals = [pts[i] for i in order], [vals[i] for i in order]
        cen = [sum(p[j] for p in pts[:-1]) / n for j in range(n)]
        xr = [cen[j] + (cen[j] - pts[-1][j]) for j in range(n)]
        fr = f(xr)
        if fr < vals[0]:
            xe = [cen[j] + 2 * (cen[j] - pts[-1][j]) for j in range(n)]
            fe = f(xe)
            pts[-1], vals[-1] = (xe, fe) if fe < fr else (xr, fr)
        elif fr < vals[-2]:
            pts[-1], vals[-1] = xr, fr
        else:
            xc = [cen[j] + 0.5 * (pts[-1][j] - cen[j]) for j in range(n)]
            fc = f(xc)
            if fc < vals[-1]:
                pts[-1], vals[-1] = xc, fc
            else:
                pts = [pts[0]] + [[pts[0][j] + 0.5 * (p[j] - pts[0][j]) for j in range(n)] for p in pts[1:]]
                vals = [vals[0]] + [f(p) for p in pts[1:]]
    return pts[min(range(n + 1), key=lambda i: vals[i])]



def fit_relax(t, phi, phi0):
    """The stretched exponential phi_inf - (phi_inf - phi0) exp(-(t / tau)^beta)
    by least squares (Nelder-Mead over phi_inf, ln tau, ln beta from a few
    starts); returns dict(phi_inf, tau, beta, rms, t_within) with t_within the
    tap where the law comes within PERCENT % of phi_inf (as `granflow fit onset
    --percent` measures the deviation from a late-time law)."""
    n = len(phi)
    late = sum(phi[-max(1, n // 5):]) / max(1, n // 5)

    def model(p, tk):
        pi, lt, lb = p
        return pi - (pi - phi0) * math.exp(-(tk / math.exp(lt)) ** math.exp(lb))

    def cost(p):
        if not (0.0 < p[0] < 1.0) or abs(p[1]) > 30 or abs(p[2]) > 5:
            return 1e9
        return math.sqrt(sum((model(p, tk) - v) ** 2 for tk, v in zip(t, phi)) / n)
    best = None
    for lt in (math.log(3.0), math.log(30.0), math.log(300.0)):
        for lb in (math.log(0.4), 0.0):
            p = nelder_mead(cost, [late, lt, lb], [0.003, 0.7, 0.3], 250)
            v = cost(p)
            if best is None or v < best[0]:
                best = (v, p)
    v, (pi, lt, lb) = best
    tau, beta = math.exp(lt), math.exp(lb)
    gap = (pi - phi0) / (0.01 * PERCENT * pi)
    t_within = tau * math.log(gap) ** (1.0 / beta) if gap > 1.0 else 0.0
    return {'phi_inf': pi, 'tau': tau, 'beta': beta, 'rms': v, 't_within': t_within, 'phi0': phi0}


def log_bins(t, p, per_decade=10):
    """Means of p over log-spaced bins of t: (t_mid, mean) pairs."""
    out, k = [], 0
    while k < len(t):
        lo = t[k]
        hi = lo * 10 ** (1.0 / per_decade)
        j = k
        while j < len(t) and t[j] < hi:
            j += 1
        j = max(j, k + 1)
        out.append((math.sqrt(t[k] * t[j - 1]), sum(p[k:j]) / (j - k)))
        k = j
    return out


def svg_frame(W, H, box, title, title_x, xticks, yrange, Y, xlabel, ylabel):
    """The opening of a plot: the canvas, its title, the frame of the plot
    box (ml, mt, pw, ph), grid lines and labels at xticks (x, label markup)
    and every 0.01 of yrange (y0, y1), and the axis titles. A list of SVG lines."""
    ml, mt, pw, ph = box
    o = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif" font-size="12">'
         % (W, H), '<rect width="100%" height="100%" fill="white"/>',
         '<text x="%d" y="24" font-size="15" text-anchor="middle">%s</text>' % (title_x, title),
         '<rect x="%d" y="%d" width="%d" height="%d" fill="none" stroke="black"/>' % (ml, mt, pw, ph)]
    for x, label in xticks:
        o.append('<line x1="%.1f" y1="%d" x2="%.1f" y2="%d" stroke="#ddd"/>' % (x, mt, x, mt + ph))
        o.append('<text x="%.1f" y="%d" text-anchor="middle">%s</text>' % (x, mt + ph + 18, label))
    v = yrange[0]
    while v <= yrange[1] + 1e-9:
        o.append('<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="#ddd"/>' % (ml, Y(v), ml + pw, Y(v)))
        o.append('<text x="%d" y="%.1f" text-anchor="end">%.2f</text>' % (ml - 5, Y(v) + 4, v))
        v += 0.01
    o.append('<text x="%d" y="%d" text-anchor="middle">%s</text>' % (ml + pw // 2, H - 16, xlabel))
    o.append('<text x="18" y="%d" transform="rotate(-90 18 %d)" text-anchor="middle">%s</text>'
             % (mt + ph // 2, mt + ph // 2, ylabel))
    return o


def svg_legend(o, lx, ly, items):
    """Legend rows from (lx, ly) down: (colour, text, stroke width (0: text
    alone), dash ('' solid), opacity (None: opaque))."""
    for k, (c, text, w, dash, op) in enumerate(items):
        y = ly + 18 * k
        if w:
            o.append('<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="%s" stroke-width="%d"%s%s/>'
                     % (lx, y, lx + 22, y, c, w, ' stroke-dasharray="%s"' % dash if dash else '',
                        ' stroke-opacity="%s"' % op if op else ''))
        o.append('<text x="%d" y="%d" font-size="11">%s</text>' % (lx + 28, y + 4, text))


def svg_curves(path, title, curves, tmax, legend=None):
    """curves: list of (gamma, binned mean, band lo, band hi, knight params or None, long binned or None)."""
    W, H, ml, mr, mt, mb = 1000, 560, 70, 290, 50, 60
    pw, ph = W - ml - mr, H - mt - mb
    ys = [v for c in curves for _, v in c[1]] + [v for c in curves if c[5] for _, v in c[5]]
    y0, y1 = math.floor(min(ys) * 100 - 0.5) / 100.0, math.ceil(max(ys) * 100 + 0.5) / 100.0
    lx1 = math.log10(tmax)
    X = lambda t: ml + pw * math.log10(max(t, 1.0)) / lx1
    Y = lambda v: mt + ph * (1.0 - (v - y0) / (y1 - y0))
    xticks = [(X(10 ** e), '10<tspan dy="-6" font-size="9">%d</tspan>' % e) for e in range(0, int(lx1) + 1)]
    o = svg_frame(W, H, (ml, mt, pw, ph), title, ml + pw // 2, xticks, (y0, y1), Y, 'taps t',
                  'bulk packing fraction after tap t')
    for cv in curves:
        gam, mean, lo, hi, kn, lng = cv[:6]
        rx = cv[6] if len(cv) > 6 else None
        c = COLOURS.get(gam, 'black')
        if lo and hi:
            pts = ['%.1f,%.1f' % (X(t), Y(v)) for t, v in hi] + ['%.1f,%.1f' % (X(t), Y(v)) for t, v in reversed(lo)]
            o.append('<polygon points="%s" fill="%s" fill-opacity="0.18" stroke="none"/>' % (' '.join(pts), c))
        if lng:
            o.append('<polyline points="%s" fill="none" stroke="%s" stroke-width="1" stroke-dasharray="2 2"/>'
                     % (' '.join('%.1f,%.1f' % (X(t), Y(v)) for t, v in lng), c))
        o.append('<polyline points="%s" fill="none" stroke="%s" stroke-width="2"/>'
                 % (' '.join('%.1f,%.1f' % (X(t), Y(v)) for t, v in mean), c))
        if kn:
            rc, A, B, tau = kn
            ts = [10 ** (lx1 * k / 200.0) for k in range(201)]
            pts = []
            for t in ts:
                d = 1.0 + B * math.log1p(t / tau)
                if d > 0:
                    pts.append('%.1f,%.1f' % (X(t), Y(min(y1, max(y0, rc - A / d)))))
            o.append('<polyline points="%s" fill="none" stroke="black" stroke-width="1" stroke-dasharray="6 3"/>'
                     % ' '.join(pts))
        if rx:
            ts = [10 ** (lx1 * k / 200.0) for k in range(201)]
            pts = ['%.1f,%.1f' % (X(t), Y(min(y1, max(y0, rx['phi_inf'] - (rx['phi_inf'] - rx['phi0'])
                                                  * math.exp(-(t / rx['tau']) ** rx['beta']))))) for t in ts]
            o.append('<polyline points="%s" fill="none" stroke="%s" stroke-width="1.2" stroke-dasharray="1 3"/>'
                     % (' '.join(pts), '#333'))
    lx, ly = ml + pw + 14, mt + 10
    items = [(COLOURS.get(c[0], 'black'), 'Gamma %s: mean of the seeds' % c[0], 2, '', None) for c in curves]
    items += legend if legend is not None else (
        [('#888', 'band: mean +- 2 standard errors', 8, '', '0.3')] +
        ([('#888', 'the longest seed (log-binned)', 1, '2 2', None)] if any(c[5] for c in curves) else []) +
        [('black', "Knight's law fitted to the mean", 1, '6 3', None)])
    svg_legend(o, lx, ly, items)
    o.append('</svg>')
    open(path, 'w').write('\n'.join(o) + '\n')


def svg_onset_map(path, title, pts):
    """pts: (gamma, phi0, phi_inf, sd_inf, phi_onset, t_onset). Packing fraction
    against Gamma: the start, the steady state (with the seeds' spread) and
    the density where the curve comes within 0.5 % of its steady state."""
    W, H, ml, mr, mt, mb = 800, 460, 70, 290, 50, 60
    pw, ph = W - ml - mr, H - mt - mb
    gs = [p[0] for p in pts]
    x0, x1 = math.floor(min(gs) * 2 - 1) / 2.0, math.ceil(max(gs) * 2 + 1) / 2.0
    ys = [v for p in pts for v in (p[1], p[2], p[4])]
    y0, y1 = math.floor(min(ys) * 100 - 0.5) / 100.0, math.ceil(max(ys) * 100 + 0.5) / 100.0
    X = lambda g: ml + pw * (g - x0) / (x1 - x0)
    Y = lambda v: mt + ph * (1.0 - (v - y0) / (y1 - y0))
    xticks, g = [], x0
    while g <= x1 + 1e-9:
        xticks.append((X(g), '%.1f' % g))
        g += 0.5
    o = svg_frame(W, H, (ml, mt, pw, ph), title, W // 2, xticks, (y0, y1), Y,
                  'Gamma (peak floor acceleration over g)', 'bulk packing fraction')
    pts = sorted(pts)
    # the region between the onset and the steady state: the slow approach
    poly = ['%.1f,%.1f' % (X(p[0]), Y(p[4])) for p in pts] + ['%.1f,%.1f' % (X(p[0]), Y(p[2])) for p in reversed(pts)]
    o.append('<polygon points="%s" fill="#1f77b4" fill-opacity="0.15" stroke="none"/>' % ' '.join(poly))
    for key, col, dash in ((1, '#555', '4 3'), (2, '#d62728', ''), (4, '#1f77b4', '')):
        o.append('<polyline points="%s" fill="none" stroke="%s" stroke-width="1.5"%s/>' % (
            ' '.join('%.1f,%.1f' % (X(p[0]), Y(p[key])) for p in pts), col, ' stroke-dasharray="%s"' % dash if dash else ''))
        for p in pts:
            o.append('<circle cx="%.1f" cy="%.1f" r="3.5" fill="%s"/>' % (X(p[0]), Y(p[key]), col))
    for p in pts:
        o.append('<line x1="%.1f" y1="%.1f" x2="%.1f" y2="%.1f" stroke="#d62728"/>' % (X(p[0]), Y(p[2] - p[3]), X(p[0]), Y(p[2] + p[3])))
        o.append('<text x="%.1f" y="%.1f" font-size="10" text-anchor="middle" fill="#1f77b4">t = %.0f</text>'
                 % (X(p[0]), Y(p[4]) + 15, p[5]))
    lx, ly = ml + pw + 14, mt + 10
    svg_legend(o, lx, ly, [('#d62728', 'steady state phi_inf (+- seeds\' spread)', 2, '', None),
                           ('#1f77b4', 'within 0.5 % of it, after t taps', 2, '', None),
                           ('#555', 'the settled loose start', 2, '', None),
                           ('#1f77b4', 'shaded: the approach to steady state', 8, '', '0.2')])
    o.append('</svg>')
    open(path, 'w').write('\n'.join(o) + '\n')


def find_runs(d):
    """A campaign's runs: {Gamma (as written): {seed: taps_G<Gamma>_s<seed>.csv}}."""
    runs = {}
    for p in glob.glob(os.path.join(d, 'taps_G*_s*.csv')):
        m = re.match(r'taps_G([0-9.]+)_s([0-9]+)\.csv$', os.path.basename(p))
        if m:
            runs.setdefault(m.group(1), {})[int(m.group(2))] = p
    return runs


def load_gamma(seeds, nmax=None):
    """The runs of one Gamma ({seed: csv path}): each seed's (t, phi), the
    taps every seed ran (at most nmax), the seeds' mean and spread tap by tap
    (None for one seed), each seed's phi_settled from its .json (None if
    missing) and their mean phi0 (the first tap's mean if none)."""
    data = {s: read_taps(seeds[s]) for s in sorted(seeds)}   # seed order: the same sums on any file system
    settled = {}
    for s in seeds:
        try:
            settled[s] = json.load(open(seeds[s][:-4] + '.json')).get('phi_settled')
        except (OSError, ValueError):
            settled[s] = None
    n = min([len(t) for t, _ in data.values()] + ([nmax] if nmax else []))
    mean = [sum(data[s][1][k] for s in data) / len(data) for k in range(n)]
    se = [spread([data[s][1][k] for s in data]) for k in range(n)]
    st = [v for v in settled.values() if v is not None]
    return {'data': data, 'n': n, 'mean': mean, 'se': se, 'settled': settled,
            'phi0': sum(st) / len(st) if st else mean[0]}


def campaign(gf, out, d, label, from_t, onset_from):
    runs = find_runs(d)
    if not runs:
        die('%s: no taps_G*_s*.csv' % d, 1)
    od = os.path.join(out, label)
    os.makedirs(od, exist_ok=True)
    md = ['## %s (%s)' % (label, d), '']
    rows_k, rows_l, rows_s, rows_r, curves, onset_args, summary, onset_pts = [], [], [], [], [], [], {}, []
    tmax = 1
    for gam in sorted(runs, key=float):
        seeds = runs[gam]
        L = load_gamma(seeds)
        data, n, mean, se, settled, phi0 = L['data'], L['n'], L['mean'], L['se'], L['settled'], L['phi0']
        t = list(range(1, n + 1))
        mpath = os.path.join(od, 'taps_G%s_mean.csv' % gam)
        write_taps(mpath, t, mean)
        kn = fit(gf, 'knight', mpath)
        ll = fit(gf, 'loglaw', mpath, ['--from', str(from_t), '--knight'])
        json.dump({'knight': kn, 'loglaw': ll}, open(os.path.join(od, 'fits_G%s_mean.json' % gam), 'w'), indent=1)
        per = [fit(gf, 'knight', p) for p in seeds.values()]
        perl = [fit(gf, 'loglaw', p, ['--from', str(from_t)]) for p in seeds.values()]
        longest = max(seeds, key=lambda s: len(data[s][0]))
        lng, lk, lfit = None, None, None
        if len(data[longest][0]) > n:
            lk = fit(gf, 'knight', seeds[longest])
            lfit = fit(gf, 'loglaw', seeds[longest], ['--from', str(from_t), '--knight'])
            json.dump({'knight': lk, 'loglaw': lfit}, open(os.path.join(od, 'fits_G%s_s%d.json' % (gam, longest)), 'w'),
                      indent=1)
            lng = log_bins(*data[longest])
            tmax = max(tmax, len(data[longest][0]))
        tmax = max(tmax, n)
        ns = len(data)
        binned = log_bins(t, mean)
        lo = log_bins(t, [m - 2 * (s or 0) / math.sqrt(ns) for m, s in zip(mean, se)])
        hi = log_bins(t, [m + 2 * (s or 0) / math.sqrt(ns) for m, s in zip(mean, se)])
        kp = (kn['rho_c'], kn['A'], kn['B'], kn['tau']) if kn.get('A') is not None else None
        rx = fit_relax(t, mean, phi0)
        rxs = [fit_relax(data[s][0][:n], data[s][1][:n], settled[s] if settled[s] is not None else phi0) for s in data]
        rxl = fit_relax(*data[longest], phi0) if lng else None
        curves.append((gam, binned, lo, hi, kp, lng))
        onset_pts.append((float(gam), phi0, rx['phi_inf'], spread([q['phi_inf'] for q in rxs]) or 0.0,
                          rx['phi_inf'] * (1.0 - 0.01 * PERCENT), rx['t_within']))
        rows_r.append('| %s | mean of %d | %.4f | %.4f +- %.4f | %.3g +- %.2g | %.3g +- %.2g | %.4f | %s | %.0f |' % (
            gam, ns, phi0, rx['phi_inf'], spread([q['phi_inf'] for q in rxs]) or 0, rx['tau'],
            spread([q['tau'] for q in rxs]) or 0, rx['beta'], spread([q['beta'] for q in rxs]) or 0, rx['rms'],
            g(kn.get('rms')), rx['t_within']))
        if rxl:
            rows_r.append('| %s | seed %d, %d taps | %.4f | %.4f | %.3g | %.3g | %.4f | %s | %.0f |' % (
                gam, longest, len(data[longest][0]), phi0, rxl['phi_inf'], rxl['tau'], rxl['beta'], rxl['rms'],
                g(lk.get('rms')) if lk else '-', rxl['t_within']))
        onset_args.append('%s=%s' % (gam, mpath))

        def at(k):
            return mean[k - 1] if k <= n else None
        st = [v for v in settled.values() if v is not None]
        rows_s.append('| %s | %d | %s | %s | %s | %s | %s | %s | %s |' % (
            gam, ns, g(sum(st) / len(st)) if st else '-', g(at(1)), g(at(10)), g(at(100)), g(at(n)),
            g(data[longest][1][-1]) + ' (t = %d)' % len(data[longest][0]) if lng else '-',
            g(sum(mean[n // 2:]) / (n - n // 2))))
        sp = {k: spread([f.get(k) for f in per]) for k in ('rho_c', 'A', 'B', 'tau')}
        se_ = kn.get('se') or {}
        rows_k.append('| %s | mean of %d | %s | %s | %s | %s | %s | %s | %s |' % (
            gam, ns, kn['status'], pm(kn.get('rho_c'), se_.get('rho_c')), pm(kn.get('A'), se_.get('A')),
            pm(kn.get('B'), se_.get('B')), pm(kn.get('tau'), se_.get('tau')), g(kn.get('rms')), g(kn.get('r2'), '%.3f')))
        rows_k.append('| %s | seeds (sd) | %s | %s | %s | %s | %s | - | - |' % (
            gam, ', '.join(f['status'] for f in per), g(sp['rho_c']), g(sp['A']), g(sp['B']), g(sp['tau'])))
        if lk:
            sl = lk.get('se') or {}
            rows_k.append('| %s | seed %d, %d taps | %s | %s | %s | %s | %s | %s | %s |' % (
                gam, longest, len(data[longest][0]), lk['status'], pm(lk.get('rho_c'), sl.get('rho_c')),
                pm(lk.get('A'), sl.get('A')), pm(lk.get('B'), sl.get('B')), pm(lk.get('tau'), sl.get('tau')),
                g(lk.get('rms')), g(lk.get('r2'), '%.3f')))
        for name, f in [('mean of %d' % ns, ll)] + ([('seed %d, %d taps' % (longest, len(data[longest][0])), lfit)]
                                                    if lfit else []):
            s2, mp = f.get('se') or {}, f.get('mapping') or {}
            rows_l.append('| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |' % (
                gam, name, f['status'], pm(f.get('rho_c'), s2.get('rho_c')), pm(f.get('c'), s2.get('c')),
                pm(f.get('K'), s2.get('K')), g(f.get('r2'), '%.3f'), g(mp.get('A_over_B')), g(mp.get('c_rel_diff'), '%.3g'),
                g(mp.get('tau_late_time'))))
        rows_l.append('| %s | seeds (sd) | %s | %s | %s | %s | - | - | - | - |' % (
            gam, ', '.join(f['status'] for f in perl), g(spread([f.get('rho_c') for f in perl])),
            g(spread([f.get('c') for f in perl])), g(spread([f.get('K') for f in perl]))))
        summary[gam] = {'relax_mean': rx, 'relax_seeds': rxs, 'relax_long': rxl, 'mean_knight': kn, 'mean_loglaw': ll, 'seeds_knight': per, 'seeds_loglaw': perl,
                        'long_knight': lk, 'long_loglaw': lfit, 'phi_settled': settled}
    onset = fit(gf, 'onset', onset_args[0], onset_args[1:] + ['--from', str(onset_from),
                                                               '--plot', os.path.join(od, 'onset.svg')])
    json.dump(onset, open(os.path.join(od, 'onset.json'), 'w'), indent=1)
    svg_onset_map(os.path.join(od, 'onset_map.svg'), 'Tapping from a loose start, %s: onset of the steady state' % label,
                  onset_pts)
    # the relaxation rate against the forcing: 1/tau = a Gamma^p by least squares in logs
    lg = [(math.log(p[0]), math.log(1.0 / summary[gm]['relax_mean']['tau'])) for gm, p in
          zip(sorted(runs, key=float), sorted(onset_pts))]
    if len(lg) >= 2:
        mx, my = sum(a for a, _ in lg) / len(lg), sum(b for _, b in lg) / len(lg)
        sxx = sum((a - mx) ** 2 for a, _ in lg)
        pw_ = sum((a - mx) * (b - my) for a, b in lg) / sxx if sxx > 0 else float('nan')
        summary['rate_power'] = {'p': pw_, 'a': math.exp(my - pw_ * mx)}
    json.dump(summary, open(os.path.join(od, 'fits.json'), 'w'), indent=1)
    svg_curves(os.path.join(od, 'curves.svg'), 'Tapping from a loose start, %s: packing fraction against taps' % label,
               curves, tmax)
    md += ['Packing fractions (bulk, after the tap): the settled start, the seeds\' mean after 1, 10, 100 and the last '
           'common tap, the long run\'s last, and the mean over the second half of the common taps.', '',
           '| Gamma | seeds | settled start | t = 1 | t = 10 | t = 100 | last common | long run, last | late mean |',
           '|---|---|---|---|---|---|---|---|---|'] + rows_s + ['']
    md += ["Knight's law, rho_c - A / (1 + B ln(1 + t / tau)), fitted to every tap (standard errors from the fit; "
           "'seeds (sd)': the spread of the per-seed fits).", '',
           '| Gamma | curve | status | rho_c | A | B | tau | rms | r2 |', '|---|---|---|---|---|---|---|---|---|'] + rows_k + ['']
    md += ['The log law rho_c - c / ln(K t), fitted from tap %d; the identity c = A / B (Knight\'s fit to the same curve) '
           'and the late-time tau = exp(1/B) tau_Knight... (granflow fit loglaw --knight\'s mapping).' % from_t, '',
           '| Gamma | curve | status | rho_c | c | K | r2 | A / B | (c - A/B) / c | 1 / K_Knight |',
           '|---|---|---|---|---|---|---|---|---|---|'] + rows_l + ['']
    md += ['The relaxation that does describe the curves: a stretched exponential phi_inf - (phi_inf - phi0) '
           'exp(-(t / tau)^beta) from the settled start phi0 (least squares; +-: the spread of the per-seed fits); '
           'rms beside Knight\'s; t_0.5%: the tap where it comes within 0.5 % of phi_inf (the onset of the steady state, '
           'as `granflow fit onset` measures the onset of a late-time law).', '',
           '| Gamma | curve | phi0 | phi_inf | tau (taps) | beta | rms | Knight rms | t_0.5% |',
           '|---|---|---|---|---|---|---|---|---|'] + rows_r + ['']
    if 'rate_power' in summary:
        md += ['The relaxation rate against the forcing: 1 / tau = %.3g Gamma^%.2f (least squares in logs over the '
               'Gammas above; the floor\'s peak speed and acceleration both grow as Gamma at a fixed tap period, its '
               'energy as Gamma^2).' % (summary['rate_power']['a'], summary['rate_power']['p']), '']
    oc = onset.get('curves', [])
    md += ['Onset (`granflow fit onset`, the log law fitted from tap %d, within %s %%):' % (onset_from, onset.get('percent')),
           '', '| Gamma | fit | rho_c | c | K | onset status | onset t | onset rho |', '|---|---|---|---|---|---|---|---|']
    for c in oc:
        md.append('| %s | %s | %s | %s | %s | %s | %s | %s |' % (c.get('gamma'), c.get('fit'), g(c.get('rho_c')), g(c.get('c')),
                                                            g(c.get('K')), c.get('onset_status'), g(c.get('onset_t')),
                                                            g(c.get('onset_rho'))))
    md += ['', '![curves](curves.svg)', '', '![onset map](onset_map.svg)', '', '![onset of the log law](onset.svg)', '']
    open(os.path.join(od, 'table.md'), 'w').write('\n'.join(md) + '\n')
    return md


def main(argv):
    if len(argv) < 3 or argv[0] in ('-h', '--help'):
        sys.stdout.write(__doc__)
        return 0 if argv and argv[0] in ('-h', '--help') else 2
    gf, out, rest = argv[0], argv[1], argv[2:]
    from_t, onset_from, camps = 10, 100, []
    k = 0
    while k < len(rest):
        a = rest[k]
        if a in ('--from', '--onset-from'):
            if k + 1 >= len(rest):
                die('%s needs a value' % a)
            try:
                v = int(rest[k + 1])
            except ValueError:
                die("%s '%s': accepted: a whole number of taps >= 1" % (a, rest[k + 1]))
            if v < 1:
                die("%s %d: accepted: a whole number of taps >= 1" % (a, v))
            if a == '--from':
                from_t = v
            else:
                onset_from = v
            k += 2
            continue
        if ':' not in a:
            die("'%s': accepted: DIR:LABEL" % a)
        d, label = a.rsplit(':', 1)
        if not os.path.isdir(d):
            die("'%s': no such directory" % d)
        camps.append((d, label))
        k += 1
    if not camps:
        die('no campaign given (DIR:LABEL)')
    for d, label in camps:
        sys.stdout.write('\n'.join(campaign(gf, out, d, label, from_t, onset_from)) + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
