#!/usr/bin/env python3
"""Run the 3d benchmark (in.benchmark3d: case band and case dem), compare the particle
displacements where both have particles (0 <= X <= 20) and the continuum with the analytic
uniaxial strain, print the table and check it (exit status 1 on a failed check).

Usage: benchmark3d.py [--lmp PATH] [--nsteps N] [--mat FILE]
rel = ||u_A - u_B||_2 / ||u_B||_2 over the points (vector u); strains are least-squares slopes
of u_x against X."""
import argparse
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
T = 1.0
KBN, KBT = 1e5, 4e4      # bond stiffnesses, passed to in.benchmark3d (mat is calibrated for them)


def lattice_strain():
    """Uniaxial strain along [100] of the FCC lattice with these bonds, affine (no rotation):
    of the 12 bonds of a sphere, 8 have n_x^2 = 1/2, so the energy per sphere is
    1/2 (1/2 sum_b [kbn n_x^4 + kbt n_x^2 (1 - n_x^2)]) eps^2 = 1/2 (kbn + kbt) eps^2 over the
    volume per sphere v = a^3/4 = 1/sqrt(2): C11 = (kbn + kbt)/v."""
    return T / ((KBN + KBT) * np.sqrt(2.0))


def run(lmp, case, nsteps, mat):
    cmd = [lmp, "-in", os.path.join(HERE, "in.benchmark3d"), "-log", "log." + case, "-screen",
           "none", "-var", "case", case, "-var", "nsteps", str(nsteps), "-var", "mat", mat,
           "-var", "kbn", repr(KBN), "-var", "kbt", repr(KBT)]
    if subprocess.run(cmd).returncode != 0:
        sys.stderr.write(open("log." + case).read()[-3000:])
        raise SystemExit("lmp failed for case %s" % case)


def atoms(case):
    lines = open("atoms.%s.txt" % case).read().splitlines()
    h = max(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    d = np.array([[float(v) for v in l.split()] for l in lines[h + 1:] if l.strip()])
    X = d[:, 1:4] - d[:, 4:7]
    key = np.lexsort(np.round(X.T[::-1], 6))     # match atoms by reference position
    return X[key], d[key, 4:7]


def nodes(case):
    rows = [l.split() for l in open("nodes.%s.txt" % case) if not l.startswith("#")]
    a = np.array([[float(v) for v in r] for r in rows if len(r) == 8])
    return a[:, 1:4], a[:, 4:7], a[:, 7]


def strain(X, u, lo, hi):
    s = (X[:, 0] >= lo) & (X[:, 0] <= hi)
    return np.polyfit(X[s, 0], u[s, 0], 1)[0]


def material(path):
    m = {}
    for line in open(path):
        w = line.split("#")[0].split()
        if len(w) == 2 and w[0] != "units":
            m[w[0]] = float(w[1])
    return m


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lmp", default=os.path.join(ROOT, "build", "intree", "build", "lmp"))
    ap.add_argument("--nsteps", type=int, default=5000)
    ap.add_argument("--mat", default=os.path.join(ROOT, "potentials", "fcc_example.demfem"))
    a = ap.parse_args()
    if not os.path.exists(os.path.basename(a.mat)):
        os.symlink(a.mat, os.path.basename(a.mat))
    for case in ("band", "dem"):
        run(a.lmp, case, a.nsteps, os.path.basename(a.mat))
    m = material(a.mat)
    eps = T / (m["lambda"] + 2.0 * m["mu"] + m["kappa"])
    Xb, ub = atoms("band")
    Xd, ud = atoms("dem")
    shared = Xd[:, 0] <= 20.1
    Xd, ud = Xd[shared], ud[shared]
    assert np.allclose(Xb, Xd), "the two cases do not share their particle sites"
    rel = lambda A, B: float(np.linalg.norm(A - B) / np.linalg.norm(B))
    inner = (Xb[:, 0] >= 2.0) & (Xb[:, 0] <= 10.0)
    P, U, role = nodes("band")
    cont = P[:, 0] >= 22.0               # nodes beyond the overlap (w = 0, free)
    e_dem, e_band = strain(Xd, ud, 2.0, 10.0), strain(Xb, ub, 2.0, 10.0)
    e_fe = np.polyfit(P[cont, 0], U[cont, 0], 1)[0]
    lateral = max(float(np.max(np.abs(ub[:, 1:]))), float(np.max(np.abs(ud[:, 1:]))))
    print("3d benchmark: FCC block in uniaxial strain, t = %g; continuum eps = t/(lambda+2mu+kappa)"
          " = %.6e" % (T, eps))
    print("%-44s %12s %12s" % ("", "value", "vs ref"))
    e_lat = lattice_strain()
    print("%-44s %12.6e %+12.2e" % ("strain of the lattice, closed form", e_lat, e_lat / eps - 1))
    print("%-44s %12.6e %+12.2e" % ("strain of pure DEM (2 <= X <= 10)", e_dem, e_dem / e_lat - 1))
    print("%-44s %12.6e %+12.2e" % ("strain of band, particles (2 <= X <= 10)", e_band,
                                      e_band / e_dem - 1))
    print("%-44s %12.6e %+12.2e" % ("strain of band, continuum nodes (x >= 22)", e_fe,
                                      e_fe / eps - 1))
    d_all, d_in = rel(ub, ud), rel(ub[inner], ud[inner])
    print("band vs pure DEM, particle displacements: rel L2 %.2e (all %d), %.2e (2 <= X <= 10)"
          % (d_all, len(ub), d_in))
    print("largest lateral displacement |u_y|, |u_z|: %.1e (of u_x %.1e)"
          % (lateral, float(np.max(np.abs(ud[:, 0])))))
    # bounds about 100 times the values measured at 5000 steps (README)
    checks = [(abs(e_dem / e_lat - 1) < 1e-4, "pure DEM strain = closed-form lattice strain to 1e-4"),
              (abs(e_band / e_dem - 1) < 1e-6, "band strain = pure DEM strain to 1e-6"),
              (d_in < 1e-4, "band vs pure DEM interior displacements < 1e-4"),
              (abs(e_fe / eps - 1) < 1e-7, "continuum strain = analytic to 1e-7")]
    bad = 0
    for ok, what in checks:
        print("%-4s %s" % ("ok" if ok else "FAIL", what))
        bad += not ok
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
