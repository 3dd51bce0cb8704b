"""fix demfem prestress: a prestressed frictional random packing coupled to a continuum stays in
equilibrium (issue 8, item 2; doc/src/demfem_formulation.rst, section 16).

System: examples/coupled-prestress/in.prestress, the 611 polydisperse frictional discs (mu = 0.5)
of a packing compressed to a pressure of 8.4 (mean contact force 7.2, mean overlap about 7e-3
of a diameter) within r < 13.5 of the cell centre, in a Q4 continuum held on its outer
boundary, radial weight 1 -> 0 over 8 < r < 12, overlap 7 < r < 13.5, NVE with damped contacts.
No load is added.

- 10^4 steps with "prestress particles" (the packing's stress measured at the first run)
  against the same run without prestress.  Measured: largest particle displacement 3.9e-3 d
  (bounded: 3.4e-3 to 5.5e-3 over the run) against 5.1e-2 d (3e-2 to 8e-2, oscillating),
  contacts lost 13 of 1294 against 169; the run without prestress warns about the stress
  mismatch.
- "prestress particles linear" on a bonded hexagonal column settled under gravity (pure DEM,
  then the settled state becomes the coupled reference, the whole column covered): the fitted
  vertical gradients against an independent fit from LAMMPS's own per-atom virial (compute
  stress/atom; for a linear field the contact midpoint moments equal the per-atom ones) to
  1e-9, and their ratio d sxx/dy / d syy/dy against K0 = lambda/M of uniaxial strain
  (measured 0.1431 against 0.1429); the applied field balances rho g exactly.
- 2 MPI ranks, and a write_restart/read_restart split (1000 + 1000 steps, the measured
  prestress carried by the restart file), against the serial run: particle positions 7e-13
  and 6e-11 diameters.
"""

import os
import re
import unittest

import numpy as np

import demfem_testing as dt

EXAMPLE = os.path.join(dt.ROOT, "examples", "coupled-prestress")
with open(os.path.join(EXAMPLE, "in.prestress")) as fh:
    SCRIPT = fh.read()
with open(os.path.join(EXAMPLE, "data.packing")) as fh:
    FILES = {"data.packing": fh.read()}

DUMP = ("dump d all custom 1 atoms.dump id x y f_cpl[1]\n"
        "dump_modify d format float %.17g sort id\nrun 0\n")


def with_steps(script, nsteps):
    return script.replace("variable     nsteps index 10000", "variable     nsteps index %d" % nsteps)


def summary(r):
    m = re.search(r"max particle displacement (\S+) after \d+ steps, contacts (\d+) of (\d+)",
                  r.log)
    return float(m.group(1)), int(m.group(2)), int(m.group(3))


@unittest.skipIf(dt.intree_lmp() is None, "needs lmp")
class Equilibrium(unittest.TestCase):
    def test_with_and_without_prestress(self):
        runs = {}
        for p in ("particles", "none"):
            r = dt.run_lammps(SCRIPT, files=FILES, args=["-var", "prestress", p])
            runs[p] = (r, summary(r))
        (rp, (qp, np_, n0)), (rn, (qn, nn_, _)) = runs["particles"], runs["none"]
        print("\n  10^4 steps: max displacement %.3g d with prestress, %.3g d without; contacts "
              "%d and %d of %d" % (qp, qn, np_, nn_, n0))
        self.assertIn("prestress measured from", rp.log)
        self.assertRegex(rp.log, r"they differ by \S+e-1\d \(relative\)")
        self.assertNotIn("does not match", rp.log)
        self.assertIn("continuum's initial stress does not match (they differ by 1 ", rn.log)
        self.assertLess(qp, 0.01)            # a hundredth of a diameter
        self.assertLess(qp, 0.2 * qn)
        self.assertLess(n0 - np_, 0.02 * n0)
        self.assertGreater(n0 - nn_, 0.05 * n0)


