#!/usr/bin/python3
"""examples/coupled-minimize: compare the minimized state with the damped-dynamics one and with
the homogeneous solution; print the costs.  Usage: compare.py [DIR] (default: .), reading
atoms.min.txt, atoms.damp.txt, nodes.min.txt, nodes.damp.txt, log.min, log.damp there.
Exit status 1 if a check fails (bounds in CHECKS)."""

import math
import os
import re
import sys

import numpy as np

D = sys.argv[1] if len(sys.argv) > 1 else "."
MUC = math.sqrt(3.0) / 4.0 * 1e5
LAM, MU, KAPPA = MUC, 0.95 * MUC, 0.1 * MUC
TX = 1.0
EPS = TX / (LAM + 2.0 * MU + KAPPA)
CHECKS = {"min vs damp, particles": 1e-6, "min vs damp, nodes": 1e-6,
          "interior strain vs analytic": 5e-4, "continuum vs analytic after offset": 1e-5,
          "final force norm": 1e-8}


def atoms(name):
    with open(os.path.join(D, name)) as fh:
        lines = fh.read().splitlines()
    k = max(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    a = np.array([[float(v) for v in l.split()] for l in lines[k + 1:] if l.strip()])
    X, Y = a[:, 1] - a[:, 3], a[:, 2] - a[:, 4]
    return a[np.lexsort((np.round(Y, 6), np.round(X, 6)))]


def nodes(name):
    rows = []
    with open(os.path.join(D, name)) as fh:
        for l in fh:
            t = l.split()
            if len(t) == 7 and not l.startswith("#"):
                rows.append([float(v) for v in t[1:]])
    return np.array(rows)    # X Y ux uy phiz role


def log_numbers(name):
    with open(os.path.join(D, name)) as fh:
        log = fh.read()
    loop = float(re.findall(r"Loop time of (\S+)", log)[0])
    it = re.search(r"Iterations, force evaluations = (\d+) (\d+)", log)
    fn = re.search(r"Force two-norm initial, final = (\S+) (\S+)", log)
    pe = []
    for l in log.splitlines():
        t = l.split()
        if len(t) == 8 and t[0].isdigit():
            try:
                pe.append(float(t[2]))
            except ValueError:
                pass
    return loop, it, fn, pe


def rel_l2(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


am, ad = atoms("atoms.min.txt"), atoms("atoms.damp.txt")
nm, nd = nodes("nodes.min.txt"), nodes("nodes.damp.txt")
tm, itm, fnm, pem = log_numbers("log.min")
td, _, _, ped = log_numbers("log.damp")
res = {}
res["min vs damp, particles"] = rel_l2(am[:, 3:5], ad[:, 3:5])
res["min vs damp, nodes"] = rel_l2(nm[:, 2:5], nd[:, 2:5])
X = am[:, 1] - am[:, 3]
inner = (X >= 6.0) & (X <= 20.0)
slope, icpt = np.polyfit(X[inner], am[inner, 3], 1)
res["interior strain vs analytic"] = abs(slope / EPS - 1.0)
cont = nm[:, 0] > 30.0
uc, an = nm[cont, 2], EPS * nm[cont, 0]
res["continuum vs analytic after offset"] = rel_l2(uc - np.mean(uc - an), an)
res["final force norm"] = float(fnm.group(2))

print("minimize: %s iterations, %s force evaluations, force norm %s -> %s, loop time %.3f s"
      % (itm.group(1), itm.group(2), fnm.group(1), fnm.group(2), tm))
print("damped dynamics: loop time %.3f s" % td)
print("energy: minimize %.15g, damped %.15g, relative difference %.1e"
      % (pem[-1], ped[-1], abs(pem[-1] - ped[-1]) / abs(ped[-1])))
print("analytic strain eps = t/(lambda+2mu+kappa) = %.6e; interior strain of the particles "
      "(6 <= X <= 20) %.6e, end offset %.3f d" % (EPS, slope, icpt / EPS))
fail = 0
for k, v in res.items():
    ok = v < CHECKS[k]
    fail |= not ok
    print("%-38s %.2e  (< %.0e) %s" % (k, v, CHECKS[k], "ok" if ok else "FAIL"))
sys.exit(1 if fail else 0)
