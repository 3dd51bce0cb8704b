"""fix demfem under gravity (issue 8, item 1; doc/src/demfem_formulation.rst, section 17).

A bonded 2d hexagonal column (nearest-neighbour distance 1, periodic in x, width 10), particles
on top (22 <= y <= 40), a Q4 continuum below (0 <= y <= 34, rollers on its sides below the
particles, fixed at y = 0), overlapping in 22 <= y <= 30.5 with a linear weight from w = 0 at
y = 23 to w = 1 at y = 29.5.  fix gravity acts on the particles (w m g after fix demfem's
share), the gravity keyword puts (1 - w) rho g on the continuum.  Damped dynamics (damp 3,
15000 steps) to the static state, compared with the analytic uniaxial-strain column

    u_y(y) = -(rho g / M) (H y - y^2 / 2),   sigma_yy(y) = -rho g (H - y),

M = lambda + 2 mu + kappa, rho = m / (sqrt(3)/2) (the lattice's), H = the top row + half a row
spacing (each row carries the mass of one row spacing).  Measured: nodal settlement 3.6e-4 of
the top settlement, element stress 3e-4 of the bottom stress (a linear FE solution of a
quadratic displacement is nodally exact, so this is the coupling's share), particles 5.5e-3
(the lattice is discrete and its ramp keeps the patch-test residual of issue 11), top
settlement 7e-5.  Energy: the work of gravity equals strain energy plus damping work to 1e-7.
"""

import math
import unittest

import numpy as np

import demfem_testing as dt

RHO, G = 1.1547005, 0.03
LAM, MU, KAPPA = 216.50635, 216.50635, 866.02540
M = LAM + 2 * MU + KAPPA
NSTEPS = 15000

HEAD = """
units        lj
dimension    2
atom_style   sphere
boundary     p f p
comm_modify  vel yes
lattice      hex 1.1547005383792515 origin 0.0 0.1 0.0
region       box block 0 10 -1 42 -0.5 0.5 units box
create_box   1 box
region       parts block INF INF 22.0 40.0 INF INF units box
create_atoms 1 region parts
set          group all diameter 1.0
set          group all mass 1.0
fix          wprop all property/atom d_wdem ghost yes
pair_style   demfem/granular bond/tol 1e-6 weight wdem
pair_coeff   * * hooke 1000.0 0.0 tangential linear_history 500.0 0.0 0.5 &
             bond 1000.0 500.0 100.0 10.0 0.0
neighbor     0.3 bin
neigh_modify delay 0 every 1 check yes
region       overlap block INF INF 22.0 30.5 INF INF units box
"""

GRAVITY = "fix          grav all gravity %g vector 0 -1 0\n" % G

FIX = """
fix          cpl all demfem mesh box Q4 5 17 0.0 10.0 0.0 34.0 &
             subset left xlo y 0 30.5 subset right xhi y 0 30.5 &
             material lambda %g mu %g kappa %g beta 50.0 rho %g j 0.1 &
             overlap overlap weight linear 0 -1 0 -29.5 -23.0 damp 3.0 &
             bc left disp 0 NULL bc right disp 0 NULL bc ylo disp 0 0 gravity grav &
             dump_mesh %d mesh.*.vtu
fix_modify   cpl energy yes
""" % (LAM, MU, KAPPA, RHO, NSTEPS)

RUN = """
fix_modify   grav energy yes
fix          2d all enforce2d
timestep     0.002
thermo_style custom step pe f_cpl[3] f_cpl[4] f_cpl[5] f_cpl[6] f_cpl[7] f_grav
thermo_modify norm no format float %%.15g
thermo       %d
run          %d
dump         d all custom 1 atoms.dump id x y f_cpl[1] f_cpl[7]
run          0
""" % (NSTEPS, NSTEPS)


