"""fix demfem ... weight v_name: the energy-partition weight given by an atom-style variable of
the reference coordinates x, y, z (doc/src/demfem_formulation.rst, section 4), evaluated by the fix at the
particles, the mesh nodes and the quadrature points alike.

1. Ramps written as variables give the same run as the built-in profiles, on the strip of
   examples/fix-demfem-basic (500 steps, traction load): per-atom weights (f_cpl[2]), nodal
   continuum weights (dump_mesh), positions, velocities, forces, torques, generalized forces,
   nodal displacements and forces, and every thermo energy agree to 1e-12 (relative to the
   largest value of each quantity) for step, linear and cubic (quad 4).
2. A non-ramp profile: a bonded hexagonal disc of particles (radius 10) inside a Q4 mesh, with a
   radial weight (w = 1 for r <= 6.5, linear in r down to 0 at r = 9.6) and an annular overlap
   5.5 <= r <= 10.6.  The per-atom and nodal weights equal the formula evaluated here in numpy;
   a short NVE run (random velocities and spins, 5000 steps) conserves the partitioned energy:
   bounded fluctuation and no drift, as in test_fix_demfem_energy.py; on 2 ranks the weights
   are the same and the energies agree to round-off.
3. Errors (LAMMPS ERROR lines, as in test_fix_demfem_errors.py): unknown variable, a variable
   that is not atom-style, formulas that use anything else than x, y, z (per-atom values,
   thermo keywords, computes, fixes, atom-style variables, random, indexed values), and values
   outside [0, 1] at a mesh node, a quadrature point and a particle (also on 2 ranks).

Measured (in-tree build, 2026-12-12; the plugin build gives the same):
  * step, linear, cubic as formulas vs the built-in profiles: 32 quantities (per-atom columns
    at steps 0 and 500, 5 nodal fields, 13 thermo columns): bitwise equal (difference 0);
    a perturbation of 1e-10 in the formula shows up as 4e-9 (so the comparison is sharp);
  * radial disc: 367 particles (109 fit, 258 ghost; 186 with 0 < w < 1), 289 nodes; per-atom
    and nodal weights equal to numpy bitwise; NVE dt = 2e-4, 5000 steps: fluctuation p-p
    3.9e-3 of KE_max (Verlet bound 7.6e-3), drift 6.7e-5 (quarters) / 9.6e-5 (fit);
    dt/2: 9.8e-4, ratio 3.95; 2 ranks: same weights, energies to 3.4e-14;
  * a cosine ramp with PI, v_s0, exponents: weights equal to numpy to 5.6e-17.
"""

import os
import re
import unittest

import numpy as np

import demfem_testing as dt
from test_fix_demfem_energy import stats as energy_stats
from test_fix_demfem_errors import GOOD, TEMPLATE, lammps, run_input

EXAMPLE = os.path.join(dt.ROOT, "examples", "fix-demfem-basic", "in.strip")
FIXLINE = re.compile(r"^fix\s+cpl mobile demfem.*?traction xhi 0.5 0.0\n", re.S | re.M)
MAT = os.path.join(dt.ROOT, "potentials", "hex2d_example.demfem")

# the library's profiles (demfem_weight_profile_eval) along x with s0 = 19.75, s1 = 28.5,
# written with the same floating-point operations
T = "(x-19.75)/(28.5-19.75)"
RAMPS = {
    "step": ("step 1 0 0 19.75 28.5", "x<19.75", ""),
    "linear": ("linear 1 0 0 19.75 28.5", "(x<=19.75) + (x>19.75)*(x<28.5)*(1-%s)" % T, ""),
    "cubic": ("cubic 1 0 0 19.75 28.5",
              "(x<=19.75) + (x>19.75)*(x<28.5)*(1-{t})*(1-{t})*(1+2*{t})".format(t=T), "quad 4"),
}
NSTEPS = 500
DUMPCOLS = ("x y vx vy fx fy omegaz tqz f_cpl[2] f_cpl[6] f_cpl[7] f_cpl[10] f_cpl[11] "
            "f_cpl[15]")


