"""Compare the coupled punch run with the DEM reference (examples/coupled-penetration).

usage: compare.py DEM_TAG COUPLED_TAG [--plot file.png]

Reads TAG.force (penetration, punch force), DEM_TAG.disp (final positions and displacements
of the bed's discs, write_dump of in.punch), COUPLED_TAG.*.vtu (the last mesh dump) and the
two logs log.TAG (loop times).  Prints the punch force rel. L2 over the curve (the coupled
force interpolated at the DEM penetrations), the far-field displacements at 8 points
(DEM: mean displacement of the discs whose reference position lies within a window of
radius 3 around the point; coupled: the FE field there), their relative error
sqrt(sum |u_c - u_d|^2 / sum |u_d|^2), the DEM's own left-right asymmetry, and the speedup:
the ratio of the CPU times of the two punch runs (LAMMPS's loop time times its "% CPU use", i.e.
the wall time each would take on a core of its own; on a shared machine the wall times
themselves vary by 4x between identical runs), with the wall-time ratio printed too.
"""
import glob
import re
import sys
import xml.etree.ElementTree as ET

import numpy as np

WINDOW = 3.0
# far-field points relative to the punch centre on the surface, in punch widths b
# (all at >= 3.25 b from it, outside the particle region of the coupled runs, rp <= 3 b)
POINTS_B = [(0.0, -3.5), (0.0, -4.25), (-3.5, -0.5), (3.5, -0.5),
            (-3.25, -2.0), (3.25, -2.0), (-4.0, -3.0), (4.0, -3.0)]


def last_snapshot(path):
    """the per-atom rows of the last snapshot of a LAMMPS custom dump"""
    text = open(path).read()
    last = text[text.rindex("ITEM: TIMESTEP"):].split("\n")
    start = next(k for k, l in enumerate(last) if l.startswith("ITEM: ATOMS")) + 1
    return np.array([l.split() for l in last[start:] if l.strip()], float)


def force(tag):
    a = np.loadtxt(tag + ".force")
    return a[:, 0], a[:, 1]


def loop_time(tag):
    """wall and CPU seconds of the last run (the punch) of log.TAG; the CPU time is the wall
    time LAMMPS reports times its "% CPU use": the wall time on a core of its own"""
    text = open("log." + tag).read()
    wall = float(re.findall(r"Loop time of (\S+) on", text)[-1])
    cpu = float(re.findall(r"(\S+)% CPU use", text)[-1]) / 100
    return wall, wall * cpu


def vtu(tag):
    f = sorted(glob.glob(tag + ".*.vtu"), key=lambda s: int(s.split(".")[-2]))[-1]
    root = ET.parse(f).getroot()
    pts = root.find(".//Points/DataArray")
    xyz = np.array(pts.text.split(), float).reshape(-1, 3)
    for da in root.iter("DataArray"):
        if da.get("Name") == "displacement":
            n = int(da.get("NumberOfComponents"))
            u = np.array(da.text.split(), float).reshape(-1, n)
    return xyz[:, :2], u[:, :2]


def interp(xy, u, p):
    """bilinear interpolation on a tensor-grid Q4 mesh (a box mesh, or mesh.py's, with or
    without a hole): the four corner nodes of the grid cell that holds p"""
    xs, ys = np.unique(xy[:, 0].round(9)), np.unique(xy[:, 1].round(9))
    index = {(a, b): k for k, (a, b) in enumerate(xy.round(9))}
    i = min(max(np.searchsorted(xs, p[0]) - 1, 0), len(xs) - 2)
    j = min(max(np.searchsorted(ys, p[1]) - 1, 0), len(ys) - 2)
    s = (p[0] - xs[i]) / (xs[i + 1] - xs[i])
    t = (p[1] - ys[j]) / (ys[j + 1] - ys[j])
    node = lambda a, b: u[index[(xs[i + a], ys[j + b])]]
    return ((1 - s) * (1 - t) * node(0, 0) + s * (1 - t) * node(1, 0)
            + (1 - s) * t * node(0, 1) + s * t * node(1, 1))


