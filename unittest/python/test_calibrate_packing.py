#!/usr/bin/python3
"""Calibration from packings (issue 8, item 3): src/DEMFEM/tools/demfem_calibrate_packing.py.

1. hex2d limit.  A periodic hexagonal packing of equal discs (d = 1) compressed to the spacing
   r = d - delta0 (unbonded, Hooke or Hertz normal law, tangential linear_history, rolling sds;
   no tangential force by symmetry, so it is in equilibrium) is read from a LAMMPS data file
   and probed.  Closed forms, derived here by hand from the contact law of
   doc/src/pair_demfem_granular.rst (n = (x_i - x_j)/r, t = e_z x n, force on i
   f = F_n(delta) n - kt xi t, xi = Du.t - R_i th_i - R_j th_j (lever arms R), torque on i
   (R_i - delta/2) kt xi - kR R_eff^2 (th_i - th_j)), linearised about the prestressed state
   (normal force f0, tangent normal stiffness k = dF_n/d delta: kn for Hooke,
   3/2 kn sqrt(R_eff delta0) for Hertz), with Df = -k (Du.n) n + f0 (Du.t / r) t
   - kt xi t (the second term: the rotation of the prestressed normal):
   * stress sigma = -(1/A) sum_c l (x) f (tension positive), A = sqrt3/2 r^2 per disc, three
     families per disc; the prestress p0 = sqrt3 f0 / r.  An affine symmetric strain E
     (Dl = E l, equilibrium for a Bravais lattice), with sum_b n n = 3/2 I,
     sum_b nnnn = 3/8 (I I + 2 sym), sum_b n t t n = 3/4 E - 3/8 tr(E) I and the change of
     volume (- tr E sigma0):
        Dsigma = lambda_t tr(E) I + 2 G_t E,
        lambda_t = sqrt3/4 (k - kt) + 5/4 p0,     G_t = sqrt3/4 (k + kt) - 3/4 p0;
     for p0 -> 0 the bonded hex2d result of doc/src/demfem_calibrate.rst (lambda = mu =
     sqrt3/4 (k - kt), mu + kappa/2 = sqrt3/4 (k + kt)).
   * uniform rotation phi of every disc (positions fixed): xi = -2 R phi on every contact,
     no net force, torque per disc 6 (r/2) kt (-2 R phi): sum tau / V = -2 kappa phi with
        kappa = sqrt3 kt d / r   (= sqrt3 kt, the bonded value, for r = d).
   * sinusoidal rotation phi = a sin(k.x), full law, translations relaxed: T(k) from an
     independent numpy solve of the same linearised lattice (below, hex_oracle_T); its k^2
     term less the rolling springs' (the dispersion correction) the same with and without
     them.  The moment springs alone (the tool's moment probes, mean of sin and cos): the
     rolling torque on disc i is -kR R_eff^2 sum_j (th_i - th_j), so
        T_roll(k) = kR R_eff^2 sum_{6 neighbours} (1 - cos k.l) / A -> sqrt3/16 kR d^2 k^2
     (round-off), and the written beta is sqrt3/16 kR d^2, the bonded beta of
     doc/src/demfem_calibrate.rst, less the O(k^4) remainder of the two-mode fit, which the
     series of the lattice sum gives (to 1 % of it).  The tool's contact sums: the same T
     (round-off), the uniform-curvature modulus sqrt3/16 kR d^2 (round-off).
   * the command line on a 4 x 3 cell with rolling resistance writes a file that fix demfem
     loads; without rolling resistance it exits 2 with the reason and writes nothing.
   Tolerance: the probes use amplitude a = 1e-6 and +-a (the odd orders cancel), the
   relaxation stops at 1e-3 of the probe force scale (none is needed for the strain and
   uniform-rotation probes of a Bravais lattice; for the curvature probes, whose translations
   relax, that is the error budget): 1e-5 relative; the prestress terms that the closed form
   must contain are 1e-3 to 3e-2 of the values (checked to be resolved).
2. Wave speeds.  A periodic strip (L_x = 4 L_y, 40 x 10 d) of 400 polydisperse frictional discs with
   rolling resistance at p0: the tangent of the strip itself gives
   c_P^2 = C_1111 / rho_b and c_S^2 = (C_1212 + (sigma0_11 - sigma0_22)/2) / rho_b (long-wave
   limits of rho u_l,tt = d_k P_kl with the first Piola increment of a prestressed medium;
   for the micropolar medium the acoustic shear branch has phi = curl(u)/2 at long waves
   and c_S^2 = (mu + kappa/2)/rho: kappa alone does not enter); rho_b = the mass of the discs
   with contacts per volume (rattlers do not take part in the wave).  The measured standing
   P wave speeds at k L = 2 pi and 4 pi are extrapolated to k = 0 (c = c0 (1 - b k^2)).
   Tolerance 2 %: the two-mode extrapolation leaves O(k^4), of the order of the square of
   the relative dispersion between the two modes (7 % measured, so 0.5 %; asserted < 1 %),
   the damped-cosine fit leaves 1-12 % of the amplitude over 3 periods (a frequency error of
   sqrt(12) res / (6 pi sqrt(N)) < 0.5 %, asserted), the amplitude (1e-6 d, a strain of
   1.5e-7) is inside the linear range.  The S wave is compared at k L = 2 pi (its mode 2 has
   the frequency of the P mode 1, and the disorder couples the two; its mode 3 is not a long
   wave in this cell): c_S(k1) must lie between c_S (1 - 2 D - 0.5 %) and c_S (1 + 0.5 %),
   D = 1 - c_P(k1)/c_P(0) the dispersion of the P wave at the same k (dispersion slows a
   long wave down; 0.5 % for the fit and the tangent).
3. Seed scatter.  Five 100-disc packings (seeds 1-5) give lambda, G, kappa whose spread over
   the seeds must exceed by far what the solver contributes: rerunning one seed's probes
   with a 100 times tighter relaxation tolerance, or a 10 times smaller amplitude (1e-8:
   the linear range of a packing at p0/kn = 1e-3 ends near a strain of 1e-6, where G drops
   by 5 % per decade of amplitude with no sliding and no contact change -- the
   non-affine displacements are large there), changes each constant by less than 5 % of
   the spread over the seeds.
   The moment springs' beta of each packing: the probes against the contact sums to 1e-10
   (the reference moments cancel in the +-a difference), beta against the uniform-curvature
   contact sum within the bound of the fit's O(k^4) remainder, B (k1 k2 d_max^2)^2 / 360 (the
   alternating series of 2 (1 - cos x) / x^2); the scatter over the seeds printed, beta > 0.
4. Bad input: a missing file, a file that is not a LAMMPS data file, a packing that is not in
   equilibrium, a pressure that is not the requested p0; each a PackingError naming the cause,
   and exit code 2 from the command line.
5. 3d moment springs (rolling and twisting) on a perturbed polydisperse cubic packing: the
   transverse and longitudinal probes against the contact sums (round-off) and the
   uniform-curvature sums (the same bound); the alpha, gamma split positive definite and
   loaded by fix demfem (H8), for the measured alpha + gamma and for rolling alone
   (alpha + gamma = -beta/2, where gamma = 0 is not positive definite).

Run standalone:  /usr/bin/python3 test_calibrate_packing.py [-v]
  (PYTHONPATH = LAMMPS python dir, LD_LIBRARY_PATH = in-tree LAMMPS build dir)
"""

