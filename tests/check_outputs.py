#!/usr/bin/env python3
"""Reads back what `granflow run --out` writes with independent decoders:
every PNG through Python's zlib and CRC-32 (chunk CRCs, the zlib stream, the
size of the decoded image), the CSV tables' columns and row counts, each VTK
file's arrays against its declared cell count, and summary.json as JSON;
and the Lacey indices of the particles and of granflow mix's tracers against
what their definition and the start by halves allow (see lacey_bounds).

usage: check_outputs.py GRANFLOW SCRATCH_DIR"""
import configparser, csv, glob, json, math, os, random, shutil, statistics, struct, subprocess, sys, zlib

gf, scratch = sys.argv[1], sys.argv[2]
scene = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'scenes', 'smoke-200.ini')
out = os.path.join(scratch, 'outputs')
shutil.rmtree(out, ignore_errors=True)
subprocess.run([gf, 'run', scene, '--quiet', '--out', out], check=True, stdout=subprocess.DEVNULL)
fails = []

def png(path):
    d = open(path, 'rb').read()
    assert d[:8] == b'\x89PNG\r\n\x1a\n', 'signature'
    i, idat, dims = 8, b'', None
    while i < len(d):
        n, = struct.unpack('>I', d[i:i + 4])
        t, c = d[i + 4:i + 8], d[i + 8:i + 8 + n]
        crc, = struct.unpack('>I', d[i + 8 + n:i + 12 + n])
        assert zlib.crc32(t + c) & 0xffffffff == crc, 'CRC of chunk %r' % t
        if t == b'IHDR':
            w, h, depth, ctype = struct.unpack('>IIBB', c[:10])
            dims = (w, h, 3 if ctype == 2 else 1)
        elif t == b'IDAT':
            idat += c
        i += 12 + n
    w, h, ch = dims
    raw = zlib.decompress(idat)
    assert len(raw) == (w * ch + 1) * h, 'decoded %d bytes, expected %d' % (len(raw), (w * ch + 1) * h)
    return w, h

for p in sorted(glob.glob(os.path.join(out, '*.png'))):
    try:
        w, h = png(p)
        print('ok   %s %dx%d' % (os.path.basename(p), w, h))
    except Exception as e:
        fails.append('%s: %s' % (p, e))

meta = json.load(open(os.path.join(out, 'summary.json')))
f = meta['fields']
cells = f['nx'] * f['ny']
want = 'frame,ix,iy,x,y,phi,vx,vy,T,sxx,sxy,syy'
for name, head, rows in (('fields.csv', want, cells * f['frames']), ('cycle_avg.csv', want[6:], cells)):
    lines = open(os.path.join(out, name)).read().splitlines()
    if lines[0] != head or len(lines) - 1 != rows:
        fails.append('%s: header %r, %d rows (want %r, %d)' % (name, lines[0], len(lines) - 1, head, rows))
    else:
        print('ok   %s: %d rows' % (name, rows))

vtks = sorted(glob.glob(os.path.join(out, '*.vtk')))
if len(vtks) != f['frames'] + 1:
    fails.append('%d VTK files for %d frames' % (len(vtks), f['frames']))
for p in vtks:
    t = open(p).read().split('\n')
    try:
        n = int([l for l in t if l.startswith('CELL_DATA')][0].split()[1])
        assert n == cells, 'CELL_DATA %d, grid %d' % (n, cells)
        k = t.index('SCALARS phi double 1')
        vals = [float(v) for v in t[k + 2:k + 2 + n]]
        assert all(0.0 <= v <= 1.0 for v in vals), 'phi outside [0, 1]'
    except Exception as e:
        fails.append('%s: %s' % (p, e))
print('ok   %d VTK files' % len(vtks) if not fails else '')