def positions(r):
    f = r.dump("atoms.dump")
    a = f[max(f)]
    return a["x"], a["y"]


# the restart holds atoms, pair style and coefficients, contact history, groups and fix
# demfem's state (the measured prestress included); regions, variables and fixes are defined
# again ("run 0 post no" before write_restart: see test_fix_demfem_parallel.py)
PART1 = with_steps(SCRIPT, 1000) + "run 0 post no\nwrite_restart split.restart\n"
_head, _rest = SCRIPT.split("read_data    data.packing\n")
_rest = _rest[_rest.index("fix          wprop"):]
_rest = "\n".join(l for l in _rest.splitlines() if not l.startswith("pair_"))
PART2 = with_steps(_head + "read_restart split.restart\nvariable     c equal 0.5*lx\n" + _rest
                   + "\n" + DUMP, 1000)
assert "read_data" not in PART2 and "pair_coeff" not in PART2


COLUMN = """
units        lj
dimension    2
atom_style   sphere
boundary     p f p
comm_modify  vel yes
lattice      hex 1.1547005383792515 origin 0.0 0.1 0.0
region       box block 0 10 -1 42 -0.5 0.5 units box
create_box   1 box
region       parts block INF INF 0.0 40.0 INF INF units box
create_atoms 1 region parts
set          group all diameter 1.0
set          group all mass 1.0
fix          wprop all property/atom d_wdem ghost yes
set          group all d_wdem 1.0
pair_style   demfem/granular bond/tol 1e-6 weight wdem
pair_coeff   * * hooke 1000.0 0.0 tangential linear_history 500.0 0.0 0.5 &
             bond 1000.0 500.0 100.0 10.0 0.0
neighbor     0.3 bin
neigh_modify delay 0 every 1 check yes
region       floor block INF INF INF 0.5 INF INF units box
group        floor region floor
group        col subtract all floor
fix          grav col gravity 0.03 vector 0 -1 0
fix          nve col nve/sphere
fix          visc col viscous 0.5
fix          2d all enforce2d
timestep     0.002
run          20000
compute      s all stress/atom NULL virial
dump         s all custom 1 stress.dump id x y c_s[1] c_s[2] c_s[4]
dump_modify  s format float %.17g
run          0
undump       s
unfix        nve
unfix        visc
region       overlap block INF INF -1.0 24.0 INF INF units box
fix          cpl all demfem mesh box Q4 5 10 0.0 10.0 0.0 40.0 &
             material lambda 216.50635 mu 216.50635 kappa 866.02540 beta 50.0 rho 1.1547005 j 0.1 &
             overlap overlap weight linear 0 -1 0 -23.0 -19.0 &
             bc ylo disp 0 0 gravity grav prestress particles linear
run          0
"""
LAM, M_COL = 216.50635, 3 * 216.50635 + 866.02540


