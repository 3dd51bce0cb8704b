"""fix demfem under gravity (issue 8, item 1; doc/src/demfem_formulation.rst, section 16).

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
settlement 7e-5.  Energy: the work of gravity equals strain energy plus damping work to 2.5e-6
of the strain energy.  Without the particles' share (fix gravity's whole m g kept) the
settlement is 12% too large.  The same column moved across the periodic boundary before the
fix is defined (80 atoms with image flag 1): the same nodal displacements to 1.2e-11.
The same loading written as fix addforce with the pair weight (w m g, through compute
property/atom d_wdem) on the particles and
body on the continuum (a constant, and an equal-style variable): the same nodal field to 1e-11.
With "prestress lithostatic" (surface at H, K0 = lambda/M) the continuum carries the column's
weight from the start: its settlement is 8.4e-4 of the run without prestress.  A uniform
prestress under gravity is warned about.  On 2 ranks, and across a write_restart/read_restart
split, the nodal field equals the serial run's (0 and 1e-11).
"""

import math
import os
import re
import unittest

import numpy as np

import demfem_testing as dt

RHO, G = 1.1547005, 0.03
LAM, MU, KAPPA = 216.50635, 216.50635, 866.02540
M = LAM + 2 * MU + KAPPA
NSTEPS = 15000    # the example's default

with open(os.path.join(dt.ROOT, "examples", "coupled-column", "in.column")) as fh:
    SCRIPT = fh.read()
GRAVITY = "fix          grav all gravity ${g} vector 0 -1 0\n"
FIXLINE = SCRIPT[SCRIPT.index("fix          cpl"):SCRIPT.index("fix_modify   cpl energy yes\n")]
# the parts, for the error cases
HEAD = SCRIPT[:SCRIPT.index(GRAVITY)]
FIX = FIXLINE + "fix          2d all enforce2d\n"
assert GRAVITY in SCRIPT and "gravity grav" in FIXLINE


