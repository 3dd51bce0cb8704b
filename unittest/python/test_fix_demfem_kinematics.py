"""fix demfem kinematics (doc/src/demfem_formulation.rst, sections 5 and 6), through the Python API.

1. Affine exactness, on Q4 and T3 (2d) and H8 and T4 (3d) box meshes that reach under the
   particle region (so that there are prescribed nodes and fit particles):
   ``fix_modify cpl affine G t`` imposes u = G Y + t (microrotation = macro-rotation) on the
   free nodes and q = G X + t on the free particles; the fix fits the prescribed nodes to the
   fit particles by least squares and interpolates the ghosts.  An affine field lies in the
   FE space, so
     - the fit residual (f_cpl[11], f_cpl[12]) is at round-off,
     - every prescribed node carries G Y + t and the macro-rotation,
     - every ghost sits at X + G X + t with theta = the macro-rotation,
   all checked here against the affine map itself (not against the code).
2. Ghosts follow the FE interpolation of a non-affine field: after a short dynamic run with
   random particle velocities, every ghost's displacement and rotation equal the bilinear
   (Q4) / trilinear (H8) interpolation of the nodal values read back from the fix's global
   array, evaluated here in Python from the node coordinates.
"""

import os
import unittest

import numpy as np

import demfem_testing as dt

try:
    from lammps import (lammps, LMP_STYLE_ATOM, LMP_STYLE_GLOBAL, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY,
                        LMP_TYPE_VECTOR)
except ImportError:  # pragma: no cover
    lammps = None

# per-atom array columns of fix demfem (0-based): role, weight, theta[3], X[3], slot,
# generalized force[6]
ROLE, WEIGHT, THETA, XREF, GF = 0, 1, 2, 5, 9
GHOST = 2
NCOL_NODE = 22


def new_lmp():
    lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    pre = dt.preload_plugin()
    if pre:
        lmp.command("plugin load %s" % pre)
    return lmp


SETUP_2D = dt.sq_strip_2d(20, 9, 11.9, 6.9) + """
fix          cpl all demfem mesh box {etype} 5 4 4.0 14.0 -0.5 6.5 &
             material lambda 1.0 mu 1.0 kappa 1.0 beta 1.0 rho 1.0 j 0.1 &
             overlap overlap weight linear 1 0 0 7.75 12.25 mass {mass}
fix          2d all enforce2d
timestep     0.001
run          0
"""

SETUP_3D = """
units        lj
atom_style   sphere
boundary     f f f
comm_modify  vel yes
lattice      sc 1.0 origin 0 0 0
region       box block -1 12 -1 5 -1 5 units box
create_box   1 box
region       parts block -0.1 7.9 -0.1 3.9 -0.1 3.9 units box
create_atoms 1 region parts
set          group all diameter 1.0
set          group all mass 1.0
fix          wprop all property/atom d_wdem ghost yes
pair_style   demfem/granular weight wdem
pair_coeff   * * hooke 1000.0 0.0 tangential linear_nohistory 0.0 0.0
region       overlap block 5.75 8.25 INF INF INF INF units box
fix          cpl all demfem mesh box {etype} 4 2 2 2.0 10.0 -0.5 3.5 -0.5 3.5 &
             material lambda 1.0 mu 1.0 kappa 1.0 alpha 0.1 beta 1.0 gamma 0.5 rho 1.0 j 0.1 &
             overlap overlap weight linear 1 0 0 5.75 8.25 mass {mass}
timestep     0.001
run          0
"""


def fix_vector(lmp, i):
    return lmp.extract_fix("cpl", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, i)


