"""Compare the coupled 3d punch run with the DEM reference (examples/coupled-penetration, 3d).

usage: compare3d.py DEM_TAG COUPLED_TAG [--b B] [--plot file.png]

The 3d counterpart of compare.py (whose readers it uses): the
punch force rel. L2 over the curve (the coupled force interpolated at the DEM penetrations), the
far-field displacements at the points of compare.py (POINTS_B, in punch diameters b from the
punch centre on the mesh top, 3.25 b to 5 b from it) in each of the two vertical planes x-y
and z-y through the punch axis (14 points), the DEM's as the mean displacement of the spheres whose reference position lies
within WINDOW of the point, the coupled run's as the FE field there (trilinear on the tensor
grid of mesh3d.py); the error sqrt(sum |u_c - u_d|^2 / sum |u_d|^2), the DEM's own asymmetry
over the mirror pairs (x -> -x, z -> -z), the error against the mirror-symmetrised DEM, and the
speedup: the ratio of the CPU times of the two punch runs.
"""
import glob
import sys
import xml.etree.ElementTree as ET

import numpy as np

from compare import POINTS_B, force, force_errors, last_snapshot, loop_time, plot_force  # (compare.py, next to this script)

WINDOW = 2.0


def points(c, ytop, cz, b):
    """the far-field points and the mirror pairs (index pairs) among them"""
    pts, pairs = [], []
    for a, h in POINTS_B:
        if a < 0.0:  # its mirror image (a > 0) adds the pair
            continue
        if a == 0.0:
            pts.append(np.array([c, ytop + h * b, cz]))
            continue
        for axis in (0, 2):
            for s in (-1, 1):
                p = np.array([c, ytop + h * b, cz])
                p[axis] += s * a * b
                pts.append(p)
            pairs.append((len(pts) - 2, len(pts) - 1, axis))
    return pts, pairs


def vtu3(tag):
    f = sorted(glob.glob(tag + ".*.vtu"), key=lambda s: int(s.split(".")[-2]))[-1]
    root = ET.parse(f).getroot()
    xyz = np.array(root.find(".//Points/DataArray").text.split(), float).reshape(-1, 3)
    for da in root.iter("DataArray"):
        if da.get("Name") == "displacement":
            u = np.array(da.text.split(), float).reshape(-1, int(da.get("NumberOfComponents")))
    return xyz, u[:, :3]


def interp3(xyz, u, p):
    """trilinear interpolation on a tensor-grid H8 mesh: the eight corners of the cell of p"""
    g = [np.unique(xyz[:, m].round(9)) for m in range(3)]
    index = {tuple(q): k for k, q in enumerate(xyz.round(9))}
    cell, t = [], []
    for m in range(3):
        i = min(max(np.searchsorted(g[m], p[m]) - 1, 0), len(g[m]) - 2)
        cell.append(i)
        t.append((p[m] - g[m][i]) / (g[m][i + 1] - g[m][i]))
    out = np.zeros(3)
    for a in (0, 1):
        for b in (0, 1):
            for c in (0, 1):
                wgt = (t[0] if a else 1 - t[0]) * (t[1] if b else 1 - t[1]) * (t[2] if c else 1 - t[2])
                out += wgt * u[index[(g[0][cell[0] + a], g[1][cell[1] + b], g[2][cell[2] + c])]]
    return out


def main(argv):
    dem, cpl = argv[1], argv[2]
    b = float(argv[argv.index("--b") + 1]) if "--b" in argv else 4.0
    pd, fd = force(dem)
    pc, fc = force(cpl)
    e_force, e_peak, keep, fci, pk = force_errors(pd, fd, pc, fc)
    end = min(pd[-1], pc[-1])
    print("force: %d points to penetration %.4g, DEM max %.5g, coupled max %.5g; rel. L2 up to the DEM "
          "peak (penetration %.4g) %.4g" % (keep.sum(), end, fd[keep].max(), fci.max(), pd[keep][pk - 1], e_peak))
    d = last_snapshot(dem + ".disp")
    xyz, u = vtu3(cpl)
    ref = d[:, 1:4] - d[:, 4:7]
    c = 0.5 * (ref[:, 0].min() + ref[:, 0].max())
    cz = 0.5 * (ref[:, 2].min() + ref[:, 2].max())
    pts, pairs = points(c, xyz[:, 1].max(), cz, b)
    print("far field (window radius %g): point, spheres, DEM u, coupled u (the FE field)" % WINDOW)
    ud, uc = [], []
    for p in pts:
        sel = np.linalg.norm(ref - p, axis=1) < WINDOW
        ud.append(d[sel, 4:7].mean(axis=0))
        uc.append(interp3(xyz, u, p))
        print("  (%6.2f, %6.2f, %6.2f) %4d  (% .3e, % .3e, % .3e)  (% .3e, % .3e, % .3e)"
              % (*p, sel.sum(), *ud[-1], *uc[-1]))
    ud, uc = np.array(ud), np.array(uc)
    e_far = np.sqrt(np.sum((uc - ud) ** 2) / np.sum(ud ** 2))
    # mirror pairs: (k, l) mirrored in axis m (x -> -x or z -> -z)
    num = den = num_s = den_s = 0.0
    for k, l, m in pairs:
        flip = np.ones(3)
        flip[m] = -1
        num += np.sum((ud[k] * flip - ud[l]) ** 2)
        den += np.sum(ud[k] ** 2 + ud[l] ** 2)
        uk = 0.5 * (ud[k] + ud[l] * flip)
        for n, um in ((k, uk), (l, uk * flip)):
            num_s += np.sum((uc[n] - um) ** 2)
            den_s += np.sum(um ** 2)
    print("far field: DEM asymmetry (mirror pairs, relative) %.3g, error against the mirror-symmetrised "
          "DEM (off-axis points) %.3g" % (np.sqrt(num / den), np.sqrt(num_s / den_s)))
    (wdem, tdem), (wcpl, tcpl) = loop_time(dem), loop_time(cpl)
    print("punch run: DEM wall %.4g s (CPU %.4g s), coupled wall %.4g s (CPU %.4g s), wall ratio %.3g"
          % (wdem, tdem, wcpl, tcpl, wdem / wcpl))
    print("force_rel_l2=%.4g far_field_rel=%.4g speedup=%.4g" % (e_force, e_far, tdem / tcpl))
    if "--plot" in argv:
        plot_force(argv[argv.index("--plot") + 1], b, (pd, fd, dem), (pc, fc, cpl),
                   "penetration / punch diameter", "punch force")
    return e_force, e_far, tdem / tcpl


if __name__ == "__main__":
    main(sys.argv)