def strip_input(weight, variable=None, extra=""):
    with open(EXAMPLE) as fh:
        text = fh.read()
    fix = ("fix          cpl mobile demfem mesh box Q4 22 4 16.0 60.0 -0.5 6.5 &\n"
           "             material lambda 216.50635 mu 216.50635 kappa 866.02540 beta 50.0 "
           "rho 1.1547005 j 0.1 &\n             overlap overlap weight %s %s &\n"
           "             traction xhi 0.5 0.0 dump_mesh %d mesh.*.vtu\n" % (weight, extra, NSTEPS))
    if variable:
        fix = 'variable     w atom "%s"\n' % variable + fix
    text, n = FIXLINE.subn(fix, text)
    assert n == 1
    text = text.replace("format float %.10g", "format float %.17g")
    text = text.replace("run          ${nsteps}",
                        "dump         d all custom %d atoms.dump id %s\n"
                        "dump_modify  d format float %%.17g sort id\n"
                        "run          %d" % (NSTEPS, DUMPCOLS, NSTEPS))
    return text


def rel(a, b):
    s = float(np.max(np.abs(b)))
    d = float(np.max(np.abs(np.asarray(a) - np.asarray(b))))
    return d / s if s > 0.0 else d


@unittest.skipIf(dt.intree_lmp() is None, "needs lmp")
class SameAsBuiltin(unittest.TestCase):
    def compare(self, name):
        builtin, formula, extra = RAMPS[name]
        a = dt.run_lammps(strip_input(builtin, extra=extra), args=["-var", "out", "50"])
        b = dt.run_lammps(strip_input("v_w", formula, extra), args=["-var", "out", "50"])
        self.assertIn("weight = atom-style variable w", b.log)
        worst = {}
        # per-atom: weights, reference positions, kinematics, forces (step 0 and the last)
        da, db = a.dump("atoms.dump"), b.dump("atoms.dump")
        self.assertEqual(sorted(da), [0, NSTEPS])
        for step in da:
            self.assertTrue(np.array_equal(da[step]["id"], db[step]["id"]))
            for c in DUMPCOLS.split():
                worst[c] = max(worst.get(c, 0.0), rel(db[step][c], da[step][c]))
        w = da[0]["f_cpl[2]"]
        self.assertTrue(np.any((w > 0.0) & (w < 1.0)) or name == "step")
        # nodal continuum weight 1 - w, displacement, pulled-back force (dump_mesh)
        va, vb = (dt.read_vtu(r.path("mesh.%d.vtu" % NSTEPS)) for r in (a, b))
        for c in ("continuum_weight", "displacement", "force", "velocity", "rotation"):
            worst["node " + c] = rel(vb[c], va[c])
        # every thermo column (energies, counts, fit residual)
        ta, tb = a.thermo[-1], b.thermo[-1]
        for c in ta:
            worst["thermo " + c] = rel(tb[c], ta[c])
        top = max(worst.values())
        print("  [%s] weight v_w vs weight %s, %d quantities compared (%d atoms, 2 frames; "
              "%d nodes; thermo): %s" % (
                  name, builtin, len(worst), len(w), len(va["points"]),
                  "bitwise equal" if top == 0.0 else "max relative difference %.2e in %s"
                  % (top, max(worst, key=worst.get))))
        for c, v in sorted(worst.items()):
            self.assertLessEqual(v, 1e-12, c)

    def test_step(self):
        self.compare("step")

    def test_linear(self):
        self.compare("linear")

    def test_cubic(self):
        self.compare("cubic")


# a bonded hexagonal disc of particles in a continuum, radial weight
R0, R1 = 6.5, 9.6
RADIAL = ("(sqrt(x*x+y*y)<={r0}) + (sqrt(x*x+y*y)>{r0})*(sqrt(x*x+y*y)<{r1})*"
          "({r1}-sqrt(x*x+y*y))/({r1}-{r0})".format(r0=R0, r1=R1))


def radial_numpy(X, Y):
    r = np.sqrt(X * X + Y * Y)
    return np.where(r <= R0, 1.0, np.where(r < R1, (R1 - r) / (R1 - R0), 0.0))