def read_nodes(lmp, nn):
    """The nodal rows, a copy of the local array's numpy view (equal to the global array
    read element by element: test_fix_demfem_local_array.py)."""
    a = lmp.numpy.extract_fix("cpl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY).copy()
    assert a.shape == (nn, NCOL_NODE), a.shape
    return a


def atoms(lmp):
    n = lmp.get_natoms()
    x = np.array(lmp.numpy.extract_atom("x")[:n], dtype=float)
    ids = np.array(lmp.numpy.extract_atom("id")[:n])
    pa = np.array(lmp.numpy.extract_fix("cpl", LMP_STYLE_ATOM, LMP_TYPE_ARRAY)[:n], dtype=float)
    return ids, x, pa


def macro_rotation(G, dim):
    if dim == 2:
        return np.array([0.5 * (G[1, 0] - G[0, 1])])
    return 0.5 * np.array([G[2, 1] - G[1, 2], G[0, 2] - G[2, 0], G[1, 0] - G[0, 1]])


def distorted_q4_msh(path):
    """Gmsh 2.2 Q4 mesh of [4, 14] x [-0.5, 6.5] (5 x 4 elements, as the box case) with the
    interior nodes moved by up to 0.3 (deterministic), physical line "right" at x = 14 and
    physical surface "all"."""
    xs, ys = np.linspace(4.0, 14.0, 6), np.linspace(-0.5, 6.5, 5)
    nodes = []
    for j, y in enumerate(ys):
        for i, x in enumerate(xs):
            dx = dy = 0.0
            if 0 < i < 5 and 0 < j < 4:
                dx, dy = 0.3 * np.sin(1.7 * i + 2.3 * j), 0.25 * np.cos(2.9 * i - 1.1 * j)
            nodes.append((x + dx, y + dy))
    tag = lambda i, j: 1 + i + 6 * j  # noqa: E731
    elems = []
    for j in range(4):
        for i in range(5):
            elems.append((3, 2, [tag(i, j), tag(i + 1, j), tag(i + 1, j + 1), tag(i, j + 1)]))
    for j in range(4):
        elems.append((1, 1, [tag(5, j), tag(5, j + 1)]))
    with open(path, "w") as fh:
        fh.write("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n2\n"
                 "1 1 \"right\"\n2 2 \"all\"\n$EndPhysicalNames\n$Nodes\n%d\n" % len(nodes))
        for k, (x, y) in enumerate(nodes):
            fh.write("%d %.17g %.17g 0\n" % (k + 1, x, y))
        fh.write("$EndNodes\n$Elements\n%d\n" % len(elems))
        for k, (typ, phys, nn) in enumerate(elems):
            fh.write("%d %d 2 %d %d %s\n" % (k + 1, typ, phys, phys, " ".join(map(str, nn))))
        fh.write("$EndElements\n")


CASES = {
    "Q4": (2, SETUP_2D, (6, 5)),
    "T3": (2, SETUP_2D, (6, 5)),
    "H8": (3, SETUP_3D, (5, 3, 3)),
    "T4": (3, SETUP_3D, (5, 3, 3)),
}


@unittest.skipIf(lammps is None, "lammps Python module not found")
class Kinematics(unittest.TestCase):
    def affine(self, etype, mass="consistent", setup_text=None):
        dim, setup, nodes_per_axis = CASES[etype]
        lmp = new_lmp()
        lmp.commands_string(setup_text or setup.format(etype=etype, mass=mass))
        nn = int(np.prod(nodes_per_axis))
        if dim == 2:
            G = np.array([[0.010, 0.004], [-0.002, 0.006]])
            t = np.array([0.05, -0.03])
        else:
            G = np.array([[0.010, 0.004, -0.003], [-0.002, 0.006, 0.001], [0.005, -0.004, 0.008]])
            t = np.array([0.05, -0.03, 0.02])
        phi = macro_rotation(G, dim)
        lmp.command("fix_modify cpl affine " + " ".join("%.17g" % v for v in
                                                        list(G.ravel()) + list(t)))
        lmp.command("run 0")
        ids, x, pa = atoms(lmp)
        X = pa[:, XREF:XREF + 3]
        ghost = pa[:, ROLE] == GHOST
        q_exact = X[:, :dim] @ G.T + t
        qmax = np.max(np.abs(q_exact))
        err_q = np.max(np.abs((x[ghost, :dim] - X[ghost, :dim]) - q_exact[ghost])) / qmax
        th = pa[ghost, THETA:THETA + 3]
        th = th[:, 2:3] if dim == 2 else th
        err_th = np.max(np.abs(th - phi)) / np.max(np.abs(phi))
        nodes = read_nodes(lmp, nn)
        presc = nodes[:, 18] == 1
        Y = nodes[:, 0:dim]
        u_exact = Y @ G.T + t
        err_u = np.max(np.abs(nodes[presc, 3:3 + dim] - u_exact[presc])) / qmax
        rot = nodes[presc, 8:9] if dim == 2 else nodes[presc, 6:9]
        err_phi = np.max(np.abs(rot - phi)) / np.max(np.abs(phi))
        res_t, res_r = fix_vector(lmp, 10), fix_vector(lmp, 11)
        counts = [int(fix_vector(lmp, k)) for k in (7, 8, 9, 12)]
        print("  [%s, %s] ghosts/fit/prescribed/free = %s; fit residual %.2e (u), %.2e (phi); "
              "rel. err ghosts q %.2e theta %.2e, prescribed u %.2e phi %.2e"
              % (etype, mass, counts, res_t, res_r, err_q, err_th, err_u, err_phi))
        lmp.close()
        self.assertGreater(counts[0], 0)
        self.assertGreater(counts[1], 0)
        self.assertGreater(counts[2], 0)
        self.assertEqual(int(np.sum(ghost)), counts[0])
        self.assertEqual(int(np.sum(presc)), counts[2])
        # round-off: 1e-12 of the displacement scale
        self.assertLess(res_t, 1e-12 * qmax)
        self.assertLess(res_r, 1e-12 * np.max(np.abs(phi)))
        for e in (err_q, err_th, err_u, err_phi):
            self.assertLess(e, 1e-12)

    def test_affine_q4(self):
        self.affine("Q4")

    def test_affine_t3(self):
        self.affine("T3")

    def test_affine_h8(self):
        self.affine("H8")

    def test_affine_t4(self):
        self.affine("T4")

    def test_affine_q4_lumped(self):
        self.affine("Q4", "lumped")

    def test_affine_gmsh_distorted_q4_material_file(self):
        """A distorted Q4 Gmsh mesh (bilinear, non-affine elements) still reproduces affine
        fields exactly; the material comes from a file; a traction on the physical line."""
        import tempfile
        d = tempfile.mkdtemp(prefix="demfem_kin_")
        msh = os.path.join(d, "distorted.msh")
        distorted_q4_msh(msh)
        mat = os.path.join(d, "unit.demfem")
        with open(mat, "w") as fh:
            fh.write("# test material\nunits lj\nlambda 1.0\nmu 1.0\nkappa 1.0\nbeta 1.0\n"
                     "rho 1.0\nj 0.1\n")
        text = SETUP_2D.format(etype="Q4", mass="consistent").replace(
            "mesh box Q4 5 4 4.0 14.0 -0.5 6.5", "mesh gmsh %s" % msh).replace(
            "material lambda 1.0 mu 1.0 kappa 1.0 beta 1.0 rho 1.0 j 0.1",
            "material %s traction right 0.01 0.0" % mat)
        self.affine("Q4", setup_text=text)

    def interpolation(self, etype):
        """Ghosts = FE interpolation of a non-affine nodal field (Q4 / H8, evaluated here)."""
        dim, setup, nodes_per_axis = CASES[etype]
        lmp = new_lmp()
        lmp.commands_string(setup.format(etype=etype, mass="consistent"))
        lmp.command("velocity all create 0.02 4928 loop geom")
        lmp.command("run 200")
        nn = int(np.prod(nodes_per_axis))
        nodes = read_nodes(lmp, nn)
        ids, x, pa = atoms(lmp)
        lmp.close()
        Y = nodes[:, 0:dim]
        U = nodes[:, 3:3 + dim]
        PHI = nodes[:, 8:9] if dim == 2 else nodes[:, 6:9]
        self.assertGreater(np.max(np.abs(U)), 1e-4)   # the field is not trivial
        axes = [np.unique(np.round(Y[:, d], 12)) for d in range(dim)]
        index = {tuple(np.round(Y[a], 12)): a for a in range(nn)}
        ghost = np.where(pa[:, ROLE] == GHOST)[0]
        self.assertGreater(len(ghost), 0)
        err_q = err_t = 0.0
        for i in ghost:
            X = pa[i, XREF:XREF + dim]
            lo, xi = [], []
            for d in range(dim):
                k = min(max(np.searchsorted(axes[d], X[d], side="right") - 1, 0), len(axes[d]) - 2)
                h = axes[d][k + 1] - axes[d][k]
                lo.append(k)
                xi.append((X[d] - axes[d][k]) / h)
            q = np.zeros(dim)
            th = np.zeros(PHI.shape[1])
            for corner in np.ndindex(*([2] * dim)):
                Nw = 1.0
                key = []
                for d in range(dim):
                    Nw *= xi[d] if corner[d] else 1.0 - xi[d]
                    key.append(round(axes[d][lo[d] + corner[d]], 12))
                a = index[tuple(key)]
                q += Nw * U[a]
                th += Nw * PHI[a]
            err_q = max(err_q, np.max(np.abs((x[i, :dim] - X) - q)))
            tt = pa[i, THETA + 2:THETA + 3] if dim == 2 else pa[i, THETA:THETA + 3]
            err_t = max(err_t, np.max(np.abs(tt - th)))
        scale_q, scale_t = np.max(np.abs(U)), max(np.max(np.abs(PHI)), 1e-300)
        print("  [%s] non-affine field: max|u| = %.3g, max|phi| = %.3g; ghost - interpolation: "
              "%.2e (q, relative), %.2e (theta, relative)"
              % (etype, scale_q, scale_t, err_q / scale_q, err_t / scale_t))
        self.assertLess(err_q, 1e-12 * scale_q)
        self.assertLess(err_t, 1e-12 * scale_t)
        # pull-back wiring: a rigid translation e is reproduced exactly by B (y = B e), so
        # sum over free DOFs of (B^T f_y).e = sum over all DOFs of f_y.e = 0 here (contact
        # forces cancel pairwise, FE internal forces cancel under translation, no loads)
        gf = pa[:, GF:GF + dim]
        total = gf[pa[:, ROLE] != GHOST].sum(axis=0) + nodes[:, 15:15 + dim].sum(axis=0)
        fscale = np.max(np.abs(gf))
        print("  [%s] sum of generalized forces on free DOFs: %s (largest particle entry %.3g)"
              % (etype, np.array2string(total, precision=3), fscale))
        self.assertGreater(fscale, 0.0)
        self.assertLess(np.max(np.abs(total)), 1e-12 * fscale * len(pa))

    def test_interpolation_q4(self):
        self.interpolation("Q4")

    def test_interpolation_h8(self):
        self.interpolation("H8")


if __name__ == "__main__":
    unittest.main(verbosity=2)
