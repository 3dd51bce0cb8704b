#!/usr/bin/python3
"""bench/python-nodal: reading fix demfem's nodal rows from Python on a 10008-node mesh.

Three paths to the same [nodes][22] numbers, after a short run of in.nodes:
  element  lmp.extract_fix(ID, LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY, row, col) per element
           (the global array; the lammps module's only path to it, 2021 and 2026)
  view     lmp.numpy.extract_fix(ID, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY): the fix's local
           array, a numpy view (timed with a copy of it, to be fair to the others)
  clib     4 Jul 2026 only: the C library's whole-array copy of a global array
           (lammps_extract_fix with row = col = -1, column-major, freed by lammps_free),
           called through ctypes, since the Python module reads only its first element
The three must agree bitwise (checked).  Wall times: min over `reps` (element: 1 rep).

--callgrind LMP: the price of keeping the view current on every step (fix_modify cpl
local_every 1), the instruction count of FixDEMFEM::refresh_local_array (inclusive)
against LAMMPS_NS::Verlet::run (the steps), for 5 + `cg-steps` steps of in.nodes; and the
same without local_every (the default: refreshed between runs only).

  PYTHONPATH=<lammps>/python LD_LIBRARY_PATH=<build>/intree/build \
    /usr/bin/python3 bench/python-nodal/bench.py [--reps 20] [--callgrind <build>/intree/build/lmp]
"""
import argparse
import ctypes
import os
import re
import subprocess
import tempfile
import time

import numpy as np
from lammps import (lammps, LMP_STYLE_GLOBAL, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY, LMP_SIZE_ROWS,
                    LMP_SIZE_COLS)

HERE = os.path.dirname(os.path.abspath(__file__))
INPUT = os.path.join(HERE, "in.nodes")


def element_path(lmp, nrow, ncol):
    return np.array([[lmp.extract_fix("cpl", LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY, r, c)
                      for c in range(ncol)] for r in range(nrow)])


def view_path(lmp):
    return lmp.numpy.extract_fix("cpl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY).copy()


def clib_path(lmp, nrow, ncol):
    f = lmp.lib.lammps_extract_fix
    f.restype = ctypes.POINTER(ctypes.c_double)
    f.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_int, ctypes.c_int,
                  ctypes.c_int]
    ptr = f(lmp.lmp, b"cpl", LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY, -1, -1)
    a = np.ctypeslib.as_array(ptr, shape=(ncol, nrow)).T.copy()
    lmp.lib.lammps_free(ptr)
    return a


def best(fn, reps):
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def python_paths(reps, nsteps):
    lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite",
                          "-var", "nsteps", str(nsteps)])
    lmp.file(INPUT)
    nrow = lmp.extract_fix("cpl", LMP_STYLE_GLOBAL, LMP_SIZE_ROWS)
    ncol = lmp.extract_fix("cpl", LMP_STYLE_GLOBAL, LMP_SIZE_COLS)
    print(f"LAMMPS {lmp.version()}: {nrow} nodes x {ncol} columns, after {nsteps} steps")
    t_el, a_el = best(lambda: element_path(lmp, nrow, ncol), 1)
    t_view, a_view = best(lambda: view_path(lmp), reps)
    rows = [("element", t_el, nrow * ncol), ("view", t_view, 1)]
    assert np.array_equal(a_view, a_el), "view and element path differ"
    if lmp.version() >= 20260000:
        t_cl, a_cl = best(lambda: clib_path(lmp, nrow, ncol), reps)
        assert np.array_equal(a_cl, a_el), "C-library copy and element path differ"
        rows.append(("clib", t_cl, 1))
    print("max |u| %.6g" % np.abs(a_view[:, 3:5]).max())
    print("| path | calls | wall time [s] | / view |")
    print("|---|---|---|---|")
    for name, t, calls in rows:
        print(f"| {name} | {calls} | {t:.3g} | {t / t_view:.3g} |")
    lmp.close()


def callgrind(lmp, warm, steps, every):
    wd = tempfile.mkdtemp(prefix="python_nodal_cg_")
    out = os.path.join(wd, "cg.out")
    subprocess.run(["valgrind", "--tool=callgrind", "--collect-atstart=no",
                    "--toggle-collect=LAMMPS_NS::Verlet::run(int)", f"--callgrind-out-file={out}",
                    lmp, "-in", INPUT, "-log", "none", "-screen", "none", "-nocite",
                    "-var", "warm", str(warm), "-var", "nsteps", str(steps),
                    "-var", "every", str(every)],
                   check=True, cwd=wd, capture_output=True)
    ann = subprocess.run(["callgrind_annotate", "--inclusive=yes", out], check=True,
                         capture_output=True, text=True).stdout

    def count(name):
        for line in ann.splitlines():
            if name in line:
                return int(re.match(r"\s*([0-9,]+)", line).group(1).replace(",", ""))
        return 0

    total = count("LAMMPS_NS::Verlet::run(int)")
    refresh = count("LAMMPS_NS::FixDEMFEM::refresh_local_array()")
    n = warm + steps
    print(f"callgrind, {n} steps, local_every {every or 'not set'}: Verlet::run {total / n:.4g} "
          f"per step, refresh_local_array {refresh / n:.4g} per step = {refresh / total:.4f} "
          "of the step")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--nsteps", type=int, default=20)
    ap.add_argument("--callgrind", metavar="LMP")
    ap.add_argument("--cg-steps", type=int, default=5)
    args = ap.parse_args()
    python_paths(args.reps, args.nsteps)
    if args.callgrind:
        for every in (1, 0):
            callgrind(args.callgrind, 5, args.cg_steps, every)
