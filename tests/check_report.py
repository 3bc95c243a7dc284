#!/usr/bin/env python3
"""Runs `granflow report --quick --out SCRATCH/report` and reads back what it
wrote: report.html is well-formed enough to open offline (every inline <svg>
parses as XML, nothing is fetched: no script, no src or href to a network
address, no external style sheet), every figure file parses, report.csv has
its header, a row for every stage and only finite numbers, and stdout has a
line for every row; and the accuracy figures the quick run gives, against
what the numerics and the physics of each case allow (below, each with the
reason for its tolerance), not against the numbers of an earlier run.

usage: check_report.py GRANFLOW SCRATCH_DIR"""
import configparser, csv, math, os, re, shutil, subprocess, sys, xml.dom.minidom

gf, scratch = sys.argv[1], sys.argv[2]
out = os.path.join(scratch, 'report')
shutil.rmtree(out, ignore_errors=True)
run = subprocess.run([gf, 'report', '--quick', '--out', out], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                     text=True)
if run.returncode != 0:
    sys.exit('granflow report --quick failed (%d): %s' % (run.returncode, run.stderr[-2000:]))
fails = []

def check(ok, what):
    print('%s %s' % ('ok  ' if ok else 'FAIL', what))
    if not ok:
        fails.append(what)

page = open(os.path.join(out, 'report.html'), encoding='utf-8').read()
check(page.startswith('<!DOCTYPE html>') and page.rstrip().endswith('</html>'), 'report.html: a whole HTML document')
svgs = re.findall(r'<svg\b.*?</svg>', page, re.S)
check(len(svgs) >= 8, 'report.html: %d inline svg elements (at least 8)' % len(svgs))
for k, s in enumerate(svgs):
    try:
        xml.dom.minidom.parseString(s)
    except Exception as e:
        check(False, 'report.html: inline svg %d does not parse: %s' % (k, e))
check(not re.search(r'<script\b', page, re.I), 'report.html: no script')
check(not re.search(r'<link\b', page, re.I), 'report.html: no linked style sheet or resource')
ext = re.findall(r'''\b(?:src|href)\s*=\s*["']?\s*(?:[a-z][a-z0-9+.-]*:|//)''', page, re.I)
check(not ext, 'report.html: no src or href with a scheme or network address (%s)' % ', '.join(ext[:3]))
check(not re.search(r'url\(\s*["\']?(?:https?:|//)', page, re.I), 'report.html: no url() to the network')
for f in sorted(os.listdir(out)):
    if f.endswith('.svg'):
        try:
            xml.dom.minidom.parse(os.path.join(out, f))
            check(True, '%s parses' % f)
        except Exception as e:
            check(False, '%s: %s' % (f, e))

rows = list(csv.reader(open(os.path.join(out, 'report.csv'))))
check(rows and rows[0] == ['stage', 'case', 'param', 'value', 'error', 'seconds'], 'report.csv: header')
bad = []
for r in rows[1:]:
    if len(r) != 6:
        bad.append(','.join(r))
        continue
    for v in r[3:]:
        try:
            if not math.isfinite(float(v)):
                bad.append(','.join(r))
        except ValueError:
            bad.append(','.join(r))
check(not bad, 'report.csv: %d rows, every number finite (%s)' % (len(rows) - 1, '; '.join(bad[:3])))
stages = {r[0] for r in rows[1:]}
need = {'particles', 'fields', 'hydro', 'mixing', 'online', 'stability'}
check(need <= stages, 'report.csv: rows of every stage (missing: %s)' % ', '.join(sorted(need - stages)))
lines = [l for l in run.stdout.splitlines() if l.split()[:1] and l.split()[0] in need]
check(len(lines) == len(rows) - 1, 'stdout: a line per case (%d lines, %d rows)' % (len(lines), len(rows) - 1))

# ---- accuracy figures ------------------------------------------------------
# The CSV prints 6 significant digits: exact relations hold to 2e-5.
R = {(r[0], r[1], r[2]): tuple(float(v) for v in r[3:]) for r in rows[1:] if len(r) == 6}