import contextlib
import io
import math
import os
import re
import sys
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import demfem_testing as dt  # noqa: E402

sys.path.insert(0, os.path.join(dt.ROOT, "src", "DEMFEM", "tools"))
from test_calibrate import lammps_module_problem  # noqa: E402

_PROBLEM = lammps_module_problem()
S3 = math.sqrt(3.0)


def write_hex(path, nx, ny, r, d=1.0, rho_p=1.0, shift=None):
    """nx x ny rectangles of two discs (spacing r), LAMMPS data file (atom_style sphere)."""
    lx, ly = nx * r, ny * S3 * r
    pts = []
    for j in range(ny):
        for i in range(nx):
            pts.append(((i + 0.25) * r, (j + 0.25) * S3 * r))
            pts.append(((i + 0.75) * r, (j + 0.75) * S3 * r))
    pts = np.array(pts)
    if shift is not None:
        pts[0] += shift
    with open(path, "w") as fh:
        fh.write("hexagonal packing\n\n%d atoms\n1 atom types\n0 %.17g xlo xhi\n0 %.17g ylo yhi\n"
                 "-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n" % (len(pts), lx, ly))
        for k, (x, y) in enumerate(pts):
            fh.write("%d 1 %.17g %.17g %.17g %.17g 0\n" % (k + 1, d, rho_p * 4 / math.pi, x, y))
    return pts, np.array([lx, ly])


