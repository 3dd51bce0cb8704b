"""fix demfem absorb: Rayleigh damping of the fine-scale motion in a band on the particle side
of the overlap (doc/src/demfem_formulation.rst, section 10.1).

The strip: a bonded 2d hexagonal lattice (the bonds of examples/coupled-wave), periodic across,
particles for 0 <= x <= 30, overlap and linear weight ramp [20, 30], a Q4 mesh (h = 2) from
x = 4 that reaches under the particles, so that 4 <= x < 20 holds fit particles, and the band
gamma = G t^2 (3 - 2t), t = (x - 8)/12.

1. Linear velocity fields are not damped: after ``fix_modify cpl vaffine`` with a general
   velocity gradient (homogeneous strain rate plus spin, and a translation) the fine-scale
   kinetic energy of the band (f_cpl[15]) is at round-off of the kinetic energy, and one step
   books no absorbed work (f_cpl[14]); with random velocities both are O(1).  The fine-scale
   kinetic energy is checked against its definition, 1/2 sum w (m |v - v^h|^2 + I |omega -
   omega^h|^2) over the band, evaluated here from the atoms and the nodal rows with the
   bilinear shape functions of the box mesh.
2. The energy balance closes: from random velocities, E (f_cpl[6]) + absorbed work (f_cpl[14])
   stays constant within the undamped run's Verlet fluctuation of E while the band absorbs most
   of the energy, and its residual is O(dt^2) (4x smaller at dt/2; below 1e-3 of the absorbed
   work there), i.e. the Verlet error, not the bookkeeping.
3. 2 MPI ranks give the same energies and absorbed work as 1 (to round-off); the absorbed work
   survives write_restart / read_restart.
4. Each ramp shape (cubic, linear, step): a linear field books no work, and the power of the
   forces is -2R with that ramp's gamma.
5. Bad input: clear errors.
"""

import math
import unittest

import numpy as np

import demfem_testing as dt
from test_fix_demfem_kinematics import new_lmp

try:
    from lammps import lammps, LMP_STYLE_ATOM, LMP_STYLE_GLOBAL, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY
    from lammps import LMP_TYPE_VECTOR
except ImportError:  # pragma: no cover
    lammps = None

SQ3 = math.sqrt(3.0)
H = 2 * SQ3  # 4 atom rows
G, S0, S1 = 20.0, 8.0, 20.0

SETUP = """
units        lj
dimension    2
atom_style   sphere
boundary     f p p
comm_modify  vel yes
atom_modify  map array
lattice      hex 1.1547005383792515 origin 0.0 0.125 0.0
region       box block -1 45 0 {H} -0.5 0.5 units box
create_box   1 box
region       parts block -0.1 30.01 INF INF INF INF units box
create_atoms 1 region parts
set          group all diameter 1.0
set          group all mass 1.0
fix          wprop all property/atom d_wdem ghost yes
pair_style   demfem/granular bond/tol 1e-6 weight wdem dissipation no
pair_coeff   * * hooke 1000.0 0.0 tangential linear_history 500.0 0.0 0.5 &
             bond 1000.0 500.0 100.0 10.0 0.0
neighbor     0.3 bin
neigh_modify delay 0 every 1 check yes
region       overlap block 20 30 INF INF INF INF units box
fix          cpl all demfem mesh box Q4 20 2 4.0 44.0 0.0 {H} &
             material lambda 216.50635 mu 216.50635 kappa 866.02540 beta 10.825318 &
             rho 1.1547005 j 0.1 overlap overlap weight linear 1 0 0 20 30 {absorb}
fix_modify   cpl energy yes
fix          2d all enforce2d
timestep     {dt}
"""
ABSORB = "absorb %g 1 0 0 %g %g" % (G, S0, S1)

BALANCE = SETUP + """
velocity     all create 1e-4 4711 dist gaussian mom no rot no loop geom
variable     om atom 0.01*sin(7.3*x+2.1*y)
set          group all omega 0.0 0.0 v_om
thermo_style custom step pe ke f_cpl[1] f_cpl[2] f_cpl[6] f_cpl[14] f_cpl[15]
thermo_modify format float %.15g norm no
thermo       {every}
run          {n}
"""