@unittest.skipIf(dt.intree_lmp() is None, "needs lmp")
class LithostaticColumn(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.r = dt.run_lammps(SCRIPT)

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

    def test_image_flags(self):
        # the same column moved by 4 (two elements, a symmetry of mesh and lattice) across the
        # periodic boundary before the fix is defined: 80 atoms get image flag 1 and unwrapped
        # reference positions outside the mesh, which the roles take inside the periodic box
        moved = SCRIPT.replace("create_atoms 1 region parts\n",
                               "create_atoms 1 region parts\ndisplace_atoms all move 4 0 0 units "
                               "box\nwrite_dump all custom image.dump id ix\n")
        r = dt.run_lammps(moved)
        ix = r.dump("image.dump")[0]["ix"]
        self.assertEqual(int(np.sum(ix != 0)), 80)
        u = dt.read_vtu(r.path("mesh.%d.vtu" % NSTEPS))["displacement"]
        u0 = dt.read_vtu(self.r.path("mesh.%d.vtu" % NSTEPS))["displacement"]
        d = float(np.max(np.abs(u - u0)) / np.max(np.abs(u0)))
        print("\n  column moved across the periodic boundary: nodal displacements %.1e" % d)
        self.assertLess(d, 1e-9)

    def test_energy_balance(self):
        th = self.r.thermo[0]
        egrav = th["f_grav"] + th["f_cpl[5]"]    # fix gravity (whole mass) + the fix's share
        strain = th["f_cpl[3]"] + th["f_cpl[4]"]
        # the partitioned total (kinetic, strain, pair, loads) + fix gravity + damping work
        total = th["f_cpl[6]"] + th["f_grav"] + th["f_cpl[7]"]
        rel = np.max(np.abs(total - total[0])) / strain[-1]
        print("\n  column: gravity work %.6g, strain energy %.6g, damping work %.6g; energy "
              "balance %.1e of the strain energy over the run" % (egrav[0] - egrav[-1],
                                                                   strain[-1], th["f_cpl[7]"][-1], rel))
        # at rest: work of gravity = 2 x strain energy (linear system)
        self.assertLess(abs((egrav[0] - egrav[-1]) - 2 * strain[-1]) / strain[-1], 1e-4)
        self.assertLess(rel, 1e-5)


    def nodal_uy(self, r):
        v = dt.read_vtu(r.path("mesh.%d.vtu" % NSTEPS))
        return v["points"], v["displacement"].reshape(-1, 3)[:, 1]

    def test_two_ranks(self):
        if dt.mpirun_cmd() is None:
            self.skipTest("needs mpirun")
        _, u0 = self.nodal_uy(self.r)
        _, u = self.nodal_uy(dt.run_lammps(SCRIPT, nprocs=2))
        d = float(np.max(np.abs(u - u0)) / np.max(np.abs(u0)))
        print("\n  column on 2 ranks: nodal displacements %.1e" % d)
        self.assertLess(d, 1e-10)

    def test_restart_split(self):
        # 7500 steps, write_restart, read_restart, 7500 steps; fix gravity and fix demfem are
        # defined again in the same order ("run 0 post no": see test_fix_demfem_parallel.py)
        run = SCRIPT[SCRIPT.index("timestep"):]
        part1 = (SCRIPT[:SCRIPT.index("thermo_style")] + "run 7500\nrun 0 post no\n"
                 "write_restart split.restart\n")
        head = SCRIPT[:SCRIPT.index("lattice")]
        fixes = SCRIPT[SCRIPT.index("fix          wprop"):SCRIPT.index("timestep")]
        fixes = fixes[:fixes.index("pair_style")] + fixes[fixes.index("neighbor"):]
        part2 = (head + "read_restart split.restart\n" + fixes + "\n"
                 + run.replace("run          ${nsteps}", "run          7500"))
        r1 = dt.run_lammps(part1)
        r2 = dt.run_lammps(part2, workdir=r1.workdir)
        _, u0 = self.nodal_uy(self.r)
        _, u = self.nodal_uy(r2)
        d = float(np.max(np.abs(u - u0)) / np.max(np.abs(u0)))
        print("\n  column restart split: nodal displacements %.1e" % d)
        self.assertLess(d, 1e-10)

    def test_body_and_addforce(self):
        # the same loading written without the gravity keyword: the particles' share by fix
        # addforce with the pair weight (doc/src/fix_demfem.rst), the continuum's by body, once
        # as a constant and once as an equal-style variable
        P, u0 = self.nodal_uy(self.r)
        for body in ("%.17g" % (-RHO * G), "v_b"):
            script = SCRIPT.replace(GRAVITY, 'variable b equal %.17g\ncompute wdem all '
                                    'property/atom d_wdem\nvariable fy atom -c_wdem*mass*${g}\n'
                                    'fix grav all addforce 0.0 v_fy 0.0\n' % (-RHO * G))
            script = script.replace("gravity grav", "body 0.0 %s" % body)
            script = script.replace("fix_modify   grav energy yes\n", "")
            script = script.replace(" f_grav", "")
            _, u = self.nodal_uy(dt.run_lammps(script))
            d = float(np.max(np.abs(u - u0)) / np.max(np.abs(u0)))
            print("\n  body %s + fix addforce with the weight against the gravity keyword: "
                  "nodal displacements %.1e" % (body, d))
            # round-off: the particles' share is m g - (1 - w) m g in one run, w m g in the other
            self.assertLess(d, 1e-10)

    def test_lithostatic_prestress(self):
        # the continuum starts from the lithostatic stress of the whole column (surface at H,
        # K0 = lambda/M of uniaxial strain): it carries its own weight and the particles' from
        # the start, so it stays where it is while the stress-free particles above settle
        f = self.r.dump("atoms.dump")
        f = f[max(f)]
        H = f["f_cpl[7]"].max() + math.sqrt(3) / 4
        script = SCRIPT.replace("gravity grav", "gravity grav prestress lithostatic %.17g %.17g"
                                % (LAM / M, H))
        r = dt.run_lammps(script)
        self.assertNotIn("does not balance", r.log)
        P, u = self.nodal_uy(r)
        _, u0 = self.nodal_uy(self.r)
        cont = P[:, 1] <= 22.0 + 1e-9
        rel = float(np.max(np.abs(u[cont])) / np.max(np.abs(u0[cont])))
        g = r.dump("atoms.dump")
        g = g[max(g)]
        Y = g["f_cpl[7]"]
        # the particles above the ramp settle as a column on a rigid base at the ramp: the
        # displacement difference between the top and y = 30 is the same as without prestress
        top = np.argmax(Y)
        print("\n  lithostatic prestress: continuum settlement %.1e of the run without it; top "
              "particle %.6e (without: %.6e)" % (rel, g["y"][top] - Y[top],
                                                 f["y"][top] - f["f_cpl[7]"][top]))
        self.assertLess(rel, 1e-2)

    def test_prestress_against_gravity_warned(self):
        # a uniform prestress cannot balance gravity: the fix warns at the first run
        script = SCRIPT.replace("gravity grav", "gravity grav prestress -1.0 -1.0 0.0")
        script = script.replace("variable     nsteps index 15000", "variable     nsteps index 10")
        pattern = (r"WARNING: Fix demfem cpl: the initial stress does not balance the body "
                   r"force and loads of the continuum: at free node \d+.*? the residual is \S+")
        warned = [re.search(pattern, dt.run_lammps(script, nprocs=n).log) for n in (1, 2)]
        self.assertIsNotNone(warned[0])
        # the check runs on each rank's owned nodes and reduces: the same node and residual
        self.assertIsNotNone(warned[1])
        self.assertEqual(warned[1].group(0), warned[0].group(0))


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

    def test_body_variable(self):
        self.expect(HEAD + FIX.replace("gravity grav", "body 0 v_nosuch") + "run 0\n",
                    "body variable nosuch does not exist")
        self.expect(HEAD + "variable b atom y\n" + FIX.replace("gravity grav", "body 0 v_b")
                    + "run 0\n", "body variable b is not equal-style")
        self.expect(HEAD + FIX.replace("gravity grav", "body 0") + "run 0\n",
                    "body needs 2 values in 2d")

    def test_under_minimize(self):
        script = HEAD + GRAVITY + FIX + "minimize 0 1e-8 10 100\n"
        self.expect(script, "the gravity keyword is not supported under minimize")


if __name__ == "__main__":
    unittest.main()
