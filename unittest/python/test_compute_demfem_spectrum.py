"""compute demfem/spectrum (doc/src/compute_demfem_spectrum.rst): the spectral energy of
per-atom fields and of fix demfem's nodal field along a line.

1. Sinusoids of known wavenumber and amplitude on a square lattice (4 atoms per bin, one
   column each): vx = A cos(k5 x + phi), vy = B sin(k12 x), a displacement U sin(k20 x)
   (compute displace/atom after displace_atoms) and an atom-style variable 2 vx.  Each puts
   1/2 M_total amp^2 / 2 (times 4 for 2 vx) in its own row j and nothing (< 1e-12 of it)
   elsewhere; the wavenumber column is 2 pi j / (hi - lo).  The binning coordinate given as
   x, as an atom-style variable x and as fix store/state's x gives the same array; so does
   the plugin in the pristine LAMMPS.
2. Parseval's identity with random velocities, two atom masses and bins holding 0, 1 or 2
   lattice columns (a range that cuts the lattice and runs past the box): the sum over k
   equals 1/2 sum_b M_b vbar_b^2, with M_b and vbar_b computed here from a dump.
3. The same array on 1 and 2 MPI ranks (to 1e-12 of the largest entry).
4. Nodes of fix demfem (Q4 mesh, h = 2, rho = 1, H = 4: 8 mass units per node column in the
   pure continuum), after fix_modify affine: a translation t puts 1/2 M t^2 in k = 0 only;
   u_x = g X + t gives 1/2 sum_columns 4 (g X + t)^2 over k (Parseval, closed form); the
   same on 2 ranks.
5. Errors for bad input, each with its message.
"""

import math
import os
import re
import unittest

import numpy as np

import demfem_testing as dt

LATTICE = """
units        lj
dimension    2
atom_style   atomic
boundary     p p p
lattice      sq 1.0 origin 0.5 0.5 0.0
region       box block 0 64 0 4 -0.5 0.5 units box
create_box   2 box
create_atoms 1 box
mass         1 2.0
mass         2 3.0
pair_style   zero 1.0
pair_coeff   * *
"""

SINE = LATTICE + """
variable     k5 equal 2*PI*5/64
variable     k12 equal 2*PI*12/64
variable     k20 equal 2*PI*20/64
variable     fvx atom 1e-3*cos(v_k5*x+0.7)
variable     fvy atom 3e-3*sin(v_k12*x)
variable     fux atom 2e-4*sin(v_k20*x)
velocity     all set v_fvx v_fvy NULL
compute      d all displace/atom
displace_atoms all move v_fux 0 0 units box
variable     w atom 2*vx
variable     s atom x
fix          ref all store/state 0 x
compute      sp all demfem/spectrum {coord} 0 64 64 vx vy c_d[1] v_w
fix          out all ave/time 1 1 1 c_sp[*] mode vector file spec.txt format " %.17g"
run          0
"""

RANDOM = LATTICE + """
set          type 1 type/fraction 2 0.4 4321
velocity     all create 1.0 8765 dist gaussian loop geom
compute      sp all demfem/spectrum x 3.7 70.1 80 vx vy
fix          out all ave/time 1 1 1 c_sp[*] mode vector file spec.txt format " %.17g"
dump         d all custom 1 atoms.dump id type x vx vy
dump_modify  d sort id format float %.17g
run          0
"""

# a strip of particles (0 <= x <= 11) coupled to a Q4 mesh of 2 x 2 elements over 4 <= x <= 44,
# -0.5 <= y <= 3.5; the weight is 0 from x = 12.25, so the nodes at x >= 14 + h = 16 are pure
# continuum (their support too): 14 node columns x = 16 ... 42, one per bin of [15, 43)
NODES = dt.sq_strip_2d(46, 5, 11.9, 3.9) + """
fix          cpl all demfem mesh box Q4 20 2 4.0 44.0 -0.5 3.5 &
             material lambda 1.0 mu 1.0 kappa 1.0 beta 1.0 rho 1.0 j 0.1 &
             overlap overlap weight linear 1 0 0 7.75 12.25 mass lumped
fix          2d all enforce2d
timestep     0.001
run          0 post no
fix_modify   cpl affine {g} 0 0 0 {t} 0
fix_modify   cpl vaffine 0 0 0 0 {t} 0
compute      sp all demfem/spectrum x 15 43 14 ux uy vx nodes cpl
fix          out all ave/time 1 1 1 c_sp[*] mode vector file spec.txt format " %.17g"
run          0 post no
"""

NODE_COLUMN_MASS = 8.0  # rho h H = 1 * 2 * 4


def read_array(path):
    """the first block of a fix ave/time mode vector file: rows of (k, E_1, E_2, ...)"""
    with open(path) as fh:
        rows = [l.split() for l in fh if not l.startswith("#")]
    n = int(rows[0][1])
    return np.array([[float(x) for x in r[1:]] for r in rows[1:1 + n]])


