#!/usr/bin/env python3
"""granflow regress, checked from outside.

usage: regress_check.py GRANFLOW SCRATCH_DIR quick   the shipped quick manifest against its committed
                                                     baseline: exit 0, JUnit XML that agrees with the table
       regress_check.py GRANFLOW SCRATCH_DIR self    a baseline with one figure changed fails naming that
                                                     figure (table, JUnit, exit 1); --update says what moved;
                                                     bad manifests are refused with what and where

JUnit is read with xml.etree and checked for its usual structure: a
testsuites root whose tests and failures attributes are the sums of its
testsuite elements', each of which counts its testcase and failure children."""
import os, re, shutil, subprocess, sys
import xml.etree.ElementTree as ET

gf, scratch, mode = sys.argv[1], os.path.abspath(sys.argv[2]), sys.argv[3]
root = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')
fails = []


def check(name, cond, *detail):
    print(('ok   ' if cond else 'FAIL ') + name)
    if not cond:
        fails.append(name)
        for d in detail:
            print('     ' + str(d)[:3000])


def regress(*args):
    p = subprocess.run([gf, 'regress'] + list(args), capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def junit(path):
    """Structure of a JUnit file; returns {(suite, case): failure message or None}."""
    r = ET.parse(path).getroot()
    assert r.tag == 'testsuites', 'root is <%s>' % r.tag
    tests = fails_ = 0
    out = {}
    for s in r:
        assert s.tag == 'testsuite', 'child <%s> of testsuites' % s.tag
        cases = s.findall('testcase')
        assert len(cases) == len(list(s)) - len(s.findall('properties')), 'testsuite holds other elements'
        nf = sum(1 for c in cases if c.find('failure') is not None)
        assert int(s.get('tests')) == len(cases), '%s: tests=%s, %d testcases' % (s.get('name'), s.get('tests'), len(cases))
        assert int(s.get('failures')) == nf, '%s: failures=%s, %d failure elements' % (s.get('name'), s.get('failures'), nf)
        for c in cases:
            assert c.get('name') and c.get('classname') == s.get('name'), 'testcase names'
            f = c.find('failure')
            assert f is None or f.get('message'), 'a failure without a message'
            out[(s.get('name'), c.get('name'))] = None if f is None else f.get('message')
        tests += len(cases)
        fails_ += nf
    assert int(r.get('tests')) == tests and int(r.get('failures')) == fails_, 'testsuites totals'
    return out


work = os.path.join(scratch, 'work')
os.makedirs(scratch, exist_ok=True)
if mode == 'quick':
    xml = os.path.join(scratch, 'quick.xml')
    rc, out, err = regress(os.path.join(root, 'tests', 'regress', 'quick.manifest'), '--work', work, '--junit', xml)
    print(out)
    check('quick manifest passes against its committed baseline (exit %d)' % rc, rc == 0, err)
    try:
        j = junit(xml)
        check('JUnit structure (%d testcases)' % len(j), True)
        n = int(re.search(r'(\d+) failures?\b', out).group(1))
        check('JUnit failures agree with the table', sum(1 for v in j.values() if v) == n)
        props = {p.get('name'): p.get('value') for p in ET.parse(xml).getroot().find('testsuite/properties')}
        check('JUnit properties: this build\'s and the baseline\'s SIMD level and machine %s' % props,
              all(props.get(k) for k in ('simd', 'machine', 'baseline_simd', 'baseline_machine')))
        cases = re.findall(r'^\[([^\]]+)\]', out, re.M)
        check('a testsuite per case', sorted({s for s, _ in j}) == sorted(cases), cases)
    except Exception as e:  # noqa: BLE001
        check('JUnit structure', False, e)
else:
    d = os.path.join(scratch, 'self')
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    smoke = os.path.join(root, 'tools', 'scenes', 'smoke-200.ini')
    man = os.path.join(d, 'one.manifest')
    with open(man, 'w') as f:
        f.write('tolerance = rel 1e-6\ntolerance mean_ke = exact\n[smoke]\ncommand = run %s --set run.cycles=1\n'
                'fields = checksum\n[mix]\ncommand = mix @smoke --cycles 2 --tracers 2000\n' % smoke)
    rc, out, err = regress(man, '--work', work, '--update')
    base = os.path.join(d, 'one.baseline')
    check('--update writes the baseline (exit %d)' % rc, rc == 0 and os.path.exists(base), out, err)
    text = open(base).read()
    check('the baseline carries the SIMD level and the machine',
          re.search(r'^simd \w+$', text, re.M) and re.search(r'^machine .+; .+$', text, re.M), text[:400])
    rc, out, err = regress(man, '--work', work)
    check('an unchanged build passes its own baseline (exit %d)' % rc, rc == 0, out[-2000:], err)

    # one figure moved by 1e-7 relative: exact fails; one by 1e-7 under rel 1e-6 passes
    m = re.search(r'^mean_ke (\S+)$', text, re.M)
    ke = float(m.group(1))
    bad = text.replace(m.group(0), 'mean_ke %.9g' % (ke * (1 + 1e-7)))
    m2 = re.search(r'^mean_com_y (\S+)$', bad, re.M)
    bad = bad.replace(m2.group(0), 'mean_com_y %.9g' % (float(m2.group(1)) * (1 + 1e-7)))
    badp = os.path.join(d, 'changed.baseline')
    open(badp, 'w').write(bad)
    xml = os.path.join(d, 'changed.xml')
    rc, out, err = regress(man, '--work', work, '--baseline', badp, '--junit', xml, '--verbose')
    rows = [l for l in out.splitlines() if 'FAIL' in l]
    check('a changed baseline fails: exit 1 (got %d)' % rc, rc == 1, out[-1500:], err)
    check('the table names the changed figure, and only it',
          len(rows) == 1 and rows[0].split()[0] == 'mean_ke' and rows[0].split()[3] == 'exact', rows)
    check('the figure within its relative tolerance passes',
          any(l.split()[:1] == ['mean_com_y'] and l.rstrip().endswith('pass') for l in out.splitlines()))
    try:
        j = junit(xml)
        failed = [(k, v) for k, v in j.items() if v]
        check('JUnit: one failure, testcase mean_ke of testsuite smoke',
              len(failed) == 1 and failed[0][0] == ('smoke', 'mean_ke') and 'mean_ke' in failed[0][1], failed)
    except Exception as e:  # noqa: BLE001
        check('JUnit structure', False, e)

    # a figure the baseline lacks is new, one it has and the run not is missing: both fail
    nb = re.sub(r'^rebuilds .*\n', '', text, count=1, flags=re.M)
    nb = nb.replace('case smoke\n', 'case smoke\nretired_figure 3\n', 1)
    nbp = os.path.join(d, 'newmissing.baseline')
    open(nbp, 'w').write(nb)
    rc, out, err = regress(man, '--work', work, '--baseline', nbp, '--quiet')
    rows = [l.split() for l in out.splitlines() if 'FAIL' in l]
    check('a figure the baseline lacks fails as new, one the run lacks as missing (exit %d)' % rc,
          rc == 1 and ['rebuilds', '-'] == rows[0][:2] and rows[0][-1] == '(new)' and rows[1][0] == 'retired_figure'
          and rows[1][-1] == '(missing)' and len(rows) == 2, rows)

    # --update against the changed baseline says what moved
    rc, out, err = regress(man, '--work', work, '--baseline', badp, '--update')
    check('--update says what moved', rc == 0 and re.search(r'\[smoke\] mean_ke: \S+ -> %s' % re.escape(m.group(1)), out)
          and '[smoke] mean_com_y:' in out, out[-1500:])
    rc, out, err = regress(man, '--work', work, '--baseline', badp)
    check('after --update it passes again', rc == 0, out[-800:])

    # a statistical band over seeds: the baseline keeps mean, std and n
    man2 = os.path.join(d, 'band.manifest')
    with open(man2, 'w') as f:
        f.write('[seeds]\ncommand = run %s --set run.cycles=1 --set run.settle_time=2\nseeds = 4 5 6\n'
                'tolerance = rel 1e-6\ntolerance mean_ke = band 2\n' % smoke)
    rc, out, err = regress(man2, '--work', work, '--update')
    t2 = open(os.path.join(d, 'band.baseline')).read()
    mb = re.search(r'^mean_ke (\S+) std (\S+) n 3$', t2, re.M)
    check('a seeded case keeps mean, std and n', rc == 0 and mb, t2[:600], err)
    if mb:
        mean, std = float(mb.group(1)), float(mb.group(2))
        for k, want in ((1.9, 0), (2.1, 1)):
            bp = os.path.join(d, 'band%d.baseline' % want)
            open(bp, 'w').write(t2.replace(mb.group(0), 'mean_ke %.17g std %.17g n 3' % (mean + k * std, std)))
            rc, out, err = regress(man2, '--work', work, '--baseline', bp)
            check('band 2: a mean %.1f std away %s' % (k, 'fails' if want else 'passes'), rc == want, out[-1200:])

    # bad manifests: what, where (file:line) and what is accepted
    def bad_manifest(name, body, *want, extra=()):
        p = os.path.join(d, 'bad.manifest')
        open(p, 'w').write(body)
        rc, out, err = regress(p, '--work', work, *extra)
        check('refused: %s (exit %d): %s' % (name, rc, err.strip()[:300]), rc == 2 and all(w in err for w in want), err)

    run = 'command = run %s\n' % smoke
    bad_manifest('unknown key', '[a]\n' + run + 'colour = red\n', 'bad.manifest:3:', "unknown key 'colour'", 'accepted')
    bad_manifest('tolerance not understood', '[a]\n' + run + 'tolerance = roughly\n', 'bad.manifest:3:',
                 "tolerance 'roughly'", 'accepted: exact')
    bad_manifest('band without seeds', '[a]\n' + run + 'tolerance x = band 3\n', 'bad.manifest:3:', 'band',
                 'seeds = S1 S2')
    bad_manifest('unknown command', '[a]\ncommand = fly high\n', 'bad.manifest:2:', "command 'fly'", 'accepted: run')
    bad_manifest('@ of no case', '[a]\ncommand = mix @nowhere\n', 'bad.manifest:2:', '@nowhere', 'accepted')
    bad_manifest('a case without a command', '[a]\nseeds = 1\n', 'bad.manifest:1:', 'without a command')
    bad_manifest('--out in a command', '[a]\n' + run.strip() + ' --out x\n', 'bad.manifest:2:', '--out',
                 'regress adds them')
    bad_manifest('no baseline', '[a]\n' + run, 'no baseline', 'accepted', 'or --update')
    rc, out, err = regress(os.path.join(d, 'none.manifest'))
    check('a missing manifest (exit %d)' % rc, rc == 2 and 'none.manifest' in err and 'cannot open' in err, err)

    # a command that fails is a failure of its case, named
    man3 = os.path.join(d, 'failing.manifest')
    open(man3, 'w').write('[broken]\ncommand = run %s --set run.dt=1\n' % smoke)
    open(os.path.join(d, 'failing.baseline'), 'w').write('granflow x\ncase broken\n')
    rc, out, err = regress(man3, '--work', work, '--junit', os.path.join(d, 'failing.xml'))
    j = junit(os.path.join(d, 'failing.xml'))
    check('a failing command fails its case (exit %d) with its message' % rc,
          rc == 1 and 'exited with status 2' in out and j.get(('broken', 'command')), out[-800:])

print('%d failed' % len(fails))
sys.exit(1 if fails else 0)
