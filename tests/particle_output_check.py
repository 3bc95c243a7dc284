#!/usr/bin/env python3
"""granflow run --trajectory and --snapshot-png, read back independently.

- extended XYZ: frame count and steps from --every and the window, the comment
  line (Lattice, the Properties OVITO reads, Time = Step x dt), the last frame
  equal to --dump's particles, and a round trip: the last frame written as the
  particle CSV that placement = file reads, run for zero steps and dumped, gives
  the same positions to the bit;
- VTK: each legacy POLYDATA file's points, vertices and point arrays against its
  declared count, and its points equal to the XYZ frame of the same step; the
  same for the XML series (.vtp, read with xml.etree) and its .pvd collection
  (a file a frame, timestep = Step x dt);
- PNG: decoded with zlib (every PNG filter type), the picture's size, the
  container's walls, and the two-colour tag at the start of driving: the left
  half's colour left of the middle, the right half's right of it, in equal parts;
- watching the run changes none of its figures (the same bits).

usage: particle_output_check.py GRANFLOW SCRATCH_DIR"""
import json, os, re, shutil, struct, subprocess, sys, zlib
import xml.etree.ElementTree as ET

gf, scratch = sys.argv[1], os.path.abspath(sys.argv[2])
here = os.path.dirname(os.path.abspath(__file__))
smoke = os.path.join(here, '..', 'tools', 'scenes', 'smoke-200.ini')
shutil.rmtree(scratch, ignore_errors=True)
os.makedirs(scratch)
fails = []
DT = 1.4e-4
PROPS = 'Properties=species:S:1:pos:R:3:velo:R:3:spin:R:1:radius:R:1'


def check(name, cond, *detail):
    print(('ok   ' if cond else 'FAIL ') + name)
    if not cond:
        fails.append(name)
        for d in detail:
            print('     ' + str(d)[:2000])


def run(*args):
    p = subprocess.run([gf, 'run'] + list(args) + ['--quiet'], capture_output=True, text=True)
    if p.returncode:
        print(p.stderr)
        sys.exit('granflow run %s: exit %d' % (' '.join(args), p.returncode))
    return json.loads(p.stdout.strip().splitlines()[-1])


def read_xyz(path):
    frames, lines, i = [], open(path).read().splitlines(), 0
    while i < len(lines):
        n = int(lines[i])
        comment = lines[i + 1]
        rows = [l.split() for l in lines[i + 2:i + 2 + n]]
        frames.append((comment, rows))
        i += 2 + n
    return frames


def kv(comment):
    return dict(re.findall(r'(\w+)=("[^"]*"|\S+)', comment))


def read_csv(path):
    rows = open(path).read().splitlines()
    assert rows[0] == 'x,y,vx,vy,w,d'
    return [[float(v) for v in r.split(',')] for r in rows[1:]]


# --- XYZ over a whole run: the last frame is the final state -------------
cyc1 = ['--set', 'run.cycles=1']
plain = run(smoke, *cyc1)
total = plain['steps']                 # settling and one driven cycle
every = total // 2 if total % 2 == 0 else total
xyz = os.path.join(scratch, 't.xyz')
dump = os.path.join(scratch, 'final.csv')
watched = run(smoke, *cyc1, '--trajectory', xyz, '--every', str(every), '--dump', dump,
              '--snapshot-png', os.path.join(scratch, 'speed'), '--snapshot-phases', '0.3')
frames = read_xyz(xyz)
want = list(range(0, total + 1, every))
steps = [int(kv(c)['Step']) for c, _ in frames]
check('XYZ frames at the multiples of --every %d: %s' % (every, steps), steps == want, want)
ok = all(len(r) == 200 and all(len(x) == 9 and x[0] == 'A' for x in r) for _, r in frames)
check('XYZ: 200 rows of species x y z vx vy vz spin radius per frame', ok)
c0 = kv(frames[0][0])
check('XYZ comment: Lattice of the container, the Properties OVITO reads',
      c0.get('Lattice') == '"20 0 0 0 %s 0 0 0 1"' % c0['Lattice'].split()[4] and PROPS in frames[0][0], frames[0][0])
