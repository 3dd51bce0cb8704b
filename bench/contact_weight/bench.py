#!/usr/bin/env python3
"""contact_weight mean against segment on the users' case: the 80 x 40 frictional bed of
examples/coupled-penetration (weight v_w, so segment weights take the adaptive quadrature of
every new pair at each neighbor-list build).  Runs the DEM reference once and the coupled run
with each rule `reps` times, interleaved; prints the LAMMPS loop times of each (all its runs), their medians
[min, max] and the ratio, and compare.py's force and far-field figures against the DEM run.

Usage: bench.py [--lmp LMP] [--reps 3] [--bed data.bed80]   (run in a scratch directory; the bed
is built by in.bed if the file is missing, as headline.sh does)
"""
import argparse
import os
import re
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
EX = os.path.join(ROOT, "examples", "coupled-penetration")


def lmp(binary, inp, tag, args):
    subprocess.run([binary, "-in", os.path.join(EX, inp), "-log", "log." + tag, "-screen", "none"]
                   + args, check=True)
    # every run of the input (the settling and the punch)
    return sum(float(x) for x in re.findall(r"Loop time of (\S+) on", open("log." + tag).read()))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lmp", default=os.path.join(ROOT, "build", "intree", "build", "lmp"))
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--bed", default="data.bed80")
    a = ap.parse_args()
    if not os.path.exists(a.bed):
        lmp(a.lmp, "in.bed", "bed", ["-var", "W", "80", "-var", "H", "40", "-var", "data", a.bed])
    lmp(a.lmp, "in.punch", "dem", ["-var", "data", a.bed, "-var", "mode", "dem", "-var", "tag",
                                   "dem"])
    times = {"mean": [], "segment": []}
    for r in range(a.reps):
        for cw in times:
            tag = "%s_%d" % (cw, r)
            times[cw].append(lmp(a.lmp, "in.punch", tag, [
                "-var", "data", a.bed, "-var", "mode", "coupled", "-var", "tag", tag,
                "-var", "cw", cw]))
    for cw, t in times.items():
        out = subprocess.run([sys.executable, os.path.join(EX, "compare.py"), "dem", cw + "_0"],
                             capture_output=True, text=True, check=True).stdout.strip().splitlines()
        print("%-8s loop time %s s: median %.3f [%.3f, %.3f]; %s" % (
            cw, " ".join("%.3f" % x for x in t), statistics.median(t), min(t), max(t), out[-1]))
    print("segment / mean: %.2f" % (statistics.median(times["segment"]) /
                                    statistics.median(times["mean"])))


if __name__ == "__main__":
    main()
