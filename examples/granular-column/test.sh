#!/usr/bin/env bash
# Run the example in full (50,000 steps, a few seconds) with the in-tree LAMMPS and
# check the numbers its README states. Run by ctest in a scratch directory.
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
LMP=${DEMFEM_LMP:-$HERE/../../build/intree/build/lmp}
"$LMP" -in "$HERE/in.granular-column" -log log.granular-column -screen none
/usr/bin/python3 - log.granular-column <<'PY'
import sys
import numpy as np
rows, cols = [], None
for line in open(sys.argv[1]):
    w = line.split()
    if w[:2] == ["Step", "Atoms"]:
        cols = w
    elif cols and len(w) == len(cols) and w[0].isdigit():
        rows.append([float(x) for x in w])
    elif line.startswith("Loop time"):
        cols = None
t = np.array(rows)
c = {name: t[:, i] for i, name in enumerate(["step", "atoms", "ekin", "erot", "eel", "egrav", "ediss", "etotal"])}
released = c["egrav"][0] - c["egrav"][-1]
drift = np.max(np.abs(c["etotal"] - c["etotal"][0]))
print(f"atoms {c['atoms'][0]:.0f} -> {c['atoms'][-1]:.0f}")
print(f"gravitational energy released {released:.6g}, dissipated {c['ediss'][-1]:.6g}")
print(f"max |E_total - E_total(0)| = {drift:.4g} = {drift / c['ediss'][-1]:.3g} of the dissipated work")
failed = []
if c["atoms"][-1] != c["atoms"][0]:
    failed.append("atoms were lost")
if not np.all(np.diff(c["ediss"]) >= 0):
    failed.append("dissipated work decreased")
if not c["ediss"][-1] > 0.5 * released:
    failed.append("less than half of the released energy was dissipated: the column did not collapse")
# The pair style books dissipation with the trapezoidal work of velocity Verlet; at ~70
# steps per contact the balance holds to ~2e-5 of the dissipated work (README).
if not drift < 1e-4 * c["ediss"][-1]:
    failed.append("energy balance violated")
for f in failed:
    print("FAILED:", f)
print(f"{4 - len(failed)} passed, {len(failed)} failed")
sys.exit(1 if failed else 0)
PY
