#!/usr/bin/env python3
"""Validation of the mixing estimate against the grains' own mixing.

usage: validate_mixing.py GRANFLOW SCENE.ini OUT [--setting GAMMA:PERIOD[:NAME]]...
           [--seeds N] [--horizon H] [--field-cycles F] [--field-realizations K] [--no-model]
           [--table TABLE.gfe]
           [--mix-opt OPT]... [--set section.key=value]... [--model-set section.key=value]...

For every drive setting (the scene's own when none is given):
  grains     N particle runs (seeds 1001 .. 1000 + N) of H driven cycles; their
             particle_mixing.csv is the truth: the Lacey index of the disks
             coloured by halves (left/right, bottom/top) when driving starts
  fields     one more particle run of F cycles (seed 2001), its fields mixed by
             `granflow mix --cycles H` (estimate a); with K > 1, an ensemble of K
             runs of F cycles (`granflow ensemble`, seeds 2001 .. 2000 + K), whose
             stated error comes from two groups of its realizations
  model      `granflow calibrate` on those fields, the calibrated continuum model
             driven 2 cycles (`granflow hydro`, with the --model-set overrides, e.g.
             hydro.eta_max=1e4: the calibrated cap makes the stepper very stiff),
             its fields mixed the same way (estimate b; --no-model leaves it out;
             an Enskog diffusivity, which needs the temperature a model's fields
             lack, is replaced by the particle fields' mean diffusivity)
  table      `granflow envelope-query TABLE GAMMA PERIOD` (estimate c: cycles to
             Lacey 0.9 only), when --table is given
Per setting and start: the grains' cycles to Lacey 0.9 (mean, spread over the
seeds; '>H' where a seed never reaches it), each estimate's, the rms Lacey
difference of each estimate from the grains' mean curve over the horizon, and
the core-seconds each cost (CPU time of the child processes). The ranking of
the settings by cycles to 0.9 (the later start) for the grains and each
estimate.

Writes OUT/validation.csv (one row per setting, start and source),
OUT/validation.md (the tables), OUT/NAME.svg (Lacey against cycles: the grains'
band, min to max over seeds, and their mean; each estimate's curve) and keeps
each run's small outputs under OUT/NAME/ (the bulky VTK and CSV field files are
removed). Runs that exist (their summary.json) are reused: rerun to resume.
Exit 0, 2 on bad arguments, 1 when a run fails.
"""
import csv, json, math, os, resource, shutil, subprocess, sys, time


def die(msg, code=2):
    sys.stderr.write('validate_mixing.py: %s\n' % msg)
    sys.exit(code)


def parse(argv):
    if len(argv) < 3 or argv[0] in ('-h', '--help'):
        sys.stdout.write(__doc__)
        sys.exit(0 if argv[:1] in (['-h'], ['--help']) else 2)
    o = {'gf': argv[0], 'scene': argv[1], 'out': argv[2], 'settings': [], 'seeds': 3, 'horizon': 30,
         'field_cycles': 6, 'field_realizations': 1, 'model': True, 'table': None, 'mix': [], 'set': [], 'model_set': []}
    a = argv[3:]
    i = 0
    while i < len(a):
        k = a[i]
        v = None
        if '=' in k and k.startswith('--'):
            k, v = k.split('=', 1)
        elif k not in ('--no-model',):
            if i + 1 >= len(a):
                die('%s needs a value' % k)
            v = a[i + 1]
            i += 1
        i += 1
        if k == '--setting':
            p = v.split(':')
            try:
                g, t = float(p[0]), float(p[1])
            except (ValueError, IndexError):
                die("--setting '%s': accepted GAMMA:PERIOD[:NAME], numbers" % v)
            o['settings'].append((g, t, p[2] if len(p) > 2 else 'G%g-T%g' % (g, t)))
        elif k in ('--seeds', '--horizon', '--field-cycles', '--field-realizations'):
            try:
                n = int(v)
            except ValueError:
                n = 0
            if n < 1:
                die("%s '%s': accepted a whole number >= 1" % (k, v))
            o[k[2:].replace('-', '_')] = n
        elif k == '--no-model':
            o['model'] = False
        elif k == '--table':
            o['table'] = v
        elif k == '--mix-opt':
            o['mix'] += v.split()
        elif k == '--set':
            o['set'].append(v)
        elif k == '--model-set':
            o['model_set'].append(v)
        else:
            die("unknown option '%s' (accepted: --setting, --seeds, --horizon, --field-cycles, --field-realizations, "
                "--no-model, "
                "--table, --mix-opt, --set, --model-set)" % k)
    return o