check('XYZ: Time = Step x dt', all(abs(float(kv(c)['Time']) - int(kv(c)['Step']) * DT) < 1e-6 * (1 + int(kv(c)['Step']) * DT)
                                   for c, _ in frames))
d = read_csv(dump)
last = frames[-1][1]
same_pos = all(float(a[1]) == b[0] and float(a[2]) == b[1] for a, b in zip(last, d))
close = all(abs(float(a[4]) - b[2]) <= 1e-6 * (1 + abs(b[2])) and abs(float(a[5]) - b[3]) <= 1e-6 * (1 + abs(b[3])) and
            abs(float(a[7]) - b[4]) <= 1e-6 * (1 + abs(b[4])) and abs(2 * float(a[8]) - b[5]) <= 1e-6 for a, b in zip(last, d))
check('XYZ last frame = --dump: positions to the bit, velocities, spins and diameters to 1e-6', same_pos and close)
keys = [k for k in plain if not re.search(r'(_s|_per_s|_s_per_cycle)$', k)]
check('trajectory and snapshots change no figure of the run',
      all(plain[k] == watched[k] for k in keys) and watched['trajectory_frames'] == len(want), [(k, plain[k], watched.get(k)) for k in keys if plain[k] != watched.get(k)])

# round trip: the last frame as a placement = file CSV, zero steps, dumped again
csv = os.path.join(scratch, 'from_xyz.csv')
with open(csv, 'w') as f:
    f.write('x,y,vx,vy,w,d\n')
    for r in last:
        f.write('%s,%s,%s,%s,%s,%.9g\n' % (r[1], r[2], r[4], r[5], r[7], 2 * float(r[8])))
scene = open(smoke).read()
scene = re.sub(r'placement = lattice', 'placement = file\nfile = from_xyz.csv', scene)
scene = re.sub(r'\nlattice_(spacing|jitter) = [^\n]*', '', scene)
sp = os.path.join(scratch, 'from_xyz.ini')
open(sp, 'w').write(scene)
again = os.path.join(scratch, 'again.csv')
run(sp, '--set', 'run.settle_time=0', '--set', 'run.cycles=0', '--dump', again)
a = read_csv(again)
check('XYZ -> placement = file -> dump: the same positions to the bit',
      len(a) == 200 and all(float(r[1]) == q[0] and float(r[2]) == q[1] for r, q in zip(last, a)))

# --- a window --------------------------------------------------------------
xw = os.path.join(scratch, 'w.xyz')
run(smoke, *cyc1, '--trajectory', xw, '--every', '1000', '--from', '3', '--to', '6')
ws = [int(kv(c)['Step']) for c, _ in read_xyz(xw)]
want = [s for s in range(0, total + 1, 1000) if 3 / DT - 1e-6 <= s <= 6 / DT + 1e-6]
check('XYZ window --from 3 --to 6, --every 1000: %d frames, steps %d .. %d' % (len(ws), ws[0], ws[-1]), ws == want, want)

# --- VTK series --------------------------------------------------------------
vt = os.path.join(scratch, 'v.vtk')
run(smoke, *cyc1, '--trajectory', vt, '--every', str(every))
for k, (comment, rows) in enumerate(frames):
    p = os.path.join(scratch, 'v_%06d.vtk' % k)
    try:
        t = open(p).read().split('\n')
        assert t[0].startswith('# vtk DataFile') and t[2] == 'ASCII' and t[3] == 'DATASET POLYDATA'
        i = t.index('POINTS 200 float')
        pts = [list(map(float, l.split())) for l in t[i + 1:i + 201]]
        assert t[i + 201] == 'VERTICES 200 400' and all(t[i + 202 + j] == '1 %d' % j for j in range(200))
        j = t.index('POINT_DATA 200')
        r = t.index('SCALARS radius float 1')
        s = t.index('SCALARS spin float 1')
        v = t.index('VECTORS velocity float')
        assert j < r < s < v and s - r - 2 == 200 and v - s - 2 == 200
        assert len([l for l in t[v + 1:] if l.strip()]) == 200
        assert all(q[0] == float(x[1]) and q[1] == float(x[2]) for q, x in zip(pts, rows)), 'points differ from the XYZ'
        check('%s: POINTS, VERTICES, radius, spin, velocity of 200; points = the XYZ frame' % os.path.basename(p), True)
    except Exception as e:  # noqa: BLE001
        check(os.path.basename(p), False, repr(e))


