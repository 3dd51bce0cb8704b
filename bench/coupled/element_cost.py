#!/usr/bin/env python3
"""bench/coupled: cost per coupled element on the long strip of issue 9 (in.bench, 64 rows,
mesh to x = 4000: 55,440 Q4 elements, 3,840 particles), consistent against lumped mass, against
the FE internal-force kernel, for one or more LAMMPS binaries (before and after a change) in one run.

Per repetition (interleaved): mode plain once, then for every binary mass consistent and mass
lumped.  CPU times (LAMMPS's section time x its "% CPU use"; the machine is shared) per step:
  step        the whole step
  fix         Modify (coupled) - Modify (plain): fix demfem's own cost
  per element fix / elements
The FE kernel: demfem_wfe_force and its element loop (KERNEL), from the cpu-clock samples of `perf record`
(1 ms each) in two lumped runs per binary that differ by 2 nsteps - 1 timed steps (the setup cancels).  Medians and [min, max] over the repetitions.

Usage: element_cost.py --lmp before=/path/lmp --lmp after=/path/lmp [--reps 5] [--nsteps 100]
       (a binary "plugin:PLUGIN.so:LMP" loads the plugin into a pristine LAMMPS)
"""
import argparse
import os
import re
import statistics
import subprocess
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ELEMENTS = 55440
ROWS, XMAX = 64, 4000
# the weighted FE internal force: demfem_wfe_force and the element loop it calls (the optimised build
# inlines the rest; without frame pointers perf cannot attribute callees, so their own samples are summed)
KERNEL = r"demfem_wfe_force|force_loop|map_derivs|demfem_elem_\w+"


def command(lmp, wd):
    if lmp.startswith("plugin:"):
        _, plugin, exe = lmp.split(":", 2)
        inp = os.path.join(wd, "in.plugin")
        with open(inp, "w") as f:
            f.write("plugin load %s\ninclude %s\n" % (plugin, os.path.join(HERE, "in.bench")))
        return [exe, "-in", inp]
    return [lmp, "-in", os.path.join(HERE, "in.bench")]


def run(lmp, mode, mass, nsteps, wd, tag, prefix=()):
    log = os.path.join(wd, "log." + tag)
    cmd = list(prefix) + command(lmp, wd) + [
        "-nocite", "-screen", "none", "-log", log, "-var", "mode", mode, "-var", "rows", str(ROWS),
        "-var", "xmax", str(XMAX), "-var", "mass", mass, "-var", "nsteps", str(nsteps), "-var", "warm", "20"]
    subprocess.run(cmd, check=True, cwd=wd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    last = open(log).read().split("Loop time of ")[-1]
    m = re.match(r"([0-9.eE+-]+) on \d+ procs for (\d+) steps", last)
    loop, steps = float(m.group(1)), int(m.group(2))
    cpu = float(re.search(r"([0-9.]+)% CPU use", last).group(1)) / 100.0
    modify = float(re.search(r"^Modify\s*\|\s*[0-9.eE+-]+\s*\|\s*([0-9.eE+-]+)", last, re.M).group(1))
    return loop * cpu / steps, modify * cpu / steps


def fe_kernel(lmp, nsteps, wd, tag):
    """CPU seconds per element and step in the FE kernel (KERNEL's own samples): perf samples of
    the cpu-clock at 1 kHz (1 ms of CPU each) in two runs that differ by nsteps timed steps only,
    so that the setup (mesh, critical time step estimate) cancels"""
    count = {}
    for n in (0, nsteps):
        data = os.path.join(wd, "perf.%s.%d" % (tag, n))
        run(lmp, "coupled", "lumped", max(n, 1), wd, "%s%d" % (tag, n),
            prefix=["perf", "record", "-q", "-e", "cpu-clock", "-F", "1000", "-g", "-o", data])
        rep = subprocess.run(["perf", "report", "-i", data, "--no-children", "-n", "--sort", "symbol", "--stdio",
                              "-g", "none"], capture_output=True, text=True).stdout
        count[n] = sum(int(m.group(1)) for m in re.finditer(r"^\s*[0-9.]+%\s+(\d+)\s+\[\.\] (" + KERNEL + r")\s",
                                                             rep, re.M))
    return 1e-3 * (count[nsteps] - count[0]) / (nsteps - 1) / ELEMENTS


def med(xs, scale=1.0):
    xs = [x * scale for x in xs]
    return "%.3g [%.3g, %.3g]" % (statistics.median(xs), min(xs), max(xs))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lmp", action="append", required=True, help="LABEL=LMP")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--nsteps", type=int, default=100)
    ap.add_argument("--no-perf", action="store_true")
    args = ap.parse_args()
    bins = [s.split("=", 1) for s in args.lmp]
    res = {(b, m): [] for b, _ in bins for m in ("consistent", "lumped")}
    plain = []
    with tempfile.TemporaryDirectory() as wd:
        for rep in range(args.reps):
            plain.append(run(bins[0][1], "plain", "consistent", args.nsteps, wd, "plain"))
            for b, lmp in bins:
                for mass in ("consistent", "lumped"):
                    res[(b, mass)].append(run(lmp, "coupled", mass, args.nsteps, wd, b + mass))
                    s, f = res[(b, mass)][-1]
                    print("rep %d %-8s %-10s step %.3e s, Modify %.3e s (plain step %.3e, Modify %.3e)"
                          % (rep, b, mass, s, f, plain[-1][0], plain[-1][1]), flush=True)
        kern = {}
        if not args.no_perf:
            for b, lmp in bins:
                ks = [fe_kernel(lmp, 2 * args.nsteps, wd, b + "perf") for _ in range(args.reps)]
                kern[b] = statistics.median(ks)
                print("%s: FE kernel %s us per element and step" % (b, med(ks, 1e6)), flush=True)
    print("\nper step, CPU s, median [min, max] of %d; plain step %s, plain Modify %s"
          % (args.reps, med([p[0] for p in plain]), med([p[1] for p in plain])))
    for b, _ in bins:
        for mass in ("consistent", "lumped"):
            r = res[(b, mass)]
            fix = [r[i][1] - plain[i][1] for i in range(len(r))]
            print("%-8s %-10s step %s s | fix %s s | per element %s us"
                  % (b, mass, med([x[0] for x in r]), med(fix), med(fix, 1e6 / ELEMENTS)))
        c = [res[(b, "consistent")][i][1] - plain[i][1] for i in range(args.reps)]
        l = [res[(b, "lumped")][i][1] - plain[i][1] for i in range(args.reps)]
        print("%-8s consistent / lumped (fix) %s%s" % (
            b, med([c[i] / l[i] for i in range(args.reps)]),
            "" if b not in kern else " | per element / FE kernel: consistent %.2f, lumped %.2f (kernel %.3g us)"
            % (statistics.median(c) / ELEMENTS / kern[b], statistics.median(l) / ELEMENTS / kern[b], 1e6 * kern[b])))


if __name__ == "__main__":
    main()