DISC = """
units        lj
dimension    2
atom_style   sphere
atom_modify  map array
boundary     f f p
comm_modify  vel yes
newton       off
lattice      hex 1.1547005383792515 origin 0.0 0.0 0.0
region       box block -18 18 -18 18 -0.5 0.5 units box
create_box   1 box
region       disc cylinder z 0 0 10.05 INF INF units box
create_atoms 1 region disc
set          group all diameter 1.0
set          group all density/disc 1.0
fix          wprop all property/atom d_wdem ghost yes
pair_style   demfem/granular bond/tol 1e-6 weight wdem
pair_coeff   * * hooke 1e5 0.0 tangential linear_history 1e5 0.0 0.0 bond 1e5 4e4 2e4 0.0 0.0
neighbor     0.3 bin
neigh_modify delay 0 every 1 check yes
region       rout cylinder z 0 0 10.6 INF INF units box
region       rin cylinder z 0 0 5.5 INF INF side out units box
region       overlap intersect 2 rout rin
variable     w atom "{radial}"
fix          cpl all demfem mesh box Q4 16 16 -16 16 -16 16 material {mat} &
             overlap overlap weight v_w inertia disc dump_mesh {nsteps} mesh.*.vtu
fix_modify   cpl energy yes
fix          2d all enforce2d
velocity     all create 2e-3 4711 dist gaussian mom no rot no loop geom
variable     om atom 0.1*sin(37.0*x+71.0*y)
set          group all omega 0.0 0.0 v_om
timestep     {dt}
dump         d all custom {nsteps} atoms.dump id x y f_cpl[1] f_cpl[2] f_cpl[6] f_cpl[7] f_cpl[8]
dump_modify  d format float %.17g sort id
thermo_style custom step ke pe f_cpl[1] f_cpl[2] f_cpl[3] f_cpl[4] f_cpl[5] f_cpl[6]
thermo_modify format float %.15g
thermo       25
run          {nsteps}
"""


@unittest.skipIf(dt.intree_lmp() is None, "needs lmp")
class Radial(unittest.TestCase):
    NSTEPS = 5000

    @classmethod
    def setUpClass(cls):
        cls.r = dt.run_lammps(DISC.format(radial=RADIAL, mat=MAT, nsteps=cls.NSTEPS, dt=2e-4))
        # dt/2 over the first half of that time: the fluctuation must fall as dt^2
        cls.r2 = dt.run_lammps(DISC.format(radial=RADIAL, mat=MAT, nsteps=cls.NSTEPS, dt=1e-4))

    def test_weights_match_formula(self):
        d = self.r.dump("atoms.dump")[0]
        X, Y, w = d["f_cpl[6]"], d["f_cpl[7]"], d["f_cpl[2]"]
        ew = float(np.max(np.abs(w - radial_numpy(X, Y))))
        v = dt.read_vtu(self.r.path("mesh.%d.vtu" % self.NSTEPS))
        P = v["points"]
        en = float(np.max(np.abs(v["continuum_weight"] - (1.0 - radial_numpy(P[:, 0], P[:, 1])))))
        roles = np.bincount((d["f_cpl[1]"] + 1).astype(int), minlength=4)
        line = [l for l in self.r.log.splitlines() if l.startswith("Fix demfem cpl: Q4")][0]
        print("  [radial] %d particles (%d free, %d fit, %d ghost), %d with 0 < w < 1; "
              "max |w - formula| = %.1e at particles, %.1e at %d nodes\n  %s"
              % (len(w), roles[1], roles[2], roles[3], int(np.sum((w > 0) & (w < 1))), ew, en,
                 len(P), line))
        self.assertLessEqual(ew, 1e-15)
        self.assertLessEqual(en, 1e-15)
        self.assertGreater(int(np.sum((w > 0) & (w < 1))), 50)
        self.assertGreater(roles[3], 0)    # ghosts
        self.assertGreater(roles[2], 0)    # fit particles

    def test_two_ranks(self):
        # every rank evaluates the formula itself: the same weights, the same run
        r2 = dt.run_lammps(DISC.format(radial=RADIAL, mat=MAT, nsteps=100, dt=2e-4).replace(
            "thermo       25", "thermo       25\ndump_modify  d every 100"), nprocs=2)
        # atom IDs depend on the decomposition: match the atoms by reference position
        w1, w2 = ([d[c][np.lexsort((d["f_cpl[7]"], d["f_cpl[6]"]))]
                   for c in ("f_cpl[6]", "f_cpl[7]", "f_cpl[2]")]
                  for d in (self.r.dump("atoms.dump")[0], r2.dump("atoms.dump")[0]))
        self.assertTrue(np.array_equal(w1[0], w2[0]) and np.array_equal(w1[1], w2[1]))
        w1, w2 = w1[2], w2[2]
        t1, t2 = self.r.thermo[-1], r2.thermo[-1]
        n = len(t2["Step"])
        self.assertTrue(np.array_equal(t1["Step"][:n], t2["Step"]))
        de = max(rel(t2[c], t1[c][:n]) for c in ("f_cpl[1]", "f_cpl[2]", "f_cpl[3]", "f_cpl[6]"))
        print("  [radial, 2 ranks] weights %s; energies over 100 steps: max relative "
              "difference %.1e" % ("bitwise equal" if np.array_equal(w1, w2) else
                                   "differ by %.1e" % float(np.max(np.abs(w1 - w2))), de))
        self.assertTrue(np.array_equal(w1, w2))
        self.assertLess(de, 1e-10)

    def test_energy(self):
        res = []
        for r, dtime in ((self.r, 2e-4), (self.r2, 1e-4)):
            th = r.thermo[-1]
            st = energy_stats(th)    # fluct p-p, drifts: of the largest kinetic energy
            # the Verlet bound of test_fix_demfem_energy.py for these bonds and this dt
            bound = (np.sqrt(12 * 1e5 / (np.pi / 4)) * dtime) ** 2 / 8
            print("  [radial NVE, dt %g, %d steps] E_total %.6g, KE_max %.4g, FE strain max "
                  "%.4g: fluct p-p %.2e, d(mean) q4-q1 %.2e, fit drift %.2e (of KE_max); "
                  "bound %.2e" % (dtime, self.NSTEPS, st["E0"], st["scale"],
                                  float(th["f_cpl[3]"].max()), st["fluct"], st["dmean"],
                                  st["dfit"], bound))
            self.assertGreater(float(th["f_cpl[3]"].max()), 1e-3 * st["scale"])    # continuum
            self.assertLess(st["fluct"], bound)
            self.assertLess(abs(st["dmean"]), 0.1 * st["fluct"])
            self.assertLess(abs(st["dfit"]), 0.1 * st["fluct"])
            res.append(st["fluct"])
        print("  [radial NVE] fluctuation(dt) / fluctuation(dt/2) = %.2f" % (res[0] / res[1]))
        self.assertGreater(res[0] / res[1], 3.0)
        self.assertLess(res[0] / res[1], 5.0)