def hex_oracle_T(pts, box, r, d, kt, kR, k_n, f0, kvec):
    """T(k) of the linearised periodic hex lattice (numpy, no LAMMPS): rotations
    th_i = sin(k.x_i) held, translations solved from the force balance (least squares: the
    rigid translations are free), T = -2 sum_i tau_i sin(k.x_i) / V."""
    n = len(pts)
    R, Reff = 0.5 * d, 0.25 * d
    arm = 0.5 * r                                   # torque lever arm R - delta0/2
    Kuu = np.zeros((2 * n, 2 * n))
    Kut = np.zeros((2 * n, n))
    Ktu = np.zeros((n, 2 * n))
    Ktt = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            dx = pts[i] - pts[j]
            dx -= box * np.round(dx / box)
            if abs(np.linalg.norm(dx) - r) > 1e-9:
                continue
            nv = dx / r
            tv = np.array([-nv[1], nv[0]])
            # force on i from contact ij: Df = -k_n (Du.n) n + f0/r (Du.t) t - kt xi t,
            # xi = Du.t - R th_i - R th_j; Du = u_i - u_j
            Mu = -k_n * np.outer(nv, nv) + (f0 / r - kt) * np.outer(tv, tv)
            for a, sa in ((i, 1.0), (j, -1.0)):
                Kuu[2 * i:2 * i + 2, 2 * a:2 * a + 2] += sa * Mu
            Kut[2 * i:2 * i + 2, i] += kt * R * tv
            Kut[2 * i:2 * i + 2, j] += kt * R * tv
            # torque on i: arm kt xi - kR Reff^2 (th_i - th_j)
            Ktu[i, 2 * i:2 * i + 2] += arm * kt * tv
            Ktu[i, 2 * j:2 * j + 2] -= arm * kt * tv
            Ktt[i, i] += -arm * kt * R - kR * Reff ** 2
            Ktt[i, j] += -arm * kt * R + kR * Reff ** 2
    th = np.sin(pts @ kvec)
    u, *_ = np.linalg.lstsq(Kuu, -Kut @ th, rcond=None)
    tau = Ktu @ u + Ktt @ th
    return -2.0 * (tau @ th) / (box[0] * box[1])