@unittest.skipIf(dt.intree_lmp() is None, "needs lmp")
class MeasuredLinear(unittest.TestCase):
    def test_settled_column(self):
        r = dt.run_lammps(COLUMN)
        num = r"(\S+) (\S+) (\S+)"
        m = re.search(r"the packing's gradients d/dx d/dy d/dz: sxx %s, syy %s, sxy %s;" %
                      (num, num, num), r.log)
        fit = np.array([float(v) for v in m.groups()]).reshape(3, 3)
        a = re.search(r"applied gradients d/dx d/dy d/dz: sxx %s, syy %s, sxy %s\n" %
                      (num, num, num), r.log)
        applied = np.array([float(v) for v in a.groups()]).reshape(3, 3)
        # independent: moments of LAMMPS's per-atom virial over the mesh [0, 10] x [0, 40]
        # (every contact of the column lies in it); only d/dy, since a contact through the
        # periodic x boundary has its midpoint beside the box while its atoms sit on both
        # sides of it
        st = r.dump("stress.dump")
        st = st[max(st)]
        yc, Jyy = 20.0, 10.0 * 40.0 ** 3 / 12
        ref = np.array([np.sum(st[k] * (st["y"] - yc)) / Jyy
                        for k in ("c_s[1]", "c_s[2]", "c_s[4]")])
        dev = np.max(np.abs(fit[:, 1] - ref)) / abs(ref[1])
        k0 = fit[0, 1] / fit[1, 1]
        # physics: the lithostatic profile sigma_yy = -rho g (H - y) on [y0, H] (y0 the floor
        # row, H the top row + half a row spacing; no contact below y0), projected like the
        # fit onto linear fields over [0, L]: slope and value at the centre in closed form
        rho_g, L = 1.1547005 * 0.03, 40.0
        y0, H = st["y"].min(), st["y"].max() + np.sqrt(3) / 4
        U = H - y0
        slope = -rho_g * ((H - yc) * U ** 2 / 2 - U ** 3 / 3) / (L ** 3 / 12)
        mean = -rho_g * U ** 2 / (2 * L)
        mm = re.search(r"prestress measured from \d+ contacts .*? syy (\S+)", r.log)
        e_slope, e_mean = abs(fit[1, 1] / slope - 1), abs(float(mm.group(1)) / mean - 1)
        print("\n  settled column, prestress particles linear: d/dy of sxx syy sxy %s, against "
              "the per-atom virial's %s (%.1e); d syy/dy against the projected lithostatic "
              "profile %.1e, mean syy %.1e; K0 %.4f (lambda/M %.4f); applied d syy/dy %.5f "
              "(rho g %.5f)" % (fit[:, 1], ref, dev, e_slope, e_mean, k0, LAM / M_COL,
                                applied[1, 1], rho_g))
        self.assertLess(dev, 1e-6)    # the log prints 6 significant digits
        # the discrete rows against the continuous profile: O((row spacing / L)^2)
        self.assertLess(e_slope, 2e-3)
        self.assertLess(e_mean, 2e-3)
        self.assertLess(abs(k0 / (LAM / M_COL) - 1), 0.01)
        # the applied field balances the continuum's weight: d sxy/dx + d syy/dy = rho g,
        # d sxx/dx + d sxy/dy = 0
        self.assertLess(abs(applied[2, 0] + applied[1, 1] - rho_g) / rho_g, 1e-6)
        self.assertLess(abs(applied[0, 0] + applied[2, 1]) / rho_g, 1e-6)


NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def assert_same_figures(test, got, ref):
    """the same log line up to the round-off of its figures (printed to 6 digits): the same
    words, every number within 1e-5 of its value or 1e-9 of the line's largest"""
    test.assertEqual(NUMBER.sub("#", got), NUMBER.sub("#", ref))
    a, b = (np.array([float(v) for v in NUMBER.findall(t)]) for t in (got, ref))
    scale = np.max(np.abs(b))
    test.assertTrue(np.all(np.abs(a - b) <= 1e-5 * np.abs(b) + 1e-9 * scale), (got, ref))


@unittest.skipIf(dt.intree_lmp() is None or dt.mpirun_cmd() is None, "needs lmp and mpirun")
class MeasuredLinearParallel(unittest.TestCase):
    def test_settled_column_four_ranks(self):
        # the column cut into 4 subdomains: each rank sums the contacts of the covered elements
        # it counts (each contact sent there from the rank that has it), and the covered
        # region's moments; the fitted and the applied gradients and the mean are the serial
        # run's (to round-off)
        r1, r4 = dt.run_lammps(COLUMN), dt.run_lammps(COLUMN, nprocs=4)
        for pattern in (r"the packing's gradients .*", r"applied gradients d/dx .*",
                        r"prestress measured from .*"):
            got = re.search(pattern, r4.log).group(0)
            print("\n  4 ranks: %s" % got[:150], end="")
            assert_same_figures(self, got, re.search(pattern, r1.log).group(0))