def row(stage, case, param):
    if (stage, case, param) not in R:
        check(False, 'report.csv: no row %s,%s,%s' % (stage, case, param))
        return (math.nan, math.nan, math.nan)
    return R[(stage, case, param)]

def err(stage, case, param):
    return row(stage, case, param)[1]

def order(e_coarse, e_fine, ratio=2.0):
    """observed order of convergence between two settings ratio apart"""
    return math.log(e_coarse / e_fine) / math.log(ratio) if e_coarse > 0 and e_fine > 0 else math.nan

def slope(xs, ys):
    """least-squares slope of log y against log x"""
    lx, ly = [math.log(x) for x in xs], [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)

scenes = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'tools', 'scenes')
smoke = configparser.ConfigParser(inline_comment_prefixes=(';',))
smoke.read(os.path.join(scenes, 'smoke-200.ini'))
kn, gn = float(smoke['contact']['kn']), float(smoke['contact']['gamma_n'])
rho_a, dmin = float(smoke['particles']['areal_density']), float(smoke['particles']['diameter_min'])

# particles: the head-on collision of two diameter-1 disks (mass m, reduced
# mass m/2) is a damped oscillator: w0^2 = kn / m_eff, contact time
# t_c = pi / sqrt(w0^2 - gamma^2/4), e = exp(-gamma t_c / 2). The value
# column is dt = t_c / N.
m_eff = 0.5 * rho_a * math.pi / 4
w0 = math.sqrt(kn / m_eff)
tc = math.pi / math.sqrt(w0 * w0 - gn * gn / 4)
e = math.exp(-gn * tc / 2)
divs = (10, 20, 50, 100, 200)
dts = [row('particles', 'restitution_double', 'dt=tc/%d' % n)[0] for n in divs]
check(all(abs(dt * n / tc - 1) < 2e-5 for dt, n in zip(dts, divs)),
      'particles: dt = t_c/N with t_c = %.6g of the damped oscillator (e = %.5f): %s' % (tc, e, dts))
ed = [err('particles', 'restitution_double', 'dt=tc/%d' % n) for n in divs]
# Velocity Verlet is second order for a smooth force, but the contact's
# force jumps on and off between steps and its dashpot sees the half-step
# velocity: both are errors of one step of the dashpot, O(gamma dt), so the
# restitution converges at first order. Bound: at most a whole step of the
# dashpot's impulse at the start and at the end, |de| / e <= gamma dt
# (1 + e) / e, plus Verlet's (w0 dt)^2 / 4 in the oscillation.
bound = [gn * dt * (1 + e) / e + (w0 * dt) ** 2 / 4 for dt in dts]
check(all(x <= b for x, b in zip(ed, bound)),
      'particles: restitution of the double scheme %s within the one-step bound %s' % (
          ['%.3g' % x for x in ed], ['%.3g' % b for b in bound]))
# order over the finest halving: 1 (dashpot) to 2 (Verlet), and the O(dt^2)
# part still visible at t_c/100 pushes it above 1: [0.8, 2.2]
p_fine = order(ed[3], ed[4])
check(0.8 <= p_fine <= 2.2 and all(a > b for a, b in zip(ed, ed[1:])),
      'particles: restitution error falls with dt, order %.2f between t_c/100 and t_c/200 (first to second: [0.8, 2.2])'
      % p_fine)
# The float library runs the same scheme as the double reference; near x = 2
# its positions round to ulp(2) = 2^-22, and the overlap, a difference of two
# positions, peaks below v0 / w0 (v0 = 1): the force, and so e, is off by at
# most about 2 ulp(2) w0 / v0 relative (2.1e-4; the dashpot's velocities
# round far less). A different scheme or law in either differs at 1e-3 and more.
fd2 = [err('particles', 'float_vs_double_at_x2', 'dt=tc/%d' % n) for n in divs]
lim2 = 2 * 2.0 ** -22 * w0
check(max(fd2) <= lim2, 'particles: float library at x = 2 against the double scheme %s within 2 ulp(2) w0 = %.2g'
      % (['%.2g' % x for x in fd2], lim2))