@unittest.skipIf(_PROBLEM, _PROBLEM or "")
class HexLimit(unittest.TestCase):
    kn, kt, kR, delta0 = 1.0e5, 8.0e4, 2.0e4, 1.0e-3

    _cache = {}

    def calibrate(self, normal, kR, nx=8, ny=5):
        """The tool's full calibration of the nx x ny hex cell (computed once per law)."""
        key = (normal, kR, nx, ny)
        if key not in self._cache:
            self._cache[key] = self._calibrate(normal, kR, nx, ny)
        return self._cache[key]

    def _calibrate(self, normal, kR, nx, ny):
        import demfem_calibrate_packing as cp
        r = 1.0 - self.delta0
        tmp = tempfile.mkdtemp()
        path = os.path.join(tmp, "hex.data")
        pts, box = write_hex(path, nx, ny, r)
        c = cp.Contact(normal, self.kn, self.kt, 0.5, kr=kR, mur=1.0 if kR else 0.0)
        cell = cp.Cell(2, c)
        cell.read(path, "data", density=1.0)     # set ... density/disc 1: m = pi R^2
        # the relaxation to 1e-6 of the probe force scale (the default 1e-3 leaves 7e-5 in G:
        # the particle rotations of the simple shear ring down at the rate 1/(2 tdamp))
        cell.probe_tol = 1e-6
        reff = 0.25
        if normal == "hooke":
            k_n, f0 = self.kn, self.kn * self.delta0
        else:
            a0 = math.sqrt(reff * self.delta0)
            k_n, f0 = 1.5 * self.kn * a0, self.kn * a0 * self.delta0
        p0 = S3 * f0 / r
        self.assertEqual(cell.check_base(p0), [])
        cal = cp.Calibration(cell, amp=1e-6)
        const = cal.run()
        cell.close()
        return const, cal, dict(r=r, k_n=k_n, f0=f0, p0=p0, pts=pts, box=box)

    def check_elastic(self, normal):
        const, cal, g = self.calibrate(normal, 0.0)
        k_n, kt, p0, r = g["k_n"], self.kt, g["p0"], g["r"]
        lam_t = S3 / 4 * (k_n - kt) + 1.25 * p0
        G_t = S3 / 4 * (k_n + kt) - 0.75 * p0
        kap_t = S3 * kt / r
        rep = cal.report
        for name, got, want, pre in (("lambda", const["lambda"], lam_t, 1.25 * p0),
                                     ("G", rep["G"], G_t, 0.75 * p0),
                                     ("kappa", const["kappa"], kap_t, kap_t - S3 * kt)):
            rel = abs(got / want - 1)
            print("hex2d %s %s: tool %.10g closed form %.10g rel %.2e (prestress term %.2e)"
                  % (normal, name, got, want, rel, pre / want))
            self.assertLess(rel, 1e-5)
            self.assertGreater(abs(pre / want), 100 * rel)    # the prestress term is resolved
        self.assertLess(rep["iso_residual_elastic"], 1e-5)
        self.assertLess(rep["iso_residual_kappa"], 1e-12)
        self.assertEqual(rep["sliding_strain"], 0.0)
        self.assertAlmostEqual(const["rho"], math.pi / 4 / (S3 / 2 * r * r), 12)
        self.assertAlmostEqual(const["j"], 0.125, 14)

    def test_hooke_strain_rotation(self):
        self.check_elastic("hooke")

    def test_hertz_strain_rotation(self):
        self.check_elastic("hertz")

    def test_curvature(self):
        """The moment springs' beta against the hex2d closed form; their probes against the
        6-neighbour lattice sum and the tool's contact sums; the relaxed probes against the
        numpy lattice; the dispersion correction independent of the rolling springs."""
        r = 1.0 - self.delta0
        A = S3 / 2 * r * r                       # area per disc
        nb = [r * np.array([math.cos(q * math.pi / 3), math.sin(q * math.pi / 3)])
              for q in range(6)]
        out = {}
        for kR in (0.0, self.kR):
            const, cal, g = self.calibrate("hooke", kR)
            out[kR] = cal
            box = g["box"]
            for dd in (0, 1):
                key = "transverse %d 0" % dd
                for m in (1, 2):
                    kv = 2 * math.pi * m * np.eye(2)[dd] / box[dd]
                    # relaxed probe (full law) against the linearised lattice solved by numpy
                    want = hex_oracle_T(g["pts"], box, r, 1.0, self.kt, kR, g["k_n"], g["f0"], kv)
                    got = cal.curv_dispersion["transverse"]["probes"][key][str(m)]["T"]
                    print("hex2d relaxed probe kR %g dir %d mode %d: T %.10g numpy lattice "
                          "%.10g rel %.2e" % (kR, dd, m, got, want, abs(got / want - 1)))
                    self.assertLess(abs(got / want - 1), 1e-5)
                    if kR == 0.0:
                        continue
                    # moment springs alone, mean of the sin and cos fields, against the
                    # lattice sum kR R_eff^2 sum_6 (1 - cos k.l) / A (R_eff = d/4)
                    rec = cal.curv_moment["transverse"]["probes"][key][str(m)]
                    Tm = 0.5 * (rec["sin"] + rec["cos"])
                    lat = kR * 0.25 ** 2 * sum(1 - math.cos(kv @ l) for l in nb) / A
                    print("hex2d moment probe dir %d mode %d: T %.15g lattice sum %.15g rel %.2e"
                          % (dd, m, Tm, lat, abs(Tm / lat - 1)))
                    self.assertLess(abs(Tm / lat - 1), 1e-10)
        mom = out[self.kR].curv_moment["transverse"]
        # the tool's contact sums: the same T per field (round-off) and the uniform-curvature
        # modulus, which for the hex lattice is the closed form sqrt3/16 kR d^2 exactly
        beta_c = S3 / 16 * self.kR
        self.assertLess(mom["max_rel_T_sum"], 1e-10)
        self.assertLess(abs(mom["B_uniform"] / beta_c - 1), 1e-13)
        # the two-mode fit of T / k^2 = B (1 - x r^2/16 + b x^2 r^4 - c x^3 r^6 + ...), x = k^2,
        # has the intercept B (1 - b x1 x2 r^4 + c x1 x2 (x1 + x2) r^6 - ...), with
        # b = sum_6 cos^6 / (6! 3/2), c = sum_6 cos^8 / (8! 3/2) (cos = khat.l / r)
        bias = []
        for dd in (0, 1):
            cq = np.array([l[dd] / r for l in nb])
            x1, x2 = ((2 * math.pi * m / g["box"][dd]) ** 2 for m in (1, 2))
            b, c = (cq ** 6).sum() / 1080.0, (cq ** 8).sum() / 60480.0
            bias.append(b * x1 * x2 * r ** 4 - c * x1 * x2 * (x1 + x2) * r ** 6)
        bias = float(np.mean(bias))
        dev = 1 - mom["B"] / beta_c
        print("hex2d beta (moment springs): probe %.10g, closed form sqrt3/16 kR d^2 = %.10g, "
              "uniform contact sum %.10g; fit bias %.3e (series %.3e); probe vs contact sums "
              "%.1e" % (mom["B"], beta_c, mom["B_uniform"], dev, bias, mom["max_rel_T_sum"]))
        self.assertLess(abs(dev - bias), 0.01 * bias)
        self.assertGreater(mom["B"], 0.0)
        self.assertEqual(out[self.kR].const["beta"], mom["B"])
        # the dispersion correction: the k^2 term of the tangential springs, the same with and
        # without the rolling springs (they add their own T only), and negative
        d0 = out[0.0].curv_dispersion["transverse"]
        dR = out[self.kR].curv_dispersion["transverse"]
        print("hex2d dispersion correction: %.8g without rolling springs, %.8g with (the full "
              "probe's slope %.8g, %.8g)" % (d0["B"], dR["B"], d0["B_full"], dR["B_full"]))
        self.assertLess(abs(dR["B"] / d0["B"] - 1), 1e-5)
        self.assertLess(d0["B"], 0.0)
        self.assertEqual(d0["B"], d0["B_full"])
        self.assertEqual(out[0.0].const["beta"], 0.0)

    def test_file_accepted_by_fix_demfem(self):
        """The command line on a hex cell with rolling resistance writes a file that fix demfem
        loads; without rolling resistance it stops with the reason and writes nothing."""
        import demfem_calibrate_packing as cp
        import test_fix_demfem_errors as fe
        tmp = tempfile.mkdtemp()
        data = os.path.join(tmp, "hex.data")
        write_hex(data, 4, 3, 1.0 - self.delta0)
        law = ["--kn", "1e5", "--kt", "8e4", "--mu", "0.5", "--amp", "1e-6"]
        path = os.path.join(tmp, "hex.demfem")
        self.assertEqual(cp.main(["--data", data, "--kr", "2e4", "--mur", "1", "--out", path]
                                 + law), 0)
        with open(path) as fh:
            text = fh.read()
        self.assertNotIn("WARNING", text)
        beta = float(re.search(r"^beta (\S+)$", text, re.M).group(1))
        self.assertGreater(beta, 0.0)
        p = dict(fe.GOOD)
        inp = fe.TEMPLATE.format(**p).replace(
            "material lambda 1.0 mu 1.0 kappa 1.0 beta 1.0 rho 1.0 j 0.1", "material " + path)
        msg, errors = fe.run_input(inp, tmp)
        self.assertIsNone(msg, errors)
        nofile = os.path.join(tmp, "none.demfem")
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            rc = cp.main(["--data", data, "--out", nofile] + law)
        print("without rolling resistance: exit %d, %s" % (rc, err.getvalue().strip()))
        self.assertEqual(rc, 2)
        self.assertIn("beta cannot be calibrated", err.getvalue())
        self.assertIn("--kr KR --mur MUR", err.getvalue())
        self.assertFalse(os.path.exists(nofile))

    def test_restart_file(self):
        """The packing read back from a restart file (with its contact histories: here the
        tool's own reference state) gives the same state and constants as its data file."""
        import demfem_calibrate_packing as cp
        tmp = tempfile.mkdtemp()
        path = os.path.join(tmp, "hex.data")
        write_hex(path, 4, 3, 1.0 - self.delta0)
        out = []
        for kind in ("data", "restart"):
            cell = cp.Cell(2, cp.Contact("hooke", self.kn, self.kt, 0.5))
            cell.read(path if kind == "data" else restart, kind)
            if kind == "data":
                restart = os.path.join(tmp, "hex.restart")
                cell.cmd("run 0 post no", "write_restart %s" % restart)
            cal = cp.Calibration(cell, amp=1e-6)
            lam, G, _ = cal.strain()
            out.append((cell.p_meas, lam, G, cal.rotation()))
            cell.close()
        # the same state to round-off; the constants to 1e-8 (the atoms come back in another
        # order, and the relaxation, stopped at 1e-3 of the probe force, amplifies round-off)
        self.assertLess(abs(out[0][0] / out[1][0] - 1), 1e-14)
        for a, b in zip(out[0][1:], out[1][1:]):
            self.assertLess(abs(a / b - 1), 1e-8)


