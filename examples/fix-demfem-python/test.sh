#!/usr/bin/env bash
# Run demfem_python.py briefly and check what it read through the lammps module:
# the nodal reference positions are the 23 x 5 grid of the mesh box of in.strip, the
# displacement read through the numpy view equals LAMMPS's variable evaluator and the
# element-by-element extract_fix, and a plot was written.
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
/usr/bin/python3 - "$HERE" <<'PY'
import sys, os
import numpy as np
sys.path.insert(0, sys.argv[1])
import demfem_python as ex
field = ex.run(500)
ex.plot(field, "fe_field.png")
X, u = field["X"], field["u"]
xs, ys = np.linspace(16.0, 60.0, 23), np.linspace(-0.5, 6.5, 5)
grid = np.array(sorted((x, y) for y in ys for x in xs))
failed = []
if not np.allclose(np.array(sorted(map(tuple, X))), grid, rtol=0, atol=1e-12):
    failed.append("nodal reference positions are not the mesh box grid")
if not u[-1, 0] == field["u_last_var"] == field["u_last_elem"]:
    failed.append("the numpy view, the variable evaluator and extract_fix disagree")
if not np.abs(u).max() > 0:
    failed.append("the traction moved nothing")
if not os.path.getsize("fe_field.png") > 1000:
    failed.append("no plot")
print(f"max |u| {np.abs(u).max():.6g}, last node u_x {u[-1, 0]:.10g} (variable "
      f"{field['u_last_var']:.10g}, extract_fix {field['u_last_elem']:.10g})")
for f in failed:
    print("FAILED:", f)
print(f"{4 - len(failed)} passed, {len(failed)} failed")
sys.exit(1 if failed else 0)
PY
