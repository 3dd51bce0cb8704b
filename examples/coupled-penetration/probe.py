"""Constrained modulus M = lambda + 2 mu + kappa of the bed, from a gravity increment.

usage: probe.py TAG rho dg H
Reads TAG.disp (in.punch -var mode dem -var g <g+dg> -var visc 0.5 with the punch held: the bed
relaxed under the extra gravity dg; 2d, or 3d from examples/coupled-penetration-3d, whose dump
has the z columns too), bins the vertical displacement of the particles by reference height, and fits the uniaxial-strain column u_y = -(rho dg / M)(H y' - y'^2/2), y' = y - 0.5
(the floor top), H the bed depth above the floor (least squares over the bins below the
surface layer).  Prints M, and the fit residual; before it, the local M (the stress increment over
the strain) in four depth bands.
"""
import sys

import numpy as np

from compare import last_snapshot  # (compare.py, next to this script)

tag, rho, dg, H = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
d = last_snapshot(tag + ".disp")
dim = (d.shape[1] - 1) // 2  # columns: id, position, displacement
uy = d[:, 2 + dim]
y = d[:, 2] - uy - 0.5
edges = np.arange(0.0, H - 2.0 + 1e-9, 2.0)
yc, ub = [], []
for a, b in zip(edges[:-1], edges[1:]):
    s = (y >= a) & (y < b)
    yc.append(y[s].mean())
    ub.append(uy[s].mean())
yc, ub = np.array(yc), np.array(ub)
f = -rho * dg * (H * yc - yc ** 2 / 2)
M = np.sum(f * f) / np.sum(f * ub)
res = np.linalg.norm(ub - f / M) / np.linalg.norm(ub)
# the local M = d(sigma_yy)/d(eps_yy) in four depth bands: the band's stress increment
# rho dg (H - y) at its middle over the slope of u_y there (a straight-line fit over its bins)
local = []
for a, b in zip(np.linspace(0, yc[-1], 5)[:-1], np.linspace(0, yc[-1], 5)[1:]):
    s = (yc >= a) & (yc <= b)
    local.append((a, b, -rho * dg * (H - 0.5 * (a + b)) / np.polyfit(yc[s], ub[s], 1)[0]))
print("probe: local M from the floor up: " + ", ".join("%.0f (y' %.0f-%.0f)" % (m, a, b) for a, b, m in local))
print("probe: %d bins, surface settlement %.4g, M = %.4g, fit residual %.3g (relative)"
      % (len(yc), ub[-1], M, res))