@unittest.skipIf(_PROBLEM, _PROBLEM or "")
class BadInput(unittest.TestCase):
    def cell(self):
        import demfem_calibrate_packing as cp
        return cp, cp.Cell(2, cp.Contact("hooke", 1e5, 8e4, 0.5))

    def test_missing_file(self):
        cp, cell = self.cell()
        with self.assertRaises(cp.PackingError) as ctx:
            cell.read("/nonexistent/packing.data", "data")
        self.assertIn("no such file", str(ctx.exception))
        cell.close()

    def test_unreadable_file(self):
        cp, cell = self.cell()
        tmp = tempfile.mkdtemp()
        path = os.path.join(tmp, "garbage.data")
        with open(path, "w") as fh:
            fh.write("this is not a data file\n\n12 atoms\nxyz\n")
        for kind in ("data", "restart"):
            with self.assertRaises(cp.PackingError) as ctx:
                cell.read(path, kind)
            self.assertIn("cannot be read as a LAMMPS %s file" % kind, str(ctx.exception))
        cell.close()

    def test_not_in_equilibrium_and_pressure(self):
        cp, cell = self.cell()
        tmp = tempfile.mkdtemp()
        path = os.path.join(tmp, "hex.data")
        write_hex(path, 4, 3, 0.999, shift=np.array([1e-3, 0.0]))
        cell.read(path, "data")
        msgs = cell.check_base(1.0)
        cell.close()
        self.assertTrue(any("not in equilibrium" in m for m in msgs), msgs)
        self.assertTrue(any("is not the requested p0 = 1" in m for m in msgs), msgs)

    def test_command_line_exit_code(self):
        import demfem_calibrate_packing as cp
        rc = cp.main(["--data", "/nonexistent/packing.data"])
        self.assertEqual(rc, 2)


