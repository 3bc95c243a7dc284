#!/usr/bin/env python3
"""The grains' collective motion, from a trajectory written once a cycle.

usage: collective_motion.py TRAJ.xyz SETTLE_STEPS WIDTH

TRAJ.xyz: `granflow run SCENE --trajectory TRAJ.xyz --every N` with N the
steps of a cycle (period / dt, rounded), so that every frame is at the same
phase; frames before SETTLE_STEPS (the settling) are left out. Positions are
taken in the container's frame (less wall_x, wall_y).

Prints, over the driven frames:
  slosh     A_n, the projection of each grain's displacement over cycle n
            less the mean displacement of its start cell (1 x 1), on
            sin(pi x / W): its rms, how much of the residual it holds
            against independent grains (coherence 1), and its
            autocorrelation by lag (alternating signs: the bed sloshes with
            twice the period; their decay: its phase slips)
  spread    the mean square residual per component about the mean of the
            start block (2 x 2) over L = 1 .. 32 cycles, and by L
  corr      the correlation of two grains' residuals over 2 cycles by their
            distance at the start (sampled pairs)
Exit 0, 2 on bad arguments.
"""
import math, random, sys

if len(sys.argv) != 4:
    sys.stdout.write(__doc__)
    sys.exit(2)
path, settle, W = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
frames = []
with open(path) as f:
    while True:
        line = f.readline()
        if not line:
            break
        n = int(line)
        com = f.readline()
        step = int(com.split('Step=')[1].split()[0])
        wx = float(com.split('wall_x=')[1].split()[0])
        wy = float(com.split('wall_y=')[1].split()[0])
        xs, ys = [], []
        for _ in range(n):
            p = f.readline().split()
            xs.append(float(p[1]) - wx)
            ys.append(float(p[2]) - wy)
        if step >= settle:
            frames.append((xs, ys))
N, n = len(frames), len(frames[0][0])
print('%d frames, %d grains' % (N, n))


def cell_means(L, size):
    acc = {}
    for k in range(N - L):
        (xa, ya), (xb, yb) = frames[k], frames[k + L]
        for i in range(n):
            a = acc.setdefault((int(xa[i] / size), int(ya[i] / size)), [0, 0.0, 0.0, 0.0, 0.0])
            dx, dy = xb[i] - xa[i], yb[i] - ya[i]
            a[0] += 1; a[1] += dx; a[2] += dy; a[3] += dx * dx; a[4] += dy * dy
    return acc


def acf(v, L):
    m = sum(v) / len(v)
    var = sum((x - m) ** 2 for x in v) / len(v)
    if L == 0:
        return var
    return sum((v[j] - m) * (v[j + L] - m) for j in range(len(v) - L)) / (len(v) - L) / var


acc = cell_means(1, 1.0)
A, rr, cnt, den = [], 0.0, 0, 0.0
for k in range(N - 1):
    (xa, ya), xb = frames[k], frames[k + 1][0]
    num = den = 0.0
    for i in range(n):
        a = acc[(int(xa[i]), int(ya[i]))]
        r = xb[i] - xa[i] - a[1] / a[0]
        s = math.sin(math.pi * xa[i] / W)
        num += r * s; den += s * s; rr += r * r; cnt += 1
    A.append(num / den)
print('slosh: A rms %.3f, residual x rms %.3f, coherence %.0f (independent grains: 1)' %
      (math.sqrt(acf(A, 0)), math.sqrt(rr / cnt), acf(A, 0) * den / (rr / cnt)))
print('slosh: autocorrelation at lags 1..8: ' + ' '.join('%+.2f' % acf(A, L) for L in range(1, 9)))
for L in (1, 2, 4, 8, 16, 32):
    if L >= N:
        break
    a = cell_means(L, 2.0)
    v = m = 0.0
    for c in a.values():
        if c[0] < 2:
            continue
        v += c[3] - c[1] ** 2 / c[0] + c[4] - c[2] ** 2 / c[0]
        m += c[0]
    print('spread: L %2d  mean square per component %8.3f  by L %6.3f' % (L, 0.5 * v / m, 0.5 * v / m / L))
a2 = cell_means(2, 2.0)
random.seed(1)
bins = {}
for k in range(0, N - 2, 3):
    (xa, ya), (xb, yb) = frames[k], frames[k + 2]
    r = []
    for i in range(n):
        c = a2[(int(xa[i] / 2), int(ya[i] / 2))]
        r.append((xb[i] - xa[i] - c[1] / c[0], yb[i] - ya[i] - c[2] / c[0]))
    for _ in range(20000):
        i, j = random.randrange(n), random.randrange(n)
        if i == j:
            continue
        d = math.hypot(xa[i] - xa[j], ya[i] - ya[j])
        b = bins.setdefault(int(d / 2.5), [0, 0.0, 0.0, 0.0])
        b[0] += 1; b[1] += r[i][0] * r[j][0] + r[i][1] * r[j][1]; b[2] += r[i][0] ** 2 + r[i][1] ** 2
        b[3] += r[j][0] ** 2 + r[j][1] ** 2
for k in sorted(bins):
    if k * 2.5 > 30 or bins[k][0] < 100:
        continue
    b = bins[k]
    print('corr: distance %4.1f-%4.1f  %+.3f' % (2.5 * k, 2.5 * k + 2.5, b[1] / math.sqrt(b[2] * b[3])))
