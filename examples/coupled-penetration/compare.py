"""Compare the coupled punch run with the DEM reference (examples/coupled-penetration).

usage: compare.py DEM_TAG COUPLED_TAG [--held DEM_HELD_TAG CPL_HELD_TAG] [--plot file.png]

Reads TAG.force (penetration, punch force), DEM_TAG.disp (final positions and displacements
of the bed's discs, write_dump of in.punch), COUPLED_TAG.*.vtu (the last mesh dump) and the
two logs log.TAG (loop times).  Prints the punch force rel. L2 over the curve (the coupled
force interpolated at the DEM penetrations), the far-field displacements at 8 points
(DEM: mean displacement of the discs whose reference position lies within a window of
radius 3 around the point; coupled: the same mean over the coupled run's discs if it kept
them all, else the FE field there), their relative error sqrt(sum |u_c - u_d|^2 / sum |u_d|^2),
the DEM's own left-right asymmetry, on a large bed the same at 8 points twice as far out
(far_field_rel_outer), and the speedup:
the ratio of the CPU times of the two punch runs (LAMMPS's loop time times its "% CPU use", i.e.
the wall time each would take on a core of its own; on a shared machine the wall times
themselves vary by 4x between identical runs), with the wall-time ratio printed too.
With --held, the displacements of each run are those minus the run of the same model with the
punch held (in.punch -var v 1e-8 -var depth 2.4e-7: the same 12000 steps): the response to the
punch alone, without the bed's own motion (a large bed settled by in.bed is not at rest) or the
coupled reference's drift; the held runs' own displacements at the points are printed.
"""
import glob
import os
import re
import sys
import xml.etree.ElementTree as ET

import numpy as np

WINDOW = 3.0
# far-field points relative to the punch centre on the mesh top, in punch widths b (at 3.25 b to
# 5 b from it; outside the particle region for rp <= 3 b)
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
    """wall and CPU seconds of the last run (the punch) of log.TAG (DIR/log.TAG for DIR/TAG); the CPU time is the wall
    time LAMMPS reports times its "% CPU use": the wall time on a core of its own"""
    text = open(os.path.join(os.path.dirname(tag), "log." + os.path.basename(tag))).read()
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


# the mirror pairs of POINTS_B, for the DEM's left-right asymmetry
MIRROR = [(k, l) for k, p in enumerate(POINTS_B) for l, q in enumerate(POINTS_B)
          if k < l and p[0] == -q[0] and p[1] == q[1] and p[0] != 0]


def rel(a, b):
    """the relative error of a against b: sqrt(sum |a - b|^2 / sum |b|^2)"""
    return np.sqrt(np.sum((np.asarray(a) - b) ** 2) / np.sum(np.asarray(b) ** 2))


def symmetrised(u):
    """the displacements u at POINTS_B averaged with their mirror images (x -> -x): on the axis
    ux = 0, at a mirror pair the mean of one and the other's mirror image"""
    u = np.asarray(u, float)
    s = u * [0, 1]
    for k, l in MIRROR:
        s[k] = 0.5 * (u[k] + u[l] * [-1, 1])
        s[l] = s[k] * [-1, 1]
    return s


def asymmetry(u):
    """the left-right asymmetry of the displacements u at POINTS_B over the mirror pairs"""
    return np.sqrt(sum(np.sum((u[k] * [-1, 1] - u[l]) ** 2) for k, l in MIRROR)
                   / sum(np.sum(u[k] ** 2 + u[l] ** 2) for k, l in MIRROR))


def far_field(points, d, cd, xy, u):
    """the rows (point, discs, DEM u, coupled u) and the errors at points: the error, the DEM's
    left-right asymmetry over the mirror pairs and the error against the mirror-symmetrised DEM
    (at the off-axis points).
    DEM u: the mean displacement of the discs whose reference position lies within WINDOW of the
    point.  Coupled u: the same mean over the coupled run's discs if it kept every one of those
    discs (a point inside its particle region), else the FE field at the point."""
    ref = d[:, 1:3] - d[:, 3:5]
    kept = set(cd[:, 0].astype(int))
    rows = []
    for p in points:
        sel = np.linalg.norm(ref - p, axis=1) < WINDOW
        ud = d[sel, 3:5].mean(axis=0)
        ids = d[sel, 0].astype(int)
        if kept.issuperset(ids):
            uc = cd[np.isin(cd[:, 0].astype(int), ids), 3:5].mean(axis=0)
        else:
            uc = interp(xy, u, p)
        rows.append((p, sel.sum(), ud, uc, kept.issuperset(ids)))
    ud, uc = np.array([r[2] for r in rows]), np.array([r[3] for r in rows])
    off = [m for pair in MIRROR for m in pair]
    return rows, rel(uc, ud), asymmetry(ud), rel(uc[off], symmetrised(ud)[off])


def force_errors(pd, fd, pc, fc):
    """the rel. L2 of the force curve (pc, fc) against (pd, fd), the first taken at the
    penetrations pd up to the end of the shorter curve: over the whole curve and up to the peak
    of fd; and that range (the mask of pd), the first curve there, the peak's index + 1"""
    end = min(pd[-1], pc[-1])
    keep = pd <= end + 1e-12
    fci = np.interp(pd[keep], pc, fc)
    pk = np.argmax(fd[keep]) + 1
    return rel(fci, fd[keep]), rel(fci[:pk], fd[keep][:pk]), keep, fci, pk


