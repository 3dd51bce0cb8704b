#!/usr/bin/env python3
"""Setup cost of fix demfem's critical time step estimate (issue 9, "Coupled stable time step").

Runs in.bench with `run 0` (no warm-up) for each size and mass option, `reps` times, and reports
the estimate's own time (printed by the fix), its Lanczos iterations, the estimate, and the wall
time of the whole process (LAMMPS start, setup of the fix, the estimate): median [min, max].

  python3 bench/coupled/setup_dt.py --lmp <build>/intree/build/lmp [--reps 3] [--rows 16 64 256]
"""
import argparse
import os
import re
import statistics
import subprocess
import time

HERE = os.path.dirname(os.path.abspath(__file__))
EST = re.compile(r"coupled critical time step (\S+) \(mass \w+; Lanczos on M_eff\^-1 K, (\d+) "
                 r"iterations, residual (\S+); (\S+) s\)")


def med(v):
    return "%.3g [%.3g, %.3g]" % (statistics.median(v), min(v), max(v))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lmp", required=True)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--rows", type=int, nargs="+", default=[16, 64, 256])
    a = ap.parse_args()
    print("%5s %-11s %12s %5s %9s %26s %26s" % ("rows", "mass", "dt_crit", "iter", "resid",
                                               "estimate [s]", "process wall [s]"))
    for rows in a.rows:
        for mass in ("consistent", "lumped"):
            est, wall = [], []
            for _ in range(a.reps):
                t0 = time.time()
                out = subprocess.run([a.lmp, "-in", os.path.join(HERE, "in.bench"), "-var", "rows",
                                      str(rows), "-var", "nsteps", "0", "-var", "warm", "0",
                                      "-var", "mass", mass, "-log", "none"],
                                     capture_output=True, text=True, check=True).stdout
                wall.append(time.time() - t0)
                m = EST.search(out)
                est.append(float(m.group(4)))
            print("%5d %-11s %12s %5s %9s %26s %26s" % (rows, mass, m.group(1), m.group(2),
                                                       m.group(3), med(est), med(wall)))


if __name__ == "__main__":
    main()
