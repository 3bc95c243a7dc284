#!/usr/bin/env python3
"""Held-out check of an envelope table (issue 10).

usage: heldout.py TRAIN.gfe HELDOUT.csv GRANFLOW [--csv OUT.csv]

TRAIN.gfe is the table of `granflow envelope` (the training grid);
HELDOUT.csv is the envelope.csv of a second `granflow envelope` run with the
same scene and options at settings that are not nodes of the training grid
(each run in full); GRANFLOW is the granflow binary. Every held-out setting
is queried in the training table (`GRANFLOW envelope-query TRAIN.gfe G P`)
and every quantity compared:

  z = |held - interp| / sqrt(sigma_interp^2 + sigma_held^2)

sigma_interp is the query's sigma (the corners' standard errors
interpolated, combined with the interpolation error), sigma_held the held-out
setting's own. Within 1 sigma: z <= 1; within 2 sigma: z <= 2. A combined
sigma of 0 gives z = 0 when the values are equal and z = inf otherwise.

Censored values (a cycle count at the cap of --cycles: a lower bound):
  - interp a lower bound, held exact: consistent (z = 0) when held >= interp;
    otherwise z as above (the held-out value is below a lower bound);
  - held a lower bound, interp exact: consistent when interp >= held;
    otherwise z as above (the estimate is below the held-out bound);
  - both lower bounds: nothing to compare; counted as consistent but only
    among the censored cases.
Every censored case is flagged in the table ("bound") and counted
separately in the summary; the "exact" figures leave them out.

Prints a row per setting and quantity and a summary per quantity and
overall. --csv OUT writes the rows as CSV as well. Exits 0 (a report, not a
test); 2 on bad arguments or unreadable input.
"""
import csv
import math
import os
import subprocess
import sys

QTY = ["p0", "rho_c", "c", "eta0", "slip", "diffusivity", "cycles_lr", "cycles_tb", "unmixed"]
USAGE = "usage: heldout.py TRAIN.gfe HELDOUT.csv GRANFLOW [--csv OUT.csv]"


def die(msg):
    sys.stderr.write("heldout.py: %s\n%s\n" % (msg, USAGE))
    sys.exit(2)


def finite(text, where):
    try:
        v = float(text)
    except ValueError:
        die("%s: '%s' is not a number" % (where, text))
    if not math.isfinite(v):
        die("%s: '%s' is not finite" % (where, text))
    return v


def read_heldout(path):
    want = ["gamma", "period"]
    for q in QTY:
        want += [q, q + "_sigma", q + "_censored"]
    rows = []
    try:
        with open(path, newline="") as f:
            rd = csv.reader(f)
            head = next(rd, None)
            if head != want:
                die("%s: the header is not that of granflow envelope's envelope.csv (gamma,period, then "
                    "Q,Q_sigma,Q_censored for %s)" % (path, " ".join(QTY)))
            for no, rec in enumerate(rd, 2):
                if not rec:
                    continue
                if len(rec) != len(want):
                    die("%s:%d: %d fields; accepted: %d" % (path, no, len(rec), len(want)))
                where = "%s:%d" % (path, no)
                row = {"gamma": finite(rec[0], where), "period": finite(rec[1], where)}
                for i, q in enumerate(QTY):
                    v = finite(rec[2 + 3 * i], where)
                    s = finite(rec[3 + 3 * i], where)
                    c = rec[4 + 3 * i]
                    if s < 0 or c not in ("0", "1"):
                        die("%s: %s sigma %s, censored '%s'; accepted: sigma >= 0, censored 0 or 1" % (where, q, s, c))
                    row[q] = (v, s, c == "1")
                rows.append(row)
    except OSError as e:
        die("%s: %s" % (path, e.strerror))
    if not rows:
        die("%s: no settings" % path)
    return rows


def query(granflow, table, gamma, period):
    cmd = [granflow, "envelope-query", table, repr(gamma), repr(period)]
    try:
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True)
    except OSError as e:
        die("%s: %s" % (granflow, e.strerror))
    if p.returncode != 0:
        die("'%s' failed (exit %d): %s" % (" ".join(cmd), p.returncode, p.stderr.strip()))
    est, inside = {}, None
    started = False
    for line in p.stdout.splitlines():
        if line.startswith("status "):
            inside = line.startswith("status inside")
        if line.startswith("quantity"):
            started = True
            continue
        if started:
            f = line.split()
            if len(f) == 5 and f[0] in QTY:
                est[f[0]] = (float(f[1]), float(f[2]), float(f[3]), f[4] == "lower")
    if inside is None or set(est) != set(QTY):
        die("'%s' printed no estimate this script can read:\n%s" % (" ".join(cmd), p.stdout))
    return est, inside


def compare(hv, hs, hc, iv, isg, ic):
    """(z, kind): kind 'exact', 'bound' (one side a lower bound), 'both' (both bounds)."""
    s = math.sqrt(isg * isg + hs * hs)
    d = abs(hv - iv)

    def zz():
        if s > 0:
            return d / s
        return 0.0 if d == 0 else math.inf

    if hc and ic:
        return 0.0, "both"
    if ic and hv >= iv:
        return 0.0, "bound"
    if hc and iv >= hv:
        return 0.0, "bound"
    return zz(), ("bound" if (hc or ic) else "exact")


def fmt(x):
    return "%.4g" % x