def spectrum(script, nprocs=1, lmp=None):
    r = dt.run_lammps(script, nprocs=nprocs, lmp=lmp)
    return read_array(r.path("spec.txt")), r


class Sinusoid(unittest.TestCase):
    def check(self, a):
        self.assertEqual(a.shape, (33, 5))
        np.testing.assert_allclose(a[:, 0], 2 * math.pi * np.arange(33) / 64.0, rtol=1e-14)
        mtot = 256 * 2.0
        for col, j, amp in ((1, 5, 1e-3), (2, 12, 3e-3), (3, 20, 2e-4), (4, 5, 2e-3)):
            expect = 0.5 * mtot * amp ** 2 / 2
            self.assertAlmostEqual(a[j, col] / expect, 1.0, delta=1e-9, msg="column %d row %d" % (col, j))
            others = np.delete(a[:, col], j)
            self.assertLess(others.max(), 1e-12 * expect, "column %d" % col)
            print("sinusoid column %d: row %d / expected - 1 = %.1e, other rows at most %.1e of it"
                  % (col, j, a[j, col] / expect - 1, others.max() / expect))

    def test_sinusoids(self):
        a, _ = spectrum(SINE.format(coord="x"))
        self.check(a)
        for coord in ("v_s", "f_ref"):
            b, _ = spectrum(SINE.format(coord=coord))
            np.testing.assert_array_equal(b, a, coord)

    def test_plugin(self):
        plugin, lmp = dt.plugin_path(), dt.pristine_lmp()
        self.assertTrue(plugin and lmp, "no plugin or pristine lmp")
        a, _ = spectrum("plugin load %s\n" % plugin + SINE.format(coord="x"), lmp=lmp)
        self.check(a)


class Parseval(unittest.TestCase):
    def test_parseval_and_ranks(self):
        a, r = spectrum(RANDOM)
        d = r.dump("atoms.dump")[0]
        x, vx, vy = np.asarray(d["x"]), np.asarray(d["vx"]), np.asarray(d["vy"])
        m = np.where(np.asarray(d["type"]).astype(int) == 2, 3.0, 2.0)
        lo, hi, n = 3.7, 70.1, 80
        inside = (x >= lo) & (x < hi)
        b = np.floor((x[inside] - lo) / (hi - lo) * n).astype(int)
        M = np.bincount(b, m[inside], n)
        self.assertTrue((M == 0).any() and len(set(M[M > 0])) > 2, "bins of unequal mass and empty bins")
        for col, v in ((1, vx), (2, vy)):
            P = np.bincount(b, (m * v)[inside], n)
            direct = 0.5 * np.sum(P[M > 0] ** 2 / M[M > 0])
            self.assertAlmostEqual(a[:, col].sum() / direct, 1.0, delta=1e-12)
            print("Parseval column %d: sum_k E / direct - 1 = %.1e" % (col, a[:, col].sum() / direct - 1))
        a2, _ = spectrum(RANDOM, nprocs=2)
        np.testing.assert_allclose(a2, a, rtol=0, atol=1e-12 * np.abs(a).max())
        print("atoms, 2 ranks vs 1: max |diff| / max = %.1e" % (np.abs(a2 - a).max() / np.abs(a).max()))


class Nodes(unittest.TestCase):
    def test_translation(self):
        t = 0.003
        a, _ = spectrum(NODES.format(g=0.0, t=t))
        self.assertEqual(a.shape, (8, 4))
        expect = 0.5 * 14 * NODE_COLUMN_MASS * t ** 2
        for col in (1, 3):  # ux, vx
            self.assertAlmostEqual(a[0, col] / expect, 1.0, delta=1e-12)
            self.assertLess(a[1:, col].max(), 1e-20 * expect)
        self.assertLess(a[:, 2].max(), 1e-30)  # uy = 0

    def test_ramp(self):
        g, t = 0.002, -0.01
        X = np.arange(16.0, 43.0, 2.0)
        expect = 0.5 * NODE_COLUMN_MASS * np.sum((g * X + t) ** 2)
        script = NODES.format(g=g, t=t)
        a, _ = spectrum(script)
        self.assertAlmostEqual(a[:, 1].sum() / expect, 1.0, delta=1e-12)
        self.assertGreater(a[1:, 1].sum(), 1e-3 * expect)  # not all in k = 0
        print("nodes, ramp: sum_k E / closed form - 1 = %.1e" % (a[:, 1].sum() / expect - 1))
        a2, _ = spectrum(script, nprocs=2)
        np.testing.assert_allclose(a2, a, rtol=0, atol=1e-12 * np.abs(a).max())
        print("nodes, 2 ranks vs 1: max |diff| / max = %.1e" % (np.abs(a2 - a).max() / np.abs(a).max()))

    def test_during_a_run_on_two_ranks(self):
        # the nodes move (vaffine) for 40 steps and the spectrum is taken at every step: on 2
        # ranks each bins the nodes it owns (the box cuts the mesh at x = 22.5), whose state
        # is current during the run; the last step's spectrum equals the serial one
        script = NODES.format(g=0.002, t=-0.01).replace("run          0 post no\n\"\"\"", "")
        script = script[:script.rindex("run          0 post no")] + "run 40 post no\n"
        last = lambda r: read_array_last(r.path("spec.txt"))
        r1 = dt.run_lammps(script)
        r2 = dt.run_lammps(script, nprocs=2)
        self.assertIn("owned nodes 30 33", r2.log)
        a, a2 = last(r1), last(r2)
        self.assertGreater(np.abs(a[:, 1]).max(), 0.0)
        np.testing.assert_allclose(a2, a, rtol=0, atol=1e-12 * np.abs(a).max())
        print("nodes during a run, 2 ranks vs 1: max |diff| / max = %.1e"
              % (np.abs(a2 - a).max() / np.abs(a).max()))


