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
scene = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'tools', 'scenes', 'smoke-200.ini')
out = os.path.join(scratch, 'outputs')
shutil.rmtree(out, ignore_errors=True)
subprocess.run([gf, 'run', scene, '--quiet', '--csv', '--vtk', '--out', out], check=True, stdout=subprocess.DEVNULL)
fails = []

def png(path, full=False):
    """the size (and with full: the tEXt entries and the RGB rows) of a PNG"""
    d = open(path, 'rb').read()
    assert d[:8] == b'\x89PNG\r\n\x1a\n', 'signature'
    i, idat, dims, text = 8, b'', None, {}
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
        elif t == b'tEXt':
            k, v = c.split(b'\0', 1)
            text[k.decode('latin-1')] = v.decode('latin-1')
        i += 12 + n
    w, h, ch = dims
    raw = zlib.decompress(idat)
    assert len(raw) == (w * ch + 1) * h, 'decoded %d bytes, expected %d' % (len(raw), (w * ch + 1) * h)
    if not full:
        return w, h
    assert ch == 3 and all(raw[y * (3 * w + 1)] == 0 for y in range(h)), 'RGB rows of filter 0 (the writer\'s)'
    rows = [raw[y * (3 * w + 1) + 1:(y + 1) * (3 * w + 1)] for y in range(h)]
    return w, h, text, rows

INK = bytes((25, 25, 30))

def pixel(rows, x, y):
    return tuple(rows[y][3 * x:3 * x + 3])

