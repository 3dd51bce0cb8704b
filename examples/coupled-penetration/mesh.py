"""A graded Q4 mesh of the bed for in.punch (Gmsh MSH 2.2), optionally with a hole under the punch.

usage: mesh.py out.msh DATA b core hx hy growth [hole_r]

The mesh covers the bed of the LAMMPS data file DATA (in.bed) as in.punch sees it: x from 0 to
the box width W, y from 0.5 (the floor's centre line) to ytop, 0.01 above the highest disc top
(in.punch's ymesh); the punch of width b sits at c = W/2 on the highest disc top under it, yc
(in.punch's ysurf).  Nodes on a tensor grid: along x, elements of width hx for
|x - c| <= core, then growing by the factor growth per element out to x = 0 and x = W; along y,
elements of height hy for y >= ytop - core, then growing down to y = ybot (the last element on
each side is stretched so that the grid ends exactly at the boundary).  With hole_r, the
elements whose four corners lie within hole_r of (c, yc) (the punch centre on the surface) are
left out: the discs there are outside the mesh (fix demfem: free particles with w = 1,
integrated as plain DEM).  hole_r must lie inside the overlap's inner radius (in.punch:
rp - ramp - 2, where the ghosts start) by about an element diagonal, so that the prescribed
nodes at the hole's edge have fit particles under them.  The elements of the core that hold
no disc centre (above the bed's rough surface) are left out too, for the same reason.
Physical groups: the lines xlo, xhi, ylo and the surface bed.
"""
import sys

import numpy as np


def graded(length, h, growth):
    """element sizes from h growing by growth, summing exactly to length"""
    sizes = []
    while sum(sizes) + h <= length * (1 + 1e-9):
        sizes.append(h)
        h *= growth
    rest = length - sum(sizes)
    if rest > 1e-9:
        if sizes and rest < 0.5 * sizes[-1]:
            sizes[-1] += rest
        else:
            sizes.append(rest)
    return sizes


def axis(lo, hi, c, core, h, growth, two_sided):
    """grid coordinates: uniform h over the core [c - core, c + core], graded outside"""
    if two_sided:
        n = max(1, round(core / h))
        inner = [c + (i - n) * h for i in range(2 * n + 1)]
    else:  # core at the top end hi only
        n = max(1, round(core / h))
        inner = [hi - (n - i) * h for i in range(n + 1)]
    left = inner[0]
    out = [left]
    for s in graded(left - lo, h * growth, growth):
        out.append(out[-1] - s)
    coords = out[::-1] + inner[1:]
    if two_sided:
        for s in graded(hi - inner[-1], h * growth, growth):
            coords.append(coords[-1] + s)
    coords[0] = lo
    coords[-1] = hi
    return coords


def discs(path):
    """W and the bed's discs (rows: id type diameter density x y z) of a data file (Atoms # sphere)"""
    lines = open(path).read().split("\n")
    W = next(float(l.split()[1]) for l in lines if l.endswith("xlo xhi"))
    start = next(k for k, l in enumerate(lines) if l.startswith("Atoms")) + 2
    a = np.array([l.split() for l in lines[start:lines.index("", start)]], float)
    return W, a[a[:, 1] == 1]


def bed(path, b):
    """W, ytop, c, yc of the bed in the data file"""
    W, d = discs(path)
    top = d[:, 5] + 0.5 * d[:, 2]
    c = 0.5 * W
    return W, top.max() + 0.01, c, top[np.abs(d[:, 4] - c) < 0.5 * b].max()


def packing_fraction(path):
    """the bed's packing fraction below its surface layer: of the discs with centres 5 to
    ytop - 5 above the floor, over that band (the continuum's rho for in.punch)"""
    W, d = discs(path)
    lo, hi = 5.0, (d[:, 5] + 0.5 * d[:, 2]).max() - 5.0
    sel = (d[:, 5] >= lo) & (d[:, 5] < hi)
    return np.sum(np.pi / 4 * d[sel, 2] ** 2) / (W * (hi - lo))


def main(a):
    out, data, (b, core, hx, hy, growth) = a[1], a[2], map(float, a[3:8])
    hole_r = float(a[8]) if len(a) > 8 else 0.0
    W, ytop, c, yc = bed(data, b)
    ybot = 0.5
    if core > c or core > ytop - ybot:
        sys.exit("mesh.py: core %g exceeds the bed's half-width %g or depth %g" % (core, c, ytop - ybot))
    centres = discs(data)[1][:, 4:6]
    xs = axis(0.0, W, c, core, hx, growth, True)
    ys = axis(ybot, ytop, c, core, hy, growth, False)
    nx = len(xs)
    # disc centres per grid cell (the discs below ybot, outside the grid, are not counted)
    count = np.zeros((len(ys) - 1, nx - 1), int)
    row, col = np.searchsorted(ys, centres[:, 1]) - 1, np.searchsorted(xs, centres[:, 0]) - 1
    inside = (row >= 0) & (col >= 0)
    np.add.at(count, (row[inside], col[inside]), 1)
    quads = []
    for j in range(len(ys) - 1):
        for i in range(nx - 1):
            if all((xs[i + a] - c) ** 2 + (ys[j + b] - yc) ** 2 < hole_r ** 2 for a in (0, 1) for b in (0, 1)):
                continue
            # the empty elements of the core (above the bed's rough surface): under the particles
            # their nodes would be prescribed by no fit particle (a singular fit)
            centre = 0.5 * (xs[i] + xs[i + 1]) - c, 0.5 * (ys[j] + ys[j + 1]) - yc
            if abs(centre[0]) < core and centre[1] > -core and count[j, i] == 0:
                continue
            n0 = j * nx + i + 1
            quads.append((n0, n0 + 1, n0 + 1 + nx, n0 + nx))
    used = sorted({n for q in quads for n in q})
    lines = {"xlo": [], "xhi": [], "ylo": []}
    for j in range(len(ys) - 1):
        lines["xlo"].append((j * nx + 1, (j + 1) * nx + 1))
        lines["xhi"].append(((j + 1) * nx, (j + 2) * nx))
    for i in range(nx - 1):
        lines["ylo"].append((i + 1, i + 2))
    with open(out, "w") as f:
        f.write("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n4\n")
        f.write('1 1 "xlo"\n1 2 "xhi"\n1 3 "ylo"\n2 4 "bed"\n$EndPhysicalNames\n')
        f.write("$Nodes\n%d\n" % len(used))
        for n in used:
            j, i = divmod(n - 1, nx)
            f.write("%d %.15g %.15g 0\n" % (n, xs[i], ys[j]))
        f.write("$EndNodes\n$Elements\n%d\n" % (sum(map(len, lines.values())) + len(quads)))
        k = 0
        for tag, name in enumerate(("xlo", "xhi", "ylo"), start=1):
            for l in lines[name]:
                k += 1
                f.write("%d 1 2 %d %d %d %d\n" % (k, tag, tag, *l))
        for q in quads:
            k += 1
            f.write("%d 3 2 4 4 %d %d %d %d\n" % (k, *q))
        f.write("$EndElements\n")
    print("mesh %s: %d nodes, %d Q4 elements (%d x %d grid%s)"
          % (out, len(used), len(quads), nx - 1, len(ys) - 1, ", with a hole" if hole_r > 0 else ""))


if __name__ == "__main__":
    main(sys.argv)
