"""fix demfem with a layered continuum: a material per element (issue 8, item 3: a
depth-dependent material, as Hertz contacts under gravity need).

The coupled bonded column of examples/coupled-column (particles on top, 22 <= y <= 40; a Q4
continuum below, 0 <= y <= 34, fixed at y = 0; damped to rest under gravity), with the
continuum below y = 12 four times stiffer (lambda, mu, kappa x 4) and twice as dense.  The
static state is the layered uniaxial-strain column

    sigma_yy(y) = -g int_y^H rho(y') dy',   u_y(y) = int_0^y sigma_yy(y') / M(y') dy',

M = lambda + 2 mu + kappa, rho the lattice's density above y = 12 (particles included) and
twice it below.  The layers are given two ways, which must agree to round-off:
  * constants as formulas of the reference position (atom-style variables of y, evaluated at
    the element centroids), on the example's box mesh (examples/coupled-column/in.column-layered);
  * a Gmsh mesh of the same grid with the physical surfaces "lower" and "upper", and a second
    material keyword for the elements of "lower".
Both are compared with the layered solution (continuum nodes with w = 0, to the coupling's
error of the uniform column, 3.6e-4 of the top settlement), and the uniform solution is shown
to miss by far more.  Bad input: an unknown element set, a formula that makes some element's
material not positive definite, two whole-mesh materials, a missing constant, and a
lithostatic prestress over a varying density.
"""

import math
import os
import unittest

import numpy as np

import demfem_testing as dt

RHO, G = 1.1547005, 0.03
LAM, MU, KAPPA = 216.50635, 216.50635, 866.02540
M0 = LAM + 2 * MU + KAPPA
YL = 12.0              # the layer boundary (an element boundary of the 5 x 17 grid)
STIFF, HEAVY = 4.0, 2.0
NSTEPS = 15000

with open(os.path.join(dt.ROOT, "examples", "coupled-column", "in.column")) as fh:
    SCRIPT = fh.read()
MATERIAL = "material lambda 216.50635 mu 216.50635 kappa 866.02540 beta 50.0 rho 1.1547005 j 0.1"
MESH = "mesh box Q4 5 17 0.0 10.0 0.0 34.0"
assert MATERIAL in SCRIPT and MESH in SCRIPT

with open(os.path.join(dt.ROOT, "examples", "coupled-column", "in.column-layered")) as fh:
    BY_FORMULA = fh.read()
assert "material lambda v_lam mu v_lam kappa v_kap beta 50.0 rho v_rho j 0.1" in BY_FORMULA
assert 'variable     lam atom "216.50635*(1+3*(y<12))"' in BY_FORMULA
BY_SET = SCRIPT.replace(MESH, "mesh gmsh column.msh").replace(
    MATERIAL, MATERIAL + " &\n             material lambda %.17g mu %.17g kappa %.17g beta 50.0 "
    "rho %.17g j 0.1 elements lower" % (LAM * STIFF, MU * STIFF, KAPPA * STIFF, RHO * HEAVY))


def write_column_msh(path):
    """the example's 5 x 17 grid over [0, 10] x [0, 34] as Gmsh MSH 2.2: physical lines xlo,
    xhi, ylo, surfaces lower (y < 12) and upper"""
    xs, ys = np.linspace(0, 10, 6), np.linspace(0, 34, 18)
    nx = len(xs)
    node = lambda i, j: j * nx + i + 1
    elems = []
    for j in range(len(ys) - 1):
        elems.append((1, 1, (node(0, j), node(0, j + 1))))
        elems.append((1, 2, (node(nx - 1, j), node(nx - 1, j + 1))))
    for i in range(nx - 1):
        elems.append((1, 3, (node(i, 0), node(i + 1, 0))))
    for j in range(len(ys) - 1):
        for i in range(nx - 1):
            phys = 4 if ys[j + 1] <= YL + 1e-9 else 5
            elems.append((3, phys, (node(i, j), node(i + 1, j), node(i + 1, j + 1), node(i, j + 1))))
    with open(path, "w") as f:
        f.write("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n5\n")
        f.write('1 1 "xlo"\n1 2 "xhi"\n1 3 "ylo"\n2 4 "lower"\n2 5 "upper"\n$EndPhysicalNames\n')
        f.write("$Nodes\n%d\n" % (nx * len(ys)))
        for j, y in enumerate(ys):
            for i, x in enumerate(xs):
                f.write("%d %.17g %.17g 0\n" % (node(i, j), x, y))
        f.write("$EndNodes\n$Elements\n%d\n" % len(elems))
        for k, (t, phys, nodes) in enumerate(elems, start=1):
            f.write("%d %d 2 %d %d %s\n" % (k, t, phys, phys, " ".join(map(str, nodes))))
        f.write("$EndElements\n")