vp = os.path.join(scratch, 'x.vtp')
run(smoke, *cyc1, '--trajectory', vp, '--every', str(every))
try:
    pvd = ET.parse(os.path.join(scratch, 'x.pvd')).getroot()
    ds = pvd.find('Collection').findall('DataSet')
    assert [d.get('file') for d in ds] == ['x_%06d.vtp' % k for k in range(len(frames))], 'pvd files'
    assert all(abs(float(d.get('timestep')) - st * DT) < 1e-6 * (1 + st * DT) for d, st in zip(ds, steps)), 'pvd times'
    for k, (comment, rows) in enumerate(frames):
        piece = ET.parse(os.path.join(scratch, ds[k].get('file'))).getroot().find('PolyData/Piece')
        assert piece.get('NumberOfPoints') == '200' and piece.get('NumberOfVerts') == '200'
        arr = {a.get('Name'): a.text.split() for a in piece.find('PointData')}
        assert len(arr['radius']) == 200 and len(arr['spin']) == 200 and len(arr['velocity']) == 600
        pts = piece.find('Points/DataArray').text.split()
        assert len(pts) == 600 and all(float(pts[3 * j]) == float(x[1]) and float(pts[3 * j + 1]) == float(x[2])
                                       for j, x in enumerate(rows)), 'points differ from the XYZ'
        verts = {a.get('Name'): list(map(int, a.text.split())) for a in piece.find('Verts')}
        assert verts['connectivity'] == list(range(200)) and verts['offsets'] == list(range(1, 201))
    check('x.pvd lists %d .vtp frames with their times; each: 200 points = the XYZ frame, radius, spin, velocity, '
          'one vertex a point' % len(ds), True)
except Exception as e:  # noqa: BLE001
    check('VTP series and its .pvd', False, repr(e))