# Lacey index M = (s0^2 - s^2) / (s0^2 - sr^2) over sample cells of 2.5 mean
# diameters (include/granflow/mix.h), s0^2 = p (1 - p), sr^2 = s0^2 K / N for
# K cells holding N points. What it allows, whatever the flow:
#  - M >= 0: s^2 = sum n_i c_i^2 / N - p^2 <= sum n_i c_i / N - p^2 = s0^2
#    (c_i^2 <= c_i), so only the printing's rounding (6 decimals) goes below.
#  - M <= 1 + 4 sigma: a random mixture has s^2 = s0^2 K/N on average with
#    standard deviation s0^2 sqrt(2K)/N (a chi^2 of K degrees of freedom), so
#    M = 1 within sigma = sqrt(2K) / N / (1 - K/N); K at most every sample
#    cell of the grid.
#  - the start by halves, left/right: the cut at width/2 = 10 lies on a
#    sample-cell edge (4 x 2.5), so every cell is pure: s^2 = (1-p) p^2 +
#    p (1-p)^2 = s0^2 and M = 0 exactly (up to the printing).
#  - top/bottom at the median height: only the row of sample cells the
#    median crosses is mixed, and a pure cell gives (c - 1/2)^2 = s0^2, so
#    s0^2 - s^2 <= f / 4 with f the share of the points in that row:
#    M <= f / (1 - K/N) (p = 1/2 exactly for an even N cut at the median).
#    For the particles at rest f is about at most a row 2.5 high packed
#    hexagonally (0.9069, the densest packing of disks) over the bed (about:
#    a disk whose centre is in the row may reach out of it; the particles'
#    start is 0.1 against that bound of 0.45, so only a gross fault, a cut
#    far from the median or colours at random, crosses it).
cfg = configparser.ConfigParser(inline_comment_prefixes=(';',))
cfg.read(scene)
width = float(cfg['container']['width'])
dmin, dmax = float(cfg['particles']['diameter_min']), float(cfg['particles']['diameter_max'])
npart = int(cfg['particles']['count'])
sample = 2.5 * 0.5 * (dmin + dmax)
grid_h = f['ny'] * f['cell_y']
ksample = math.ceil(width / sample - 1e-9) * math.ceil(grid_h / sample - 1e-9)
assert abs(width / 2 / sample - round(width / 2 / sample)) < 1e-9, 'the left/right cut is not on a sample-cell edge'

def lacey_sigma(n):
    return math.sqrt(2 * ksample) / n / (1 - ksample / n)

def lacey_bounds(name, rows, n, tb0_max=None):
    """rows: (cycle, lacey_lr, lacey_tb); n points; tb0_max: bound at cycle 0"""
    hi = 1 + 4 * lacey_sigma(n)
    bad = [r for r in rows if not all(-1e-6 <= v <= hi for v in r[1:])]
    if bad:
        fails.append('%s: Lacey outside [0, 1 + 4 sigma = %.3f] at cycles %s' % (name, hi, [r[0] for r in bad][:5]))
    elif abs(rows[0][1]) > 1e-6:
        fails.append('%s: left/right Lacey %g at cycle 0, the start by halves has 0' % (name, rows[0][1]))
    elif tb0_max is not None and not rows[0][2] <= tb0_max:
        fails.append('%s: top/bottom Lacey %g at cycle 0 above %.3f, the most the row at the median allows'
                     % (name, rows[0][2], tb0_max))
    else:
        print('ok   %s: %d cycles in [0, %.3f], cycle 0: left/right 0, top/bottom %.4f%s'
              % (name, len(rows), hi, rows[0][2], '' if tb0_max is None else ' <= %.3f' % tb0_max))

# the particles' own mixing indices, one row per cycle from the start of driving
prow = []
pm = open(os.path.join(out, 'particle_mixing.csv')).read().splitlines()
cycles = int(cfg['run']['cycles'])
if pm[0] != 'cycle,lacey_lr,lacey_tb' or len(pm) - 1 != cycles + 1:
    fails.append('particle_mixing.csv: header %r, %d rows (want %d: cycles 0 to %d)' % (pm[0], len(pm) - 1, cycles + 1,
                                                                                     cycles))
else:
    prow = [(int(l.split(',')[0]), float(l.split(',')[1]), float(l.split(',')[2])) for l in pm[1:]]
    disk_area = 0.25 * math.pi * (((dmin + dmax) / 2) ** 2 + (dmax - dmin) ** 2 / 12)   # <d^2>, d uniform
    f_row = min(1.0, width * sample * math.pi / (2 * math.sqrt(3)) / disk_area / npart)
    lacey_bounds('particle_mixing.csv', prow, npart, f_row / (1 - ksample / npart))

# granflow mix on the same run: CSV, JSON, PNG and SVG read back independently
mixd = os.path.join(scratch, 'mix')
shutil.rmtree(mixd, ignore_errors=True)
subprocess.run([gf, 'mix', out, '--cycles', '4', '--tracers', '3000', '--diffusivity', 'enskog', '--quiet',
                '--poincare-periods', '20', '--out', mixd], check=True, stdout=subprocess.DEVNULL)
rows = open(os.path.join(mixd, 'mixing.csv')).read().splitlines()
head = 'cycle,lacey,segregation,lacey_lr,segregation_lr,lacey_tb,segregation_tb'
vals = [[float(v) for v in r.split(',')] for r in rows[1:]]
if rows[0] != head or len(vals) != 5 or any(r[1] != min(r[3], r[5]) for r in vals) or \
        any(abs(r[2] - (r[4] if r[3] <= r[5] else r[6])) > 1e-12 for r in vals):
    fails.append('mixing.csv: header %r, %d rows, or the worse start not in lacey/segregation' % (rows[0], len(vals)))
else:
    print('ok   mixing.csv: %d rows' % len(vals))
ms = json.load(open(os.path.join(mixd, 'summary.json')))
if len(vals) == 5:
    lacey_bounds('mixing.csv', [(int(r[0]), r[3], r[5]) for r in vals], int(ms['tracers']))