# ---------------------------------------------------------------------------- errors

GOOD_W = "(x<=7.75) + (x>7.75)*(x<12.25)*(12.25-x)/4.5"


def with_variable(formula, style="atom", name="w", extra=""):
    text = TEMPLATE.format(**GOOD)
    text = text.replace("weight linear 1 0 0 7.75 12.25", "weight v_" + name)
    var = extra + ('variable     w %s "%s"\n' % (style, formula) if formula is not None else "")
    return text.replace("fix          cpl all demfem", var + "fix          cpl all demfem")


@unittest.skipIf(lammps is None, "lammps Python module not found")
class Errors(unittest.TestCase):
    def setUp(self):
        import tempfile
        self.dir = tempfile.mkdtemp(prefix="demfem_wv_err_")

    def expect(self, words, text, label):
        msg, errors = run_input(text, self.dir)
        self.assertIsNotNone(msg, "no error raised for %s" % label)
        self.assertTrue(errors, "no ERROR line in the log for %s" % label)
        for w in words:
            self.assertTrue(any(re.search(w, e) for e in errors), (w, errors))
        print("  %-18s -> %s" % (label, errors[0][:230]))

    def test_control_runs(self):
        msg, errors = run_input(with_variable(GOOD_W), self.dir)
        self.assertIsNone(msg, msg)
        self.assertFalse(errors)

    def test_unknown_variable(self):
        self.expect([r"weight variable nosuch does not exist"],
                    with_variable(GOOD_W, name="nosuch"), "unknown")

    def test_not_atom_style(self):
        self.expect([r"weight variable w is not an atom-style variable"],
                    with_variable("0.5", style="equal"), "equal-style")

    def test_formula_not_of_xyz(self):
        cases = [
            ("vx", "(x<9)*(vx+1)", r"uses 'vx'"),
            ("type", "(x<9)*type", r"uses 'type'"),
            ("mass", "(x<9)*mass", r"uses 'mass'"),
            ("thermo keyword", "(x<9)*(step+1)", r"uses 'step'"),
            ("compute", "(x<9)*c_thermo_temp", r"uses 'c_thermo_temp'"),
            ("fix", "(x<9)*f_wprop", r"uses 'f_wprop'"),
            ("custom property", "(x<9)*d_wdem", r"uses 'd_wdem'"),
            ("indexed", "(x<9)*x[3]/x[3]", r"uses 'x\[' \(an indexed value\)"),
            ("random", "(x<9)*random(0,1,4711)", r"uses the function random\(\)"),
            ("atom-style v_", "(x<9)*v_a", r"uses v_a, a per-atom or vector-style variable"),
            ("unknown v_", "(x<9)*v_nosuch", r"uses v_nosuch, which does not exist"),
        ]
        for label, formula, pattern in cases:
            with self.subTest(label):
                self.expect([r"weight variable w must be a function of the reference "
                             r"coordinates x, y, z only", pattern],
                            with_variable(formula, extra='variable     a atom "x+1"\n'), label)

    def test_equal_style_reference_allowed(self):
        msg, errors = run_input(with_variable(
            "(x<=v_s0) + (x>v_s0)*(x<12.25)*(12.25-x)/4.5",
            extra="variable     s0 equal 7.75\n"), self.dir)
        self.assertIsNone(msg, msg)
        self.assertFalse(errors)

    def test_value_above_one_at_node(self):
        # the mesh starts at x = 4: w(4) = 1.1
        self.expect([r"weight variable w is 1.1 at mesh node 0, reference point \(4, -0.5, 0\)",
                     r"must lie in \[0, 1\]"], with_variable("1.5-x/10"), "w > 1 at a node")

    def test_value_below_zero_at_quadrature_point(self):
        # -1 between the nodes x = 12 and 14 only, i.e. at the Gauss points 13 -+ 1/sqrt(3) of
        # the last element column; no particle is there (x <= 11.9)
        self.expect([r"weight variable w is -1 at quadrature point \d+ of element 4,",
                     r"must lie in \[0, 1\]"],
                    with_variable(GOOD_W + " - (x>12.3)*(x<13.9)"), "w < 0 at a qp")

    def test_value_above_one_at_particle(self):
        # 1.5 at the particles x < 2, which are outside the mesh (4 <= x <= 14)
        self.expect([r"weight variable w is 1.5 at particle atom ID 1, reference point "
                     r"\(0, 0, 0\)"], with_variable(GOOD_W + " + (x<2)*0.5"), "w > 1 at atoms")

    def test_value_above_one_at_particle_parallel(self):
        # 2 ranks split the box at x = 9.5: the offending particles (x = 11, between the nodes
        # and Gauss points of their element) are on rank 1 (IDs 71..84 there), the message is
        # printed by rank 0
        r = dt.run_lammps(with_variable(GOOD_W + " + (x>10.5)*(x<11.5)"), nprocs=2,
                          check=False)
        errs = r.errors()
        print("  %-18s -> %s" % ("2 ranks", errs[0][:200] if errs else "(none)"))
        pattern = (r"weight variable w is 1\.27\d* at particle atom ID (7[1-9]|8[0-4]), "
                   r"reference point \(11, 0, 0\)")
        self.assertTrue(any(re.search(pattern, e) for e in errs), errs)

    def test_math_error_at_particle_parallel(self):
        # sqrt of a negative number only at the particles x < 3, on rank 0 only (no node or
        # quadrature point is there): LAMMPS's error->one, the run aborts and does not hang
        r = dt.run_lammps(with_variable(GOOD_W + " + 0*sqrt(x-3)"), nprocs=2, check=False,
                          timeout=120)
        errs = r.errors()
        print("  %-18s -> %s" % ("2 ranks, sqrt(<0)", errs[0][:200] if errs else "(none)"))
        self.assertNotEqual(r.returncode, 0)
        self.assertTrue(any(re.search(r"Variable demfem_cpl_w: Sqrt of negative value", e)
                            for e in errs), errs)