@unittest.skipIf(dt.intree_lmp() is None or dt.mpirun_cmd() is None, "needs lmp and mpirun")
class Parallel(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.ref = dt.run_lammps(with_steps(SCRIPT, 2000) + DUMP, files=FILES)
        x, y = positions(cls.ref)
        cls.xy = np.concatenate([x, y])

    def compare(self, r, label):
        x, y = positions(r)
        d = float(np.max(np.abs(np.concatenate([x, y]) - self.xy)))
        print("\n  [%s] particle positions: max |diff| %.2e (diameters)" % (label, d))
        self.assertLess(d, 1e-9)

    def test_two_ranks(self):
        self.compare(dt.run_lammps(with_steps(SCRIPT, 2000) + DUMP, files=FILES, nprocs=2),
                     "2 ranks")

    def test_measured_on_four_ranks(self):
        # the packing's stress is summed per covered element on the rank that counts it (each
        # contact sent there from the rank that has it): the same figures as the serial run's
        # (to round-off), and the same balance report
        r = dt.run_lammps(with_steps(SCRIPT, 20) + DUMP, files=FILES, nprocs=4)
        for pattern in (r"prestress measured from .*", r"mean stress in the covered elements: .*"):
            got, ref = re.search(pattern, r.log), re.search(pattern, self.ref.log)
            print("\n  4 ranks: %s" % got.group(0)[:150], end="")
            assert_same_figures(self, got.group(0), ref.group(0))

    def test_restart_split(self):
        r1 = dt.run_lammps(PART1, files=FILES)
        r2 = dt.run_lammps(PART2, workdir=r1.workdir)
        self.assertNotIn("prestress measured from", r2.log)    # carried by the restart file
        self.compare(r2, "restart split")


@unittest.skipIf(dt.intree_lmp() is None, "needs lmp")
class PrestressErrors(unittest.TestCase):
    def expect(self, pre, pattern, extra=""):
        script = SCRIPT.replace("${pre}", pre).replace("run          0\n", extra + "run 0\n", 1)
        script = script[:script.index("variable     nc0")]
        r = dt.run_lammps(script, files=FILES, check=False)
        self.assertNotEqual(r.returncode, 0)
        self.assertTrue(any(pattern in e for e in r.errors()), r.errors())

    def test_too_few_components(self):
        self.expect("prestress -1 -1", "prestress needs 3 stress components sxx syy sxy")

    def test_not_a_number(self):
        self.expect("prestress -1 -1 abc", "prestress component sxy = abc is neither a number "
                    "nor v_name")

    def test_not_finite(self):
        self.expect("prestress v_s -1 0", "prestress sxx is inf at quadrature point 0 of element 0",
                    extra='variable s atom exp(1000)\n')

    def test_not_atom_style(self):
        self.expect("prestress v_s -1 0", "prestress sxx variable s is not an atom-style variable",
                    extra="variable s equal -1\n")

    def test_lithostatic_needs_gravity(self):
        self.expect("prestress lithostatic 0.5 40", "prestress lithostatic needs the gravity "
                    "keyword")

    def test_linear_needs_one_density(self):
        script = SCRIPT.replace("rho 0.86", "rho v_rho")
        script = script.replace("${pre}", "prestress particles linear").replace(
            "run          0\n", 'variable rho atom "0.86*(1+(x>20))"\nrun 0\n', 1)
        r = dt.run_lammps(script[:script.index("variable     nc0")], files=FILES, check=False)
        self.assertNotEqual(r.returncode, 0)
        self.assertTrue(any("prestress particles linear needs one density rho over the mesh" in e
                            for e in r.errors()), r.errors())

    def test_lithostatic_negative_K0(self):
        self.expect("prestress lithostatic -0.5 40", "K0 = -0.5 must be >= 0")

    def test_given_twice(self):
        self.expect("prestress particles prestress particles", "prestress given twice")


if __name__ == "__main__":
    unittest.main()
