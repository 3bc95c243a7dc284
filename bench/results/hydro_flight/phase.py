import csv, sys, collections
# phase.py PARTICLE_FIELDS.csv MODEL_FIELDS.csv...: per phase frame (every 4th), the bed's centre of
# mass, its mean vy, the bottom row's phi and (particles) the mean stress of the interior
# (phi > 0.5, 5 < y < 20); the CSVs from --csv (granflow merge/hydro --out DIR --csv).
def load(p):
    F = collections.defaultdict(list)
    with open(p) as f:
        r = csv.DictReader(f)
        for row in r:
            F[int(row['frame'])].append(row)
    return F
def summary(F, has_s):
    out = []
    for fr in sorted(F):
        m = my = mv = mb = 0.0; nb = 0; P = 0.0; nP = 0
        for row in F[fr]:
            phi = float(row['phi']); y = float(row['y'])
            m += phi; my += phi * y; mv += phi * float(row['vy'])
            if int(row['iy']) == 0: mb += phi; nb += 1
            if has_s and phi > 0.5 and 5 < y < 20:
                P += 0.5 * (float(row['sxx']) + float(row['syy'])); nP += 1
        out.append((fr, my / m, mv / m, mb / max(nb, 1), P / max(nP, 1)))
    return out
a = summary(load(sys.argv[1]), True)
bs = [summary(load(p), False) for p in sys.argv[2:]]
print('frame  part:com  vy   phi_bot  P    | models com vy phi_bot')
for i in range(0, len(a), 4):
    s = '%3d  %6.2f %6.3f %5.3f %6.2f |' % a[i]
    for b in bs: s += ' %6.2f %6.3f %5.3f |' % b[i][1:4]
    print(s)
