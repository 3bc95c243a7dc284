#!/usr/bin/python3
"""An experiment on the mixing estimate (bench/results/mixing_validation,
fourth results): tracers moved by the grains' own displacement maps.

usage: mixing_cycle_maps.py TRAJ.xyz SETTING_DIR T0 PERIOD NCYC [L=1] [mode=random|seq] [H=120] [NT=20000] [seed=1]

TRAJ.xyz is `granflow run SCENE --trajectory TRAJ.xyz --every 1000 --from
T0-0.1` of a short run (NCYC driven cycles from time T0, the settling
time). The grains' positions at the cycle starts give, cell by cell (cells
of 1 x 1), the mean displacement over L cycles of the grains that start
there (empty cells take their neighbours' mean). Tracers start on the
grains' own start positions (jittered by 0.4), coloured by halves; each hop
moves them by one such map read bilinearly, drawn at random (mode=random) or
in turn (mode=seq). The Lacey curves (sample cells of 2.5) are compared with
the mean of SETTING_DIR/grains-*/particle_mixing.csv (bench/validate_mixing.py
keeps those): one line, the rms difference and the cycles to 0.9, left/right
then bottom/top. Needs numpy (Debian: python3-numpy).
"""
import numpy as np, sys, glob, csv
xyz, sd, T0, PER, NC = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5])
opts = dict(a.split('=') for a in sys.argv[6:])
H = int(opts.get('H', 120)); NT = int(opts.get('NT', 20000)); smooth = float(opts.get('smooth', 0))
rng = np.random.default_rng(int(opts.get('seed', 1)))
want = [T0 + PER * k for k in range(NC + 1)]
frames = {}; times = []
with open(xyz) as f:
    while True:
        l = f.readline()
        if not l: break
        n = int(l); hdr = f.readline()
        t = float(hdr.split('Time=')[1].split()[0])
        W = float(hdr.split('Lattice="')[1].split()[0]); Hc = float(hdr.split('Lattice="')[1].split()[4])
        best = min(range(len(want)), key=lambda k: abs(want[k] - t))
        if abs(want[best] - t) < 0.11 and (best not in frames or abs(want[best]-t) < frames[best][0]):
            a = np.loadtxt([f.readline() for _ in range(n)], usecols=(1, 2))
            frames[best] = (abs(want[best]-t), a)
        else:
            for _ in range(n): f.readline()
P = [frames[k][1] for k in range(NC + 1)]
nx, ny = int(W), int(Hc)
# per cycle displacement maps on the cells (cell 1 x 1)
LW = int(opts.get('L', 1))
maps = []
for k in range(NC + 1 - LW):
    d = P[k + LW] - P[k]
    ix = np.clip(P[k][:, 0].astype(int), 0, nx - 1); iy = np.clip(P[k][:, 1].astype(int), 0, ny - 1)
    s = np.zeros((ny, nx, 2)); c = np.zeros((ny, nx))
    np.add.at(s, (iy, ix), d); np.add.at(c, (iy, ix), 1)
    m = np.where(c[..., None] > 0, s / np.maximum(c, 1)[..., None], 0)
    # fill empty cells by neighbours, layer by layer
    filled = c > 0
    for _ in range(nx + ny):
        if filled.all(): break
        acc = np.zeros_like(m); cnt = np.zeros((ny, nx))
        for dy, dx in ((0, 1), (0, -1), (1, 0), (-1, 0)):
            sh = np.roll(np.roll(m * filled[..., None], dy, 0), dx, 1); fc = np.roll(np.roll(filled, dy, 0), dx, 1)
            if dy == 1: sh[0] = 0; fc[0] = False
            if dy == -1: sh[-1] = 0; fc[-1] = False
            if dx == 1: sh[:, 0] = 0; fc[:, 0] = False
            if dx == -1: sh[:, -1] = 0; fc[:, -1] = False
            acc += sh; cnt += fc
        new = (~filled) & (cnt > 0)
        m[new] = acc[new] / cnt[new][:, None]; filled = filled | new
    maps.append(m)