def cpu_of_children():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(cmd, log):
    """Runs cmd, its output to log; returns the core-seconds it took."""
    c0, t0 = cpu_of_children(), time.time()
    with open(log, 'w') as f:
        p = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT)
    if p.returncode != 0:
        sys.stderr.write('validate_mixing.py: failed (exit %d): %s\n  see %s\n' % (p.returncode, ' '.join(cmd), log))
        sys.exit(1)
    return cpu_of_children() - c0, time.time() - t0


def slim(d):
    """Removes the bulky outputs of a run directory (VTK, field CSV, PNG)."""
    for f in os.listdir(d):
        if f.endswith('.vtk') or f in ('fields.csv', 'cycle_avg.csv') or f.startswith('montage_'):
            os.remove(os.path.join(d, f))


def read_curve(path, cols):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return [[float(r[c]) for r in rows] for c in cols]


def cycles_to(curve, level=0.9):
    for k, v in enumerate(curve):
        if v >= level:
            return k
    return None


def rms(a, b):
    n = min(len(a), len(b))
    return math.sqrt(sum((a[k] - b[k]) ** 2 for k in range(n)) / n) if n else float('nan')


def cost_file(d):
    return os.path.join(d, 'validate_cost.json')


def cached_run(cmd, d, done_file):
    """Runs cmd unless d/done_file exists; the cost is kept beside it."""
    if os.path.exists(os.path.join(d, done_file)) and os.path.exists(cost_file(d)):
        return json.load(open(cost_file(d)))
    os.makedirs(d, exist_ok=True)
    cpu, wall = run(cmd, os.path.join(d, 'validate.log'))
    c = {'cpu_s': cpu, 'wall_s': wall}
    json.dump(c, open(cost_file(d), 'w'))
    return c


def fmt_cycles(v, h):
    return '>%d' % h if v is None else '%d' % v


