#!/usr/bin/env python3
"""bench/parallel: a mesh-dominated coupled run on 1 and 2 ranks (README.md).

The strip of bench/coupled/in.bench widened to x = 4000 (-var xmax 4000, rows 64: a Q4 mesh
of 55,440 elements, 57,449 nodes, and 3,840 particles).  For each rank count and mode
(coupled with mass consistent or lumped, and plain: the particles alone, fix nve/sphere):

- time per step: `reps` runs of `nsteps` timed steps after `warm` steps; LAMMPS's loop time
  per step and its "% CPU use"; median and [min, max] over the runs;
- communication per step, per rank and MPI function: bytes handed to MPI, from the PMPI
  shim mpicount.c (built here with mpicc), as the difference of a run of 2 nsteps and one
  of nsteps steps, divided by nsteps, so that the setup cancels;
- peak resident memory per rank (VmHWM), and the mesh's share of it: coupled minus plain;
- CPU time per step and rank (user + system, getrusage in the shim), from the same two run
  lengths: the rank's own work, which the machine's load does not change the way it changes
  wall time (a rank that waits in MPI may spin, and that counts).

Usage: bench.py --lmp LMP [--ranks 1 2] [--reps 3] [--nsteps 100] [--xmax 4000] [--rows 64]
(--reps 0: no wall-time runs)
"""
import argparse
import os
import re
import statistics
import subprocess
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
INPUT = os.path.join(HERE, "..", "coupled", "in.bench")
MODES = [("consistent", "coupled", "consistent"), ("lumped", "coupled", "lumped"),
         ("plain", "plain", "consistent")]


def run(args, wd, np, mode, mass, nsteps, count_prefix=None):
    log = os.path.join(wd, "log.%s.%d.%d" % (mode + mass, np, nsteps))
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    cmd = ["mpirun", "--oversubscribe", "-np", str(np)]
    if count_prefix:
        cmd += ["-x", "LD_PRELOAD=" + os.path.join(wd, "libmpicount.so"),
                "-x", "MPICOUNT_OUT=" + count_prefix]
    cmd += [args.lmp, "-in", INPUT, "-nocite", "-screen", "none", "-log", log,
            "-var", "mode", mode, "-var", "mass", mass, "-var", "rows", str(args.rows),
            "-var", "xmax", str(args.xmax), "-var", "nsteps", str(nsteps),
            "-var", "warm", str(args.warm)]
    subprocess.run(cmd, check=True, cwd=wd, env=env)
    return log


def loop_time(log):
    """(seconds per step, % CPU use) of the last run in the log."""
    text = open(log).read()
    loops = re.findall(r"Loop time of (\S+) on \d+ procs for (\d+) steps", text)
    cpu = re.findall(r"(\S+)% CPU use", text)
    t, n = loops[-1]
    return float(t) / int(n), float(cpu[-1])


def counts(prefix, np):
    """per rank: {function: (calls, bytes)}, VmHWM in kB, CPU seconds"""
    out = []
    for r in range(np):
        d, hwm, cpu = {}, 0, 0.0
        for line in open("%s.%d" % (prefix, r)):
            f = line.split()
            if f[0] == "VmHWM":
                hwm = int(f[1])
            elif f[0] == "CPU":
                cpu = float(f[1])
            else:
                d[f[0]] = (int(f[1]), int(f[2]))
        out.append((d, hwm, cpu))
    return out


def spread(values):
    return "%.3g [%.3g, %.3g]" % (statistics.median(values), min(values), max(values))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lmp", required=True)
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--nsteps", type=int, default=100)
    ap.add_argument("--warm", type=int, default=10)
    ap.add_argument("--xmax", type=float, default=4000)
    ap.add_argument("--rows", type=int, default=64)
    args = ap.parse_args()
    wd = tempfile.mkdtemp(prefix="bench-parallel-")
    subprocess.run(["mpicc", "-O2", "-shared", "-fPIC", "-o", "libmpicount.so",
                    os.path.join(HERE, "mpicount.c")], check=True, cwd=wd)

    if args.reps > 0:    # --reps 0: communication, memory and CPU time only
        print("# time per step (s): median [min, max] of %d runs; %% CPU use median" % args.reps)
        print("| ranks | mode | time per step | % CPU |")
        print("|---|---|---|---|")
        times = {}
        for _ in range(args.reps):    # interleaved, so that a change of load hits every case
            for np in args.ranks:
                for name, mode, mass in MODES:
                    times.setdefault((np, name), []).append(
                        loop_time(run(args, wd, np, mode, mass, args.nsteps)))
        for np in args.ranks:
            for name, _, _ in MODES:
                t = times[(np, name)]
                print("| %d | %s | %s | %.0f |" % (np, name, spread([x[0] for x in t]),
                                                    statistics.median([x[1] for x in t])))

    print("\n# communication per step and rank (bytes handed to MPI; calls), peak memory")
    print("| ranks | mode | rank | function | calls/step | bytes/step | VmHWM (MB) | CPU/step (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for np in args.ranks:
        for name, mode, mass in MODES:
            c = []
            for n in (args.nsteps, 2 * args.nsteps):
                prefix = os.path.join(wd, "count.%s.%d.%d" % (name, np, n))
                run(args, wd, np, mode, mass, n, prefix)
                c.append(counts(prefix, np))
            for r in range(np):
                (d1, _, cpu1), (d2, hwm, cpu2) = c[0][r], c[1][r]
                rows = [(f, (d2[f][0] - d1.get(f, (0, 0))[0]) / args.nsteps,
                         (d2[f][1] - d1.get(f, (0, 0))[1]) / args.nsteps) for f in sorted(d2)]
                rows = [x for x in rows if x[1] > 0] or [("-", 0, 0)]
                for f, calls, nbytes in rows:
                    print("| %d | %s | %d | %s | %.2f | %.0f | %.1f | %.3g |" %
                          (np, name, r, f, calls, nbytes, hwm / 1024.0,
                           (cpu2 - cpu1) / args.nsteps))


if __name__ == "__main__":
    main()