def gamma_of(x, ramp="cubic"):
    t = np.clip((x - S0) / (S1 - S0), 0.0, 1.0)
    p = {"cubic": t * t * (3 - 2 * t), "linear": t, "step": 1.0 * (t > 0)}[ramp]
    return G * p


def fine_ke_here(lmp, ramp=None):
    """1/2 sum w (m |v - v^h|^2 + I |omega - omega^h|^2) over the free particles with gamma > 0,
    v^h the bilinear interpolation of the nodal velocities (node rows of the local array);
    with a ramp shape, each term times gamma (the Rayleigh dissipation function R)."""
    n = lmp.get_natoms()
    v = np.array(lmp.numpy.extract_atom("v")[:n], dtype=float)
    om = np.array(lmp.numpy.extract_atom("omega")[:n], dtype=float)
    pa = np.array(lmp.numpy.extract_fix("cpl", LMP_STYLE_ATOM, LMP_TYPE_ARRAY)[:n], dtype=float)
    nodes = lmp.numpy.extract_fix("cpl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY).copy()
    Y, Vn, Pn = nodes[:, 0:2], nodes[:, 9:11], nodes[:, 14]
    # the box mesh's coordinates are exact copies along each grid line
    xs, ys = np.unique(Y[:, 0]), np.unique(Y[:, 1])
    assert len(xs) * len(ys) == len(Y)
    index = {(a, b): k for k, (a, b) in enumerate(Y)}
    ke, count = 0.0, 0
    for i in range(n):
        X = pa[i, 5:7]
        if pa[i, 0] not in (0, 1) or gamma_of(X[0]) <= 0.0:
            continue
        ex = min(np.searchsorted(xs, X[0], side="right") - 1, len(xs) - 2)
        ey = min(np.searchsorted(ys, X[1], side="right") - 1, len(ys) - 2)
        x0, x1, y0, y1 = xs[ex], xs[ex + 1], ys[ey], ys[ey + 1]
        tx, ty = (X[0] - x0) / (x1 - x0), (X[1] - y0) / (y1 - y0)
        vh, ph = np.zeros(2), 0.0
        for (cx, wx) in ((x0, 1 - tx), (x1, tx)):
            for (cy, wy) in ((y0, 1 - ty), (y1, ty)):
                k = index[(cx, cy)]
                vh += wx * wy * Vn[k]
                ph += wx * wy * Pn[k]
        w, m, I = pa[i, 1], 1.0, 0.4 * 0.25
        g = gamma_of(X[0], ramp) if ramp else 1.0
        ke += 0.5 * g * w * (m * ((v[i, :2] - vh) ** 2).sum() + I * (om[i, 2] - ph) ** 2)
        count += 1
    return ke, count


@unittest.skipIf(lammps is None, "lammps Python module not found")
class TestLinearFieldsUndamped(unittest.TestCase):
    def test_linear_and_random(self):
        lmp = new_lmp()
        lmp.commands_string(SETUP.format(H=H, absorb=ABSORB, dt=0.002))
        lmp.command("thermo_style custom step pe ke f_cpl[1] f_cpl[2] f_cpl[14] f_cpl[15]")
        lmp.command("run 0")
        vec = lambda k: lmp.extract_fix("cpl", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, k)  # noqa: E731
        # homogeneous strain rate + spin (skew part) and a translation
        L = np.array([[3e-3, -2e-3], [5e-3, -1e-3]])
        lmp.command("fix_modify cpl vaffine %r %r %r %r 0.01 -0.02" % (L[0, 0], L[0, 1], L[1, 0],
                                                                      L[1, 1]))
        lmp.command("run 0")
        ke = vec(0) + vec(1)
        fine, fine_here = vec(14), fine_ke_here(lmp)
        print("\nlinear velocity field: KE %.6e, fine-scale KE of the band %.3e (here %.3e, %d "
              "band particles)" % (ke, fine, fine_here[0], fine_here[1]))
        self.assertGreater(fine_here[1], 40)
        self.assertLess(fine, 1e-28 * ke)
        self.assertLess(fine_here[0], 1e-28 * ke)
        lmp.command("run 1")
        w1 = vec(13)
        print("after one step: absorbed work %.3e (gamma dt KE = %.3e)" % (w1, G * 0.002 * ke))
        self.assertLess(abs(w1), 1e-14 * G * 0.002 * ke)

        # a non-affine field: the same measures are O(1), and the code's fine-scale kinetic
        # energy is the definition's
        lmp.command("fix_modify cpl vaffine 0 0 0 0 0 0")
        lmp.command("velocity all create 1e-4 4711 dist gaussian mom no rot no")
        lmp.command("run 0")
        ke = vec(0) + vec(1)
        fine, fine_here = vec(14), fine_ke_here(lmp)
        print("random velocities: KE %.6e, fine-scale KE of the band %.6e (here %.6e)"
              % (ke, fine, fine_here[0]))
        self.assertGreater(fine, 0.05 * ke)
        self.assertAlmostEqual(fine / fine_here[0], 1.0, delta=1e-12)
        lmp.command("run 1")
        self.assertGreater(vec(13), 0.1 * G * 0.002 * fine)
        lmp.close()


@unittest.skipIf(lammps is None, "lammps Python module not found")
class TestRamps(unittest.TestCase):
    """For each ramp shape: a linear velocity field books no work in one step, and from random
    velocities the power of the band's forces is -2R (R the Rayleigh function with gamma of
    that ramp): over one short step (the lattice near rest, so contact forces are O(dt)) the
    absorbed work is dt 2R to O(dt) relative, here 1e-4, and far from 2R dt with another
    shape's gamma."""

    def test_power(self):
        dtime, shapes = 1e-5, ("cubic", "linear", "step")
        for ramp in shapes:
            lmp = new_lmp()
            lmp.commands_string(SETUP.format(H=H, absorb=ABSORB + " ramp " + ramp, dt=dtime))
            vec = lambda k: lmp.extract_fix("cpl", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, k)  # noqa: E731
            lmp.command("run 0")
            lmp.command("fix_modify cpl vaffine 3e-3 -2e-3 5e-3 -1e-3 0.01 -0.02")
            lmp.command("run 0")
            ke = vec(0) + vec(1)
            lmp.command("run 1")
            W_lin = vec(13)
            lmp.command("fix_modify cpl vaffine 0 0 0 0 0 0")
            lmp.command("velocity all create 1e-4 4711 dist gaussian mom no rot no")
            lmp.command("run 0")
            R = {s: fine_ke_here(lmp, s) for s in shapes}   # R with each shape's gamma
            lmp.command("run 1")
            W = vec(13) - W_lin
            lmp.close()
            ratio = {s: W / (dtime * 2 * R[s][0]) for s in shapes}
            print("ramp %s: linear field, work in one step %.1e (gamma dt KE %.1e); random: "
                  "work in one step / (dt 2R) with the gamma of %s (%d band particles)"
                  % (ramp, W_lin, G * dtime * ke, ", ".join("%s %.6f" % kv for kv in ratio.items()),
                     R[ramp][1]))
            self.assertLess(abs(W_lin), 1e-14 * G * dtime * ke)
            self.assertGreater(R[ramp][1], 40)
            for s in shapes:
                if s == ramp:
                    self.assertAlmostEqual(ratio[s], 1.0, delta=1e-3)
                else:
                    self.assertGreater(abs(ratio[s] - 1.0), 1e-2)


def balance(dtime, n, absorb=ABSORB, nprocs=1, extra=""):
    r = dt.run_lammps(BALANCE.format(H=H, absorb=absorb, dt=dtime, n=n, every=n // 40) + extra,
                      nprocs=nprocs)
    th = r.thermo[0]
    return r, th["f_cpl[6]"], th["f_cpl[14]"]


class TestEnergyBalance(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.skip = dt.skip_reason("demfem/granular")
        if cls.skip:
            return
        T = 8.0  # time units: the band absorbs most of the energy
        cls.res = {}
        for label, absorb, dtime in (("undamped", "", 0.002), ("absorb", ABSORB, 0.002),
                                     ("absorb dt/2", ABSORB, 0.001)):
            _, E, W = balance(dtime, int(round(T / dtime)), absorb)
            cls.res[label] = (E, W)
            print("%-12s E0 %.10e  E_end %.10e  W_end %.10e  max|E + W - E0| %.3e" % (
                label, E[0], E[-1], W[-1], np.abs(E + W - E[0]).max()))

    def setUp(self):
        if self.skip:
            self.skipTest(self.skip)

    def test_balance_closes(self):
        E0, W0 = self.res["undamped"]
        E, W = self.res["absorb"]
        self.assertTrue(np.all(W0 == 0.0))
        fl0 = np.abs(E0 - E0[0]).max()
        resid = np.abs(E + W - E[0]).max()
        self.assertGreater(W[-1], 0.5 * E[0])        # most of the energy absorbed
        self.assertTrue(np.all(np.diff(W) >= 0.0))   # dissipative
        self.assertLess(resid, fl0)                  # closes to the Verlet level
        E2, W2 = self.res["absorb dt/2"]
        self.assertLess(np.abs(E2 + W2 - E2[0]).max(), 1e-3 * W2[-1])

    def test_residual_second_order(self):
        E, W = self.res["absorb"]
        E2, W2 = self.res["absorb dt/2"]
        r1 = np.abs(E + W - E[0]).max()
        r2 = np.abs(E2 + W2 - E2[0]).max()
        print("residual ratio dt / dt/2: %.2f" % (r1 / r2))
        self.assertGreater(r1 / r2, 3.0)
        self.assertLess(r1 / r2, 5.0)


class TestParallelRestart(unittest.TestCase):
    def setUp(self):
        reason = dt.skip_reason("demfem/granular")
        if reason:
            self.skipTest(reason)

    def test_two_ranks(self):
        _, E1, W1 = balance(0.002, 1000)
        _, E2, W2 = balance(0.002, 1000, nprocs=2)
        self.assertGreater(W1[-1], 0.0)
        np.testing.assert_allclose(E2, E1, rtol=1e-10)
        np.testing.assert_allclose(W2, W1, rtol=1e-9, atol=1e-12 * E1[0])

    def test_restart(self):
        r, _, W = balance(0.002, 400, extra="run 0 post no\nwrite_restart absorb.restart\n")
        again = dt.run_lammps(
            "read_restart absorb.restart\n" + SETUP.split("create_box")[1].split("\n", 1)[1]
            .replace("create_atoms 1 region parts\n", "").format(H=H, absorb=ABSORB, dt=0.002) +
            "thermo_style custom step pe f_cpl[14]\nthermo_modify format float %.15g\nrun 0\n",
            workdir=r.workdir)
        self.assertEqual(again.thermo[-1]["f_cpl[14]"][-1], W[-1])


class TestErrors(unittest.TestCase):
    CASES = [
        ("absorb 20 1 0 0 8", "absorb needs 6 values"),
        ("absorb -1 1 0 0 8 20", "absorb gamma must be >= 0"),
        ("absorb 20 0 0 0 8 20", "absorb direction must be nonzero"),
        ("absorb 20 1 0 0 20 8", "absorb needs s0 < s1"),
        ("absorb 20 1 0 0 2 20", "the absorbing band reaches free particles outside the mesh"),
        ("absorb 20 1 0 0 8 20 ramp", "absorb ramp needs a shape"),
        ("absorb 20 1 0 0 8 20 ramp cosine", "absorb ramp must be cubic, linear or step, not cosine"),
    ]

    def setUp(self):
        reason = dt.skip_reason("demfem/granular")
        if reason:
            self.skipTest(reason)

    def test_errors(self):
        for absorb, msg in self.CASES:
            r = dt.run_lammps(SETUP.format(H=H, absorb=absorb, dt=0.002) + "run 0\n", check=False)
            errs = " ".join(r.errors())
            self.assertIn(msg, errs, "%s: %s" % (absorb, errs))

    def test_warning_gamma_dt(self):
        r = dt.run_lammps(SETUP.format(H=H, absorb="absorb 400 1 0 0 8 20", dt=0.002) + "run 0\n")
        self.assertIn("absorb gamma dt = 0.8 exceeds 0.5", r.log)


if __name__ == "__main__":
    unittest.main()
