#!/usr/bin/env python3
"""Runs `granflow report --quick --out SCRATCH/report` and reads back what it
wrote: report.html is well-formed enough to open offline (every inline <svg>
parses as XML, nothing is fetched: no script, no src or href to a network
address, no external style sheet), every figure file parses, report.csv has
its header, a row for every stage and only finite numbers, and stdout has a
line for every row.

usage: check_report.py GRANFLOW SCRATCH_DIR"""
import csv, math, os, re, shutil, subprocess, sys, xml.dom.minidom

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
sys.exit(1 if fails else 0)
