#!/usr/bin/env python3
"""examples/coupled-wave, oblique incidence: the energy reflected into the particle region over
time, after a point impulse (in.oblique), without and with the absorbing band.

Three runs of in.oblique: the pure-DEM reference (the lattice continued to xend), the coupling
without the band (the mesh still reaching under it) and with it.  The block is linear at this
amplitude, so coupled minus reference in the particle region x < s0 - band - 1 is the wave the
coupling sent back (as in wave.py).  Its energy is estimated as twice its kinetic energy,
sum m |dv|^2 + I domega^2 (equal shares for propagating waves; an estimate, not resolved by
mode), over the pulse energy (thermo pe + ke of the reference once the source is off).

Usage: oblique.py [--lmp LMP] [--absorb G] [--band B] [--table file.md] [--plot file.png]
"""
import argparse
import os
import subprocess

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
M, I = 1.0, 0.1
S0, NRUN, EVERY, DT = 100.0, 3000, 250, 0.002


def run(lmp, tag, extra):
    """one run of in.oblique; extra: its variables, over this script's s0, nrun and every"""
    cmd = [lmp, "-in", os.path.join(HERE, "in.oblique"), "-nocite", "-screen", "none",
           "-log", "log." + tag, "-var", "tag", tag]
    for k, v in dict({"s0": S0, "nrun": NRUN, "every": EVERY}, **extra).items():
        cmd += ["-var", k, str(v)]
    pre = os.environ.get("DEMFEM_TEST_LOAD_PLUGIN")
    if pre:
        with open(tag + ".in", "w") as f:
            f.write("plugin load %s\n" % pre + open(os.path.join(HERE, "in.oblique")).read())
        cmd[2] = tag + ".in"
    subprocess.run(cmd, check=True)


def frames(tag, nrun=NRUN, every=EVERY):
    """per step: dict reference-position key -> (vx, vy, omegaz), keyed by the step-0 position;
    and key -> step-0 (x, y)"""
    out = {}
    key0 = None
    for n in range(0, nrun + 1, every):
        with open("%s.%d.dump" % (tag, n)) as f:
            lines = f.readlines()
        i = next(k for k, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
        a = np.loadtxt(lines[i + 1:])
        if key0 is None:
            key0 = [(int(round(2 * x)), int(round(y * 4))) for x, y in a[:, 1:3]]
            X0 = a[:, 1:3].copy()
        out[n] = dict(zip(key0, a[:, 3:6]))
    return out, dict(zip(key0, X0))


def thermo(log, step, cols):
    names = None
    for line in open(log):
        w = line.split()
        if w[:1] == ["Step"]:
            names = w
        elif names and len(w) == len(names) and w[0] == str(step):
            return sum(float(w[names.index(c)]) for c in cols)
    raise RuntimeError("no step %d in %s" % (step, log))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lmp", default=os.environ.get("DEMFEM_LMP", "lmp"))
    ap.add_argument("--absorb", type=float, default=7.0)
    ap.add_argument("--band", type=float, default=40.0)
    ap.add_argument("--table")
    ap.add_argument("--plot")
    args = ap.parse_args()
    xw = S0 - args.band - 1.0
    run(args.lmp, "obl_ref", {"mode": "ref"})
    ref, X = frames("obl_ref")
    E0 = thermo("log.obl_ref", EVERY, ("PotEng", "KinEng"))
    res = {}
    for label, g in (("no band", 0.0), ("absorb %g, band %g" % (args.absorb, args.band), args.absorb)):
        tag = "obl_G%g" % g
        run(args.lmp, tag, {"mode": "coupled", "absorb": g, "band": args.band})
        cpl, _ = frames(tag)
        series = []
        for n in sorted(cpl):
            e = 0.0
            for k, v in cpl[n].items():
                if X[k][0] < xw:
                    d = v - ref[n][k]
                    e += M * (d[0] ** 2 + d[1] ** 2) + I * d[2] ** 2
            W = thermo("log." + tag, n, ("f_cpl[14]",))
            series.append((n * DT, e / E0, W / E0))
        res[label] = series
        print(label + ": " + "  ".join("t=%.1f %.2e" % (t, e) for t, e, _ in series[::2]))
    if args.table:
        labels = list(res)
        with open(args.table, "w") as f:
            f.write("| t | " + " | ".join("reflected, %s" % l for l in labels) +
                    " | absorbed work, %s |\n" % labels[1])
            f.write("|---" * (len(labels) + 2) + "|\n")
            for i in range(len(res[labels[0]])):
                f.write("| %.1f | " % res[labels[0]][i][0] +
                        " | ".join("%.2e" % res[l][i][1] for l in labels) +
                        " | %.2e |\n" % res[labels[1]][i][2])
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 4))
        for l, s in res.items():
            s = np.array(s)
            ax.semilogy(s[:, 0], np.maximum(s[:, 1], 1e-8), label="reflected, " + l)
        s = np.array(res[list(res)[1]])
        ax.semilogy(s[:, 0], np.maximum(s[:, 2], 1e-8), "--", label="absorbed work")
        finish_plot(fig, ax, "energy / pulse energy", args.plot)


def finish_plot(fig, ax, ylabel, fn):
    ax.set_xlabel("time")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(fn, dpi=60)


if __name__ == "__main__":
    main()
