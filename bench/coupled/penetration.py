#!/usr/bin/env python3
"""bench/coupled: CPU time of examples/coupled-penetration (the punch into the 80 x 40 bed, rp = 3b),
consistent against lumped mass, for one or two LAMMPS binaries (before and after a change), with the
force and far-field figures of compare.py against one DEM run.

For each repetition, the coupled punch run of every configuration (interleaved) and, once, the DEM
reference.  CPU time = LAMMPS's loop time x its "% CPU use" (as compare.py: the time the run would
take on a core of its own; the machine is shared); medians and [min, max] over the repetitions.  A
configuration "LABEL:LMP:MASS[:EXTRA]" runs LMP with -var mass MASS and the extra -var options
(e.g. "v=0.0500000000001" for a perturbed rerun).  LMP may be "plugin:PLUGIN.so:LMP" for a
pristine LAMMPS that loads the plugin.  The bed (data.bed80) is built by in.bed unless --data names it.

Usage: penetration.py --config before:/path/lmp:consistent --config after:/path/lmp:consistent \\
           --config after:/path/lmp:lumped [--reps 3] [--data data.bed80] [--dem-lmp LMP]
"""
import argparse
import os
import re
import statistics
import subprocess
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
EX = os.path.abspath(os.path.join(HERE, "..", "..", "examples", "coupled-penetration"))


def parse_config(s):
    label, rest = s.split(":", 1)
    plugin = None
    if rest.startswith("plugin:"):
        _, plugin, rest = rest.split(":", 2)
    parts = rest.split(":")
    lmp, mass, extra = parts[0], parts[1], parts[2:]
    return dict(label=label, plugin=plugin, lmp=lmp, mass=mass, extra=extra)


def run(cfg, mode, tag, data, wd):
    inp = os.path.join(EX, "in.punch")
    if cfg.get("plugin"):
        inp = os.path.join(wd, "in.plugin")
        with open(inp, "w") as f:
            f.write("plugin load %s\ninclude %s\n" % (cfg["plugin"], os.path.join(EX, "in.punch")))
    cmd = [cfg["lmp"], "-in", inp, "-var", "data", data, "-var", "mode", mode, "-var", "tag", tag,
           "-log", "log." + tag, "-screen", "none", "-nocite"]
    if mode == "coupled":
        cmd += ["-var", "mass", cfg["mass"]]
        for e in cfg["extra"]:
            k, v = e.split("=", 1)
            cmd += ["-var", k, v]
    subprocess.run(cmd, check=True, cwd=wd)
    txt = open(os.path.join(wd, "log." + tag)).read().split("Loop time of ")[-1]
    loop = float(txt.split()[0])
    cpu = float(re.search(r"([0-9.]+)% CPU use", txt).group(1)) / 100.0
    return loop * cpu


def compare(dem_tag, tag, wd):
    out = subprocess.run(["/usr/bin/python3", os.path.join(EX, "compare.py"), dem_tag, tag], cwd=wd,
                         capture_output=True, text=True, check=True).stdout
    last = out.strip().splitlines()[-1]
    return dict(kv.split("=") for kv in last.split())


def med(xs):
    return "%.3g [%.3g, %.3g]" % (statistics.median(xs), min(xs), max(xs))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", action="append", required=True)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--data", default=None)
    ap.add_argument("--dem-lmp", default=None, help="LAMMPS for the DEM run and the bed (default: the first config's)")
    args = ap.parse_args()
    cfgs = [parse_config(s) for s in args.config]
    dem = dict(cfgs[0], lmp=args.dem_lmp or cfgs[0]["lmp"], plugin=None if args.dem_lmp else cfgs[0]["plugin"])
    with tempfile.TemporaryDirectory() as wd:
        data = os.path.abspath(args.data) if args.data else os.path.join(wd, "data.bed80")
        if not args.data:
            subprocess.run([dem["lmp"], "-in", os.path.join(EX, "in.bed"), "-var", "W", "80", "-var", "H", "40",
                            "-var", "data", data, "-log", "log.bed", "-screen", "none"], check=True, cwd=wd)
        t_dem = run(dem, "dem", "dem", data, wd)
        cpu = {i: [] for i in range(len(cfgs))}
        fig = {}
        for rep in range(args.reps):
            for i, c in enumerate(cfgs):
                tag = "c%d_%d" % (i, rep)
                cpu[i].append(run(c, "coupled", tag, data, wd))
                fig[i] = compare("dem", tag, wd)
                print("rep %d %-28s CPU %.3g s  %s" % (rep, c["label"] + " " + c["mass"] + " " + " ".join(c["extra"]),
                                                     cpu[i][-1], " ".join("%s=%s" % kv for kv in fig[i].items())),
                      flush=True)
        print("DEM punch run CPU %.3g s" % t_dem)
        for i, c in enumerate(cfgs):
            print("%-12s %-11s %-20s CPU %s s | force_rel_l2 %s far_field_rel %s | speedup vs DEM %.3g"
                  % (c["label"], c["mass"], " ".join(c["extra"]), med(cpu[i]), fig[i]["force_rel_l2"],
                     fig[i]["far_field_rel"], t_dem / statistics.median(cpu[i])))


if __name__ == "__main__":
    main()
