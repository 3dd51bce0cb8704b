"""A graded H8 mesh of the 3d bed for in.punch3d (Gmsh MSH 2.2), optionally with a hole under the punch.

usage: mesh3d.py out.msh DATA b core hx hy growth [hole_r]

The 3d counterpart of mesh.py (whose grading it uses): the mesh
covers the bed of the LAMMPS data file DATA (in.bed3d) as in.punch3d sees it, x and z from 0 to the
box width W, y from 0.5 (the floor's centre plane) to ytop, 0.01 above the highest sphere top;
the punch (a disc of diameter b) sits at (c, yc, c), c = W/2, on the highest sphere top under
it.  Nodes on a tensor grid: along x and z, elements of width hx for |x - c| <= core, growing by
the factor growth per element outside; along y, elements of height hy for y >= ytop - core,
growing down to the floor.  With hole_r, the elements whose eight corners lie within hole_r of
(c, yc, c) are left out: the spheres there are outside the mesh (plain DEM particles).  The
elements of the core that hold no sphere centre (above the rough surface) are left out too, so
that every prescribed node has fit particles under it.
Physical groups: the faces xlo, xhi, zlo, zhi, ylo and the volume bed.
"""
import sys

import numpy as np

from mesh import axis, discs  # (mesh.py, next to this script: the grading, the data-file reader)


def bed(path, b):
    """W, ytop, c, yc of the 3d bed in the data file (rows: id type diameter density x y z)"""
    W, d = discs(path)
    top = d[:, 5] + 0.5 * d[:, 2]
    c = 0.5 * W
    under = np.hypot(d[:, 4] - c, d[:, 6] - c) < 0.5 * b
    return W, top.max() + 0.01, c, top[under].max()


def packing_fraction(path):
    """the bed's packing fraction below its surface layer: of the spheres with centres 3 to
    ytop - 3 above the floor, over that slab (the continuum's rho for in.punch3d)"""
    W, d = discs(path)
    lo, hi = 3.0, (d[:, 5] + 0.5 * d[:, 2]).max() - 3.0
    sel = (d[:, 5] >= lo) & (d[:, 5] < hi)
    return np.sum(np.pi / 6 * d[sel, 2] ** 3) / (W * W * (hi - lo))


def main(a):
    out, data, (b, core, hx, hy, growth) = a[1], a[2], map(float, a[3:8])
    hole_r = float(a[8]) if len(a) > 8 else 0.0
    W, ytop, c, yc = bed(data, b)
    if core > c or core > ytop - 0.5:
        sys.exit("mesh3d.py: core %g exceeds the bed's half-width %g or depth %g" % (core, c, ytop - 0.5))
    xs = axis(0.0, W, c, core, hx, growth, True)
    ys = axis(0.5, ytop, c, core, hy, growth, False)
    zs = xs
    nx, ny, nz = len(xs), len(ys), len(zs)
    node = lambda i, j, k: (k * ny + j) * nx + i + 1
    centres = discs(data)[1][:, 4:7]
    count = np.zeros((nx - 1, ny - 1, nz - 1), int)
    cell = [np.searchsorted(g, centres[:, m]) - 1 for m, g in enumerate((xs, ys, zs))]
    inside = (cell[0] >= 0) & (cell[1] >= 0) & (cell[2] >= 0)
    np.add.at(count, tuple(ci[inside] for ci in cell), 1)
    hexes, faces = [], {"xlo": [], "xhi": [], "zlo": [], "zhi": [], "ylo": []}
    for k in range(nz - 1):
        for j in range(ny - 1):
            for i in range(nx - 1):
                corners = [(xs[i + p], ys[j + q], zs[k + r]) for r in (0, 1) for q in (0, 1) for p in (0, 1)]
                if all((x - c) ** 2 + (y - yc) ** 2 + (z - c) ** 2 < hole_r ** 2 for x, y, z in corners):
                    continue
                centre = 0.5 * (xs[i] + xs[i + 1]) - c, 0.5 * (ys[j] + ys[j + 1]) - yc, 0.5 * (zs[k] + zs[k + 1]) - c
                if abs(centre[0]) < core and abs(centre[2]) < core and centre[1] > -core and count[i, j, k] == 0:
                    continue
                # Gmsh's hexahedron: the face zeta = -1 counterclockwise, then zeta = +1 (x, y, z = xi, eta, zeta)
                hexes.append((node(i, j, k), node(i + 1, j, k), node(i + 1, j + 1, k), node(i, j + 1, k),
                              node(i, j, k + 1), node(i + 1, j, k + 1), node(i + 1, j + 1, k + 1), node(i, j + 1, k + 1)))
                if i == 0:
                    faces["xlo"].append((node(0, j, k), node(0, j, k + 1), node(0, j + 1, k + 1), node(0, j + 1, k)))
                if i == nx - 2:
                    faces["xhi"].append((node(i + 1, j, k), node(i + 1, j + 1, k), node(i + 1, j + 1, k + 1), node(i + 1, j, k + 1)))
                if k == 0:
                    faces["zlo"].append((node(i, j, 0), node(i, j + 1, 0), node(i + 1, j + 1, 0), node(i + 1, j, 0)))
                if k == nz - 2:
                    faces["zhi"].append((node(i, j, k + 1), node(i + 1, j, k + 1), node(i + 1, j + 1, k + 1), node(i, j + 1, k + 1)))
                if j == 0:
                    faces["ylo"].append((node(i, 0, k), node(i + 1, 0, k), node(i + 1, 0, k + 1), node(i, 0, k + 1)))
    used = sorted({n for h in hexes for n in h})
    names = list(faces)
    with open(out, "w") as f:
        f.write("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n%d\n" % (len(names) + 1))
        for tag, name in enumerate(names, start=1):
            f.write('2 %d "%s"\n' % (tag, name))
        f.write('3 %d "bed"\n$EndPhysicalNames\n' % (len(names) + 1))
        f.write("$Nodes\n%d\n" % len(used))
        for n in used:
            k, rest = divmod(n - 1, nx * ny)
            j, i = divmod(rest, nx)
            f.write("%d %.15g %.15g %.15g\n" % (n, xs[i], ys[j], zs[k]))
        f.write("$EndNodes\n$Elements\n%d\n" % (sum(map(len, faces.values())) + len(hexes)))
        e = 0
        for tag, name in enumerate(names, start=1):
            for q in faces[name]:
                e += 1
                f.write("%d 3 2 %d %d %d %d %d %d\n" % (e, tag, tag, *q))
        for h in hexes:
            e += 1
            f.write("%d 5 2 %d %d %s\n" % (e, len(names) + 1, len(names) + 1, " ".join(map(str, h))))
        f.write("$EndElements\n")
    print("mesh %s: %d nodes, %d H8 elements (%d x %d x %d grid%s)"
          % (out, len(used), len(hexes), nx - 1, ny - 1, nz - 1, ", with a hole" if hole_r > 0 else ""))


if __name__ == "__main__":
    main(sys.argv)
