#!/usr/bin/env python3
"""Error against run time of the hydrodynamic model, grids 16 to 128 across.

Runs `granflow hydro SCENE` for one driven cycle (after 7 time units of
settling) at nx = 16, 32, 64, 128 cells across, with the Runge-Kutta-Legendre
viscous super-steps (rkl2) and, where it finishes in reasonable time, the
plain explicit scheme. Each run's cycle-averaged velocity is averaged onto
the 16-across grid (mass-weighted boxes) and compared with the finest rkl2
run: e = sqrt(sum M |v - v_ref|^2 / sum M |v_ref|^2). With --particles DIR the
same error against a particle run's cycle_avg.csv is given too (a run written
with `granflow run ... --csv`).
Prints a table (one row per run) and writes an SVG plot of error against the
model's seconds per cycle.

usage: hydro_convergence.py GRANFLOW SCENE OUTDIR [--particles DIR] [--plain-max NX]
"""
import csv, json, math, os, subprocess, sys

args = sys.argv[1:]
gf, scene, out = args[0], args[1], args[2]
particles = args[args.index('--particles') + 1] if '--particles' in args else None
plain_max = int(args[args.index('--plain-max') + 1]) if '--plain-max' in args else 32
os.makedirs(out, exist_ok=True)
WIDTH = 50.0
COARSE = 16

def run(nx, scheme):
    d = os.path.join(out, '%s_%d' % (scheme, nx))
    cmd = [gf, 'hydro', scene, '--quiet', '--csv', '--out', d, '--set', 'grid.cell=%r' % (WIDTH / nx),
           '--set', 'run.cycles=1', '--set', 'run.settle_time=7', '--set', 'hydro.scheme=' + scheme]
    r = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return json.loads(r.stdout.strip().splitlines()[-1]), os.path.join(d, 'cycle_avg.csv')

def coarse(path, cell):
    """mass-weighted box averages of (vx, vy) on the COARSE-across grid"""
    box = WIDTH / COARSE
    acc = {}
    with open(path) as f:
        for row in csv.DictReader(f):
            x, y, phi = float(row['x']), float(row['y']), float(row['phi'])
            i, k = int(x // box), int(y // box)
            m = phi * cell * cell
            a = acc.setdefault((i, k), [0.0, 0.0, 0.0])
            a[0] += m; a[1] += m * float(row['vx']); a[2] += m * float(row['vy'])
    return {key: (a[0], a[1] / a[0], a[2] / a[0]) for key, a in acc.items() if a[0] > 0}

def error(a, ref):
    num = den = 0.0
    for key, (m, vx, vy) in ref.items():
        if key not in a:
            continue
        num += m * ((a[key][1] - vx) ** 2 + (a[key][2] - vy) ** 2)
        den += m * (vx * vx + vy * vy)
    return math.sqrt(num / den) if den > 0 else float('nan')

runs = []
for scheme in ('rkl2', 'plain'):
    for nx in (16, 32, 64, 128):
        if scheme == 'plain' and nx > plain_max:
            continue
        meta, path = run(nx, scheme)
        runs.append((scheme, nx, meta, coarse(path, WIDTH / nx)))
        print('ran %s nx=%d: %.3g s per cycle' % (scheme, nx, meta['model_s_per_cycle']), file=sys.stderr)
ref = [r for r in runs if r[0] == 'rkl2' and r[1] == 128][0][3]
pref = coarse(os.path.join(particles, 'cycle_avg.csv'), 1.0) if particles else None

print('| scheme | nx x nz | s per cycle | sub-steps | viscous evaluations | memory (bytes) | error vs rkl2 128 | error vs particles |')
print('|---|---|---|---|---|---|---|---|')
pts = []
for scheme, nx, meta, c in runs:
    e = error(c, ref)
    ep = error(c, pref) if pref else float('nan')
    print('| %s | %d x %d | %.4g | %d | %d | %d | %s | %s |' % (scheme, meta['nx'], meta['nz'], meta['model_s_per_cycle'],
          meta['substeps'], meta['rhs_evals'], meta['bytes'], '%.3g' % e if not (scheme == 'rkl2' and nx == 128) else 'reference',
          '%.3g' % ep if pref else '-'))
    if not (scheme == 'rkl2' and nx == 128):
        pts.append((scheme, nx, meta['model_s_per_cycle'], e))

# SVG: log10 error against log10 seconds per cycle
W, H, L, B = 640, 420, 70, 50
xs = [math.log10(p[2]) for p in pts]; ys = [math.log10(p[3]) for p in pts if p[3] > 0]
x0, x1 = math.floor(min(xs)), math.ceil(max(xs)); y0, y1 = math.floor(min(ys)), math.ceil(max(ys))
if y1 == y0: y1 = y0 + 1
X = lambda v: L + (math.log10(v) - x0) / (x1 - x0) * (W - L - 20)
Y = lambda v: H - B - (math.log10(v) - y0) / (y1 - y0) * (H - B - 20)
svg = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif" font-size="12">' % (W, H),
       '<rect width="100%" height="100%" fill="white"/>',
       '<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="black"/>' % (L, H - B, W - 20, H - B),
       '<line x1="%d" y1="%d" x2="%d" y2="20" stroke="black"/>' % (L, H - B, L)]
for e in range(x0, x1 + 1):
    x = X(10 ** e)
    svg.append('<line x1="%.1f" y1="%d" x2="%.1f" y2="%d" stroke="#ccc"/><text x="%.1f" y="%d" text-anchor="middle">1e%d</text>' % (x, H - B, x, 20, x, H - B + 16, e))
for e in range(y0, y1 + 1):
    y = Y(10 ** e)
    svg.append('<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="#ccc"/><text x="%d" y="%.1f" text-anchor="end">1e%d</text>' % (L, y, W - 20, y, L - 6, y + 4, e))
svg.append('<text x="%d" y="%d" text-anchor="middle">model seconds per shaking cycle (one core)</text>' % ((L + W) // 2, H - 12))
svg.append('<text x="16" y="%d" transform="rotate(-90 16 %d)" text-anchor="middle">error of the cycle-averaged velocity vs rkl2 128</text>' % (H // 2, H // 2))
for scheme, colour in (('rkl2', '#c0392b'), ('plain', '#2471a3')):
    p = [q for q in pts if q[0] == scheme and q[3] > 0]
    if not p: continue
    svg.append('<polyline fill="none" stroke="%s" stroke-width="2" points="%s"/>' % (colour, ' '.join('%.1f,%.1f' % (X(q[2]), Y(q[3])) for q in p)))
    for q in p:
        svg.append('<circle cx="%.1f" cy="%.1f" r="4" fill="%s"/><text x="%.1f" y="%.1f">%d</text>' % (X(q[2]), Y(q[3]), colour, X(q[2]) + 6, Y(q[3]) - 6, q[1]))
    svg.append('<text x="%d" y="%d" fill="%s">%s</text>' % (W - 120, 36 + 16 * (scheme == 'plain'), colour, scheme + ' (labels: nx)'))
svg.append('</svg>')
with open(os.path.join(out, 'hydro_convergence.svg'), 'w') as f:
    f.write('\n'.join(svg) + '\n')
print('plot: ' + os.path.join(out, 'hydro_convergence.svg'))