def labelled(name, path, want_area=None, bar=None):
    """A picture a person can read: a title (the Title entry and its ink at the
    top), the data area (granflow:area or granflow:tile) inside margins that
    hold the axes' labels, the frame around it, tick labels left of it and
    under it; want_area (w, h): the data area's size in pixels; bar: the
    colour bar's top and bottom colours (granflow:colorbar's ends), which its
    labels' values follow. Returns the text entries and rows."""
    w, h, text, rows = png(path, True)
    assert text.get('Title'), 'no title'
    top_ink = sum(rows[y].count(INK) for y in range(6, 26))
    assert top_ink > 40 * len(text['Title']) // 4, 'the title is not drawn (%d ink pixels)' % top_ink
    ax, ay, aw, ah = map(int, (text.get('granflow:area') or text['granflow:tile']).split())
    if want_area:
        assert (aw, ah) == tuple(want_area), 'data area %dx%d, want %dx%d' % (aw, ah, want_area[0], want_area[1])
    assert ax >= 50 and ay >= 40 and w >= ax + aw + 16 and h >= ay + ah + 30, \
        'margins: area %dx%d at (%d, %d) in %dx%d' % (aw, ah, ax, ay, w, h)
    assert all(pixel(rows, x, ay - 1) == tuple(INK) for x in range(ax - 1, ax + aw + 1)), 'no frame over the area'
    assert sum(rows[y][3 * (ax - 48):3 * (ax - 6)].count(INK) for y in range(ay, ay + ah)) > 20, 'no y tick labels'
    below = ay + ah   # x tick labels: under the area, or under the lowest row of panels
    if 'granflow:panels' in text:
        ncol, nrow, pitch_x, pitch_y = map(int, text['granflow:panels'].split())
        below += (nrow - 1) * pitch_y
    assert sum(rows[y][3 * ax:3 * (ax + aw)].count(INK) for y in range(below + 6, below + 16)) > 20, \
        'no x tick labels'
    if bar:
        bx, by, bw, bh, lo, hi = text['granflow:colorbar'].split()
        bx, by, bw, bh = int(bx), int(by), int(bw), int(bh)
        assert pixel(rows, bx + bw // 2, by) == bar[0] and pixel(rows, bx + bw // 2, by + bh - 1) == bar[1], \
            'colour bar ends %r %r, want %r %r' % (pixel(rows, bx + bw // 2, by), pixel(rows, bx + bw // 2, by + bh - 1),
                                                   bar[0], bar[1])
        for yy in (by, by + bh - 1):
            assert sum(rows[y][3 * (bx + bw + 5):3 * (bx + bw + 45)].count(INK) for y in range(yy - 4, yy + 6)) > 6, \
                'colour bar without a value at y = %d' % yy
    print('ok   %s: %dx%d, titled %r, data %dx%d at (%d, %d)%s' % (name, w, h, text['Title'], aw, ah, ax, ay,
                                                                   ', colour bar' if bar else ''))
    return text, rows

for p in sorted(glob.glob(os.path.join(out, '*.png'))):
    try:
        w, h = png(p)
        print('ok   %s %dx%d' % (os.path.basename(p), w, h))
    except Exception as e:
        fails.append('%s: %s' % (p, e))

meta = json.load(open(os.path.join(out, 'summary.json')))
f = meta['fields']
pj = json.load(open(os.path.join(out, 'pictures.json')))
S = min(12, max(3, -(-100 // f['nx'])))   # pixels a cell: tiles at least 100 wide
for q in ('vx', 'vy', 'T', 'phi'):
    try:
        text, rows = labelled('montage_%s.png' % q, os.path.join(out, 'montage_%s.png' % q),
                              (f['nx'] * S, pj['rows_shown'] * S), ((255, 255, 255), (0, 0, 0)))
        lo, hi = map(float, text['granflow:colorbar'].split()[4:])
        m = pj['montage_' + q]
        assert abs(lo - m['black']) <= 1e-4 * abs(hi) and abs(hi - m['white']) <= 1e-4 * abs(hi), \
            'colour bar %g .. %g, pictures.json %r' % (lo, hi, m)
        tiles, cols, px, py, s_ = map(int, text['granflow:tiles'].split())
        assert tiles == f['frames'] and s_ == S, 'tiles %d (frames %d), %d px a cell' % (tiles, f['frames'], s_)
        w_, h_ = len(rows[0]) // 3, len(rows)
        assert w_ >= 58 + cols * f['nx'] * S + 100 and h_ >= 60 + (tiles + cols - 1) // cols * pj['rows_shown'] * S, \
            'montage %dx%d too small for its tiles, axes and colour bar' % (w_, h_)
    except Exception as e:
        fails.append('montage_%s.png: %s' % (q, e))
try:
    labelled('velocity.png', os.path.join(out, 'velocity.png'), (f['nx'] * 12, pj['rows_shown'] * 12),
             ((255, 255, 255), (0, 0, 0)))
except Exception as e:
    fails.append('velocity.png: %s' % e)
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

# The tracers' start, predicted from fields.csv alone: they start at phase
# 0 (where the grains are coloured: a cycle's start), which lies halfway
# between the last frame's centre and the first's, so granflow mix seeds
# them (gf_mix_seed_density) in proportion to the mean phi of frames 0 and
# F - 1, counted where that mean reaches rho_min (stratified: cell k of the
# cumulative weight gets its share to within one tracer), uniformly inside
# each cell (include/granflow/mix.h), and mixing.csv's cycle 0 is before
# any step. Re-seeded here with the same counts and 60 sets of uniform
# positions (Python's generator): the top/bottom index at the median height
# has a mean and a spread over the positions (the cells the sample-cell
# edges and the median cut); the run's must lie within 5 of those standard
# deviations. (Tracers seeded with the wrong weights, or a wrong median,
# index or sample cell, move it by far more: 0.45 instead of 0.25 for the
# weights the projection's scratch overwrote.)
ntr, side = int(ms['tracers']), float(ms['sample_cell'])
nxf, nyf, frames = f['nx'], f['ny'], f['frames']
wts = [0.0] * (nxf * nyf)
for r in csv.DictReader(open(os.path.join(out, 'fields.csv'))):
    if int(r['frame']) in (0, frames - 1):
        wts[int(r['iy']) * nxf + int(r['ix'])] += 0.5 * float(r['phi']) * (2 if frames == 1 else 1)
wts = [v if v >= ms['rho_min'] else 0.0 for v in wts]
cum, tot = [], 0.0
for v in wts:
    tot += v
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
rows_shown = json.load(open(os.path.join(out, 'pictures.json')))['rows_shown']
try:
    labelled('mix bands.png', os.path.join(mixd, 'bands.png'), (f['nx'] * 8, rows_shown * 8))
    labelled('mix poincare.png', os.path.join(mixd, 'poincare.png'), (f['nx'] * 10, rows_shown * 10))
    # ftle.png: the classes of summary.json, regular in blues, chaotic in reds,
    # each drawn when it has seeds, and its legend's count
    text, rows = labelled('mix ftle.png', os.path.join(mixd, 'ftle.png'), (f['nx'] * 10, rows_shown * 10),
                          ((160, 15, 15), (25, 55, 160)))
    fl = text['granflow:ftle'].split()
    thr, nseeds, nchaos = float(fl[1]), int(fl[3]), int(fl[5])
    assert abs(thr - ms['ftle_threshold']) <= 1e-5 * thr and nseeds == ms['ftle_seeds'], (fl, ms['ftle_threshold'])
    assert (nchaos == 0) == (ms['unmixed_fraction'] == 1.0) and (nchaos == nseeds) == (ms['unmixed_fraction'] == 0.0)
    # the bar (0 .. 3 thr): blues below the threshold, reds from it up
    bx, by, bw, bh = map(int, text['granflow:colorbar'].split()[:4])
    for frac, want in ((0.05, 'blue'), (0.3, 'blue'), (0.36, 'red'), (0.6, 'red'), (0.95, 'red')):
        r, g, b = pixel(rows, bx + bw // 2, by + round((1 - frac) * (bh - 1)))
        got = 'red' if r > b + 60 and r > g + 40 else 'blue' if b > r + 60 else 'neither'
        assert got == want, 'ftle.png colour bar at %.2f of 3 x the threshold: %s (%d, %d, %d), want %s' % (
            frac, got, r, g, b, want)
    ax, ay, aw, ah = map(int, text['granflow:area'].split())
    px = [pixel(rows, x, y) for y in range(ay, ay + ah) for x in range(ax, ax + aw)]
    red = sum(1 for r, g, b in px if r > b + 60 and r > g + 40)
    blue = sum(1 for r, g, b in px if b > r + 60)
    assert (red > 0) == (nchaos > 0) and (blue > 0) == (nchaos < nseeds), \
        'ftle.png: %d red, %d blue pixels for %d chaotic seeds of %d' % (red, blue, nchaos, nseeds)
    print('ok   mix ftle.png: %d chaotic of %d seeds (unmixed fraction %.3f), %d red and %d blue pixels'
          % (nchaos, nseeds, ms['unmixed_fraction'], red, blue))
except Exception as e:
    fails.append('mix pictures: %s' % e)
try:
    import xml.dom.minidom
    xml.dom.minidom.parse(os.path.join(mixd, 'mixing.svg'))
    print('ok   mixing.svg parses')
except Exception as e:
    fails.append('mixing.svg: %s' % e)

for m in fails:
    print('FAIL ' + m)
sys.exit(1 if fails else 0)
