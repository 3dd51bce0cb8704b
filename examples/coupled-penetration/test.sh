#!/usr/bin/env bash
# Short form of the example (about 15 s of CPU, both runs) with the in-tree LAMMPS: the small
# committed bed data.bed40 (872 discs, W = 40, H = 20, in.bed), a punch of width 4 driven to a
# penetration of 0.35 (before the DEM bed's first slip event near 0.45), DEM and coupled
# (particles within r < 10 of the punch).  Checks (bounds from the measurement in README.md):
# the coupled reference balance below 1 mean contact force (fix demfem's own warning level;
# measured 0.19 at a particle, 0.21 at a node), and the punch force rel. L2 over the curve
# against DEM below 0.12 (measured 0.068).  Run by ctest in a scratch directory.
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
LMP=${DEMFEM_LMP:-$HERE/../../build/intree/build/lmp}
cp "$HERE/data.bed40" .
for m in dem coupled; do
  "$LMP" -in "$HERE/in.punch" -var data data.bed40 -var mode $m -var tag $m -var b 4 \
    -var depth 0.35 -var rp 10 -var ramp 3 -var K0 1.0 -var lam 140 -var mu 50 -var kap 100 \
    -var rho 0.85 -log log.$m -screen none
done
/usr/bin/python3 - <<'PY'
import re
import numpy as np
m = re.search(r"largest out-of-balance force .*? (\S+) mean contact forces at a particle .*?, (\S+) at a node",
              open("log.coupled").read())
bp, bn = float(m.group(1)), float(m.group(2))
d, c = np.loadtxt("dem.force"), np.loadtxt("coupled.force")
e = np.linalg.norm(c[:, 1] - d[:, 1]) / np.linalg.norm(d[:, 1])
print("balance of the coupled reference: %.3g (particle), %.3g (node) mean contact forces" % (bp, bn))
print("punch force to penetration %.3g: DEM %.4g, coupled %.4g, rel. L2 over the curve %.4g"
      % (d[-1, 0], d[-1, 1], c[-1, 1], e))
ok = bp < 1 and bn < 1 and e < 0.12
print("1 passed, 0 failed" if ok else "0 passed, 1 failed")
raise SystemExit(0 if ok else 1)
PY