maps = np.array(maps)
if smooth > 0:
    # average each map with the mean map: m = mean + (m - mean) * smooth
    mean = maps.mean(0); maps = mean + (maps - mean) * smooth
def interp(m, x, y):
    gx = np.clip(x - 0.5, 0, nx - 1.0001); gy = np.clip(y - 0.5, 0, ny - 1.0001)
    i = gx.astype(int); j = gy.astype(int); fx = gx - i; fy = gy - j
    return ((1 - fx) * (1 - fy))[:, None] * m[j, i] + (fx * (1 - fy))[:, None] * m[j, i + 1] + ((1 - fx) * fy)[:, None] * m[j + 1, i] + (fx * fy)[:, None] * m[j + 1, i + 1]
# tracers: the grains' start positions with a jitter
idx = rng.integers(0, len(P[0]), NT)
x = P[0][idx, 0] + rng.uniform(-0.4, 0.4, NT); y = P[0][idx, 1] + rng.uniform(-0.4, 0.4, NT)
x = np.clip(x, 0.01, W - 0.01); y = np.clip(y, 0.01, Hc - 0.01)
clr = x < W / 2; ctb = y < np.median(P[0][:, 1])
S = 2.5 * float(opts.get('dmean', 1.0))
def lacey(x, y, col):
    a = np.minimum((x / S).astype(int), int(np.ceil(W / S)) - 1); b = (y / S).astype(int)
    key = b * 1000 + a
    u, inv = np.unique(key, return_inverse=True)
    n = np.bincount(inv); n1 = np.bincount(inv, weights=col.astype(float))
    p = col.mean(); N = len(x); K = len(u)
    s2 = ((n1 / n - p) ** 2 * n).sum() / N; s0 = p * (1 - p); sr = s0 * K / N
    return (s0 - s2) / (s0 - sr)
L = [(lacey(x, y, clr), lacey(x, y, ctb))]
mode = opts.get('mode', 'random')
hist = [(x.copy(), y.copy())]
c = 0
while c < H:
    j = rng.integers(0, len(maps)) if mode == 'random' else (c // LW) % len(maps)
    d = interp(maps[j], x, y)
    x0, y0 = x, y
    x = x + d[:, 0]; y = y + d[:, 1]
    x = np.where(x < 0, -x, x); x = np.where(x > W, 2 * W - x, x); y = np.abs(y)
    x = np.clip(x, 0.01, W - 0.01); y = np.clip(y, 0.01, Hc - 0.01)
    for q in range(1, LW + 1):
        if c + q > H: break
        if q == LW: L.append((lacey(x, y, clr), lacey(x, y, ctb)))
        else:
            # between hops: the straight line (a stand-in for the curve's shape)
            f = q / LW; L.append((lacey(x0 + f * (x - x0), y0 + f * (y - y0), clr), lacey(x0 + f * (x - x0), y0 + f * (y - y0), ctb)))
    c += LW
gs = [list(csv.DictReader(open(f))) for f in sorted(glob.glob(sd + '/grains-*/particle_mixing.csv'))]
def c09(v):
    for i, q in enumerate(v):
        if q >= 0.9: return i
out = []
for k, nm in ((0, 'lacey_lr'), (1, 'lacey_tb')):
    n = min(H + 1, min(len(g) for g in gs))
    mean = np.array([np.mean([float(g[i][nm]) for g in gs]) for i in range(n)])
    e = np.array([l[k] for l in L[:n]])
    gc = [c09([float(g[i][nm]) for i in range(n)]) for g in gs]
    out.append('%s rms %.3f est09 %s grains09 %s end %.2f/%.2f | c10 %.2f/%.2f c30 %.2f/%.2f' % (nm[-2:].upper(), np.sqrt(((e - mean) ** 2).mean()), c09(e), gc, e[-1], mean[-1], e[10], mean[10], e[30], mean[30]))
print(sd.split('/')[-1].ljust(16), ' || '.join(out))
