#!/usr/bin/env python3
"""examples/spectrum: checks the spectrum of in.spectrum's standing waves (README).

Usage: check.py spectrum.txt log.lammps
"""
import math
import sys

import numpy as np

KN, KT, M = 1000.0, 500.0, 1.0   # in.spectrum's bond stiffnesses and atom mass
DT, MTOT = 0.002, 256.0          # time step; total mass (128 atom columns of 2 atoms)
MODES = {2: 2e-3, 8: 1e-3}       # row j (k = 2 pi j / 64) -> velocity amplitude


def omega2(k):
    """longitudinal plane mode of the bonded hex lattice, bonds along x (d = 1):
    m omega^2 = 2 kn (1 - cos kd) + (kn + 3 kt)(1 - cos kd/2)"""
    return (2 * KN * (1 - np.cos(k)) + (KN + 3 * KT) * (1 - np.cos(k / 2))) / M


def blocks(path):
    """fix ave/time mode vector file: step -> array of rows (k, E_vx, E_ux)"""
    out, rows = {}, [l.split() for l in open(path) if not l.startswith("#")]
    i = 0
    while i < len(rows):
        step, n = int(rows[i][0]), int(rows[i][1])
        out[step] = np.array([[float(x) for x in r[1:]] for r in rows[i + 1:i + 1 + n]])
        i += 1 + n
    return out


def thermo_ke(log):
    ke, cols = {}, None
    for line in open(log):
        w = line.split()
        if w[:1] == ["Step"]:
            cols = w
        elif cols and len(w) == len(cols) and w[0].isdigit():
            ke[int(w[0])] = float(w[cols.index("KinEng")])
    return ke


def main():
    spec, ke = blocks(sys.argv[1]), thermo_ke(sys.argv[2])
    fails = []

    def check(ok, what):
        print(("ok   " if ok else "FAIL ") + what)
        if not ok:
            fails.append(what)

    worst = {"mode": 0.0, "share": 0.0, "other": 0.0, "parseval": 0.0}
    for step, a in sorted(spec.items()):
        k, Ev, Eu = a[:, 0], a[:, 1], a[:, 2]
        EL = Ev + omega2(k) * Eu
        for j, amp in MODES.items():
            E0 = 0.5 * MTOT * amp ** 2 / 2
            # velocity Verlet's frequency of the mode: sin(w dt / 2) = omega dt / 2
            w = 2.0 / DT * math.asin(math.sqrt(omega2(k[j])) * DT / 2)
            worst["mode"] = max(worst["mode"], abs(EL[j] / E0 - 1))
            worst["share"] = max(worst["share"], abs(Ev[j] / EL[j] - math.cos(w * step * DT) ** 2))
        others = np.delete(EL, list(MODES))
        worst["other"] = max(worst["other"], others.max() / min(EL[j] for j in MODES))
        worst["parseval"] = max(worst["parseval"], abs(Ev.sum() / ke[step] - 1))
    n = len(spec)
    check(n >= 2, "%d spectra read (steps %d .. %d)" % (n, min(spec), max(spec)))
    check(abs(spec[0][8, 0] - 2 * math.pi / 8) < 1e-12, "row 9 is k = 2 pi / 8 d: %.12f" % spec[0][8, 0])
    check(worst["mode"] < 2e-3, "mode energy E_vx + omega^2 E_ux = 1/2 M A^2 / 2 at every step: "
          "worst rel. diff %.2e (< 2e-3)" % worst["mode"])
    check(worst["share"] < 1e-3, "kinetic share E_vx / E = cos^2(omega(k) t), omega from the lattice "
          "dispersion as integrated by velocity Verlet: worst diff %.2e (< 1e-3)" % worst["share"])
    check(worst["other"] < 1e-6, "energy outside the two excited rows: at most %.2e of a mode's (< 1e-6)"
          % worst["other"])
    check(worst["parseval"] < 1e-9, "sum over k of E_vx = thermo ke (Parseval; all atoms of a column "
          "share vx): worst rel. diff %.2e (< 1e-9)" % worst["parseval"])
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
