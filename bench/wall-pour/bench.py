#!/usr/bin/python3
"""bench/wall-pour: fix pour + fix wall/gran with pair demfem/granular against pair granular,
and the energy balance with three floors (in.pour).

Per LAMMPS release (--lmp LABEL=PATH, an lmp with DEMFEM compiled in, e.g. the in-tree build):
  trajectories, wall gran, 40000 steps, x and v of every grain every 1000 steps:
    peer      pair granular
    demfem    pair demfem/granular history/legacy yes (the mode that reproduces pair granular's
              history transfer with rolling and twisting)
    envelope  pair granular with atom_modify sort 0: the same forces summed in another order,
              i.e. how far round-off alone carries this chaotic flow
  reported: max |x - x_peer| (unwrapped) over the grains per frame (all three have 200 grains
  at the same insertion positions: checked), printed at a few frames; and the end state:
  pair elastic + gravity energy, mean grain height, kinetic energy.
  energy, pair demfem/granular (default history), E = T + pe (pair elastic + gravity) +
  dissipated: E(end) / E0 - 1, E0 at time 0.3 (all grains in free fall, no contact yet):
    wall gran (not tallied), wall particles and wall reflect at dt and dt/2.
--cross A B: also max |x_A - x_B| per frame for the same style in two releases.
"""
import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "unittest", "python"))
import demfem_testing as dt  # noqa: E402
INPUT = os.path.join(HERE, "in.pour")
NSTEPS, EVERY, DT = 40000, 1000, 3.0e-4
SHOW = (2000, 3000, 5000, 8000, 10000, 15000, 20000, 40000)


def run(lmp, wd, name, **var):
    dump = os.path.join(wd, name + ".dump")
    args = [lmp, "-in", INPUT, "-log", os.path.join(wd, name + ".log"), "-screen", "none",
            "-nocite", "-var", "dump", dump]
    for k, v in var.items():
        args += ["-var", k, str(v)]
    subprocess.run(args, check=True, cwd=wd)
    return dump, os.path.join(wd, name + ".log")


def frames(path):
    """dump custom -> {step: array [id xu yu zu vx vy vz]}, sorted by id"""
    cols = ("id", "xu", "yu", "zu", "vx", "vy", "vz")
    return {s: np.column_stack([f[c] for c in cols]) for s, f in dt.read_dump(path).items()}


def thermo(log):
    """the run's thermo rows -> {step: v_etot}, and the dissipated work at the end"""
    rows, on = {}, False
    for line in open(log):
        t = line.split()
        if t[:2] == ["Step", "Atoms"]:
            on = True
            continue
        if on:
            if len(t) != 7:
                break
            rows[int(t[0])] = [float(x) for x in t[1:]]
    return rows


def balance(log, label):
    th = thermo(log)
    first = sorted(th)[1]     # the first thermo step after the insertion (time 0.3)
    e0, e1 = th[first][5], th[max(th)][5]
    diss0 = th[first][4]
    print(f"| {label} | {th[max(th)][0]:.0f} | {e0:.10g} | {diss0:g} | {e1:.10g} | "
          f"{e1 / e0 - 1:.3e} |")
    return e1 / e0 - 1


def maxdiff(a, b, steps=SHOW):
    fa, fb = frames(a), frames(b)
    out = []
    for s in steps:
        A, B = fa[s], fb[s]
        assert A.shape == B.shape and np.array_equal(A[:, 0], B[:, 0]), "different grains"
        out.append(np.abs(A[:, 1:4] - B[:, 1:4]).max())
    return out


def end_state(dump, log):
    th = thermo(log)[NSTEPS]
    z = frames(dump)[NSTEPS][:, 3]
    return f"pe {th[3]:.6g}, mean z {z.mean():.6g}, T {th[1] + th[2]:.3g}"


def release(label, lmp, wd):
    print(f"\n## LAMMPS {label} ({lmp})\n")
    peer, peer_log = run(lmp, wd, f"{label}-peer", style="granular")
    dem, dem_log = run(lmp, wd, f"{label}-demfem", style="demfem/granular", legacy="yes")
    env, env_log = run(lmp, wd, f"{label}-envelope", style="granular", sort="no")
    print("max |x - x(pair granular)| over the 200 grains, wall gran:\n")
    print("| run | " + " | ".join(f"step {s}" for s in SHOW) + " |")
    print("|---|" + "---|" * len(SHOW))
    for name, path in (("pair demfem/granular, history/legacy yes", dem),
                       ("pair granular, atom_modify sort 0 (envelope)", env)):
        print(f"| {name} | " + " | ".join(f"{d:.2e}" for d in maxdiff(peer, path)) + " |")
    print("\nend state (step %d):\n" % NSTEPS)
    for name, d, l in (("pair granular", peer, peer_log), ("pair demfem/granular", dem, dem_log),
                       ("pair granular, sort 0", env, env_log)):
        print(f"- {name}: {end_state(d, l)}")
    print("\nenergy balance, pair demfem/granular:\n")
    print("| floor | grains | E0 (time 0.3) | dissipated at E0 | E(end) | E(end)/E0 - 1 |")
    print("|---|---|---|---|---|---|")
    res = {}
    for wall, dt, n in (("gran", DT, NSTEPS), ("particles", DT, NSTEPS),
                        ("particles", DT / 2, 2 * NSTEPS), ("reflect", DT, NSTEPS),
                        ("reflect", DT / 2, 2 * NSTEPS)):
        tag = f"{wall}-{dt:g}"
        _, log = run(lmp, wd, f"{label}-energy-{tag}", style="demfem/granular", wall=wall,
                     dt=dt, nsteps=n, every=int(EVERY * DT / dt))
        res[tag] = balance(log, f"{wall}, dt {dt:g}")
    return {"peer": peer, "demfem": dem}, res


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--lmp", action="append", required=True, metavar="LABEL=PATH")
    args = ap.parse_args()
    wd = tempfile.mkdtemp(prefix="wall_pour_")
    runs = {}
    for spec in args.lmp:
        label, path = spec.split("=", 1)
        runs[label], _ = release(label, path, wd)
    labels = list(runs)
    if len(labels) == 2:
        a, b = labels
        print(f"\n## {a} against {b}, wall gran: max |x_{a} - x_{b}|\n")
        print("| style | " + " | ".join(f"step {s}" for s in SHOW) + " |")
        print("|---|" + "---|" * len(SHOW))
        for k in ("peer", "demfem"):
            d = maxdiff(runs[a][k], runs[b][k])
            print(f"| {k} | " + " | ".join(f"{x:.2e}" for x in d) + " |")
    print(f"\n(work files in {wd})")
