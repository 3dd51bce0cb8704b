#!/usr/bin/env python3
"""examples/coupled-wave, spurious heating after an impact: the kinetic energy of the fine-scale
motion in the particle region over time, coupled (without and with the absorbing band) against
pure DEM.

The impact is in.oblique's point impulse (a radial force pulse on the 7 atoms around (40, 25)
of the bonded hexagonal block, free edges), here with the overlap at s0 = 140 so that the
widest band (80 d) lies between the source and the overlap.  Runs:

  DEM       the lattice continued over the continuum's region, to x = XEND;
  coupled   particles for x <= s0 + W, the Q4 mesh (h = 2) from 58 to XEND (under the band of
            80 d, also without damping), linear weight, consistent mass; without the band,
            with the tuned bands of the 1d strip (step ramp G = 1.75 and cubic ramp G = 3.5,
            b = 80) and with the oblique case's (cubic, G = 7, b = 40).

XEND is chosen so that nothing comes back from x = XEND into the measured region before the
last snapshot (longest path source -> XEND -> XW at the long-wave speed c_L, the fastest
signal of the lattice and of the continuum).

The measured region is the free particles of the coupled runs that lie outside every band,
step-0 x < XW = 59, and the same atoms (by step-0 position) of the DEM run.  In both, with the
same definition: the coarse field is the least-squares (L2, mass-weighted) projection of the
particles' (v_x, v_y, omega_z) in that region onto the bilinear functions of the coupled
mesh's element grid continued over it (h = 2 in x, 50.6/25 in y); the fine-scale motion is the
particle velocity minus it, and its kinetic energy is

  K_f = 1/2 sum m |v - v^h(X)|^2 + 1/2 sum I (omega - omega^h(X))^2,   I = 0.4 m r^2.

In the coupled run there is no FE field under these particles, so the projection stands in for
the FE interpolation that the band uses.  The total kinetic energy of the region, K, is given
too.  Energies are over the pulse energy E0 (DEM pe + ke once the source is off).  The spurious
heating is K_f(coupled) - K_f(DEM).

Usage: impact.py [--lmp LMP] [--short] [--reuse] [--json file] [--table file.md] [--plot file.png]
  --short: the DEM run, no band and the tuned step band, to t = 10 (test_impact.sh)
"""
import argparse
import json
import math
import os

import numpy as np

import oblique

M, I = oblique.M, oblique.I
KN, KT = 1000.0, 500.0
C_L = math.sqrt(3.0 * (3.0 * KN + KT) / (8.0 * M))  # long-wave speed, lattice = continuum
S0, W, XSRC, LY, H = 140.0, 20.0, 40.0, 50.0, 2.0
XM0 = 58.0   # the coupled mesh's left end for every run: s0 - h (ceil(80/h) + 1)
XW = 59.0    # measured region: step-0 x < XW (outside every band)
DT, EVERY = 0.002, 250
RUNS = [  # label, in.oblique variables (mode ref: DEM)
    ("DEM", {"mode": "ref"}),
    ("no band", {"mode": "coupled", "absorb": 0.0, "band": 80.0}),
    ("absorb 1.75 step, band 80", {"mode": "coupled", "absorb": 1.75, "band": 80.0, "ramp": "step"}),
    ("absorb 3.5 cubic, band 80", {"mode": "coupled", "absorb": 3.5, "band": 80.0}),
    ("absorb 7 cubic, band 40", {"mode": "coupled", "absorb": 7.0, "band": 40.0, "under": S0 - XM0}),
]