def main(argv):
    dem, cpl = argv[1], argv[2]
    b = float(argv[argv.index("--b") + 1]) if "--b" in argv else 8.0
    pd, fd = force(dem)
    pc, fc = force(cpl)
    end = min(pd[-1], pc[-1])
    keep = pd <= end + 1e-12
    fci = np.interp(pd[keep], pc, fc)
    e_force = np.linalg.norm(fci - fd[keep]) / np.linalg.norm(fd[keep])

    d = last_snapshot(dem + ".disp")
    ref = d[:, 1:3] - d[:, 3:5]
    c = 0.5 * (ref[:, 0].min() + ref[:, 0].max())
    xy, u = vtu(cpl)
    ytop = xy[:, 1].max()
    num = den = 0.0
    rows = []
    for (a, h) in POINTS_B:
        p = np.array([c + a * b, ytop + h * b])
        sel = np.linalg.norm(ref - p, axis=1) < WINDOW
        ud = d[sel, 3:5].mean(axis=0)
        uc = interp(xy, u, p)
        num += np.sum((uc - ud) ** 2)
        den += np.sum(ud ** 2)
        rows.append((p, sel.sum(), ud, uc))
    e_far = np.sqrt(num / den)
    (wdem, tdem), (wcpl, tcpl) = loop_time(dem), loop_time(cpl)
    # the DEM's own left-right asymmetry (mirror pairs of points), a floor for the far field
    mir = [(k, l) for k, p in enumerate(POINTS_B) for l, q in enumerate(POINTS_B)
           if k < l and p[0] == -q[0] and p[1] == q[1] and p[0] != 0]
    asym = np.sqrt(sum(np.sum((rows[k][2] * [-1, 1] - rows[l][2]) ** 2) for k, l in mir)
                   / sum(np.sum(rows[k][2] ** 2 + rows[l][2] ** 2) for k, l in mir))
    print("force: %d points to penetration %.4g, DEM max %.5g, coupled max %.5g"
          % (keep.sum(), end, fd[keep].max(), fci.max()))
    print("far field (window radius %g): point, discs, DEM u, coupled u" % WINDOW)
    for p, n, ud, uc in rows:
        print("  (%7.2f, %7.2f) %4d  (% .4e, % .4e)  (% .4e, % .4e)" % (p[0], p[1], n, ud[0], ud[1], uc[0], uc[1]))
    # against the mirror-symmetrised DEM field (the continuum's problem is symmetric)
    num_s = den_s = 0.0
    for k, l in mir:
        uk = 0.5 * (rows[k][2] + rows[l][2] * [-1, 1])
        for m, um in ((k, uk), (l, uk * [-1, 1])):
            num_s += np.sum((rows[m][3] - um) ** 2)
            den_s += np.sum(um ** 2)
    print("DEM left-right asymmetry of the far field (mirror pairs, relative): %.3g" % asym)
    print("far field against the mirror-symmetrised DEM (off-axis points): %.3g" % np.sqrt(num_s / den_s))
    print("punch run: DEM wall %.4g s (CPU %.4g s), coupled wall %.4g s (CPU %.4g s), wall ratio %.3g"
          % (wdem, tdem, wcpl, tcpl, wdem / wcpl))
    print("force_rel_l2=%.4g far_field_rel=%.4g speedup=%.4g" % (e_force, e_far, tdem / tcpl))
    if "--plot" in argv:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(5, 3.6))
        ax.plot(pd / b, fd, label="DEM (%s)" % dem)
        ax.plot(pc / b, fc, "--", label="coupled (%s)" % cpl)
        ax.set_xlabel("penetration / punch width")
        ax.set_ylabel("punch force (per unit thickness)")
        ax.legend()
        fig.tight_layout()
        fig.savefig(argv[argv.index("--plot") + 1], dpi=120)
    return e_force, e_far, tdem / tcpl


if __name__ == "__main__":
    main(sys.argv)
