#!/usr/bin/env bash
# Short form of the example (about 15 s of CPU, both runs) with the in-tree LAMMPS: the small
# committed bed data.bed40 (872 discs, W = 40, H = 20, in.bed), a punch of width 4 driven to a
# penetration of 0.35 (before the DEM bed's first slip event near 0.45), DEM and coupled
# (particles within r < 10 of the punch).  Checks (bounds from the measurement in README.md):
# the coupled reference balance below 1 mean contact force (fix demfem's own warning level;
# measured 0.19 at a particle, 0.21 at a node), and the punch force rel. L2 over the curve
# against DEM below 0.12 (measured 0.068); ensemble.py over two copies of the bed gives no
# DEM-vs-DEM spread and the force rel. L2 of the one bed.  Run by ctest in a scratch directory.
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
LMP=${DEMFEM_LMP:-$HERE/../../build/intree/build/lmp}
cp "$HERE/data.bed40" .
for m in dem coupled; do
  "$LMP" -in "$HERE/in.punch" -var data data.bed40 -var mode $m -var tag $m -var b 4 \
    -var depth 0.35 -var rp 10 -var ramp 3 -var K0 1.0 -var lam 140 -var mu 50 -var kap 100 \
    -var rho 0.85 -log log.$m -screen none
done
for d in copy1 copy2; do
  mkdir -p $d && ln -sf "$PWD"/dem.* "$PWD"/coupled.* "$PWD"/log.dem "$PWD"/log.coupled $d/
done
HERE=$HERE /usr/bin/python3 - <<'PY'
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
ok = bool(bp < 1 and bn < 1 and e < 0.12)
# ensemble.py over two copies of this bed: the DEM-vs-DEM spread must vanish, and the mean
# curves' force rel. L2 must be the one above (the same curves, here averaged with themselves)
import os, sys
sys.path.insert(0, os.environ["HERE"])
import ensemble
r = ensemble.main(["ensemble.py", "dem", "coupled", "copy1", "copy2", "--b", "4"])
print("ensemble of two copies: force rel. L2 %.4g, DEM-vs-DEM force %.3g, far field %.3g"
      % (r["force_rel_l2"], r["dem_pair_force"], r["dem_pair_far_field"]))
ok2 = bool(abs(r["force_rel_l2"] - e) < 1e-12 and r["dem_pair_force"] == 0 and r["dem_pair_far_field"] == 0)
print("%d passed, %d failed" % (ok + ok2, 2 - ok - ok2))
raise SystemExit(0 if ok and ok2 else 1)
PY