def layered_uy(y, H):
    """u_y of the layered column at heights y <= H: the integral of sigma_yy / M, in closed
    form per layer"""
    y = np.asarray(y, dtype=float)
    rl, ml = RHO * HEAVY, M0 * STIFF     # the lower layer
    def lower(t):    # sigma = -g (rho (H - YL) + rl (YL - t)) below YL
        return -G / ml * (RHO * (H - YL) * t + rl * (YL * t - 0.5 * t * t))
    upper = lower(YL) - (G * RHO / M0) * (H * (y - YL) - 0.5 * (y * y - YL * YL))
    return np.where(y <= YL, lower(y), upper)


def uniform_uy(y, H):
    return -(RHO * G / M0) * (H * y - 0.5 * y * y)


@unittest.skipIf(dt.intree_lmp() is None, "needs lmp")
class LayeredColumn(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.formula = dt.run_lammps(BY_FORMULA)
        r = dt.run_lammps("print ready\n")
        write_column_msh(r.path("column.msh"))
        cls.byset = dt.run_lammps(BY_SET, workdir=r.workdir)

    def nodal(self, r):
        v = dt.read_vtu(r.path("mesh.%d.vtu" % NSTEPS))
        P, U = v["points"], v["displacement"].reshape(-1, 3)
        order = np.lexsort((P[:, 0], P[:, 1]))
        return P[order], U[order]

    def test_layered_settlement(self):
        atoms = self.formula.dump("atoms.dump")
        Y = atoms[max(atoms)]["f_cpl[7]"]
        H = Y.max() + math.sqrt(3) / 4
        P, U = self.nodal(self.formula)
        ys = sorted(set(np.round(P[P[:, 1] <= 22.0 + 1e-9, 1], 9)))
        unode = np.array([U[np.abs(P[:, 1] - y) < 1e-9, 1].mean() for y in ys])
        exact = layered_uy(np.array(ys), H)
        scale = abs(layered_uy(np.array([22.0]), H)[0])
        err = np.max(np.abs(unode - exact)) / scale
        miss = np.max(np.abs(uniform_uy(np.array(ys), H) - exact)) / scale
        self.assertIn("a material per element", self.formula.log)
        print("\n  layered column (formulas): continuum nodes %.1e of the settlement at y = 22 "
              "(%.6e); the uniform column's solution misses by %.2f" % (err, scale, miss))
        self.assertLess(err, 1e-3)
        self.assertGreater(miss, 0.3)

    def test_element_set_equals_formula(self):
        P1, U1 = self.nodal(self.formula)
        P2, U2 = self.nodal(self.byset)
        self.assertLess(np.max(np.abs(P1 - P2)), 1e-12)
        d = float(np.max(np.abs(U1 - U2)) / np.max(np.abs(U1)))
        print("\n  layered column: Gmsh element set against formulas, nodal displacements %.1e" % d)
        self.assertLess(d, 1e-10)


HEAD = SCRIPT[:SCRIPT.index("timestep")]


@unittest.skipIf(dt.intree_lmp() is None, "needs lmp")
class MaterialErrors(unittest.TestCase):
    def expect(self, script, pattern, files=None):
        r = dt.run_lammps(script + "run 0\n", check=False, files=files)
        self.assertNotEqual(r.returncode, 0)
        self.assertTrue(any(pattern in e for e in r.errors()), r.errors())

    def test_unknown_set(self):
        self.expect(HEAD.replace(MATERIAL, MATERIAL + " material " + MATERIAL[9:] +
                                 " elements nosuch"),
                    "Fix demfem: material for elements nosuch:")

    def test_not_positive_definite_somewhere(self):
        script = HEAD.replace("fix          cpl", 'variable kap atom "866.0254*(y>4)-1"\n'
                              "fix          cpl").replace("kappa 866.02540", "kappa v_kap")
        self.expect(script, "Fix demfem: material at element 0 (centroid (1, 1, 0)): "
                    "micropolar material not positive definite")

    def test_twice_for_the_whole_mesh(self):
        self.expect(HEAD.replace(MATERIAL, MATERIAL + " " + MATERIAL),
                    "material given twice for the whole mesh")

    def test_missing_constant(self):
        self.expect(HEAD.replace(" rho 1.1547005 j 0.1", " j 0.1"),
                    "Fix demfem: material (constants): constant rho is missing")

    def test_lithostatic_needs_one_density(self):
        script = BY_FORMULA[:BY_FORMULA.index("timestep")].replace(
            "gravity grav", "gravity grav prestress lithostatic 0.5 40.0")
        self.expect(script, "prestress lithostatic needs one density rho over the mesh")


if __name__ == "__main__":
    unittest.main()