@unittest.skipIf(_PROBLEM, _PROBLEM or "")
class WaveSpeeds(unittest.TestCase):
    def test_strip(self):
        import demfem_calibrate_packing as cp
        c = cp.Contact("hooke", 1e5, 8e4, 0.5, kr=2e4, mur=0.2)
        cell = cp.Cell(2, c, seed=3)
        cell.build(400, 100.0, aspect=4.0)
        self.assertEqual(cell.check_base(100.0), [])
        cal = cp.Calibration(cell, amp=1e-6)
        cal.strain()
        C, s0 = cal.C, cell.sigma0
        rho, _, rho_b = cell.inertia()
        want = {"P": math.sqrt(C[0, 0, 0, 0] / rho_b),
                "S": math.sqrt((C[0, 1, 0, 1] + 0.5 * (s0[0, 0] - s0[1, 1])) / rho_b)}
        # c_P ~ 1.9 c_S here, so the P mode m and the S mode 2m have nearly the same frequency
        # and the disorder of the packing couples them (measured: the S mode 2 fit left 12 %
        # of the amplitude, mode 2 came out 14 % slower than mode 1; mode 3, kd = 0.46, 7 %
        # faster: not a long wave in this cell).  P: modes 1 and 2, extrapolated; S: mode 1,
        # which the dispersion can only slow down, by about as much as the P wave's at the
        # same k (measured with its two modes)
        cs = {}
        for name, pol, modes in (("P", [1.0, 0.0, 0.0], (1, 2)), ("S", [0.0, 1.0, 0.0], (1,))):
            for m in modes:
                k, w, res, slide = cell.standing_wave(0, pol, 1e-6, want[name], mode=m)
                cs[name, m] = (k, w / k)
                # frequency uncertainty of a sinusoid fitted to N samples over 3 periods with
                # a noise of res times the amplitude: sqrt(12) res / (2 pi 3 sqrt(N))
                nsamp = len(cell.wave_record[0])
                sig = math.sqrt(12.0) * res / (2 * math.pi * 3.0 * math.sqrt(nsamp))
                print("wave %s mode %d (kd %.3f): c %.5g, tangent %.5g, fit residual %.3f "
                      "(frequency +- %.2e), at a Coulomb limit %.3f"
                      % (name, m, k * cell.dmean, w / k, want[name], res, sig, slide))
                self.assertLess(sig, 0.005)
                self.assertLess(slide, 0.02)
        (k1, c1), (k2, c2) = cs["P", 1], cs["P", 2]
        c0 = (c1 * k2 ** 2 - c2 * k1 ** 2) / (k2 ** 2 - k1 ** 2)
        disp = 1 - c1 / c0
        cS = cs["S", 1][1]
        print("wave P: extrapolated %.5g, tangent %.5g (rel %.2e); dispersion at mode 1 %.2e; "
              "wave S mode 1: rel %.2e to the tangent; with rho incl. rattlers the tangent "
              "speeds are %.5g, %.5g" % (c0, want["P"], c0 / want["P"] - 1, disp,
                                        cS / want["S"] - 1,
                                        want["P"] * math.sqrt(rho_b / rho),
                                        want["S"] * math.sqrt(rho_b / rho)))
        self.assertLess((c2 / c1 - 1) ** 2, 0.01)        # the O(k^4) remainder < 1 %
        self.assertLess(abs(c0 / want["P"] - 1), 0.02)
        self.assertGreater(disp, 0.0)
        self.assertLess(cS / want["S"] - 1, 0.005)
        self.assertGreater(cS / want["S"] - 1, -2 * disp - 0.005)
        cell.close()


