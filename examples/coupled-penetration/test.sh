#!/usr/bin/env bash
# Short form of the example (about 15 s of CPU, both runs) with the in-tree LAMMPS: the small
# committed bed data.bed40 (872 discs, W = 40, H = 20, in.bed), a punch of width 4 driven to a
# penetration of 0.35 (before the DEM bed's first slip event near 0.45), DEM and coupled
# (particles within r < 10 of the punch).  Checks (bounds from the measurement in README.md):
# the coupled reference balance below 1 mean contact force (fix demfem's own warning level;
# measured 0.19 at a particle, 0.21 at a node), and the punch force rel. L2 over the curve
# against DEM below 0.12 (measured 0.068); ensemble.py over two copies of the bed gives no
# DEM-vs-DEM spread and the force rel. L2 of the one bed.  The 3d tools, without LAMMPS:
# mesh3d.py's H8 mesh of a regular bed of spheres (with a hole) has positive Jacobians at every
# corner, its elements fill the box less the hole's and the empty cells, each side face set
# covers its face; compare3d.py's trilinear interpolation reproduces an affine field exactly.
# Run by ctest in a scratch directory.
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

# the 3d tools on a regular bed: spheres of diameter 1 on a cubic grid of spacing 1 filling
# 0 < x, z < 12, 0.5 < y < 8.5, written as in.bed3d's data file would be
import mesh3d, compare3d
W, rows = 12.0, []
for k in range(12):
    for j in range(8):
        for i in range(12):
            rows.append("%d 1 1.0 1.0 %g %g %g 0 0 0" % (len(rows) + 1, i + 0.5, j + 1.0, k + 0.5))
with open("data.grid3d", "w") as f:
    f.write("LAMMPS data file\n\n%d atoms\n1 atom types\n\n0 %g xlo xhi\n-1 20 ylo yhi\n0 %g zlo zhi\n\n"
            "Atoms # sphere\n\n%s\n" % (len(rows), W, W, "\n".join(rows)))
mesh3d.main(["mesh3d.py", "grid3d.msh", "data.grid3d", "2", "4", "1", "1", "1.5", "2.5"])
text = open("grid3d.msh").read().split("$Nodes\n")[1]
nn = int(text.split("\n")[0])
xyz = {int(l.split()[0]): np.array(l.split()[1:], float) for l in text.split("\n")[1:nn + 1]}
els = [list(map(int, l.split())) for l in text.split("$Elements\n")[1].split("\n")[1:] if l and l[0] != "$"]
hexes = [e[5:] for e in els if e[1] == 5]
vol, jmin = 0.0, 1.0
for h in hexes:
    X = np.array([xyz[n] for n in h])
    # corner Jacobians of the trilinear map (Gmsh hexahedron order) and the volume by 2x2x2 Gauss
    for c, (a, b, d) in enumerate([(1, 3, 4), (2, 0, 5), (3, 1, 6), (0, 2, 7), (7, 5, 0), (4, 6, 1), (5, 7, 2), (6, 4, 3)]):
        J = np.linalg.det(np.array([X[a] - X[c], X[b] - X[c], X[d] - X[c]]))
        jmin = min(jmin, J / np.prod(X.max(0) - X.min(0)))
    vol += np.prod(X.max(0) - X.min(0))
W_, ytop, c, yc = mesh3d.bed("data.grid3d", 2)
side = {e[3]: 0.0 for e in els if e[1] == 3}
for e in els:
    if e[1] == 3:
        Q = np.array([xyz[n] for n in e[5:]])
        side[e[3]] += np.linalg.norm(np.cross(Q[1] - Q[0], Q[3] - Q[0]))
full = {1: W * (ytop - 0.5), 2: W * (ytop - 0.5), 3: W * (ytop - 0.5), 4: W * (ytop - 0.5), 5: W * W}
print("mesh3d: %d H8 elements, volume %.6g of the box's %.6g, smallest corner Jacobian %.3g, side faces %s"
      % (len(hexes), vol, W * W * (ytop - 0.5), jmin, " ".join("%.6g/%.6g" % (side[t], full[t]) for t in sorted(side))))
# removed: the hole (corners within 2.5 of the punch centre) and the core's cells without a
# sphere centre (above the top row of centres, 8.0); the rest is the box
ok3 = bool(jmin > 0 and vol < W * W * (ytop - 0.5) and vol > 0.95 * W * W * (ytop - 0.5)
           and all(abs(side[t] - full[t]) < 1e-9 * full[t] for t in side))
pts = np.array(list(xyz.values()))
A, t0 = np.array([[0.1, -0.2, 0.3], [0.05, 0.2, -0.1], [-0.3, 0.1, 0.07]]), np.array([1.0, 2.0, 3.0])
u = pts @ A.T + t0
rng = np.random.default_rng(1)
probe = [np.array([rng.uniform(0.5, 11.5), rng.uniform(1.0, 4.0), rng.uniform(0.5, 11.5)]) for _ in range(20)]
err = max(np.abs(compare3d.interp3(pts, u, p) - (A @ p + t0)).max() for p in probe)
print("compare3d.interp3 of an affine field at 20 points: largest error %.3g" % err)
ok4 = bool(err < 1e-12)
print("%d passed, %d failed" % (ok + ok2 + ok3 + ok4, 4 - ok - ok2 - ok3 - ok4))
raise SystemExit(0 if ok and ok2 and ok3 and ok4 else 1)
PY
