"""fix demfem contact_weight segment (doc/src/demfem_formulation.rst, sections 4.1-4.2): on the
drifting bonded strip of test_fix_demfem_parallel.py (every particle moves ~4 diameters and
crosses subdomain boundaries; the ramp is the overlap band, so contacts of free particles and
ghosts straddle both band ends), with segment weights

- 2 ranks and a restart split (written on 2 ranks, continued on 1) agree with the serial run to
  round-off (the ghost atoms' reference positions are communicated, the reference box is in
  the restart file);
- weight v_name (the same linear ramp as a formula: adaptive quadrature, tolerance 1e-10 on
  each contact weight) follows the built-in profile's run to the tolerance;
- the run differs from the mean rule's (the option is on), and the log reports the elements
  crossed by a band end (integrated exactly only with quad >= 3: a warning with quad 2);
- 3d: an H8 mesh whose band ends cut elements: with quad 3 the continuum's weighted mass is
  exactly rho int (1 - w) dV (read as the FE kinetic energy of a uniform unit velocity),
  against the closed form; with quad 2 it is not, and the fix warns;
- the patch test's periodic, sheared box on 2 ranks gives the serial generalized forces (the
  periodic images' reference positions);
- the tilted (triclinic) box of the exact patch test, in.tilted2d: the free particles, whose
  contacts all have weight 1, carry no force (< 1e-8 of the mean bond force, on 1 and 2
  ranks): a contact through the tilted y boundary gets its segment weight from its own
  reference segment (the box wrap subtracts whole edge vectors; an orthogonal wrap put it one
  tilt away, 0.34 of the mean bond force);
- errors: an unknown contact_weight value; with weight v_name, a formula whose mean along a
  contact's segment leaves [0, 1] (a narrow peak between two particles that no particle,
  node or quadrature point sees), naming the two atoms.
"""

import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import demfem_testing as dt
import test_fix_demfem_kinematics as kin
import test_fix_demfem_parallel as par


def seg(text):
    out = text.replace("mass consistent &", "mass consistent contact_weight segment quad 3 &")
    assert out != text
    return out


FIX = seg(par.FIX)
FIX_V = par.WVAR + FIX.replace("weight linear 1 0 0 18.75 30.25", "weight v_w")


def full_script(fix=FIX):
    return par.HEAD + par.BUILD + fix + par.START + "run 1000\n"


def part1_script():
    return (par.HEAD + par.BUILD + FIX + par.START
            + "run 500\nrun 0 post no\nwrite_restart split.restart\n")


def part2_script():
    return (par.HEAD + "read_restart split.restart\n"
            + "region overlap block 18.75 30.25 INF INF INF INF units box\n" + FIX + "run 500\n")