def grid_projector(X):
    """the matrix P (n x n) of the least-squares projection of per-atom values at step-0
    positions X (n x 2) onto the bilinear functions of the element grid (uniform masses: the
    mass weighting drops out)"""
    ny = int(round((LY + 0.6) / H))
    hy = (LY + 0.6) / ny
    y0 = -0.3
    nx = int(math.ceil((XW - 0.0) / H))
    x0 = XM0 - H * round((XM0 - 0.0) / H)   # the mesh's node lines continued to the left
    ix = np.clip(((X[:, 0] - x0) // H).astype(int), 0, nx - 1)
    iy = np.clip(((X[:, 1] - y0) // hy).astype(int), 0, ny - 1)
    xi = (X[:, 0] - x0) / H - ix
    eta = (X[:, 1] - y0) / hy - iy
    N = np.zeros((len(X), (nx + 1) * (ny + 1)))
    rows = np.arange(len(X))
    for dx, dy, f in ((0, 0, (1 - xi) * (1 - eta)), (1, 0, xi * (1 - eta)),
                      (0, 1, (1 - xi) * eta), (1, 1, xi * eta)):
        N[rows, (iy + dy) * (nx + 1) + ix + dx] += f
    used = N.any(axis=0)
    N = N[:, used]
    return N @ np.linalg.solve(N.T @ N, N.T)


def energies(series, keys, P):
    """per snapshot: (K_f, K) of the atoms keys"""
    out = []
    mw = np.array([M, M, I])
    for n in sorted(series):
        v = np.array([series[n][k] for k in keys])
        fine = v - P @ v
        out.append((0.5 * float((mw * fine ** 2).sum()), 0.5 * float((mw * v ** 2).sum())))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lmp", default=os.environ.get("DEMFEM_LMP", "lmp"))
    ap.add_argument("--short", action="store_true")
    ap.add_argument("--json", default="impact.json")
    ap.add_argument("--table")
    ap.add_argument("--plot")
    ap.add_argument("--reuse", action="store_true", help="skip the runs whose log is there")
    args = ap.parse_args()
    nrun = 5000 if args.short else 6500
    runs = RUNS[:3] if args.short else RUNS
    t_end = nrun * DT
    # nothing back from x = XEND into x < XW before t_end, with a margin of 10 d
    xend = math.ceil((C_L * t_end + XSRC + XW + 10.0) / 2.0 / H) * H
    print("impact: s0 = %g, XEND = %g, t_end = %g, first return from XEND at t = %.2f"
          % (S0, xend, t_end, (2 * xend - XSRC - XW) / C_L))
    common = {"s0": S0, "W": W, "xend": xend, "Ly": LY, "xsrc": XSRC, "h": H, "nrun": nrun,
              "every": EVERY, "xdump": XW + 0.5}
    res = {"t": [n * DT for n in range(0, nrun + 1, EVERY)], "xend": xend, "runs": {}}
    keys = P = None
    for label, v in runs:
        tag = "imp_" + "".join(c if c.isalnum() else "_" for c in label)
        if not (args.reuse and os.path.exists("log." + tag)):
            oblique.run(args.lmp, tag, dict(common, **v))
        series, X = oblique.frames(tag, nrun, EVERY)
        if keys is None:   # the DEM run: the measured atoms and E0
            keys = [k for k in X if X[k][0] < XW]
            Xm = np.array([X[k] for k in keys])
            P = grid_projector(Xm)
            # the coarse field holds linear fields: their fine-scale part is zero
            lin = np.column_stack([np.ones(len(Xm)), Xm, Xm[:, 0] * Xm[:, 1]])
            assert np.abs(P @ lin - lin).max() < 1e-9 * np.abs(lin).max()
            res["E0"] = oblique.thermo("log." + tag, EVERY, ("PotEng", "KinEng"))
            res["atoms"] = len(keys)
        assert all(k in X for k in keys), "the runs do not share the measured atoms"
        e = energies(series, keys, P)
        res["runs"][label] = {"Kf": [a / res["E0"] for a, _ in e], "K": [b / res["E0"] for _, b in e]}
        if v["mode"] == "coupled":
            res["runs"][label]["absorbed"] = [oblique.thermo("log." + tag, n, ("f_cpl[14]",)) / res["E0"]
                                              for n in range(0, nrun + 1, EVERY)]
        print("%-20s K_f/E0: " % label + "  ".join("t=%g %.3e" % (t, k) for t, k in
                                                   zip(res["t"][::4], res["runs"][label]["Kf"][::4])))
    with open(args.json, "w") as f:
        json.dump(res, f)
    labels = list(res["runs"])
    if args.table:   # K_f of the DEM run and the heating of each coupled run; then K the same way
        with open(args.table, "w") as f:
            for key, name in (("Kf", "K_f"), ("K", "K")):
                f.write("| t | %s DEM | " % name + " | ".join("%s − %s DEM, %s" % (name, name, l)
                                                          for l in labels[1:]) + " |\n")
                f.write("|---" * (len(labels) + 1) + "|\n")
                for i, t in enumerate(res["t"]):
                    if i % 2 == 0:
                        x = [res["runs"][l][key][i] for l in labels]
                        f.write("| %.1f | %.2e | " % (t, x[0]) +
                                " | ".join("%.2e" % (y - x[0]) for y in x[1:]) + " |\n")
                f.write("\n")
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 4))
        dem = np.array(res["runs"]["DEM"]["Kf"])
        ax.semilogy(res["t"], np.maximum(dem, 1e-6), "k", label="K_f, DEM")
        for l in labels[1:]:
            ax.semilogy(res["t"], np.maximum(np.array(res["runs"][l]["Kf"]) - dem, 1e-6),
                        label="spurious heating, " + l)
        oblique.finish_plot(fig, ax, "fine-scale kinetic energy (x < %g) / pulse energy" % XW,
                            args.plot)


if __name__ == "__main__":
    main()