def lacey_of(xs, ys, colour, w, h, side):
    """the Lacey index of include/granflow/mix.h, counted here"""
    ncx, ncy = math.ceil(w / side - 1e-9), math.ceil(h / side - 1e-9)
    n, n1 = [0] * (ncx * ncy), [0] * (ncx * ncy)
    for x, y, c in zip(xs, ys, colour):
        k = min(max(int(y // side), 0), ncy - 1) * ncx + min(max(int(x // side), 0), ncx - 1)
        n[k] += 1
        n1[k] += c
    N = len(xs)
    p = sum(colour) / N
    s2 = sum(a * (b / a - p) ** 2 for a, b in zip(n, n1) if a) / N
    s0 = p * (1 - p)
    return (s0 - s2) / (s0 - s0 * sum(1 for a in n if a) / N)

# The tracers' start, predicted from fields.csv alone: gf_mix_seed places
# them in proportion to the frame-averaged phi of the cells with phi >=
# rho_min (stratified: cell k of the cumulative weight gets its share to
# within one tracer), uniformly inside each cell (include/granflow/mix.h),
# and mixing.csv's cycle 0 is before any step. Re-seeded here with the same
# counts and 60 sets of uniform positions (Python's generator): the
# top/bottom index at the median height has a mean and a spread over the
# positions (the cells the sample-cell edges and the median cut); the run's
# must lie within 5 of those standard deviations. (Tracers seeded with the
# wrong weights, or a wrong median, index or sample cell, move it by far
# more: 0.45 instead of 0.25 for the weights the projection's scratch
# overwrote.)
ntr, side = int(ms['tracers']), float(ms['sample_cell'])
nxf, nyf, frames = f['nx'], f['ny'], f['frames']
wts = [0.0] * (nxf * nyf)
for r in csv.DictReader(open(os.path.join(out, 'fields.csv'))):
    q = float(r['phi'])
    if q >= ms['rho_min']:
        wts[int(r['iy']) * nxf + int(r['ix'])] += q
cum, tot = [], 0.0
for v in wts:
    tot += v / frames
    cum.append(tot)
seeded, c = [], 0
for k in range(ntr):
    q = (k + 0.5) / ntr * tot
    while c + 1 < len(cum) and cum[c] <= q:
        c += 1
    seeded.append(c)
m0 = []
for rep in range(60):
    rng = random.Random(rep)
    xs = [((c % nxf) + rng.random()) * f['cell_x'] for c in seeded]
    ys = [((c // nxf) + rng.random()) * f['cell_y'] for c in seeded]
    cut = sorted(ys)[ntr // 2]
    m0.append(lacey_of(xs, ys, [int(y >= cut) for y in ys], nxf * f['cell_x'], nyf * f['cell_y'], side))
mean0, sd0 = statistics.mean(m0), statistics.stdev(m0)
if not vals or abs(vals[0][5] - mean0) > 5 * sd0:
    fails.append('mixing.csv: top/bottom Lacey %.4f at cycle 0, the tracers seeded by the fields give %.4f +- %.4f'
                 % (vals[0][5] if vals else math.nan, mean0, sd0))
else:
    print('ok   mixing.csv: top/bottom Lacey %.4f at cycle 0, seeded by the fields %.4f +- %.4f'
          % (vals[0][5], mean0, sd0))
# granflow mix reads the particles' indices from particle_mixing.csv: its end values are that file's
pe = ms['particles']
if not (prow and abs(pe['lacey_end_left_right'] - prow[-1][1]) < 1e-4 and
        abs(pe['lacey_end_top_bottom'] - prow[-1][2]) < 1e-4):
    fails.append('mix summary.json: particles\' end indices %r, particle_mixing.csv %r' % (pe, prow[-1:]))
else:
    print('ok   mix summary.json: the particles\' end indices are particle_mixing.csv\'s last row')
need = ('cycles_to_lacey_0.9', 'unmixed_fraction', 'ftle_threshold', 'tracers', 'cycles', 'diffusivity_mean', 'particles')
missing = [k for k in need if k not in ms]
if missing or not (0.0 <= ms['unmixed_fraction'] <= 1.0) or ms['particles']['cycles_compared'] != 2:
    fails.append('mix summary.json: missing %r or values out of range: %r' % (missing, ms))
else:
    print('ok   mix summary.json (particles compared over %d cycles)' % ms['particles']['cycles_compared'])
for name in ('bands.png', 'poincare.png', 'ftle.png'):
    try:
        w, h = png(os.path.join(mixd, name))
        print('ok   mix %s %dx%d' % (name, w, h))
    except Exception as e:
        fails.append('mix %s: %s' % (name, e))
try:
    import xml.dom.minidom
    xml.dom.minidom.parse(os.path.join(mixd, 'mixing.svg'))
    print('ok   mixing.svg parses')
except Exception as e:
    fails.append('mixing.svg: %s' % e)

for m in fails:
    print('FAIL ' + m)
sys.exit(1 if fails else 0)
