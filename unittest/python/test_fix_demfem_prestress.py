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

    def test_lithostatic_negative_K0(self):
        self.expect("prestress lithostatic -0.5 40", "K0 = -0.5 must be >= 0")

    def test_given_twice(self):
        self.expect("prestress particles prestress particles", "prestress given twice")


if __name__ == "__main__":
    unittest.main()
