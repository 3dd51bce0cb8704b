"""fix demfem options on the strip of examples/fix-demfem-basic (2000 steps each):

- weight step / cubic (with quad 4): NVE energy bounded like the default linear weight
  (|E_total - E_0| < 1e-4 of the largest FE strain energy); step gives a diagonal M_eff;
- damp a: the partitioned energy decays and E_total + dissipated work (f_cpl[7]) is conserved
  to the same bar (the damping work is booked as 2 a T dt, trapezoidal);
- bc ... disp: the held nodes keep the held value; bc ... vel: they move as v t
  (read back from the fix's nodal array in a dump_mesh VTU file);
- particles <region>: the particle domain given explicitly changes the prescribed nodes.
"""

import os
import re
import unittest

import numpy as np

import demfem_testing as dt

EXAMPLE = os.path.join(dt.ROOT, "examples", "fix-demfem-basic", "in.strip")
FIXLINE = re.compile(r"^fix\s+cpl mobile demfem.*?traction xhi 0.5 0.0\n", re.S | re.M)


def strip_input(fix_options, extra="", nsteps=2000):
    with open(EXAMPLE) as fh:
        text = fh.read()
    fix = ("fix          cpl mobile demfem mesh box Q4 22 4 16.0 60.0 -0.5 6.5 &\n"
           "             material lambda 216.50635 mu 216.50635 kappa 866.02540 beta 50.0 "
           "rho 1.1547005 j 0.1 &\n             overlap overlap " + fix_options + "\n")
    text, n = FIXLINE.subn(fix, text)
    assert n == 1
    text = text.replace("run          ${nsteps}", extra + "run %d" % nsteps)
    text = text.replace("f_cpl[13] f_cpl[11]", "f_cpl[13] f_cpl[11] f_cpl[7]")
    return text


@unittest.skipIf(dt.intree_lmp() is None, "needs lmp")
class Options(unittest.TestCase):
    def energy_run(self, opts, label, overlap=None):
        text = strip_input(opts + " traction xhi 0.5 0.0")
        if overlap:
            text = text.replace("region       overlap block 18.75 30.25",
                                "region       overlap block %s" % overlap)
        r = dt.run_lammps(text, args=["-var", "out", "20"])
        th = r.thermo[-1]
        E = th["f_cpl[6]"]
        dev = float(np.max(np.abs(E - E[0])))
        scale = float(np.max(th["f_cpl[3]"]))
        diag = "M_eff diagonal" in [l for l in r.log.splitlines()
                                    if l.startswith("Fix demfem cpl")][0]
        print("  [%s] max |E - E0| / max U_FE = %.2e; M_eff %s; particle KE max %.3g"
              % (label, dev / scale, "diagonal" if diag else "non-diagonal",
                 float(np.max(th["f_cpl[1]"]))))
        self.assertLess(dev, 1e-4 * scale)
        self.assertGreater(float(np.max(th["f_cpl[1]"])), 1e-3 * scale)
        return diag

    def test_weight_step(self):
        # the step on the node line x = 20 (overlap from 19.75: ghosts x >= 20 have w = 0, the
        # prescribed nodes x = 16, 18 have w = 1 over their whole support): no slaved DOF has
        # mass, M_eff is diagonal
        diag = self.energy_run("weight step 1 0 0 20.0 30.25", "step", overlap="19.75 30.25")
        self.assertTrue(diag)

    def test_weight_step_inside_element(self):
        # the step inside the element 18..20: the prescribed nodes x = 18 get continuum mass
        self.assertFalse(self.energy_run("weight step 1 0 0 18.75 30.25", "step at 18.75"))

    def test_weight_cubic(self):
        self.assertFalse(self.energy_run("weight cubic 1 0 0 18.75 30.25 quad 4", "cubic, quad 4"))

    def test_damping_balance(self):
        r = dt.run_lammps(strip_input("weight linear 1 0 0 18.75 30.25 damp 2.0 "
                                      "traction xhi 0.5 0.0"), args=["-var", "out", "20"])
        th = r.thermo[-1]
        E, D = th["f_cpl[6]"], th["f_cpl[7]"]
        bal = E + D
        scale = float(np.max(th["f_cpl[3]"]))
        dev = float(np.max(np.abs(bal - bal[0])))
        ke_end = th["f_cpl[1]"][-1] + th["f_cpl[2]"][-1]
        print("  [damp 2] dissipated %.4g; max |E + D - E0| / max U_FE = %.2e; final KE %.3g"
              % (D[-1], dev / scale, ke_end))
        self.assertGreater(D[-1], 0.1 * scale)
        self.assertLess(dev, 1e-4 * scale)

    def test_bc_disp_and_vel(self):
        # a node set (xhi) and a region (bottom row of nodes beyond the overlap; ylo itself
        # includes prescribed nodes, which cannot be held: an error)
        opts = ("weight linear 1 0 0 18.75 30.25 bc xhi disp 0.05 NULL "
                "bc ybot vel NULL -0.01 dump_mesh 1000 mesh.*.vtu")
        text = strip_input(opts).replace(
            "region       overlap", "region       ybot block 31 INF INF -0.4 INF INF units box\n"
                                    "region       overlap")
        r = dt.run_lammps(text, args=["-var", "out", "100"])
        vtu = dt.read_vtu(r.path("mesh.2000.vtu"))
        P, U, role = vtu["points"], vtu["displacement"].reshape(-1, 3), vtu["role"]
        xhi = np.abs(P[:, 0] - 60.0) < 1e-12
        ylo = (np.abs(P[:, 1] + 0.5) < 1e-12) & (P[:, 0] > 31.0)
        t = 2000 * 0.002
        print("  [bc] xhi ux = %s; ylo (x > 31) uy: %.6g .. %.6g (expected %.6g)"
              % (np.unique(U[xhi, 0]), U[ylo, 1].min(), U[ylo, 1].max(), -0.01 * t))
        self.assertTrue(np.all(U[xhi, 0] == 0.05))
        self.assertTrue(np.allclose(U[ylo, 1], -0.01 * t, rtol=1e-12, atol=0))
        self.assertTrue(np.all(role[xhi] == 2))
        self.assertTrue(np.all(role[ylo] == 2))
        # the held displacement is felt inside: the free nodes next to xhi moved
        nxt = np.abs(P[:, 0] - 58.0) < 1e-12
        self.assertGreater(float(np.min(U[nxt, 0])), 0.0)

    def test_particles_region(self):
        # the particle domain given as a region x < 17: only the node column x = 16 (5 nodes)
        # is prescribed; fit = free sites in the element column 16..18 (x = 16, 17, 18 on
        # even rows, 16.5, 17.5 on odd rows: 4 x 3 + 4 x 2 = 20)
        r = dt.run_lammps(strip_input("weight linear 1 0 0 18.75 30.25 particles pdom",
                                      extra="", nsteps=0).replace(
            "region       overlap", "region       pdom block INF 17.0 INF INF INF INF units box\n"
                                    "region       overlap"))
        line = [l for l in r.log.splitlines() if l.startswith("Fix demfem cpl")][0]
        print("  [particles pdom] " + line)
        self.assertIn("(5 prescribed", line)
        self.assertIn("20 fit, 124 free", line)


if __name__ == "__main__":
    unittest.main(verbosity=2)
