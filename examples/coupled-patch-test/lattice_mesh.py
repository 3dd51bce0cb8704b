#!/usr/bin/env python3
"""T3 meshes whose vertices are sites of the patch test's hexagonal lattice (d = 1) and whose
edges lie on lattice lines (equilateral triangles of side 2), so that no bond crosses an element
edge: the shape functions are affine along every bond (demfem_formulation.rst, section 4.3,
condition 2).  y runs from 0 to 8 sqrt(3), the 16 rows of in.patch2d and in.tilted2d.

Usage: lattice_mesh.py XLO XHI OUT.msh   (XLO, XHI integers): the two x ends vertical, closed by
       right-angled halves of the triangles (in.patch2d);
       lattice_mesh.py --tilted ILO IHI OUT.msh   (ILO, IHI even): a parallelogram whose two ends
       are the lattice lines at 60 degrees through the sites (i, 0), i = ILO and IHI, where site
       (i, m) is at (i + m/2, m sqrt(3)/2): every element is a whole triangle (in.tilted2d).
Writes Gmsh ASCII 2.2.
"""
import math
import sys


def rows(xlo, xhi, nrow=8):
    """vertex rows k = 0..nrow at y = k sqrt(3): x = xlo + (k % 2) + 2 i, plus the two ends"""
    out = []
    for k in range(nrow + 1):
        xs = set(range(xlo + k % 2, xhi + 1, 2)) | {xlo, xhi}
        out.append(sorted(xs))
    return out


def tilted(ilo, ihi):
    """the parallelogram of side-2 triangles between the 60-degree lattice lines i = ilo, ihi:
    vertices at the sites (2 I, 2 J), J = 0..8"""
    r3 = math.sqrt(3.0)
    cols = range(ilo // 2, ihi // 2 + 1)
    ids, nodes = {}, []
    for J in range(9):
        for I in cols:
            ids[(I, J)] = len(nodes) + 1
            nodes.append((2 * I + J, J * r3))
    tris = []
    for J in range(8):
        for I in cols[:-1]:
            tris.append((ids[(I, J)], ids[(I + 1, J)], ids[(I, J + 1)]))
            tris.append((ids[(I + 1, J)], ids[(I + 1, J + 1)], ids[(I, J + 1)]))
    return nodes, tris


def boxed(xlo, xhi):
    r3 = math.sqrt(3.0)
    R = rows(xlo, xhi)
    ids, nodes = {}, []
    for k, xs in enumerate(R):
        for x in xs:
            ids[(x, k)] = len(nodes) + 1
            nodes.append((x, k * r3))
    tris = []
    for k in range(len(R) - 1):
        B, T = R[k], R[k + 1]
        i = j = 0
        while i < len(B) - 1 or j < len(T) - 1:
            # advance along the row whose next point comes first (the bottom one on a tie)
            if j == len(T) - 1 or (i < len(B) - 1 and B[i + 1] <= T[j + 1]):
                tris.append((ids[(B[i], k)], ids[(B[i + 1], k)], ids[(T[j], k + 1)]))
                i += 1
            else:
                tris.append((ids[(B[i], k)], ids[(T[j + 1], k + 1)], ids[(T[j], k + 1)]))
                j += 1
    return nodes, tris


def main():
    if sys.argv[1] == "--tilted":
        ilo, ihi, path = int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
        if ilo % 2 or ihi % 2 or ihi <= ilo:
            raise SystemExit("lattice_mesh.py --tilted: ILO < IHI, both even")
        nodes, tris = tilted(ilo, ihi)
    else:
        nodes, tris = boxed(int(sys.argv[1]), int(sys.argv[2]))
        path = sys.argv[3]
    with open(path, "w") as f:
        f.write("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n")
        f.write("$PhysicalNames\n1\n2 1 \"solid\"\n$EndPhysicalNames\n")
        f.write("$Nodes\n%d\n" % len(nodes))
        for n, (x, y) in enumerate(nodes):
            f.write("%d %.17g %.17g 0\n" % (n + 1, x, y))
        f.write("$EndNodes\n$Elements\n%d\n" % len(tris))
        for e, t in enumerate(tris):
            f.write("%d 2 2 1 1 %d %d %d\n" % (e + 1, *t))
        f.write("$EndElements\n")


if __name__ == "__main__":
    main()