@unittest.skipIf(_PROBLEM, _PROBLEM or "")
class MomentSprings3d(unittest.TestCase):
    """Spheres with rolling and twisting springs (a perturbed polydisperse cubic packing read
    from a data file; the moment probes hold the translations, so it need not be in
    equilibrium): the probes against the contact sums, beta and alpha + beta + gamma against
    the uniform-curvature sums, and the file's alpha, gamma split accepted by fix demfem."""

    def test_probes_and_file(self):
        import demfem_calibrate_packing as cp
        import test_fix_demfem_errors as fe
        from test_fix_demfem_kinematics import SETUP_3D
        tmp = tempfile.mkdtemp()
        data = os.path.join(tmp, "cubic.data")
        with open(data, "w") as fh:
            fh.write(dt.packing_data(n=(6, 6, 6), rmin=0.5, rmax=0.6, jitter=0.08, vmax=0.0,
                                     wmax=0.0, seed=7))
        c = cp.Contact("hooke", 1e5, 8e4, 0.5, kr=2e4, mur=0.2, ktw=1e3, mutw=0.1)
        cell = cp.Cell(3, c)
        cell.read(data, "data")
        cal = cp.Calibration(cell, amp=1e-7)
        mom = cal.curvature_moment()
        L = cell.box()[1][0, 0]
        bound = (8 * math.pi ** 2 / L ** 2 * 1.2 ** 2) ** 2 / 360     # k1 k2 d_max^2
        for name in ("transverse", "longitudinal"):
            v = mom[name]
            print("3d %s: B %.8g, uniform contact sum %.8g (rel %.2e, bound %.2e), probe vs "
                  "contact sums %.1e" % (name, v["B"], v["B_uniform"],
                                         v["B"] / v["B_uniform"] - 1, bound, v["max_rel_T_sum"]))
            self.assertLess(v["max_rel_T_sum"], 1e-10)
            self.assertLess(abs(v["B"] / v["B_uniform"] - 1), bound)
        cell.close()
        beta = mom["transverse"]["B"]
        apg = mom["longitudinal"]["B"] - beta
        # the split: gamma = 0 when that is positive definite, else inside the admissible
        # interval; rolling alone (ktw = 0) in an isotropic packing gives
        # alpha + gamma = -beta / 2, where gamma = 0 is not
        for s_apg, s_beta in ((apg, beta), (-0.5 * beta, beta)):
            al, ga = cp.split_alpha_gamma(s_apg, s_beta)
            const = dict(alpha=al, beta=s_beta, gamma=ga, **{"lambda": 1e4, "mu": 1e3,
                                                               "kappa": 1e4, "rho": 1.0, "j": 0.1})
            print("3d split of alpha + gamma = %.6g, beta = %.6g: alpha %.6g gamma %.6g"
                  % (s_apg, s_beta, al, ga))
            self.assertEqual(cp.positive_definite(const, 3), "")
            self.assertAlmostEqual(al + ga, s_apg, delta=1e-12 * abs(s_apg))
            path = os.path.join(tmp, "cubic.demfem")
            cp.write_material(path, const, ["units lj"])
            inp = SETUP_3D.format(etype="H8", mass="lumped").replace(
                "material lambda 1.0 mu 1.0 kappa 1.0 alpha 0.1 beta 1.0 gamma 0.5 rho 1.0 j 0.1",
                "material " + path)
            self.assertIn("material " + path, inp)
            msg, errors = fe.run_input(inp, tmp)
            self.assertIsNone(msg, errors)
        self.assertEqual(cp.split_alpha_gamma(apg, beta)[1], 0.0)