# --- PNG ----------------------------------------------------------------------
def png(path):
    b = open(path, 'rb').read()
    assert b[:8] == b'\x89PNG\r\n\x1a\n'
    i, idat, text = 8, b'', {}
    while i < len(b):
        n, = struct.unpack('>I', b[i:i + 4])
        typ, c = b[i + 4:i + 8], b[i + 8:i + 8 + n]
        if typ == b'IHDR':
            w, h, depth, ctype = struct.unpack('>IIBB', c[:10])
            assert depth == 8 and ctype == 2
        elif typ == b'IDAT':
            idat += c
        elif typ == b'tEXt':
            k, v = c.split(b'\0', 1)
            text[k.decode('latin-1')] = v.decode('latin-1')
        i += 12 + n
    raw, bpp, stride = zlib.decompress(idat), 3, 3 * w
    out, prev = [], bytearray(stride)
    for y in range(h):
        f, row = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for x in range(stride):
            a = row[x - bpp] if x >= bpp else 0
            up, ul = prev[x], (prev[x - bpp] if x >= bpp else 0)
            if f == 1: row[x] = (row[x] + a) & 255
            elif f == 2: row[x] = (row[x] + up) & 255
            elif f == 3: row[x] = (row[x] + (a + up) // 2) & 255
            elif f == 4:
                pp = a + up - ul
                pa, pb, pc = abs(pp - a), abs(pp - up), abs(pp - ul)
                row[x] = (row[x] + (a if pa <= pb and pa <= pc else up if pb <= pc else ul)) & 255
        out.append(bytes(row))
        prev = row
    return w, h, out, text


tag = os.path.join(scratch, 'tag')
run(smoke, *cyc1, '--snapshot-png', tag, '--snapshot-cycles', '1', '--snapshot-phases', '0,0.5',
    '--snapshot-colour', 'tag', '--snapshot-width', '400')
names = sorted(os.listdir(tag))
check('tag snapshots: one file a phase %s' % names, names == ['snap_c0001_p0000.png', 'snap_c0001_p0500.png'])
W, H, full, text = png(os.path.join(tag, 'snap_c0001_p0000.png'))
# the scene: the data area of the picture (granflow:area), --snapshot-width
# pixels wide, inside margins with the title, the axes and the legend
ax, ay, w, h = map(int, text.get('granflow:area', '0 0 0 0').split())
rows = [r[3 * ax:3 * (ax + w)] for r in full[ay:ay + h]]
pad = 0.04 * 20 + 1.2                 # the view: the container with a margin, cells of width / (20 + 2 pad)
sx = 400 / (20 + 2 * pad)
check('picture: the scene 400 wide, %d high, at (%d, %d) in %dx%d with a title %r' % (h, ax, ay, W, H, text.get('Title')),
      w == 400 and h > 100 and ax >= 50 and ay >= 40 and W > ax + w + 100 and H > ay + h + 30 and
      text.get('Title') == 'smoke-200: cycle 1, phase 0.000')
orange, blue = [], []
for y, r in enumerate(rows):
    for x in range(w):
        px = r[3 * x:3 * x + 3]
        if px == b'\xeb\x7d\x1e': orange.append(x)
        elif px == b'\x28\x69\xc8': blue.append(x)
mid = (pad + 10) * sx
check('tag at the start of driving: left half (%d px, mean x %.0f) left of the middle %.0f, right half (%d px, mean x %.0f) right of it'
      % (len(orange), sum(orange) / max(1, len(orange)), mid, len(blue), sum(blue) / max(1, len(blue))),
      orange and blue and max(orange) < mid + sx and min(blue) > mid - sx and 0.8 < len(orange) / len(blue) < 1.25)
# the legend beside the scene: a swatch of each colour and its name
right = [r[3 * (ax + w):] for r in full]
ink = sum(r.count(b'\x19\x19\x1e') for r in right)
check('the tag legend right of the scene: both swatches and %d ink pixels of names' % ink,
      any(b'\xeb\x7d\x1e' in r for r in right) and any(b'\x28\x69\xc8' in r for r in right) and ink > 200)
wall = int(pad * sx) - 1
dark = sum(1 for r in rows if r[3 * wall:3 * wall + 3] == b'\x1e\x1e\x1e')
check('the left wall drawn at x = %d px (%d dark pixels down the column)' % (wall, dark), dark > h // 3)
ws_, hs_, srows, stext = png(os.path.join(scratch, 'speed', 'snap_c0001_p0300.png'))
sa = list(map(int, stext.get('granflow:area', '0 0 0 0').split()))
bar = stext.get('granflow:colorbar', '').split()
ends = ()
if len(bar) == 6:
    bx, by, bw, bh = map(int, bar[:4])
    ends = (srows[by][3 * (bx + bw // 2):3 * (bx + bw // 2) + 3], srows[by + bh - 1][3 * (bx + bw // 2):3 * (bx + bw // 2) + 3])
# the speed colours: dark violet (at rest) to pale yellow (a quarter of the floor's peak speed A 2 pi / T)
check('speed snapshot decodes (%dx%d, scene %r), its colour bar from dark violet %r (0) to pale yellow %r (%s)'
      % (ws_, hs_, sa, ends[1] if ends else None, ends[0] if ends else None, bar[5] if len(bar) == 6 else None),
      sa[2] == 800 and ws_ > 800 and len(bar) == 6 and float(bar[4]) == 0.0 and float(bar[5]) > 0.0 and
      ends == (bytes((250, 240, 150)), bytes((20, 12, 60))))

print('%d failed' % len(fails))
sys.exit(1 if fails else 0)