# the energy balance (kinetic + elastic + dissipated) is as good as the
# scheme: the same one-step bound
eb = [err('particles', 'energy_balance', 'dt=tc/%d' % n) for n in divs]
check(all(x <= b for x, b in zip(eb, bound)), 'particles: energy balance %s within the one-step bound'
      % ['%.3g' % x for x in eb])
# mean_ke of one driven cycle at dt against t_c/200: the runs part by chaos,
# so they are two samples of the same statistic; the kinetic energy of 200
# disks fluctuates by about sqrt(2/N) = 0.1 of itself at an instant, and a
# cycle's mean by less: 0.1.
mk = [err('particles', 'mean_ke', 'dt=tc/%d' % n) for n in divs[:-1]]
check(max(mk) <= 0.1, 'particles: mean_ke within 0.1 of the t_c/200 run at every step %s' % ['%.3g' % x for x in mk])

# fields: the standard error of the mean of N samples of a cell is sigma /
# sqrt(N), and the report divides out the c4(N) bias of the sample standard
# deviation, so the mean over the bed falls as N^-1/2 for independent cycles
# (or realizations); it averages every disjoint block of N of the 8 cycles,
# since the cells of one block move together (from the first N cycles
# alone, a change of the particles' bits moved the velocity's exponent from
# -0.62 to -0.95, and -0.45 to -0.15 over realizations; with the blocks
# -0.56 and -0.48). The exponent from N = 2 to 8: the relative spread of a
# cell's s at N = 2 is sqrt(1 - c4^2) / c4 = 0.76, over some 50 independent
# bed cells 0.11, which makes 0.08 in the exponent over a factor 4 in N:
# -0.5 +- 0.25 is 3 of those (correlated cycles would make it shallower).
for case, unit in (('se_phi', 'cycles'), ('se_velocity', 'cycles'), ('se_phi_realizations', 'realizations'),
                   ('se_velocity_realizations', 'realizations')):
    ns = (2, 4, 8)
    sl = slope(ns, [err('fields', case, '%s=%d' % (unit, n)) for n in ns])
    check(-0.75 <= sl <= -0.25, 'fields: %s falls as N^%.2f (N^-0.5 +- 0.25)' % (case, sl))

# mixing: Lacey curves of N tracers against 8000: sampling noise, so the rms
# error falls as N^-1/2 (steeper towards 8000 for the tracers the reference
# shares). An rms over 13 cycles of two indices, correlated in time, is good
# to some 25 %: over 250 .. 4000 (a factor 16) the exponent to +-0.13, and
# [-1, -0.25] is -0.5 and 3 of those either side, allowing the steepening.
nt = (250, 1000, 4000)
et = [err('mixing', 'tracers', 'tracers=%d' % n) for n in nt]
sl = slope(nt, et)
check(-1.0 <= sl <= -0.25 and et[0] > et[-1], 'mixing: Lacey rms error %s falls as N^%.2f ([-1, -0.25])'
      % (['%.3g' % x for x in et], sl))
# the step: the default step's error (against 4 times as many steps, same
# tracers) must be far below the sampling error of the largest tracer count
# tried, or the tracer count would not be what sets the accuracy (README):
# at most half of it; and more steps never worse than the fewest.
steps = sorted((v[0], v[1]) for k, v in R.items() if k[0] == 'mixing' and k[1] == 'steps') or [(math.nan, math.nan)]
ref = row('mixing', 'reference_step', 'steps=default')
check(ref[1] <= 0.5 * et[-1] and steps[-1][1] <= steps[0][1],
      'mixing: the default step (%g a period) %.3g off 4x the steps, below half the sampling error %.3g of %d tracers; '
      '%g steps %.3g, %g steps %.3g' % (ref[0], ref[1], et[-1], nt[-1], steps[0][0], steps[0][1], steps[-1][0],
                                         steps[-1][1]))