@unittest.skipIf(dt.intree_lmp() is None, "needs lmp")
class LithostaticColumn(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.r = dt.run_lammps(HEAD + GRAVITY + FIX + RUN)

    def analytic(self, y, H):
        return -(RHO * G / M) * (H * y - 0.5 * y * y)

    def test_settlement_and_stress(self):
        atoms = self.r.dump("atoms.dump")
        f = atoms[max(atoms)]
        Y = f["f_cpl[7]"]
        uy = f["y"] - Y
        H = Y.max() + math.sqrt(3) / 4
        utop = self.analytic(H, H)
        v = dt.read_vtu(self.r.path("mesh.%d.vtu" % NSTEPS))
        P, U = v["points"], v["displacement"].reshape(-1, 3)
        # the continuum below the ramp (w = 0): nodes, and the element stress M du/dy
        ys = sorted(set(np.round(P[P[:, 1] <= 22.0 + 1e-9, 1], 9)))
        unode = np.array([U[np.abs(P[:, 1] - y) < 1e-9, 1].mean() for y in ys])
        node_err = np.max(np.abs(unode - self.analytic(np.array(ys), H))) / abs(utop)
        ym = 0.5 * (np.array(ys[1:]) + np.array(ys[:-1]))
        sig = M * np.diff(unode) / np.diff(ys)
        sig_an = -RHO * G * (H - ym)
        sig_err = np.max(np.abs(sig - sig_an)) / (RHO * G * H)
        lateral = np.max(np.abs(U[:, 0])) / abs(utop)
        part_err = np.max(np.abs(uy - self.analytic(Y, H))) / abs(utop)
        top_err = abs(uy.min() - utop) / abs(utop)
        print("\n  column: top settlement %.6e (analytic %.6e, rel %.1e); continuum nodes %.1e, "
              "element stress %.1e of rho g H, lateral %.1e; particles %.1e of the top "
              "settlement" % (uy.min(), utop, top_err, node_err, sig_err, lateral, part_err))
        self.assertLess(node_err, 1e-3)
        self.assertLess(sig_err, 1e-3)
        self.assertLess(top_err, 1e-3)
        self.assertLess(lateral, 1e-3)
        self.assertLess(part_err, 1e-2)

    def test_energy_balance(self):
        th = self.r.thermo[0]
        egrav = th["f_grav"] + th["f_cpl[5]"]    # fix gravity (whole mass) + the fix's share
        strain = th["f_cpl[3]"] + th["f_cpl[4]"]
        balance = (egrav - egrav[0]) + (strain - strain[0]) + th["f_cpl[7]"]
        rel = np.max(np.abs(balance)) / strain[-1]
        print("\n  column: gravity work %.6g, strain energy %.6g, damping work %.6g; balance "
              "%.1e of the strain energy" % (egrav[0] - egrav[-1], strain[-1],
                                              th["f_cpl[7]"][-1], rel))
        # at rest: work of gravity = 2 x strain energy (linear system)
        self.assertLess(abs((egrav[0] - egrav[-1]) - 2 * strain[-1]) / strain[-1], 1e-4)
        self.assertLess(rel, 1e-5)


@unittest.skipIf(dt.intree_lmp() is None, "needs lmp")
class GravityErrors(unittest.TestCase):
    def expect(self, script, pattern):
        r = dt.run_lammps(script, check=False)
        self.assertNotEqual(r.returncode, 0)
        self.assertTrue(any(pattern in e for e in r.errors()), r.errors())

    def test_no_such_fix(self):
        self.expect(HEAD + FIX + "run 0\n", "gravity fix grav does not exist")

    def test_not_a_gravity_fix(self):
        self.expect(HEAD + "fix grav all addforce 0 -0.03 0\n" + FIX + "run 0\n",
                    "gravity fix grav is a fix addforce, not a fix gravity")

    def test_gravity_after_fix_demfem(self):
        self.expect(HEAD + FIX.replace("gravity grav", "") + GRAVITY + "run 0\n",
                    "fix grav (gravity) acts on 200 atoms of group all but is defined after fix "
                    "demfem")

    def test_under_minimize(self):
        script = HEAD + GRAVITY + FIX + "fix 2d all enforce2d\nminimize 0 1e-8 10 100\n"
        self.expect(script, "the gravity keyword is not supported under minimize")


if __name__ == "__main__":
    unittest.main()
