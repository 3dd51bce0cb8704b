"""fix demfem: the critical time step of the coupled system (issue 9, "Coupled stable time
step"; doc/src/demfem_formulation.rst, section 10).

At its first run the fix estimates dt_crit = 2 / sqrt(lambda_max(M^-1 K)) of the coupled
system (Lanczos on the free DOFs: free and fit particles, free nodes; M = M_eff or its row sums
with 'mass lumped'; K = the weighted continuum stiffness plus the weighted contact stiffness of
every particle, pulled back through the slaving map), prints it and warns when the timestep
exceeds it.  The estimate is checked against the stability limit of the run itself, found by
bisection on dt: a run is unstable when its kinetic energy grows by more than GROWTH over
NSTEPS steps of undamped NVE from a random start (instability beyond 2 / omega_max is
exponential; a stable run keeps its energy).  Nothing of the estimate enters the bisection.

Setup: the bonded hexagonal strip of test_fix_demfem_energy.py (d = 1, 7 rows, bonds kbn 1e5
kbt 4e4 kbr 2e4 and hooke 1e5, particles 0 <= X <= 24 clamped for X < 0.6) with the lattice's
constants and a microinertia j = 1; a Q4 mesh of 7 x 2 elements over 12.25 .. 40.25 with
prescribed nodes under the free particles (fit particles, a non-diagonal M_eff); overlap
19.25 .. 25 with a linear weight over 12.25 .. 24.25; random particle velocities (translation
and rotation).

Checked, for 'mass consistent' and 'mass lumped':
  * the estimate is not above the bisected bracket [lo, hi) of the limit and not below
    SAFE_FACTOR lo (measured: inside the bracket, which is 0.09% wide);
  * just above the limit (1.01 x the bracket's top) the run is unstable and warns, just below it
    (0.995 x its bottom) it is stable and does not, for both masses (the case of issue 9: a
    lumped run blew up without a warning).  Lumped and consistent limits are now within 0.1%
    here: the lumped rotational rows are no lighter than the DOFs' own inertias (formulation
    section 9), and it was the fit particles' rotational row sums that made the lumped limit
    19% lower before;
  * on 2 ranks the estimate is the serial one (to the 6 printed digits).
"""

import math
import re
import time
import unittest

import numpy as np

import demfem_testing as dt
import test_fix_demfem_energy as energy

# the strip of test_fix_demfem_energy.py, up to its overlap
STRIP = energy.SCRIPT[:energy.SCRIPT.index("region       overlap")]
SCRIPT = STRIP + """region       overlap block 19.25 25.0 INF INF INF INF units box
fix          cpl mobile demfem mesh box Q4 7 2 12.25 40.25 -0.4330127 5.6291651 &
             material lambda 25980.762114370929 mu 25980.762114673584 &
             kappa 69282.032300427047 beta 2165.0635094610948 rho 0.90689968211710892 j 1.0 &
             overlap overlap weight linear 1 0 0 12.25 24.25 mass {mass} inertia disc
fix          2d all enforce2d
velocity     mobile create 2e-3 4711 dist gaussian mom no rot no
variable     om atom 0.1*(random(-1.0,1.0,2718))
set          group mobile omega 0.0 0.0 v_om
timestep     {dt}
thermo_style custom step f_cpl[1] f_cpl[2]
thermo_modify format float %.10g lost ignore
thermo       {every}
run          {nsteps}
"""

NSTEPS = 3000
GROWTH = 1e3          # kinetic energy growth that marks an unstable run
SAFE_FACTOR = 0.97    # the estimate lies in [SAFE_FACTOR, 1] x the bisected limit
BISECTIONS = 9
EST_RE = re.compile(r"coupled critical time step (\S+) \(mass (\w+); Lanczos on M_eff\^-1 K, "
                    r"(\d+) iterations, residual (\S+); (\S+) s\)")
WARN_RE = re.compile(r"WARNING: Fix demfem cpl: timestep \S+ exceeds the estimated critical "
                     r"time step")