def read_array_last(path):
    """the last block of a fix ave/time mode vector file"""
    with open(path) as fh:
        rows = [l.split() for l in fh if not l.startswith("#")]
    k = 0
    while k + 1 + int(rows[k][1]) < len(rows):
        k += 1 + int(rows[k][1])
    return np.array([[float(x) for x in r[1:]] for r in rows[k + 1:k + 1 + int(rows[k][1])]])


ERRORS = [
    ("compute sp all demfem/spectrum x 0 64 vx", r"needs coord lo hi N value"),
    ("compute sp all demfem/spectrum x 5 5 8 vx", r"lo = 5 must be below hi = 5"),
    ("compute sp all demfem/spectrum x 0 64 1 vx", r"N = 1 bins \(need at least 2\)"),
    ("compute sp all demfem/spectrum x 0 64 8 ux", r"unknown value ux"),
    ("compute sp all demfem/spectrum q 0 64 8 vx", r"unknown coordinate q"),
    ("compute sp all demfem/spectrum vx 0 64 8 vx", r"vx is a value, not a coordinate"),
    ("compute sp all demfem/spectrum x 0 64 8 y", r"y is a coordinate, not a value"),
    ("compute sp all demfem/spectrum x 0 64 8 vz", r"vz in a 2d simulation"),
    ("compute sp all demfem/spectrum x 0 64 8 c_nope", r"compute ID nope of c_nope does not exist"),
    ("compute ke all ke\ncompute sp all demfem/spectrum x 0 64 8 c_ke", r"compute ke has no per-atom values"),
    ("compute d all displace/atom\ncompute sp all demfem/spectrum x 0 64 8 c_d",
     r"compute d has a per-atom array: give a column"),
    ("compute d all displace/atom\ncompute sp all demfem/spectrum x 0 64 8 c_d[5]",
     r"c_d\[5\]: compute d has 4 per-atom columns"),
    ("compute sp all demfem/spectrum x 0 64 8 f_nope", r"fix ID nope of f_nope does not exist"),
    ("fix av all ave/atom 10 1 10 vx\ncompute sp all demfem/spectrum x 0 64 8 f_av\n"
     "thermo_style custom step c_sp[2][2]\nthermo 5\nrun 10", r"fix av of f_av is not computed at this step"),
    ("variable q equal 1\ncompute sp all demfem/spectrum x 0 64 8 v_q", r"variable q is not atom-style"),
    ("compute sp all demfem/spectrum x 0 64 8 v_nope", r"variable nope does not exist"),
    ("compute sp all demfem/spectrum x 0 64 8 vx nodes", r"nodes needs one fix ID"),
    ("compute sp all demfem/spectrum x 0 64 8 vx nodes nope\nrun 0", r"nodes fix ID nope does not exist"),
    ("fix nve all nve\ncompute sp all demfem/spectrum x 0 64 8 vx nodes nve\nrun 0",
     r"nodes fix nve is fix nve, not fix demfem"),
    ("compute sp all demfem/spectrum x 0 64 8 c_d[1] nodes cpl", r"unknown value c_d\[1\] with nodes"),
    ("variable s atom x\ncompute sp all demfem/spectrum v_s 0 64 8 vx nodes cpl",
     r"unknown coordinate v_s with nodes"),
]


class Errors(unittest.TestCase):
    def test_errors(self):
        for cmd, msg in ERRORS:
            with self.subTest(cmd=cmd):
                r = dt.run_lammps(LATTICE + cmd + "\n", check=False)
                text = r.log + r.stdout
                self.assertNotEqual(r.returncode, 0)
                self.assertRegex(text, r"ERROR: Compute demfem/spectrum: " + msg)


if __name__ == "__main__":
    unittest.main()