def main(argv):
    args, out_csv = [], None
    i = 0
    while i < len(argv):
        a = argv[i]
        if a == "--csv":
            if i + 1 >= len(argv):
                die("--csv needs a file name")
            out_csv = argv[i + 1]
            i += 2
            continue
        if a in ("-h", "--help"):
            print(__doc__)
            return 0
        if a.startswith("--"):
            die("unknown option '%s'" % a)
        args.append(a)
        i += 1
    if len(args) != 3:
        die("%d arguments; accepted: TRAIN.gfe HELDOUT.csv GRANFLOW" % len(args))
    table, held_csv, granflow = args
    if not os.path.isfile(table):
        die("%s: no such file (the training table, envelope.gfe)" % table)
    if not table.endswith(".gfe"):
        die("%s: accepted as TRAIN: an envelope table, envelope.gfe" % table)
    if not held_csv.endswith(".csv"):
        die("%s: accepted as HELDOUT: the held-out envelope's envelope.csv" % held_csv)
    if not (os.path.isfile(granflow) and os.access(granflow, os.X_OK)):
        die("%s: not an executable file (the granflow binary, e.g. build/tools/granflow)" % granflow)
    held = read_heldout(held_csv)
    queries = [query(granflow, table, r["gamma"], r["period"]) for r in held]

    print("training table %s; held-out %s (%d settings)" % (table, held_csv, len(held)))
    print("z = |held - interp| / sqrt(sigma_interp^2 + sigma_held^2); 'bound': one side a lower bound (cycles at "
          "the cap), consistent when the bound is not contradicted")
    head = "%-7s %-7s %-12s %-11s %-10s %-11s %-10s %-10s %-8s %-6s %s" % (
        "gamma", "period", "quantity", "held", "sigma_h", "interp", "sigma_i", "interp_err", "z", "<=1/2", "note")
    rows = []
    for r, (est, inside) in zip(held, queries):
        print()
        print(head)
        for q in QTY:
            hv, hs, hc = r[q]
            iv, isg, ie, ic = est[q]
            z, kind = compare(hv, hs, hc, iv, isg, ic)
            note = []
            if hc:
                note.append("held lower bound")
            if ic:
                note.append("interp lower bound")
            if kind == "bound" and z == 0.0:
                note.append("consistent as bound")
            if kind == "both":
                note.append("both bounds: not compared")
            if hs == 0 and isg == 0:
                note.append("sigma 0")
            if not inside:
                note.append("OUTSIDE the training grid")
            w = ("1" if z <= 1 else "2" if z <= 2 else "-")
            print("%-7s %-7s %-12s %-11s %-10s %-11s %-10s %-10s %-8s %-6s %s" % (
                fmt(r["gamma"]), fmt(r["period"]), q, fmt(hv) + ("+" if hc else ""), fmt(hs),
                fmt(iv) + ("+" if ic else ""), fmt(isg), fmt(ie), "%.2f" % z, w, "; ".join(note)))
            rows.append(dict(gamma=r["gamma"], period=r["period"], quantity=q, held=hv, sigma_held=hs,
                             held_censored=int(hc), interp=iv, sigma_interp=isg, interp_err=ie,
                             interp_censored=int(ic), z=z, kind=kind, inside=int(inside)))

    print()
    print("summary (exact: neither side censored; bound: one side a lower bound; rms z of the exact ones; a "
          "Gaussian gives 68.3% within 1 and 95.4% within 2)")
    print("%-12s %-14s %-14s %-8s %-8s %s" % ("quantity", "within 1", "within 2", "rms z", "max z", "censored cases"))

    def line(name, sel):
        ex = [x for x in sel if x["kind"] == "exact"]
        bd = [x for x in sel if x["kind"] != "exact"]
        n = len(ex)
        w1 = sum(1 for x in ex if x["z"] <= 1)
        w2 = sum(1 for x in ex if x["z"] <= 2)
        fin = [x["z"] for x in ex if math.isfinite(x["z"])]
        rms = math.sqrt(sum(z * z for z in fin) / len(fin)) if fin else float("nan")
        mx = max((x["z"] for x in ex), default=float("nan"))
        pct = lambda a, b: "%d/%d" % (a, b) + (" (%.0f%%)" % (100.0 * a / b) if b else "")
        if bd:
            ok = sum(1 for x in bd if x["z"] <= 1)
            ok2 = sum(1 for x in bd if x["z"] <= 2)
            both = sum(1 for x in bd if x["kind"] == "both")
            cen = "%d: %d within 1, %d within 2 (%d both bounds)" % (len(bd), ok, ok2, both)
        else:
            cen = "-"
        print("%-12s %-14s %-14s %-8s %-8s %s" % (name, pct(w1, n), pct(w2, n), "%.2f" % rms if fin else "-",
                                                  "%.2f" % mx if n else "-", cen))
        return n, w1, w2, len(bd)

    for q in QTY:
        line(q, [x for x in rows if x["quantity"] == q])
    line("all", rows)
    allw1 = sum(1 for x in rows if x["z"] <= 1)
    allw2 = sum(1 for x in rows if x["z"] <= 2)
    print("all, the censored cases counted as above: within 1 %d/%d, within 2 %d/%d" % (allw1, len(rows), allw2,
                                                                                         len(rows)))
    if out_csv:
        keys = ["gamma", "period", "quantity", "held", "sigma_held", "held_censored", "interp", "sigma_interp",
                "interp_err", "interp_censored", "z", "kind", "inside"]
        try:
            with open(out_csv, "w", newline="") as f:
                wr = csv.DictWriter(f, fieldnames=keys)
                wr.writeheader()
                for x in rows:
                    wr.writerow({k: ("%.9g" % x[k] if isinstance(x[k], float) else x[k]) for k in keys})
        except OSError as e:
            die("%s: %s" % (out_csv, e.strerror))
        print("wrote %s" % out_csv)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