@unittest.skipIf(dt.intree_lmp() is None, "needs lmp")
class Syntax(unittest.TestCase):
    def test_functions_numbers_constants(self):
        # a cosine ramp with PI, an equal-style variable, exponent notation, spaces, y and z
        f = ("(x <= v_s0) + (x>v_s0)*(x<12.25)*(0.5 + 0.5*cos(PI*(x-v_s0)/4.5e0)) "
             "+ 0.0E+00*abs(y) + 1e-300*z")
        text = with_variable(f, extra="variable     s0 equal 7.75\n").replace(
            "run          0", "dump         d all custom 1 a.dump id f_cpl[2] f_cpl[6]\n"
            "dump_modify  d format float %.17g\nrun          0")
        r = dt.run_lammps(text)
        d = r.dump("a.dump")[0]
        X = d["f_cpl[6]"]
        ref = np.where(X <= 7.75, 1.0,
                       np.where(X < 12.25, 0.5 + 0.5 * np.cos(np.pi * (X - 7.75) / 4.5), 0.0))
        err = float(np.max(np.abs(d["f_cpl[2]"] - ref)))
        print("  [cosine ramp] max |w - numpy| = %.1e over %d particles" % (err, len(X)))
        self.assertLessEqual(err, 1e-15)
        self.assertTrue(np.any((ref > 0.0) & (ref < 1.0)))


if __name__ == "__main__":
    unittest.main(verbosity=2)
