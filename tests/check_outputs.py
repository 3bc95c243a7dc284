#!/usr/bin/env python3
"""Reads back what `granflow run --out` writes with independent decoders:
every PNG through Python's zlib and CRC-32 (chunk CRCs, the zlib stream, the
size of the decoded image), the CSV tables' columns and row counts, each VTK
file's arrays against its declared cell count, and summary.json as JSON.

usage: check_outputs.py GRANFLOW SCRATCH_DIR"""
import glob, json, os, shutil, struct, subprocess, sys, zlib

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

# the particles' own mixing indices, one row per cycle from the start of driving
pm = open(os.path.join(out, 'particle_mixing.csv')).read().splitlines()
if pm[0] != 'cycle,lacey_lr,lacey_tb' or any(not (-0.5 < float(l.split(',')[1]) < 1.5) for l in pm[1:]):
    fails.append('particle_mixing.csv: header %r or Lacey out of range' % pm[0])
else:
    print('ok   particle_mixing.csv: %d rows' % (len(pm) - 1))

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
