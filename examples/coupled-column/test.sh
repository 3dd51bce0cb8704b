#!/usr/bin/env bash
# Run the example in full (15000 steps, about 3 s) with the in-tree LAMMPS and check the top
# settlement against the analytic column (README.md); the full comparison (nodes, stress,
# particles, energy, image flags) is unittest/python/test_fix_demfem_gravity.py.  Run by ctest
# in a scratch directory.
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
LMP=${DEMFEM_LMP:-$HERE/../../build/intree/build/lmp}
"$LMP" -in "$HERE/in.column" -log log.column -screen none
/usr/bin/python3 - <<'PY'
import math
lines = open("atoms.dump").read().splitlines()
n = int(lines[3])
cols = lines[8].split()[2:]
rows = [dict(zip(cols, map(float, l.split()))) for l in lines[9:9 + n]]
rho, g, M = 1.1547005, 0.03, 3 * 216.50635 + 866.02540
H = max(r["f_cpl[7]"] for r in rows) + math.sqrt(3) / 4
utop = -rho * g * H * H / (2 * M)
u = min(r["y"] - r["f_cpl[7]"] for r in rows)
rel = abs(u - utop) / abs(utop)
print("top settlement %.6e, analytic %.6e (rho g H^2 / 2M), relative %.1e" % (u, utop, rel))
print("1 passed, 0 failed" if rel < 1e-3 else "0 passed, 1 failed")
raise SystemExit(0 if rel < 1e-3 else 1)
PY