# hydro: the column and the channel are second order in the cell size
# (central differences of p and of the viscous stress on the staggered grid;
# the donor-cell flux vanishes at rest). The observed order approaches 2 as
# the O(h^3) term fades: on the finest pair it must lie in [1.7, 2.3]; on
# 16 -> 32, where that term is larger, above 1.5.
for case in ('column_plain', 'column_rkl2', 'channel_rkl2', 'channel_plain'):
    eh = [err('hydro', case, 'nz=%d' % n) for n in (16, 32, 64)]
    p1, p2 = order(eh[0], eh[1]), order(eh[1], eh[2])
    if case == 'channel_plain':
        # its error stops falling at 128 cells, where millions of float
        # sub-steps round (README): its 32 -> 64 pair is not asserted
        check(1.5 <= p1 <= 2.5, 'hydro: %s second order, %.2f on 16 -> 32' % (case, p1))
    else:
        check(p1 >= 1.5 and 1.7 <= p2 <= 2.3, 'hydro: %s second order, %.2f on 16 -> 32, %.2f on 32 -> 64'
              % (case, p1, p2))
# the column's steady state is that of the spatial scheme: plain and RKL2
# reach the same one (up to the speed of 1e-7 they stop at), within 5 % of
# its error
for n in (16, 32, 64):
    a, b = err('hydro', 'column_plain', 'nz=%d' % n), err('hydro', 'column_rkl2', 'nz=%d' % n)
    check(abs(a - b) <= 0.05 * a, 'hydro: column on %d cells, plain %.4g and RKL2 %.4g the same steady state' % (n, a, b))

# stability, particles: velocity Verlet on a spring is stable up to w dt = 2;
# the bed's fastest mode is the lightest disk (w0 = sqrt(2 kn / m_min) for a
# pair) held by its neighbours: isotropic contacts around it give w^2 up to
# z/4 w0^2, 1.5 w0^2 for z = 6, so the largest stable dt lies between about
# 0.8 and 1 times 2 / w0; 0.7 allows for anisotropic contacts. The log
# bisection (6 halvings over a factor 30) leaves 3 % either way.
m_min = rho_a * math.pi / 4 * dmin * dmin
for k, v in sorted(R.items()):
    if k[:2] == ('stability', 'dem_largest_stable_dt'):
        kk = v[0]
        wp = math.sqrt(kk / (0.5 * m_min))
        x = v[1] / (2 / wp)
        lim = row('stability', 'dem_dt_limit', k[2])[1]
        check(0.7 / 1.03 <= x <= 1.03, 'stability: particles at kn = %g stable to %.3f x 2/w0 ([0.7, 1] within 3 %%)'
              % (kk, x))
        # gf_dem_dt_limit is t_0/10, t_0 = pi / w0 the lightest pair's
        # undamped contact time (its dashpot bound 0.5/gamma does not bind here)
        check(abs(lim / (0.1 * math.pi / wp) - 1) < 2e-5 and lim < v[1],
              'stability: gf_dem_dt_limit at kn = %g is t_0/10 = %.6g (%.6g) and below the measured %.3g'
              % (kk, 0.1 * math.pi / wp, lim, v[1]))
# stability, hydro: the stepper's limit solves the symplectic-Euler
# stability of one mode with the Gershgorin bounds of the acoustic and the
# viscous eigenvalues: a bound, so the step it gives is stable (ratio >= 1,
# less the bisection's 4 %: 6 halvings over [0.5, 64]). It takes both bounds
# as one mode, which gives at least half of the smaller of the two separate
# limits: with Gershgorin near exact on a uniform box, the measured step is
# at most about twice the limit (2.3 with the bisection).
for k, v in sorted(R.items()):
    if k[:2] == ('stability', 'hydro_largest_stable_dt'):
        lim = row('stability', 'hydro_dt_limit', k[2])[1]
        x = v[1] / lim
        check(0.96 <= x <= 2.3, 'stability: hydro at %s stable to %.3f x its limit ([1, 2] within 4 %%)' % (k[2], x))

sys.exit(1 if fails else 0)