@unittest.skipIf(dt.intree_lmp() is None or dt.mpirun_cmd() is None, "needs lmp and mpirun")
class Runs(par.Compare):
    """compare() and state() of the parallel test, against the serial segment-weight run"""

    @classmethod
    def setUpClass(cls):
        cls.ref = dt.run_lammps(full_script(), nprocs=1)

    def test_segment_two_ranks(self):
        self.compare(dt.run_lammps(full_script(), nprocs=2), "segment, 2 ranks")

    def test_segment_restart_2_to_1(self):
        r1 = dt.run_lammps(part1_script(), nprocs=2)
        r2 = dt.run_lammps(part2_script(), nprocs=1, workdir=r1.workdir)
        self.compare(r2, "segment, restart split 2 -> 1 ranks")

    def test_segment_log(self):
        self.assertIn("elements crossed by a band end", self.ref.log)
        self.assertIn("integrated exactly, 0 point by point", self.ref.log)
        r = dt.run_lammps(full_script(FIX.replace("quad 3", "quad 2")).replace("run 1000", "run 0"))
        self.assertIn("'quad 3' integrates affine ones exactly", r.log)

    def test_differs_from_mean(self):
        # the mean rule's run is the parallel test's reference; the two rules differ where a
        # contact straddles a band end (x = 18.75, 30.25): forces change by O(d/W), positions
        # after 1000 steps by far more than round-off
        a, _, _ = self.state(self.ref)
        b, _, _ = self.state(dt.run_lammps(par.full_script(), nprocs=1))
        dx = max(float(np.max(np.abs(a[k] - b[k]))) for k in ("x", "y"))
        print("  segment vs mean rule: max |dx| = %.2e" % dx)
        self.assertGreater(dx, 1e-6)

    def test_variable_weight(self):
        # the linear ramp as a formula: each contact weight to 1e-10 (adaptive quadrature), so
        # the run follows the built-in one to ~1e-10 of the forces, not bitwise.  With quad 2
        # both integrate the crossed elements point by point (a formula has no known band
        # ends to fit them at), at the same points with the same weights
        r = dt.run_lammps(full_script(FIX_V.replace("quad 3", "quad 2")), nprocs=2)
        r0 = dt.run_lammps(full_script(FIX.replace("quad 3", "quad 2")), nprocs=1)
        a, d, _ = self.state(r)
        a0, d0, _ = self.state(r0)
        dx = max(float(np.max(np.abs(a[k] - a0[k]))) for k in ("x", "y"))
        drift = float(np.max(np.abs(d0[0::3])))
        print("  weight v_w, segment, 2 ranks vs built-in linear, 1 rank: max |dx| = %.2e "
              "(drift %.3g)" % (dx, drift))
        self.assertLess(dx, 1e-8 * drift)


class PeriodicImages(unittest.TestCase):
    """the patch test's periodic, sheared box (examples/coupled-patch-test/in.patch2d): the
    ghost images across y get their reference positions shifted by the reference period, not
    the deformed one; 2 ranks (the images then come from the other rank too) against 1"""

    def run_patch(self, nprocs):
        root = dt.ROOT
        with open(os.path.join(root, "examples", "coupled-patch-test", "in.patch2d")) as fh:
            script = fh.read()
        args = ["-var", "wprof", "linear", "-var", "W", "8", "-var", "off", "0", "-var", "cw",
                "segment", "-var", "quad", "3", "-var", "tag", "p", "-var", "mat",
                os.path.join(root, "potentials", "hex2d_example.demfem")]
        r = dt.run_lammps(script, nprocs=nprocs, args=args)
        atoms = dt.read_dump(r.path("atoms.p.txt"))[1]
        key = np.lexsort((atoms["y"], atoms["x"]))
        return np.column_stack([atoms["f_cpl[%d]" % k][key] for k in (10, 11, 15)])

    def test_two_ranks(self):
        a, b = self.run_patch(1), self.run_patch(2)
        d = float(np.max(np.abs(a - b)))
        print("  patch test, segment weights, 2 ranks vs 1: generalized forces %.1e (of %.3g)"
              % (d, float(np.max(np.abs(a)))))
        self.assertLess(d, 1e-12 * float(np.max(np.abs(a))))


    def run_tilted(self, nprocs):
        ex = os.path.join(dt.ROOT, "examples", "coupled-patch-test")
        work = tempfile.mkdtemp(prefix="demfem_test_")
        subprocess.run([sys.executable, os.path.join(ex, "lattice_mesh.py"), "--tilted", "10",
                        "40", os.path.join(work, "tilted_T3.msh")], check=True)
        with open(os.path.join(ex, "in.tilted2d")) as fh:
            script = fh.read()
        args = ["-var", "tag", "t", "-var", "ipe", "33", "-var", "mat",
                os.path.join(dt.ROOT, "potentials", "hex2d_example.demfem")]
        r = dt.run_lammps(script, nprocs=nprocs, args=args, workdir=work)
        atoms = dt.read_dump(r.path("atoms.t.txt"))[1]
        free = atoms["f_cpl[1]"] == 0
        return np.hypot(atoms["f_cpl[10]"][free], atoms["f_cpl[11]"][free])

    def test_tilted_box(self):
        fbar = 7.5406    # the mean bond force of in.tilted2d's strain (patch_residual.py)
        for n in (1, 2):
            f = self.run_tilted(n)
            print("  tilted patch test, %d rank(s): %d free particles, largest force %.1e of "
                  "the mean bond force" % (n, len(f), f.max() / fbar))
            self.assertEqual(len(f), 112)
            self.assertLess(f.max(), 1e-8 * fbar)


