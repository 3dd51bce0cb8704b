"""fix pour + fix wall/gran with pair demfem/granular (bench/wall-pour/in.pour, its figures in
bench/wall-pour/README.md; doc/src/pair_demfem_granular.rst, Restrictions).

200 grains poured at once fall onto a floor, with the same contact law for pair and wall
(hooke, linear_history, rolling sds, twisting marshall, mass_velocity damping).

1. With a fix wall/gran floor, pair demfem/granular (history/legacy yes) and pair granular
   give the same pour: bitwise with LAMMPS 29Sep2021.  With 4 Jul 2026 they differ by
   round-off from the first floor contacts (step ~1600) on; at step 5000 2.0e-13 in the
   positions and 2.3e-12 in the velocities, measured, where this flow amplifies round-off
   about 100-fold per 2500 steps.  1e-10 is asserted there; a different law or a wrong
   wall interplay moves grains by far more.
2. Energy (E = T + pair elastic + gravity + the pair's dissipated work, E0 in free fall):
   a fix wall/gran floor is not tallied (28% of E0 missing at the end); a floor of frozen
   particles of the pair style closes the balance up to the time discretization, which is
   second order: the end error at dt/2 is a quarter of that at dt (3.96 measured).
"""

import os
import unittest

import numpy as np

import demfem_testing as dt

INPUT = os.path.join(dt.ROOT, "bench", "wall-pour", "in.pour")


def run(nsteps, every, **var):
    args = ["-var", "nsteps", str(nsteps), "-var", "every", str(every)]
    for k, v in var.items():
        args += ["-var", k, str(v)]
    with open(INPUT) as fh:
        return dt.run_lammps(fh.read(), args=args)


def frames(path):
    """dump custom -> {step: array [id xu yu zu vx vy vz]}, sorted by id"""
    cols = ("id", "xu", "yu", "zu", "vx", "vy", "vz")
    return {s: np.column_stack([f[c] for c in cols]) for s, f in dt.read_dump(path).items()}


def balance(res):
    th = res.thermo[-1]
    e = th["v_etot"]
    assert th["v_diss"][1] == 0.0 and th["Atoms"][1] > 0    # E0: inserted, no contact yet
    return e[-1] / e[1] - 1.0


class WallPour(unittest.TestCase):
    def setUp(self):
        if dt.skip_reason("demfem/granular") or dt.skip_reason("granular"):
            self.skipTest("needs pair granular and pair demfem/granular")

    def test_wall_gran_pour_same_as_pair_granular(self):
        peer = run(5000, 1000, style="granular")
        dem = run(5000, 1000, style="demfem/granular", legacy="yes")
        a, b = frames(peer.path("pour.dump")), frames(dem.path("pour.dump"))
        for s in (3000, 5000):
            self.assertEqual(a[s].shape, (200, 7))
            np.testing.assert_array_equal(a[s][:, 0], b[s][:, 0])
        self.assertLess(a[3000][:, 3].min(), 0.5)     # grains are on the wall by step 3000
        diff = np.abs(a[5000][:, 1:] - b[5000][:, 1:]).max()
        release = 2021 if "29 Sep 2021" in peer.log else 2026
        print("\n  [LAMMPS %d] pour + wall/gran, step 5000: max |demfem - granular| = %.3g "
              "(x and v)" % (release, diff))
        if release == 2021:
            self.assertEqual(diff, 0.0)
        else:
            self.assertLess(diff, 1e-10)

    def test_energy_wall_gran_gap_and_particle_floor(self):
        gap = balance(run(40000, 1000, style="demfem/granular", wall="gran"))
        e1 = balance(run(40000, 1000, style="demfem/granular", wall="particles"))
        e2 = balance(run(80000, 2000, style="demfem/granular", wall="particles", dt=1.5e-4))
        print("\n  pour: wall/gran floor E/E0 - 1 = %.4g; particle floor %.3e (dt), %.3e (dt/2), "
              "ratio %.3f" % (gap, e1, e2, e1 / e2))
        self.assertLess(gap, -0.2)
        self.assertLess(abs(e1), 1e-3)
        self.assertTrue(3.5 < e1 / e2 < 4.5, e1 / e2)


if __name__ == "__main__":
    unittest.main()