@unittest.skipIf(_PROBLEM, _PROBLEM or "")
class SeedScatter(unittest.TestCase):
    def test_scatter_is_the_packings(self):
        import demfem_calibrate_packing as cp
        contact = cp.Contact("hooke", 1e5, 8e4, 0.5, kr=2e4, mur=0.2)
        vals = []
        for seed in range(1, 6):
            cell = cp.Cell(2, contact, seed=seed)
            cell.build(100, 100.0)
            self.assertEqual(cell.check_base(100.0), [])
            cal = cp.Calibration(cell, amp=1e-7)
            lam, G, _ = cal.strain()
            kap = cal.rotation()
            mom = cal.curvature_moment()["transverse"]
            vals.append((lam, G, kap, mom["B"]))
            # the moment springs' beta against the contact sums of the same packing: the same T
            # per field to round-off, and the uniform-curvature modulus to the O(k^4) remainder
            # of the two-mode fit, at most B (k1 k2 d_max^2)^2 / 360
            lo, h = cell.box()
            k1, k2 = (2 * math.pi * m / h[0, 0] for m in (1, 2))
            bound = (k1 * k2 * (2 * cell.gather("radius", 1).max()) ** 2) ** 2 / 360
            print("seed %d: beta %.6g, uniform-curvature contact sum %.6g (rel %.2e, bound "
                  "%.2e), probe vs contact sums %.1e, at a rolling limit %.3g"
                  % (seed, mom["B"], mom["B_uniform"], mom["B"] / mom["B_uniform"] - 1, bound,
                     mom["max_rel_T_sum"], cal.report["sliding_moment"]))
            self.assertLess(mom["max_rel_T_sum"], 1e-10)
            self.assertLess(abs(mom["B"] / mom["B_uniform"] - 1), bound)
            if seed == 1:
                alt = []
                for tol, amp in ((1e-5, 1e-7), (1e-3, 1e-8)):
                    cell.probe_tol = tol
                    cal2 = cp.Calibration(cell, amp=amp)
                    l2, G2, _ = cal2.strain()
                    alt.append((l2, G2, cal2.rotation()))
                cell.probe_tol = 1e-3
            cell.close()
        vals = np.array(vals)
        spread = vals.max(axis=0) - vals.min(axis=0)
        print("seed scatter beta (moment springs): median %.6g, min %.6g, max %.6g, spread "
              "%.1f %%" % (np.median(vals[:, 3]), vals[:, 3].min(), vals[:, 3].max(),
                           100 * spread[3] / np.median(vals[:, 3])))
        self.assertTrue(np.all(vals[:, 3] > 0))
        for name, i in (("lambda", 0), ("G", 1), ("kappa", 2)):
            dev = max(abs(a[i] - vals[0, i]) for a in alt)
            print("seed scatter %s: median %.6g, spread %.3g (%.1f %%); solver (tolerance, "
                  "amplitude) %.3g" % (name, np.median(vals[:, i]), spread[i],
                                      100 * spread[i] / np.median(vals[:, i]), dev))
            self.assertLess(dev, 0.05 * spread[i])
            self.assertTrue(np.all(vals[:, i] > 0))


if __name__ == "__main__":
    unittest.main()