BAD = par.HEAD + par.BUILD + """
neighbor     0.3 bin
fix          wprop all property/atom d_wdem ghost yes
fix          cpl all demfem mesh box Q4 22 4 16.0 60.0 -0.5 6.5 &
             material lambda 216.50635 mu 216.50635 kappa 866.02540 beta 50.0 rho 1.1547005 j 0.1 &
             overlap overlap weight %s mass consistent contact_weight %s
fix          2d all enforce2d
timestep     0.002
run          0
"""


class Errors(unittest.TestCase):
    def test_unknown_value(self):
        r = dt.run_lammps(BAD % ("linear 1 0 0 18.75 30.25", "trapezoid"), check=False)
        self.assertIn("contact_weight must be mean or segment, not trapezoid", r.log + r.stdout)

    def test_segment_mean_out_of_range(self):
        # the linear ramp plus a peak of height 20 and width 0.02 at the midpoint of the
        # 60-degree bond from the site (20, 0) to (20.5, 0.866): 0.25 or more away from every
        # particle, node and Gauss point of the mesh (h = 2, x = 16 + 2k), so that its tail
        # there is below exp(-156); along the bond its mean is 20 * 0.02 sqrt(pi) / 1 ~ 0.7,
        # which takes the bond's mean of w (0.86 without the peak) past 1
        var = par.WVAR.replace('"(x<=18.75)', '"20*exp(-((x-20.25)^2 + (y-0.4330127018922193)^2)'
                               '/0.0004) + (x<=18.75)')
        assert var != par.WVAR
        r = dt.run_lammps(var + BAD % ("v_w", "segment"), check=False)
        print("  " + next(l for l in (r.log + r.stdout).splitlines() if "ERROR" in l))
        out = r.log + r.stdout
        self.assertIn("along the reference segment of atoms", out)
        self.assertIn("a weight must lie in [0, 1]", out)


# the 3d block of the kinematics test, its ramp end moved from 8.25 to 8.5 (so that the two cut
# elements' errors do not cancel), then every DOF at v = (1, 0, 0)
CUT_3D = (kin.SETUP_3D.replace("8.25", "8.5").replace("{mass}", "consistent contact_weight segment quad {quad}")
          + "velocity all set 1 0 0\nfix_modify cpl vaffine 0 0 0 0 0 0 0 0 0 1 0 0\n"
          + 'print "FEKE $(f_cpl[2]:%.17g)"\n')


@unittest.skipIf(dt.intree_lmp() is None, "needs lmp")
class CutElements3D(unittest.TestCase):
    """H8 elements 2 wide over 2 <= x <= 10, 4 x 4 across; the ramp from 5.75 to 8.5 cuts the
    elements [4, 6] and [8, 10] (8 elements).  Every node moving at v = (1, 0, 0), the FE kinetic
    energy is 1/2 rho int (1 - w) dV = 1/2 * 16 * (2.75 / 2 + 1.5) = 23."""

    def feke(self, quad):
        r = dt.run_lammps(CUT_3D.format(etype="H8", quad=quad))
        line = [ln for ln in r.log.splitlines() if ln.startswith("FEKE ")][0]
        return float(line.split()[1]), r.log

    def test_exact_with_quad3(self):
        ke, log = self.feke(3)
        print("H8, quad 3: FE kinetic energy %.17g (exact 23)" % ke)
        self.assertIn("8 elements crossed by a band end: 8 integrated exactly, 0 point by point", log)
        self.assertAlmostEqual(ke, 23.0, delta=1e-12)

    def test_pointwise_with_quad2(self):
        ke, log = self.feke(2)
        print("H8, quad 2 (point by point): FE kinetic energy %.17g (exact 23)" % ke)
        self.assertIn("'quad 3' integrates affine ones exactly", log)
        self.assertGreater(abs(ke - 23.0), 1e-3)


if __name__ == "__main__":
    unittest.main(verbosity=2)
