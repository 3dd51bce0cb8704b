#!/usr/bin/python3
"""Numbers of examples/coupled-inclusion (see README.md): the relaxed coupled state against the
homogeneous uniaxial-stress solution of the micropolar continuum.

usage: check.py log.inclusion atoms.final mesh.N.vtu [material file]
Prints the figures and exits 1 if one of the README's bounds is exceeded."""
import re
import sys

import numpy as np

log, atoms, vtu = sys.argv[1:4]
matfile = sys.argv[4] if len(sys.argv) > 4 else "hex2d_example.demfem"
mat = {}
for line in open(matfile):
    w = line.split("#")[0].split()
    if len(w) == 2:
        mat[w[0]] = w[1]
lam, mu, kap = (float(mat[k]) for k in ("lambda", "mu", "kappa"))
T, XLO, YLO, AREA = 1.0, -16.0, -16.0, 32.0 * 32.0

# homogeneous uniaxial stress sigma_xx = t (sigma = lambda tr(eps) I + (2 mu + kappa) eps for a
# symmetric strain and phi = 0): eps_yy = -lambda/(lambda + 2 mu + kappa) eps_xx
c = lam + 2.0 * mu + kap
exx = T / (c - lam * lam / c)
eyy = -lam / c * exx
u_exact = lambda X, Y: np.stack([exx * (X - XLO), eyy * (Y - YLO)], axis=1)
U_exact = 0.5 * T * exx * AREA

# thermo: last row
cols, rows = None, []
for line in open(log):
    w = line.split()
    if w[:1] == ["Step"]:
        cols = w
    elif cols and len(w) == len(cols) and w[0].isdigit():
        rows.append([float(v) for v in w])
th = dict(zip(cols, np.array(rows).T))
ke, pe = th["KinEng"][-1], th["PotEng"][-1]    # thermo_modify norm no: extensive
U = th["f_cpl[3]"][-1] + th["f_cpl[4]"][-1]

# particles: id x y role w X Y
a = np.loadtxt(atoms, skiprows=9)
x, y, role, w, X, Y = a[:, 1], a[:, 2], a[:, 3], a[:, 4], a[:, 5], a[:, 6]
inner = np.hypot(X, Y) < 5.0
A = np.stack([X[inner] - XLO, Y[inner] - YLO, np.ones(inner.sum())], axis=1)
gx = np.linalg.lstsq(A, x[inner] - X[inner], rcond=None)[0]
gy = np.linalg.lstsq(A, y[inner] - Y[inner], rcond=None)[0]
up = np.stack([x - X, y - Y], axis=1)
err_p = np.linalg.norm(up[inner] - u_exact(X[inner], Y[inner])) / np.linalg.norm(
    u_exact(X[inner], Y[inner]))

# mesh: nodes outside the disc (continuum weight 1)
txt = open(vtu).read()
def arr(name, ncomp):
    m = re.search(r'Name="%s"[^>]*>(.*?)</DataArray>' % name, txt, re.S)
    return np.array(m.group(1).split(), float).reshape(-1, ncomp)
disp = arr("displacement", 3)[:, :2]
cw = arr("continuum_weight", 1)[:, 0]
m = re.search(r'<Points>\s*<DataArray[^>]*>(.*?)</DataArray>', txt, re.S)
P = np.array(m.group(1).split(), float).reshape(-1, 3)
cont = cw == 1.0
ue = u_exact(P[cont, 0], P[cont, 1])
err_n = np.linalg.norm(disp[cont] - ue) / np.linalg.norm(ue)

print("uniaxial stress t = %g: exact eps_xx = %.6e, eps_yy = %.6e, strain energy %.6e"
      % (T, exx, eyy, U_exact))
print("particles r < 5 (%d, w = 1): fitted eps_xx = %.6e (%+.2e), eps_yy = %.6e (%+.2e), "
      "eps_xy+eps_yx = %.2e; displacement rel L2 error %.2e"
      % (inner.sum(), gx[0], gx[0] / exx - 1, gy[1], gy[1] / eyy - 1, gx[1] + gy[0], err_p))
print("continuum nodes (w = 0, %d): displacement rel L2 error %.2e" % (cont.sum(), err_n))
print("strain energy (FE + pair) %.6e (%+.2e of the homogeneous value); pe %.6e, pe + U = "
      "%.1e of U (static: pe = -U); kinetic energy %.1e"
      % (U, U / U_exact - 1, pe, (pe + U) / U, ke))
print("roles: %d ghosts, %d fit, %d prescribed nodes"
      % (th["f_cpl[8]"][-1], th["f_cpl[9]"][-1], th["f_cpl[10]"][-1]))
bad = []
if not ke < 1e-15 * U:
    bad.append("not relaxed")
if not abs(pe + U) < 1e-6 * U:
    bad.append("pe != -U: not static")
if not abs(gx[0] / exx - 1) < 5e-4 or not abs(gy[1] / eyy - 1) < 1e-3:
    bad.append("particle strain off the homogeneous solution")
if not err_n < 1.5e-3:
    bad.append("continuum displacement off the homogeneous solution")
for b in bad:
    print("FAILED:", b)
print("%d failed" % len(bad))
sys.exit(1 if bad else 0)