def rings(ref, ytop, b):
    """the far-field point sets: the default points, and on a bed at least twice as deep and wide
    as they reach (reference positions ref, mesh top ytop) the same pattern at twice the distance
    (OUTER): (name, scale)"""
    out = [("", 1.0)]
    reach = 2 * max(-h for a, h in POINTS_B) * b, 2 * max(a for a, h in POINTS_B) * b
    if ytop - 2 * reach[0] > ref[:, 1].min() and 2 * reach[1] < 0.5 * (ref[:, 0].max() - ref[:, 0].min()):
        out.append(("_outer", 2.0))
    return out


def points(c, ytop, b, s):
    """POINTS_B at s times their distances from the punch centre c on the mesh top ytop"""
    return [np.array([c + s * a * b, ytop + s * h * b]) for a, h in POINTS_B]


def main(argv):
    dem, cpl = argv[1], argv[2]
    b = float(argv[argv.index("--b") + 1]) if "--b" in argv else 8.0
    pd, fd = force(dem)
    pc, fc = force(cpl)
    e_force, e_peak, keep, fci, pk = force_errors(pd, fd, pc, fc)
    end = min(pd[-1], pc[-1])

    d = last_snapshot(dem + ".disp")
    cd = last_snapshot(cpl + ".disp")
    xy, u = vtu(cpl)
    held = None
    if "--held" in argv:
        k = argv.index("--held")
        held = (last_snapshot(argv[k + 1] + ".disp"), last_snapshot(argv[k + 2] + ".disp"), vtu(argv[k + 2]))
        for a, h in ((d, held[0]), (cd, held[1])):
            assert np.array_equal(a[:, 0], h[:, 0]), "a held run must have its punch run's discs"
        assert np.array_equal(xy, held[2][0]), "the held coupled run must have the coupled run's mesh"
    ref = d[:, 1:3] - d[:, 3:5]
    c = 0.5 * (ref[:, 0].min() + ref[:, 0].max())
    ytop = xy[:, 1].max()
    print("force: %d points to penetration %.4g, DEM max %.5g, coupled max %.5g; rel. L2 up to the DEM "
          "peak (penetration %.4g) %.4g" % (keep.sum(), end, fd[keep].max(), fci.max(), pd[keep][pk - 1], e_peak))
    errors = {}
    for name, s in rings(ref, ytop, b):
        pts = points(c, ytop, b, s)
        rows, e_far, asym, e_sym = far_field(pts, d, cd, xy, u)
        if held:
            hrows = far_field(pts, held[0], held[1], *held[2])[0]
            print("far field%s of the held runs (DEM u, coupled u):" % name)
            for r, h in zip(rows, hrows):
                print("  (%7.2f, %7.2f)  (% .4e, % .4e)  (% .4e, % .4e)" % (*r[0], *h[2], *h[3]))
            print("far field%s without the held runs subtracted: error %.4g" % (name, e_far))
            dd, cc = d.copy(), cd.copy()
            dd[:, 3:5] -= held[0][:, 3:5]
            dd[:, 1:3] -= held[0][:, 3:5]  # the reference positions (x - u) stay those of the bed
            cc[:, 3:5] -= held[1][:, 3:5]
            cc[:, 1:3] -= held[1][:, 3:5]
            rows, e_far, asym, e_sym = far_field(pts, dd, cc, xy, u - held[2][1])
        errors[name] = e_far
        print("far field%s (points at %g x the default distances, window radius %g): point, discs, "
              "DEM u, coupled u (p: from the coupled run's discs, else the FE field)" % (name, s, WINDOW))
        for p, n, ud, uc, fromp in rows:
            print("  (%7.2f, %7.2f) %4d  (% .4e, % .4e)  (% .4e, % .4e) %s"
                  % (p[0], p[1], n, ud[0], ud[1], uc[0], uc[1], "p" if fromp else ""))
        print("far field%s: DEM left-right asymmetry (mirror pairs, relative) %.3g, error against the "
              "mirror-symmetrised DEM (off-axis points) %.3g" % (name, asym, e_sym))
        if name:
            print("far_field_rel%s=%.4g" % (name, e_far))
    (wdem, tdem), (wcpl, tcpl) = loop_time(dem), loop_time(cpl)
    print("punch run: DEM wall %.4g s (CPU %.4g s), coupled wall %.4g s (CPU %.4g s), wall ratio %.3g"
          % (wdem, tdem, wcpl, tcpl, wdem / wcpl))
    print("force_rel_l2=%.4g far_field_rel=%.4g speedup=%.4g" % (e_force, errors[""], tdem / tcpl))
    if "--plot" in argv:
        plot_force(argv[argv.index("--plot") + 1], b, (pd, fd, dem), (pc, fc, cpl),
                   "penetration / punch width", "punch force (per unit thickness)")
    return e_force, errors[""], tdem / tcpl


def plot_force(path, b, dem, cpl, xlabel, ylabel):
    """the two force curves (penetration, force, tag) against the penetration in punch widths"""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.plot(dem[0] / b, dem[1], label="DEM (%s)" % dem[2])
    ax.plot(cpl[0] / b, cpl[1], "--", label="coupled (%s)" % cpl[2])
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main(sys.argv)