def svg_plot(path, title, h, grains, ests, table=None):
    """Lacey against cycles for both starts side by side: the grains' band and
    mean, each estimate's curve, and the table's cycles to 0.9 (a diamond on
    the 0.9 line with its sigma; an arrow for a lower bound) when given."""
    W, H, ml, mr, mt, mb = 980, 420, 60, 20, 50, 60
    pw = (W - ml - mr - 40) / 2.0
    ph = H - mt - mb
    colours = {'fields': '#d62728', 'model': '#1f77b4'}
    out = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif" font-size="12">'
           % (W, H), '<rect width="100%" height="100%" fill="white"/>',
           '<text x="%d" y="22" font-size="15" text-anchor="middle">%s</text>' % (W // 2, title)]
    for s, start in enumerate(('left/right', 'bottom/top')):
        x0 = ml + s * (pw + 40)
        X = lambda c: x0 + pw * c / float(h)
        Y = lambda v: mt + ph * (1.0 - max(-0.05, min(1.05, v)) / 1.0)
        out.append('<rect x="%.1f" y="%d" width="%.1f" height="%d" fill="none" stroke="black"/>' % (x0, mt, pw, ph))
        for t in range(0, 11, 2):
            v = t / 10.0
            out.append('<line x1="%.1f" y1="%.1f" x2="%.1f" y2="%.1f" stroke="#ddd"/>' % (x0, Y(v), x0 + pw, Y(v)))
            out.append('<text x="%.1f" y="%.1f" text-anchor="end">%.1f</text>' % (x0 - 4, Y(v) + 4, v))
        step = max(1, int(round(h / 6.0)))
        for c in range(0, h + 1, step):
            out.append('<text x="%.1f" y="%d" text-anchor="middle">%d</text>' % (X(c), mt + ph + 16, c))
        out.append('<line x1="%.1f" y1="%.1f" x2="%.1f" y2="%.1f" stroke="#888" stroke-dasharray="4 3"/>'
                   % (x0, Y(0.9), x0 + pw, Y(0.9)))
        out.append('<text x="%.1f" y="%.1f" fill="#666">0.9</text>' % (x0 + pw - 24, Y(0.9) - 4))
        out.append('<text x="%.1f" y="%d" text-anchor="middle">driven cycles</text>' % (x0 + pw / 2, H - 18))
        out.append('<text x="%.1f" y="%d" text-anchor="middle" font-size="13">start %s</text>' % (x0 + pw / 2, mt - 8, start))
        lo, hi, mean = grains[s]
        pts = ['%.1f,%.1f' % (X(c), Y(v)) for c, v in enumerate(hi)] + \
              ['%.1f,%.1f' % (X(c), Y(v)) for c, v in reversed(list(enumerate(lo)))]
        out.append('<polygon points="%s" fill="#999" fill-opacity="0.35" stroke="none"/>' % ' '.join(pts))
        out.append('<polyline points="%s" fill="none" stroke="black" stroke-width="2"/>'
                   % ' '.join('%.1f,%.1f' % (X(c), Y(v)) for c, v in enumerate(mean)))
        for name, curves in ests.items():
            out.append('<polyline points="%s" fill="none" stroke="%s" stroke-width="1.6"/>'
                       % (' '.join('%.1f,%.1f' % (X(c), Y(v)) for c, v in enumerate(curves[s][:h + 1])), colours[name]))
        tk = ('cycles_lr', 'cycles_tb')[s]
        if table and tk in table:
            v, sg, lower = table[tk]
            xv, y9 = X(min(v, h)), Y(0.9)
            out.append('<line x1="%.1f" y1="%.1f" x2="%.1f" y2="%.1f" stroke="#2ca02c" stroke-width="2"/>'
                       % (X(max(0.0, min(h, v - sg))), y9, X(min(h, v + sg)), y9))
            out.append('<path d="M %.1f %.1f l 6 6 l -6 6 l -6 -6 z" fill="#2ca02c"/>' % (xv, y9 - 6))
            if lower or v > h:
                out.append('<text x="%.1f" y="%.1f" fill="#2ca02c">&gt;</text>' % (xv + 8, y9 + 4))
    out.append('<text x="18" y="%.1f" transform="rotate(-90 18 %.1f)" text-anchor="middle">Lacey index</text>'
               % (mt + ph / 2, mt + ph / 2))
    lx = ml + 10
    legend = [('#999', 'grains: min-max over seeds', 8), ('black', 'grains: mean', 2)] + \
             [(colours[n], 'estimate from the %s' % ('particle fields' if n == 'fields' else 'calibrated model'), 2)
              for n in ests]
    if table and ('cycles_lr' in table or 'cycles_tb' in table):
        legend.append(('#2ca02c', 'envelope table: cycles to 0.9 +- sigma (diamond on the 0.9 line)', 3))
    for k, (c, text, wdt) in enumerate(legend):
        y = mt + 14 + 16 * k
        out.append('<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="%s" stroke-width="%d"%s/>'
                   % (lx, y, lx + 24, y, c, wdt, ' stroke-opacity="0.5"' if wdt == 8 else ''))
        out.append('<text x="%d" y="%d">%s</text>' % (lx + 30, y + 4, text))
    out.append('</svg>')
    open(path, 'w').write('\n'.join(out) + '\n')


def main(argv):
    o = parse(argv)
    gf, h = o['gf'], o['horizon']
    if not os.path.exists(o['scene']):
        die("scene '%s' not found" % o['scene'])
    os.makedirs(o['out'], exist_ok=True)
    sets = []
    for s in o['set']:
        sets += ['--set', s]
    if not o['settings']:
        o['settings'] = [(None, None, 'scene')]
    rows, ranks = [], {}
    K = o['field_realizations']
    # the mixing outputs of each option set apart, so that runs of other
    # options reuse the particle and model runs
    mixdir = 'mix' + ('' if not o['mix'] else '-' + ''.join(ch if ch.isalnum() or ch in '.:' else '_'
                                                         for ch in '_'.join(o['mix'])))
    md = ['# Mixing estimate against the grains', '',
          'scene %s, %d seeds, horizon %d cycles, fields from %s, mix options: %s' %
          (o['scene'], o['seeds'], h, '%d cycles' % o['field_cycles'] if K == 1 else
           '%d realizations of %d cycles' % (K, o['field_cycles']), ' '.join(o['mix']) or '(defaults)'), '']
    for g, t, name in o['settings']:
        d = os.path.join(o['out'], name)
        drive = [] if g is None else ['--set', 'drive.gamma=%g' % g, '--set', 'drive.period=%g' % t]
        # the truth: the grains' own mixing, seed by seed
        curves, gcost = [[], []], 0.0
        for k in range(o['seeds']):
            rd = os.path.join(d, 'grains-%d' % (k + 1))
            c = cached_run([gf, 'run', o['scene']] + sets + drive +
                           ['--set', 'scene.seed=%d' % (1001 + k), '--set', 'run.cycles=%d' % h, '--quiet', '--out', rd],
                           rd, 'summary.json')
            slim(rd)
            gcost += c['cpu_s']
            lr, tb = read_curve(os.path.join(rd, 'particle_mixing.csv'), ('lacey_lr', 'lacey_tb'))
            curves[0].append(lr)
            curves[1].append(tb)
        band = []
        for s in range(2):
            n = min(len(c) for c in curves[s])
            cs = [c[:n] for c in curves[s]]
            band.append(([min(c[q] for c in cs) for q in range(n)], [max(c[q] for c in cs) for q in range(n)],
                         [sum(c[q] for c in cs) / len(cs) for q in range(n)]))
        # estimate (a): the fields of a short independent run, mixed over the horizon
        if K == 1:
            fd = os.path.join(d, 'fields')
            fc = cached_run([gf, 'run', o['scene']] + sets + drive +
                            ['--set', 'scene.seed=2001', '--set', 'run.cycles=%d' % o['field_cycles'], '--quiet',
                             '--out', fd], fd, 'summary.json')
        else:
            fd = os.path.join(d, 'fields-%dx%d' % (K, o['field_cycles']))
            fc = cached_run([gf, 'ensemble', o['scene']] + sets + drive +
                            ['--realizations', str(K), '--seed', '2001', '--threads', '2',
                             '--set', 'run.cycles=%d' % o['field_cycles'], '--quiet', '--out', fd], fd, 'summary.json')
        slim(fd)
        ests, costs = {}, {}
        mc = cached_run([gf, 'mix', fd, '--cycles', str(h), '--out', os.path.join(fd, mixdir)] + o['mix'],
                        os.path.join(fd, mixdir), 'summary.json')
        ests['fields'] = read_curve(os.path.join(fd, mixdir, 'mixing.csv'), ('lacey_lr', 'lacey_tb'))
        stated = {'fields': json.load(open(os.path.join(fd, mixdir, 'summary.json'))).get('uncertainty')}
        costs['fields'] = (fc['cpu_s'] + mc['cpu_s'], fc['cpu_s'], K * o['field_cycles'])
        # estimate (b): the continuum model calibrated on those fields
        if o['model']:
            md_dir = os.path.join(d, 'model')
            os.makedirs(md_dir, exist_ok=True)
            cc = cached_run([gf, 'calibrate', fd, '-o', os.path.join(md_dir, 'hydro.ini')], md_dir, 'hydro.ini')
            model_ini = os.path.join(md_dir, 'model.ini')
            with open(model_ini, 'w') as f:
                f.write(open(os.path.join(fd, 'scene.ini')).read() + '\n' + open(os.path.join(md_dir, 'hydro.ini')).read())
            hd = os.path.join(md_dir, 'hydro')
            ms = []
            for v in o['model_set']:
                ms += ['--set', v]
            hc = cached_run([gf, 'hydro', model_ini, '--set', 'run.cycles=2'] + ms + ['--quiet', '--out', hd], hd,
                            'summary.json')
            slim(hd)
            # a model's fields carry no temperature: an Enskog diffusivity
            # is taken from the particle fields' mean (their mix summary)
            mopt = list(o['mix'])
            for q, v in enumerate(mopt):
                if v.startswith('enskog'):
                    dm = json.load(open(os.path.join(fd, mixdir, 'summary.json'))).get('diffusivity_mean')
                    mopt[q] = '%g' % (dm or 0.0)
            # the grains' measured dispersion (the mixer's default) comes
            # from the particle run the model was calibrated on
            if '--diffusivity' not in mopt and os.path.exists(os.path.join(fd, 'dispersion.csv')):
                mopt += ['--dispersion', fd]
            mm = cached_run([gf, 'mix', hd, '--cycles', str(h), '--out', os.path.join(hd, mixdir)] + mopt,
                            os.path.join(hd, mixdir), 'summary.json')
            ests['model'] = read_curve(os.path.join(hd, mixdir, 'mixing.csv'), ('lacey_lr', 'lacey_tb'))
            costs['model'] = (fc['cpu_s'] + cc['cpu_s'] + hc['cpu_s'] + mm['cpu_s'], fc['cpu_s'], K * o['field_cycles'])
        # estimate (c): the table, cycles only
        table = None
        if o['table'] and g is not None:
            q = subprocess.run([gf, 'envelope-query', o['table'], '%g' % g, '%g' % t], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
            table = {}
            for line in q.stdout.splitlines():
                p = line.split()
                if len(p) == 5 and p[0] in ('cycles_lr', 'cycles_tb'):
                    table[p[0]] = (float(p[1]), float(p[2]), p[4] == 'lower')
                if line.startswith('status'):
                    table['status'] = line.split(':')[0].split()[1]
        title = '%s: %s, %d seeds (grains) against the estimates from %s' % (
            name, 'the scene\'s drive' if g is None else 'Gamma %g, period %g' % (g, t), o['seeds'],
            '%d particle cycles' % o['field_cycles'] if K == 1 else '%d x %d particle cycles' % (K, o['field_cycles']))
        svg_plot(os.path.join(o['out'], name + '.svg'), title, h, band, ests, table)
        md += ['## %s' % title, '',
               '| start | source | cycles to Lacey 0.9 | rms Lacey difference over %d cycles | stated error (verdict) | core-seconds |' % h,
               '|---|---|---|---|---|---|']
        for s, start in enumerate(('left/right', 'bottom/top')):
            per_seed = [cycles_to(c) for c in curves[s]]
            reached = [v for v in per_seed if v is not None]
            mean = sum(reached) / len(reached) if len(reached) == len(per_seed) else None
            spread = '%s' % ', '.join(fmt_cycles(v, h) for v in per_seed)
            md.append('| %s | grains (%d seeds) | %s (seeds: %s) | - | - | %.0f |' %
                      (start, o['seeds'], fmt_cycles(None if mean is None else round(mean), h), spread, gcost))
            rows.append({'setting': name, 'gamma': g, 'period': t, 'start': start, 'source': 'grains',
                         'cycles_to_0.9': '' if mean is None else '%.2f' % mean,
                         'cycles_per_seed': ' '.join(fmt_cycles(v, h) for v in per_seed), 'rms_lacey': '',
                         'stated_sigma': '', 'verdict': '',
                         'core_s': '%.1f' % gcost, 'particle_cycles': o['seeds'] * h})
            for name_e, cur in ests.items():
                ce = cycles_to(cur[s][:h + 1])
                r = rms(cur[s][:h + 1], band[s][2])
                u = stated.get(name_e) or {}
                key = ('sigma_lacey_total_left_right', 'sigma_lacey_total_top_bottom')[s]
                st = '%.3f (%s)' % (u[key], u.get('verdict', '?')) if key in u else '-'
                md.append('| %s | %s | %s | %.3f | %s | %.0f (%d particle cycles) |' %
                          (start, name_e, fmt_cycles(ce, h), r, st, costs[name_e][0], costs[name_e][2]))
                rows.append({'setting': name, 'gamma': g, 'period': t, 'start': start, 'source': name_e,
                             'cycles_to_0.9': '' if ce is None else ce, 'cycles_per_seed': '', 'rms_lacey': '%.4f' % r,
                             'stated_sigma': '%.4f' % u[key] if key in u else '', 'verdict': u.get('verdict', ''),
                             'core_s': '%.1f' % costs[name_e][0], 'particle_cycles': costs[name_e][2]})
            if table and ('cycles_lr', 'cycles_tb')[s] in table:
                v, sg, lower = table[('cycles_lr', 'cycles_tb')[s]]
                md.append('| %s | table (%s) | %s%.1f +- %.1f | - | - | 0 at query |' %
                          (start, table.get('status', '?'), '>=' if lower else '', v, sg))
                rows.append({'setting': name, 'gamma': g, 'period': t, 'start': start, 'source': 'table',
                             'cycles_to_0.9': '%s%.2f' % ('>=' if lower else '', v), 'cycles_per_seed': '',
                             'rms_lacey': '', 'stated_sigma': '%.4f' % sg, 'verdict': table.get('status', ''),
                             'core_s': '0', 'particle_cycles': 0})
        md.append('')
        md.append('![%s](%s.svg)' % (name, name))
        md.append('')
        # the ranking key: cycles to Lacey 0.9 of the later start (never
        # within the horizon: h + 1), then the lower of the two Lacey indices
        # at the horizon, higher first
        def key(curve_pair):
            v = [cycles_to(c[:h + 1]) for c in curve_pair]
            return (max(h + 1 if x is None else x for x in v), -min(c[min(h, len(c) - 1)] for c in curve_pair))
        ranks.setdefault('grains', []).append((key([band[0][2], band[1][2]]), name))
        for name_e, cur in ests.items():
            ranks.setdefault(name_e, []).append((key(cur), name))
        sys.stderr.write('validate_mixing.py: %s done\n' % name)
    with open(os.path.join(o['out'], 'validation.csv'), 'w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=['setting', 'gamma', 'period', 'start', 'source', 'cycles_to_0.9',
                                          'cycles_per_seed', 'rms_lacey', 'stated_sigma', 'verdict', 'core_s',
                                          'particle_cycles'])
        w.writeheader()
        w.writerows(rows)
    md += ['## Ranking: cycles to Lacey 0.9 of the later start, then the lower Lacey index at cycle %d' % h, '']
    for src, r in ranks.items():
        md.append('- %s: %s' % (src, ', '.join('%s (%s, %.2f)' % (n, fmt_cycles(None if c[0] > h else c[0], h), -c[1])
                                              for c, n in sorted(r))))
    same = all([n for _, n in sorted(r)] == [n for _, n in sorted(ranks['grains'])] for r in ranks.values())
    md += ['', 'estimates rank the settings as the grains do: %s' % ('yes' if same else 'no'), '']
    open(os.path.join(o['out'], 'validation.md'), 'w').write('\n'.join(md) + '\n')
    sys.stdout.write('\n'.join(md) + '\n')


if __name__ == '__main__':
    main(sys.argv[1:])