def run(mass, dtime, nsteps, nprocs=1):
    return dt.run_lammps(SCRIPT.format(mass=mass, dt=dtime, nsteps=nsteps,
                                       every=max(nsteps // 10, 1)),
                         nprocs=nprocs, check=False)


def estimate(mass, nprocs=1):
    r = run(mass, 1e-5, 0, nprocs)
    m = EST_RE.search(r.log)
    if not m:
        raise AssertionError("no estimate in the log:\n" + r.log[-3000:])
    return dict(dt=float(m.group(1)), iterations=int(m.group(3)), resid=float(m.group(4)),
                seconds=float(m.group(5)))


def stable(mass, dtime):
    """True if NSTEPS of NVE at dtime keep the kinetic energy below GROWTH x its start."""
    r = run(mass, dtime, NSTEPS)
    th = dt.parse_thermo(r.log)
    if r.returncode != 0 or not th:
        return False, r
    ke = th[-1]["f_cpl[1]"] + th[-1]["f_cpl[2]"]
    if len(ke) < 11 or not np.all(np.isfinite(ke)):
        return False, r
    return bool(ke.max() < GROWTH * ke[0]), r


def bisect(mass, lo, hi):
    """The largest stable time step, bracketed in [lo, hi) to (hi - lo) / 2^BISECTIONS."""
    ok_lo, _ = stable(mass, lo)
    ok_hi, _ = stable(mass, hi)
    if not ok_lo or ok_hi:
        raise AssertionError("no bracket for %s: stable(%g) = %s, stable(%g) = %s"
                             % (mass, lo, ok_lo, hi, ok_hi))
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        if stable(mass, mid)[0]:
            lo = mid
        else:
            hi = mid
    return lo, hi


class CriticalTimeStep(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        t0 = time.time()
        cls.est, cls.lim = {}, {}
        for mass in ("consistent", "lumped"):
            e = estimate(mass)
            cls.est[mass] = e
            cls.lim[mass] = bisect(mass, 0.8 * e["dt"], 1.25 * e["dt"])
        cls.elapsed = time.time() - t0
        print("\ncoupled critical time step: estimate vs bisection (%d steps, KE growth %g); "
              "%.1f s" % (NSTEPS, GROWTH, cls.elapsed))
        print("%-11s %12s %6s %9s %9s %26s %16s" % ("mass", "estimate", "iter", "resid",
                                                    "cost [s]", "stable limit in",
                                                    "est / limit"))
        for mass in ("consistent", "lumped"):
            e, (lo, hi) = cls.est[mass], cls.lim[mass]
            print("%-11s %12.6g %6d %9.1e %9.3f   [%10.6g, %10.6g)  %.4f .. %.4f" % (
                mass, e["dt"], e["iterations"], e["resid"], e["seconds"], lo, hi,
                e["dt"] / hi, e["dt"] / lo))

    def test_estimate_safe_and_close(self):
        for mass in ("consistent", "lumped"):
            with self.subTest(mass=mass):
                e, (lo, hi) = self.est[mass]["dt"], self.lim[mass]
                self.assertLessEqual(e, hi, "the estimate is above the stability limit")
                self.assertGreaterEqual(e, SAFE_FACTOR * lo,
                                        "the estimate is more than 1/%g below the limit"
                                        % SAFE_FACTOR)

    def test_warns_above_the_limit_only(self):
        # just above the bisected limit the run blows up and the fix warns; just below it the
        # run is stable and does not warn (the case of issue 9: a lumped run blew up without a
        # warning)
        for mass in ("consistent", "lumped"):
            lo, hi = self.lim[mass]
            for dtime, unstable in ((1.01 * hi, True), (0.995 * lo, False)):
                with self.subTest(mass=mass, dt=dtime):
                    ok, r = stable(mass, dtime)
                    warned = bool(WARN_RE.search(r.log))
                    print("%s, dt = %g: %s, warned %s" % (mass, dtime, "stable" if ok else "unstable",
                                                         warned))
                    self.assertEqual(ok, not unstable)
                    self.assertEqual(warned, unstable)

    def test_two_ranks(self):
        for mass in ("consistent", "lumped"):
            with self.subTest(mass=mass):
                e2 = estimate(mass, nprocs=2)["dt"]
                print("%s: 1 rank %.6g, 2 ranks %.6g" % (mass, self.est[mass]["dt"], e2))
                self.assertAlmostEqual(e2 / self.est[mass]["dt"], 1.0, delta=1e-5)


if __name__ == "__main__":
    unittest.main(verbosity=2)
