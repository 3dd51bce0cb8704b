#!/usr/bin/python3
"""demfem_calibrate_packing.py -- tangent micropolar constants of a prestressed, frictional,
unbonded packing (discs in 2d, spheres in 3d) by probes of a periodic cell with LAMMPS (pair
style demfem/granular), written as a potentials/*.demfem file and a JSON report.

Conventions (doc/src/demfem_formulation.rst, section 2): eps_kl = u_l,k + e_lkm phi_m,
kap_kl = phi_k,l, sig_kl = lam eps_mm d_kl + (mu+kappa) eps_kl + mu eps_lk,
m_kl = alpha kap_mm d_kl + beta kap_kl + gamma kap_lk; plane strain: lam, mu, kappa, beta.
Stresses are Cauchy stresses, tension positive (sigma = -(LAMMPS virial pressure tensor)).

Probes (doc/src/demfem_calibrate_packing.rst has the derivations):
 * strain: the periodic cell and the particles are displaced affinely by u = a H x (H an
   upper-triangular unit gradient: a stretch or a simple shear), with velocities a H x / T for
   n steps of T/n while every force and torque is zeroed (fix freeze) and fix deform moves the
   box with 'remap v' (ghost images get the affine velocity, so the tangential springs of the
   contacts through the boundary see the affine motion too); then translations and rotations
   relax by damped dynamics.  The symmetric part of the change of the virial stress, less the
   rotation of the prestress by the skew part of H, over +-a gives the tangent
   C_ijkl = d sig_ij / d E_kl; its least-squares isotropic part gives lambda and
   G = mu + kappa/2 (the classical shear modulus), with the relative residual.
 * rotation: every particle is turned by a uniform +-a about axis e (omega = a e / T for one
   step, forces and torques zeroed), the box is not; the translations relax with the rotations
   held.  sum(torque) / V = -2 kappa a e.
 * curvature: phi = a e f(k.x), f = sin, cos, k = 2 pi m / L along a cell axis, m = 1, 2,
   T(k) = -2 sum_i tau_i.e f(k.x_i) / (a V).  (1) the moduli, written: the moment springs
   alone (tangential springs removed, translations held), whose T averaged over sin and cos
   is (2/V) sum_c w_c (1 - cos k.l_c); T / k^2 = B + C k^2 from the two wavelengths, B = beta
   for e perpendicular to k and B = alpha + beta + gamma for e along k (3d), checked against
   the contact sums (Cell.moment_sum_T, Cell.curvature_modulus_sum); gamma = 0 unless that is
   not positive definite (split_alpha_gamma).  (2) the dispersion correction, reported: the
   full contact law, translations relaxed, rotations held, f = sin, less the moment springs'
   T: T0 + B k^2, B the k^2 term of the tangential springs (negative).
 * rho = total mass / V, j = total moment of inertia / total mass (I = m R^2 / 2 for discs,
   2/5 m R^2 for spheres: the integrator's).
"""

import argparse
import ctypes
import datetime
import json
import math
import os
import shutil
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from demfem_calibrate import KEYS  # noqa: E402  (the material-file keys, one format)


class PackingError(ValueError):
    """Bad input: a packing that cannot be read, is not in equilibrium or not at p0."""


# --------------------------------------------------------------------------------------
# contact law
# --------------------------------------------------------------------------------------


class Contact:
    """The demfem/granular contact law of the packing: no contact damping (the probes move
    particles with large velocities for one step, and the relaxation uses a global drag)."""

    def __init__(self, normal="hooke", kn=1.0e5, kt=None, mu=0.5, tangential="linear_history",
                 kr=0.0, mur=0.0, ktw=0.0, mutw=0.0):
        if normal not in ("hooke", "hertz"):
            raise PackingError("normal law must be hooke or hertz, not %r" % normal)
        if tangential not in ("linear_history", "mindlin"):
            raise PackingError("tangential law must be linear_history or mindlin, not %r"
                               % tangential)
        self.normal, self.tangential = normal, tangential
        self.kn = float(kn)
        self.kt = float(kt) if kt is not None else 0.8 * self.kn
        self.mu, self.kr, self.mur = float(mu), float(kr), float(mur)
        self.ktw, self.mutw = float(ktw), float(mutw)
        for name in ("kn", "kt", "mu"):
            if not getattr(self, name) > 0.0:
                raise PackingError("contact %s must be > 0 (got %g)" % (name, getattr(self, name)))
        for name in ("kr", "mur", "ktw", "mutw"):
            if getattr(self, name) < 0.0:
                raise PackingError("contact %s must be >= 0 (got %g)" % (name, getattr(self, name)))

    # the moment-spring probes: the tangential stiffness divided and the rolling and twisting
    # friction coefficients multiplied by this factor (the pair style needs kt > 0; the
    # tangential torques are then below round-off, and no moment spring reaches its limit)
    MOMENT_ONLY = 1.0e20

    def moment_springs(self, dim):
        """True when the contacts have springs on the relative rotation: rolling (and, in 3d,
        twisting), the only carriers of the curvature moduli."""
        return self.kr > 0.0 or (dim == 3 and self.ktw > 0.0)

    def pair_coeff(self, moment_only=False):
        """The pair_coeff command; moment_only: without the tangential springs (kt / MOMENT_ONLY),
        so that with the translations held only the moment springs respond to rotations, and
        with their elastic tangent (mu_R, mu_tw x MOMENT_ONLY: a contact near its rolling limit
        would slip at any finite probe amplitude; those at the limit are reported)."""
        f = self.MOMENT_ONLY if moment_only else 1.0
        s = "pair_coeff * * %s %.17g 0.0 tangential %s %.17g 0.0 %.17g" % (
            self.normal, self.kn, self.tangential, self.kt / f, self.mu)
        if self.kr > 0.0:
            s += " rolling sds %.17g 0.0 %.17g" % (self.kr, self.mur * f)
        if self.ktw > 0.0:
            s += " twisting sds %.17g 0.0 %.17g" % (self.ktw, self.mutw * f)
        return s

    def stiffness(self, delta, reff):
        """Tangent normal stiffness dF/d delta at overlap delta."""
        if self.normal == "hooke":
            return self.kn
        return 1.5 * self.kn * math.sqrt(max(delta, 0.0) * reff)

    def describe(self):
        return self.pair_coeff()[len("pair_coeff * * "):]


# --------------------------------------------------------------------------------------
# the periodic cell in LAMMPS
# --------------------------------------------------------------------------------------


def _lammps():
    from lammps import lammps
    return lammps(cmdargs=["-log", "none", "-echo", "none", "-screen", "none", "-nocite"])


class Cell:
    """A periodic packing in a LAMMPS instance, with the probes."""

    def __init__(self, dim, contact, shape=None, units="lj", verbose=False, ftol=1.0e-7,
                 ptol=2.0e-3, seed=1):
        if dim not in (2, 3):
            raise PackingError("dimension must be 2 or 3")
        self.dim = dim
        self.contact = contact
        self.shape = shape or ("disc" if dim == 2 else "sphere")
        if self.shape == "disc" and dim != 2:
            raise PackingError("shape disc needs dimension 2")
        self.units = units
        self.verbose = verbose
        self.ftol, self.ptol = float(ftol), float(ptol)
        self.seed = int(seed)
        self.max_relax_chunks = 200
        self.probe_tol = 1e-3
        self.dragged = False
        self.tdamp_tc = 30.0            # drag time of the build, in t_c (protocol)
        self.L = _lammps()
        self.lammps_version = self.L.version()
        self.tmp = tempfile.mkdtemp(prefix="demfem_calib_")
        self.base = os.path.join(self.tmp, "base.restart")
        self.nsteps = 0
        self.log = []

    def close(self):
        if self.L is not None:
            self.L.close()
            self.L = None
        shutil.rmtree(self.tmp, ignore_errors=True)

    def say(self, msg):
        self.log.append(msg)
        if self.verbose:
            sys.stderr.write(msg + "\n")

    def cmd(self, *lines):
        for c in lines:
            self.L.command(c)

    # ---- state access ------------------------------------------------------------------
    def natoms(self):
        return int(self.L.get_natoms())

    def gather(self, name, count=3):
        a = self.L.gather_atoms(name, 1, count)
        return np.array(a[:], float).reshape(self.natoms(), count)

    def scatter(self, name, arr):
        arr = np.ascontiguousarray(arr, float).ravel()
        self.L.scatter_atoms(name, 1, 3, (ctypes.c_double * len(arr))(*arr))

    def box(self):
        lo, hi, xy, yz, xz, _, _ = self.L.extract_box()
        lo, hi = np.array(lo), np.array(hi)
        h = np.zeros((3, 3))           # columns: the cell vectors a, b, c
        h[:, 0] = (hi[0] - lo[0], 0.0, 0.0)
        h[:, 1] = (xy, hi[1] - lo[1], 0.0)
        h[:, 2] = (xz, yz, hi[2] - lo[2])
        return lo, h

    def volume(self):
        _, h = self.box()
        return h[0, 0] * h[1, 1] * (h[2, 2] if self.dim == 3 else 1.0)

    # ---- settings that restart files do not keep ----------------------------------------
    def _settings(self, dt):
        c = self.contact
        self.dt = dt
        self.tdamp = self.tdamp_tc * dt / 0.05        # dt = 0.05 t_c
        self.cmd("comm_modify vel yes",
                 "neighbor %.17g bin" % (0.15 * self.dmin),
                 "neigh_modify every 1 delay 0 check yes",
                 c.pair_coeff(),
                 "timestep %.17g" % dt,
                 "compute pv all pressure NULL virial",
                 "compute pl all pair/local force p4 p8",
                 "compute cn all contact/atom",
                 "thermo_style custom step pe ke c_pv[1] c_pv[2] c_pv[3] c_pv[4] c_pv[5] c_pv[6]",
                 "thermo_modify norm no")
        for k in range(6):
            self.cmd("variable pv%d equal c_pv[%d]" % (k + 1, k + 1))
        if self.dim == 2:
            self.cmd("fix e2d all enforce2d")

    def _pair_style(self):
        self.cmd("pair_style demfem/granular dissipation no")

    def _header(self):
        self.cmd("clear", "units %s" % self.units, "dimension %d" % self.dim,
                 "atom_style sphere", "atom_modify map array", "newton on",
                 "boundary p p p")

    # ---- building a packing ------------------------------------------------------------
    def build(self, n, p0, dmin=0.8, dmax=1.2, density=1.0, phi0=None, max_cycles=10,
              aspect=1.0):
        """n particles, diameters uniform in [dmin, dmax], random non-overlapping positions
        at packing fraction phi0 in a periodic rectangle (box) with L_x = aspect L_y
        (= aspect L_z), then compressed isotropically to the virial pressure p0 and relaxed
        to equilibrium (_compress)."""
        dim = self.dim
        if not (0 < dmin <= dmax):
            raise PackingError("diameters: need 0 < dmin <= dmax (got %g %g)" % (dmin, dmax))
        if not p0 > 0:
            raise PackingError("target pressure p0 must be > 0 (got %g)" % p0)
        if n < 4:
            raise PackingError("need at least 4 particles (got %d)" % n)
        rng = np.random.default_rng(self.seed)
        d = rng.uniform(dmin, dmax, n)
        phi0 = phi0 or (0.5 if dim == 2 else 0.3)
        vp = (math.pi / 4.0 * d ** 2) if dim == 2 else (math.pi / 6.0 * d ** 3)
        Lb = (vp.sum() / phi0 / aspect) ** (1.0 / dim) * np.ones(dim)
        Lb[0] *= aspect
        x = self._random_positions(d, Lb, rng)
        self.dmin, self.dmean = float(d.min()), float(d.mean())
        self._header()
        zr = "-0.5 0.5" if dim == 2 else "0 %.17g" % Lb[2]
        self.cmd("region cell block 0 %.17g 0 %.17g %s" % (Lb[0], Lb[1], zr),
                 "create_box 1 cell")
        xx = np.zeros((n, 3))
        xx[:, :dim] = x
        self.L.create_atoms(n, list(range(1, n + 1)), [1] * n, [float(c) for c in xx.ravel()])
        dens = "density/disc" if self.shape == "disc" else "density"
        for i in range(n):
            self.cmd("set atom %d diameter %.17g" % (i + 1, d[i]))
        self.cmd("set group all %s %.17g" % (dens, density))
        self._pair_style()
        dt = self._dt_estimate(p0, density)
        self._settings(dt)
        self._compress(p0, max_cycles)
        self.origin = "built: %d %s, d in [%g, %g], density %g, seed %d, phi0 %g, aspect %g" % (
            n, "discs" if self.shape == "disc" else "spheres", dmin, dmax, density, self.seed,
            phi0, aspect)
        self._finish_base()

    def _random_positions(self, d, Lb, rng):
        """Random sequential addition without overlap (periodic), largest first."""
        dim = self.dim
        order = np.argsort(-d)
        pos = np.zeros((len(d), dim))
        placed = []
        for i in order:
            for _ in range(10000):
                p = rng.uniform(0, Lb, dim)
                if placed:
                    q = pos[placed]
                    dx = q - p
                    dx -= Lb * np.round(dx / Lb)
                    if np.any(np.einsum("ij,ij->i", dx, dx) < (0.5 * (d[placed] + d[i])) ** 2):
                        continue
                pos[i] = p
                placed.append(i)
                break
            else:
                raise PackingError("could not place particle %d at phi0 (lower phi0)" % i)
        return pos

    def _dt_estimate(self, p0, density):
        """dt = 0.05 sqrt(m_min / k), k the contact stiffness at the mean force ~ p0 d^(dim-1)."""
        self._set_stiffness(p0 * self.dmean ** (self.dim - 1))
        return 0.05 * math.sqrt(self._mass(self.dmin, density) / self.k_contact)

    def _set_stiffness(self, f):
        """k_contact: the larger of kt and the normal tangent stiffness at the normal force f
        between two particles of mean size (Hertz: F = kn sqrt(R_eff delta) delta)."""
        c = self.contact
        reff = 0.25 * self.dmean
        delta = f / c.kn if c.normal == "hooke" else (f / (c.kn * math.sqrt(reff))) ** (2.0 / 3.0)
        self.k_contact = max(c.stiffness(delta, reff), c.kt)

    def _mass(self, dia, rho_p):
        return (math.pi / 4.0 * dia ** 2 if self.shape == "disc" else math.pi / 6.0 * dia ** 3) * rho_p

    def packing_fraction(self):
        r = self.gather("radius", 1)[:, 0]
        vp = np.pi * r ** 2 if self.dim == 2 else 4.0 / 3.0 * np.pi * r ** 3
        return float(vp.sum() / self.volume())

    def pressure(self):
        """Virial pressure (mean of the diagonal of the LAMMPS virial tensor; dim entries)."""
        self.cmd("run 0")
        return sum(self.L.extract_variable("pv%d" % (k + 1)) for k in range(self.dim)) / self.dim

    def stress(self):
        """Cauchy stress (tension positive, symmetric, 3x3) at the current state (runs run 0)."""
        self.cmd("run 0")
        p = [self.L.extract_variable("pv%d" % (k + 1)) for k in range(6)]
        s = -np.array([[p[0], p[3], p[4]], [p[3], p[1], p[5]], [p[4], p[5], p[2]]])
        if self.dim == 2:
            s[2, :] = s[:, 2] = 0.0
        return s

    def _drag(self, rotations=True):
        """Integrate (translations, and rotations if asked) under a global drag: fix langevin at
        T = 0, damping time tdamp (a force -m v / tdamp, and a torque on omega)."""
        integ = "nve/sphere" + (" disc" if self.shape == "disc" else "") if rotations else "nve"
        self.cmd("fix int all %s" % integ)
        self._add_drag(rotations)

    def _add_drag(self, rotations):
        self.cmd("fix drag all langevin 0.0 0.0 %.17g %d%s" %
                 (self.tdamp, 1000 + self.seed, " omega yes" if rotations else ""))
        self.dragged, self.dragged_rot = True, rotations

    def _undrag(self):
        self.cmd("unfix int", "unfix drag")
        self.dragged = False

    def _run(self, n):
        self.cmd("run %d" % n)
        self.nsteps += n

    def _compress(self, p0, max_cycles):
        """Isotropic compression under a global drag (fix langevin at T = 0, damping time
        tdamp): fix deform at the true volumetric strain rate 2e-3/t_c (t_c = sqrt(m/k)) to
        the packing fraction 0.70 (2d) / 0.50 (3d); then cycles of (a) fix press/berendsen
        iso p0 (damping time 20 t_c, modulus = the contact stiffness over d^(dim-2), dilate
        all) for at least 4000 steps and until the pressure is within 1 % of p0, (b) a
        relaxation at fixed volume to the imbalance ftol; done when the relaxed pressure is
        within ptol of p0."""
        dim = self.dim
        tc = self.dt / 0.05
        self._drag(True)
        phi_fast = 0.70 if dim == 2 else 0.50
        axes = " ".join("%s trate %.17g" % (ax, -2e-3 / tc / dim) for ax in "xyz"[:dim])
        self.cmd("fix dfm all deform 1 %s remap x" % axes)
        while self.packing_fraction() < phi_fast:
            self._run(200)
        self.cmd("unfix dfm")
        self.say("compressed to phi %.5f (%d steps)" % (self.packing_fraction(), self.nsteps))
        K = 0.3 * self.k_contact / self.dmean ** (dim - 2)
        for cycle in range(max_cycles):
            self.cmd("fix baro all press/berendsen iso %.17g %.17g %.17g modulus %.17g dilate all"
                     % (p0, p0, 20 * tc, K))
            for _ in range(200):
                self._run(1000)
                p = self.pressure()
                if abs(p - p0) < 0.01 * p0 and self.nsteps > 4000:
                    break
            self.cmd("unfix baro")
            ok = self._relax_to_equilibrium(rotations=True, max_chunks=self.max_relax_chunks)
            p = self.pressure()
            self.say("cycle %d: phi %.6f p %.8g relaxed %s steps %d" %
                     (cycle, self.packing_fraction(), p, ok, self.nsteps))
            if ok and abs(p - p0) <= self.ptol * p0:
                break
        else:
            raise PackingError("no equilibrium at p0 = %g after %d compression cycles "
                               "(last p = %g)" % (p0, max_cycles, p))
        self._undrag()
        self.cmd("change_box all triclinic")

    # ---- equilibrium -------------------------------------------------------------------
    def contact_forces(self, rolling=False):
        """Normal and tangential force magnitudes (Fn, |Ft|[, |Fr|]) of the pairs within the
        cutoff (compute pair/local: force = Fn, p4 = |Ft|, p8 = |Fr| the rolling force)."""
        from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY, LMP_SIZE_ROWS
        self.cmd("run 0")
        nl = self.L.extract_compute("pl", LMP_STYLE_LOCAL, LMP_SIZE_ROWS)
        if not nl:
            return np.zeros(0), np.zeros(0)
        arr = self.L.extract_compute("pl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        a = np.array([[arr[i][0], arr[i][1], arr[i][2]] for i in range(nl)])
        if rolling:
            return a[:, 0], a[:, 1], a[:, 2]
        return a[:, 0], a[:, 1]

    def imbalance(self, rotations=True):
        """Largest of |F_i|, 2 m_i |v_i| / dt (first entry) and |tau_i| / R_i,
        2 I_i |omega_i| / (R_i dt) (second entry) over the mean contact normal force: the
        contact forces and torques (the drag is removed for the measurement) and the momenta
        (an underdamped mode passes through zero force at full speed; 2/dt bounds the
        frequency of every mode that velocity Verlet integrates stably, so m v 2/dt bounds
        the force amplitude m w^2 x of the mode)."""
        drag = self.dragged
        if drag:
            self.cmd("unfix drag")
        self.cmd("run 0")
        f = np.linalg.norm(self.gather("f"), axis=1)
        t = np.linalg.norm(self.gather("torque"), axis=1)
        v = np.linalg.norm(self.gather("v"), axis=1)
        w = np.linalg.norm(self.gather("omega"), axis=1)
        if drag:
            self._add_drag(self.dragged_rot)
        m = np.array(self.L.gather_atoms("rmass", 1, 1)[:], float)
        R = np.array(self.L.gather_atoms("radius", 1, 1)[:], float)
        cI = 0.5 if self.shape == "disc" else 0.4
        wb = 2.0 / self.dt
        fn = self._fn_mean()
        fmax = max(np.max(f), np.max(m * v) * wb) / fn
        tmax = max(np.max(t / R), np.max(cI * m * R * w) * wb) / fn
        return fmax, (tmax if rotations else 0.0)

    def _fn_mean(self):
        if not getattr(self, "fn_mean", None):
            fn, _ = self.contact_forces()
            self.fn_mean = float(np.mean(fn[fn > 0])) if np.any(fn > 0) else 1.0
        return self.fn_mean

    def _relax_to_equilibrium(self, rotations=True, max_chunks=60, chunk=500, tol=None):
        """Run chunks until the imbalance (over the mean contact force) is below tol (ftol)."""
        tol = self.ftol if tol is None else tol
        for _ in range(max_chunks):
            self._run(chunk)
            fmax, tmax = self.imbalance(rotations)
            if fmax <= tol and tmax <= tol:
                return True
        return False

    def _finish_base(self):
        """Record the reference quantities of the state and save it (restart file)."""
        self.fn_mean = None
        fn, _ = self.contact_forces()
        touching = fn > 0
        if not np.any(touching):
            raise PackingError("packing %s has no contacts" % self.origin)
        self.fn_mean = float(np.mean(fn[touching]))
        self.ncontacts = int(np.sum(touching))
        self.fmax0, self.tmax0 = self.imbalance(True)
        self.sigma0 = self.stress()
        self.p_meas = -np.trace(self.sigma0) / self.dim
        self.mobilised0 = self.sliding_fraction()
        self.near_limit0 = self.sliding_fraction(0.01)
        self.cn0 = self.contact_numbers()
        self.rattlers = self.cn0 == 0
        self.ke0 = self.L.get_thermo("ke")
        self.cmd("run 0 post no", "write_restart %s" % self.base)

    def check_base(self, p0=None):
        msgs = []
        if self.fmax0 > self.ftol or self.tmax0 > self.ftol:
            msgs.append("not in equilibrium: largest force %.3g, largest torque/(R_mean) %.3g of "
                        "the mean contact force (tolerance %.3g)" % (self.fmax0, self.tmax0, self.ftol))
        if p0 is not None and abs(self.p_meas - p0) > self.ptol * p0:
            msgs.append("virial pressure %.6g is not the requested p0 = %.6g (tolerance %.3g "
                        "relative)" % (self.p_meas, p0, self.ptol))
        if not self.p_meas > 0:
            msgs.append("virial pressure %.6g is not positive (not a prestressed packing)"
                        % self.p_meas)
        return msgs

    def contact_numbers(self):
        """Touching contacts per particle (compute contact/atom), in atom-ID order."""
        from lammps import LMP_STYLE_ATOM, LMP_TYPE_VECTOR
        self.cmd("run 0")
        n = self.natoms()
        cn = self.L.extract_compute("cn", LMP_STYLE_ATOM, LMP_TYPE_VECTOR)
        ids = self.L.extract_atom("id")
        out = np.zeros(n)
        for i in range(n):
            out[ids[i] - 1] = cn[i]
        return out

    def sliding_fraction(self, within=1e-9):
        """Fraction of the touching contacts at a Coulomb limit: |Ft| = mu Fn (sliding) or, with
        rolling resistance, |Fr| = mu_R Fn (rolling slip), to `within` relative."""
        fn, ft, fr = self.contact_forces(rolling=True)
        t = fn > 0
        if not np.any(t):
            return 0.0
        lim = ft[t] >= self.contact.mu * fn[t] * (1.0 - within)
        if self.contact.kr > 0:
            lim |= fr[t] >= self.contact.mur * fn[t] * (1.0 - within)
        return float(np.mean(lim))

    def contact_changes(self):
        """Contacts opened or closed since the reference state, over the reference contacts
        (sum over the particles of |change of the contact number| / 2, a lower bound)."""
        return float(np.abs(self.contact_numbers() - self.cn0).sum() / 2 / self.ncontacts)

    # ---- reading a packing -------------------------------------------------------------
    def read(self, path, kind, density=None):
        if not os.path.isfile(path):
            raise PackingError("packing file %s: no such file" % path)
        self._header()
        try:
            if kind == "restart":
                self.cmd("read_restart %s" % path)
            else:
                self.cmd("read_data %s" % path)
                # after the box: 29 Sep 2021's pair style creates a fix in its constructor
                self._pair_style()
        except Exception as exc:  # noqa: BLE001  (LAMMPS raises a plain Exception)
            raise PackingError("packing file %s cannot be read as a LAMMPS %s file: %s"
                               % (path, "restart" if kind == "restart" else "data",
                                  str(exc).strip())) from None
        if self.natoms() < 4:
            raise PackingError("packing file %s has %d particles" % (path, self.natoms()))
        per = self.L.extract_global("periodicity")
        if list(per[:self.dim]) != [1] * self.dim:
            raise PackingError("packing file %s: the cell must be periodic in x, y%s"
                               % (path, ", z" if self.dim == 3 else ""))
        if self.L.extract_setting("dimension") != self.dim:
            raise PackingError("packing file %s is %dd, the tool was asked for %dd"
                               % (path, self.L.extract_setting("dimension"), self.dim))
        if not self.L.extract_setting("triclinic"):
            self.cmd("change_box all triclinic")
        if density is not None:
            dens = "density/disc" if self.shape == "disc" else "density"
            self.cmd("set group all %s %.17g" % (dens, density))
        rad = self.gather("radius", 1)[:, 0]
        self.dmin, self.dmean = 2 * float(rad.min()), 2 * float(rad.mean())
        # dt from the contact stiffness at the mean contact force
        self._settings(1.0)
        fn, _ = self.contact_forces()
        m = np.array(self.L.gather_atoms("rmass", 1, 1)[:], float)
        self._set_stiffness(np.mean(fn[fn > 0]) if np.any(fn > 0) else 1.0)
        self.dt = 0.05 * math.sqrt(m.min() / self.k_contact)
        self.cmd("timestep %.17g" % self.dt)
        self.tdamp = self.tdamp_tc * self.dt / 0.05
        self.origin = "read from %s (%s file)" % (path, kind)
        self._finish_base()

    # ---- probes ------------------------------------------------------------------------
    def restore(self):
        """The reference state, with the probe drag time max(30, 3 L/d_mean) t_c (the lowest
        mode of the cell, ~ c 2 pi / L, about critically damped)."""
        self._header()
        self.cmd("read_restart %s" % self.base)
        self._settings(self.dt)
        L = min(np.diag(self.box()[1])[:self.dim])
        self.tdamp = max(30.0, 3.0 * L / self.dmean) * self.dt / 0.05

    def _impose(self, vel, omega, nsub, deform=None):
        """Move every particle with velocity vel and spin omega for nsub steps of dt with all
        forces and torques zeroed (fix freeze); deform = fix deform arguments for the box."""
        self.scatter("v", vel)
        self.scatter("omega", omega)
        self.cmd("fix int all nve/sphere%s" % (" disc" if self.shape == "disc" else ""),
                 "fix hold all freeze")
        if deform:
            self.cmd("fix dfm all deform 1 %s remap v" % deform)
        self._run(nsub)
        self.cmd("unfix hold", "unfix int")
        if deform:
            self.cmd("unfix dfm")
        z = np.zeros((self.natoms(), 3))
        self.scatter("v", z)
        self.scatter("omega", z)

    def _relax(self, rotations, a, force=None):
        """Relax a probe of amplitude a: to an imbalance of probe_tol times the force scale
        of the probe, k a d_mean (or `force`)."""
        self._drag(rotations)
        force = self.k_contact * abs(a) * self.dmean if force is None else force
        tol = self.probe_tol * force / self._fn_mean()
        ok = self._relax_to_equilibrium(rotations, max_chunks=self.max_chunks, chunk=self.chunk,
                                        tol=max(tol, 2.0 * max(self.fmax0, self.tmax0)))
        self._undrag()
        if not rotations:
            self.scatter("omega", np.zeros((self.natoms(), 3)))
        return ok

    def probe_strain(self, H, a, nsub=10):
        """Affine displacement u = a H x (H upper triangular) of box and particles, relaxed.
        Returns (Cauchy stress, converged, sliding fraction)."""
        self.restore()
        lo, h = self.box()
        T = nsub * self.dt
        x = self.gather("x")
        vel = (a / T) * ((x - lo) @ H.T)
        hn = h + a * H @ h                   # new cell vectors
        dim = self.dim
        parts = ["x delta 0 %.17g" % (hn[0, 0] - h[0, 0]), "y delta 0 %.17g" % (hn[1, 1] - h[1, 1]),
                 "xy final %.17g" % hn[0, 1]]
        if dim == 3:
            parts += ["z delta 0 %.17g" % (hn[2, 2] - h[2, 2]), "xz final %.17g" % hn[0, 2],
                      "yz final %.17g" % hn[1, 2]]
        self._impose(vel, np.zeros_like(vel), nsub, " ".join(parts))
        ok = self._relax(True, a)
        return self.stress(), ok, (self.sliding_fraction(), self.contact_changes())

    def probe_rotation(self, field, a):
        """Rotation a * field (N x 3 rotation vectors) of the particles, box fixed, translations
        relaxed with the rotations held.  Returns (torques N x 3, x, converged, sliding)."""
        self.restore()
        x = self.gather("x")
        w = field(x)
        self._impose(np.zeros_like(w), (a / self.dt) * w, 1)
        ok = self._relax(False, a)
        self.cmd("run 0")
        return self.gather("torque"), x, ok, (self.sliding_fraction(), self.contact_changes())

    def probe_moment(self, field, a):
        """Rotation a * field of the particles with the translations held, the tangential
        springs removed and the moment springs' limits lifted (Contact.pair_coeff(
        moment_only=True)): the elastic torques of the moment springs alone, whose rolling and
        twisting displacements integrate the relative rotation only.  No relaxation: nothing
        moves.  Returns (torques N x 3, x, the fraction of the contacts loaded past their
        real rolling limit)."""
        self.restore()
        self.cmd(self.contact.pair_coeff(moment_only=True))
        x = self.gather("x")
        w = field(x)
        self._impose(np.zeros_like(w), (a / self.dt) * w, 1)
        self.cmd("run 0")
        return self.gather("torque"), x, self.sliding_fraction()

    def contact_pairs(self):
        """The touching pairs of the current state (centre distance < R_i + R_j), by a
        periodic cell list: (i, j) in atom-ID order, the branch vectors l = x_i - x_j
        (minimum image), R_i, R_j."""
        x = self.gather("x")
        r = self.gather("radius", 1)[:, 0]
        dim = self.dim
        lo, h = self.box()
        hinv = np.linalg.inv(h)
        s = ((x - lo) @ hinv.T)[:, :dim] % 1.0
        cut = 2.0 * r.max()
        width = 1.0 / np.linalg.norm(hinv[:dim, :dim], axis=1)   # between opposite faces
        if np.any(width <= 2.0 * cut):
            raise PackingError("the cell is not wider than two largest diameters (the contact "
                               "sums need one image per contact)")
        nb = (width / cut).astype(int)
        cell = np.minimum((s * nb).astype(int), nb - 1)
        key = np.ravel_multi_index(cell.T, nb)
        members = {}
        for i, k in enumerate(key):
            members.setdefault(int(k), []).append(i)
        offsets = np.array(np.meshgrid(*[[-1, 0, 1]] * dim, indexing="ij")).reshape(dim, -1).T
        cand = set()
        for k, mine in members.items():
            c0 = np.array(np.unravel_index(k, nb))
            for o in offsets:
                other = members.get(int(np.ravel_multi_index((c0 + o) % nb, nb)))
                if other:
                    cand.update((i, j) for i in mine for j in other if i < j)
        if not cand:
            return np.zeros((0, 2), int), np.zeros((0, 3)), np.zeros(0), np.zeros(0)
        ij = np.array(sorted(cand))
        ds = s[ij[:, 0]] - s[ij[:, 1]]
        ds -= np.round(ds)
        l = np.zeros((len(ij), 3))
        l[:, :dim] = ds @ h[:dim, :dim].T
        touch = np.linalg.norm(l, axis=1) < r[ij[:, 0]] + r[ij[:, 1]]
        ij, l = ij[touch], l[touch]
        return ij, l, r[ij[:, 0]], r[ij[:, 1]]

    def _moment_weights(self, pairs, e):
        """w = kR R_eff^2 |e x n|^2 + ktw (e.n)^2 per contact of pairs (contact_pairs()), for
        the rotation vectors e (one per contact, or one for all), n = l / |l|."""
        _, l, ri, rj = pairs
        n = l / np.linalg.norm(l, axis=1)[:, None]
        reff = ri * rj / (ri + rj)
        e = np.broadcast_to(e, n.shape)
        ee = np.einsum("ij,ij->i", e, e)
        en = np.einsum("ij,ij->i", e, n)
        c = self.contact
        return c.kr * reff ** 2 * (ee - en ** 2) + c.ktw * en ** 2

    def moment_sum_T(self, field):
        """T = 4 E / V of the moment springs for the held rotations `field` (N x 3 rotation
        vectors, unit amplitude; T as the probes define it), summed over the contacts:
        E = sum_c (kR R_eff^2 |Dth x n|^2 + ktw (Dth.n)^2) / 2, Dth = th_i - th_j, n = l / |l|."""
        pairs = self.contact_pairs()
        ij = pairs[0]
        th = field(self.gather("x"))
        w = self._moment_weights(pairs, th[ij[:, 0]] - th[ij[:, 1]])
        return 2.0 * float(w.sum()) / self.volume()

    def curvature_modulus_sum(self, khat, e):
        """The modulus of the moment springs for the uniform curvature phi_k,l = e_k khat_l:
        (1/V) sum_c (kR R_eff^2 |e x n|^2 + ktw (e.n)^2) (khat.l)^2 (in 2d e = e_z is normal
        to every n: rolling only)."""
        pairs = self.contact_pairs()
        w = self._moment_weights(pairs, e)
        return float((w * (pairs[1] @ khat) ** 2).sum() / self.volume())

    def standing_wave(self, axis, pol, amp, c_guess, periods=3.0, samples=30, mode=1):
        """Free oscillation of a standing wave u ~ amp e sin(k.x), k = 2 pi mode / L along
        cell axis `axis`, e = unit vector pol (along k: P wave, across: S wave).  The wave is
        loaded statically, by the body force m_i g e sin(k.x_i) with g = amp c_guess^2 k^2
        (fix addforce, relaxed under the drag with the rotations free, so that the
        non-affine part of the long-wave displacement is in place; rattlers, particles
        without contacts, are not loaded: they would drift), then released (no drag, no
        load).  Run with +g and -g: the half difference q(t) of the mass-weighted
        projections of the displacement on e sin(k.x) removes whatever the reference state
        does by itself (its residual creep).  Returns (k, omega, fit residual, sliding):
        omega from the least-squares fit q(t) = A cos(w t) + B sin(w t) + C."""
        e = np.asarray(pol, float) / np.linalg.norm(pol)
        rec, slide = [], []
        for sign in (1.0, -1.0):
            self.restore()
            lo, h = self.box()
            x0 = self.gather("x")
            m = np.array(self.L.gather_atoms("rmass", 1, 1)[:], float)
            kvec = 2 * math.pi * mode * np.linalg.inv(h)[axis, :]
            k = float(np.linalg.norm(kvec))
            g = sign * amp * c_guess ** 2 * k ** 2
            arg = "(%.17g*(x-%.17g)+%.17g*(y-%.17g)+%.17g*(z-%.17g))" % (
                kvec[0], lo[0], kvec[1], lo[1], kvec[2], lo[2])
            for c, name in zip(e, "xyz"):
                self.cmd("variable wf%s atom mass*%.17g*sin%s" % (name, g * c, arg))
            cn = self.contact_numbers()
            self.cmd("variable inbb atom c_cn>0", "group backbone variable inbb")
            self.cmd("fix load backbone addforce v_wfx v_wfy v_wfz")
            self._relax(True, amp, force=abs(g) * float(np.mean(m)))
            self.cmd("unfix load")
            self.scatter("v", np.zeros_like(x0))
            self.scatter("omega", np.zeros_like(x0))
            self.cmd("fix int all nve/sphere%s" % (" disc" if self.shape == "disc" else ""))
            ph = (x0 - lo) @ kvec
            period = 2 * math.pi / (c_guess * k)
            every = max(1, int(round(period / samples / self.dt)))
            nsamp = int(math.ceil(periods * samples))
            w = m * np.sin(ph) * (cn > 0)          # rattlers are not loaded and do not count

            def proj():
                du = self.gather("x") - x0
                du -= np.round(du @ np.linalg.inv(h).T) @ h.T      # minimum image
                return float(((du @ e) * w).sum() / (w * np.sin(ph)).sum())
            t, q = [0.0], [proj()]
            for i in range(nsamp):
                self._run(every)
                t.append((i + 1) * every * self.dt)
                q.append(proj())
            self.cmd("unfix int")
            rec.append(np.array(q))
            slide.append(self.sliding_fraction())
        t = np.array(t)
        q = 0.5 * (rec[0] - rec[1])
        omega, res = fit_frequency(t, q, 2 * math.pi / period)
        self.wave_record = (t, q, rec)
        return k, omega, res, max(slide)

    # ---- mass and inertia --------------------------------------------------------------
    def inertia(self):
        """rho (all particles), j, and rho of the particles with contacts (without rattlers)."""
        m = np.array(self.L.gather_atoms("rmass", 1, 1)[:], float)
        r = np.array(self.L.gather_atoms("radius", 1, 1)[:], float)
        cI = 0.5 if self.shape == "disc" else 0.4
        V = self.volume()
        rho_bb = m[~self.rattlers].sum() / V
        return m.sum() / V, float(np.sum(cI * m * r * r) / m.sum()), rho_bb


# --------------------------------------------------------------------------------------
# the calibration of one cell
# --------------------------------------------------------------------------------------


def fit_frequency(t, q, w0):
    """Least-squares fit of q = exp(-g t) (A cos(w t) + B sin(w t)) + C (the wave loses
    energy to the other modes of the packing): (w, g) on a grid around (w0, 0), then
    alternating golden-section refinements; returns (w, relative rms residual)."""
    def resid(w, g):
        d = np.exp(-g * t)
        A = np.array([d * np.cos(w * t), d * np.sin(w * t), np.ones_like(t)]).T
        coef, *_ = np.linalg.lstsq(A, q, rcond=None)
        return float(np.sqrt(np.mean((A @ coef - q) ** 2))), coef

    def golden(f, a, b, n=50):
        r = (math.sqrt(5) - 1) / 2
        for _ in range(n):
            c1, c2 = b - r * (b - a), a + r * (b - a)
            if f(c1) < f(c2):
                b = c2
            else:
                a = c1
        return 0.5 * (a + b)
    ws = np.linspace(0.5 * w0, 1.5 * w0, 101)
    gs = np.linspace(0.0, 0.5 * w0, 26)
    best = min((resid(w, g)[0], w, g) for w in ws for g in gs)
    _, w, g = best
    dw, dg = ws[1] - ws[0], gs[1] - gs[0]
    for _ in range(4):
        w = golden(lambda x: resid(x, g)[0], w - dw, w + dw)
        g = golden(lambda x: resid(w, x)[0], max(0.0, g - dg), g + dg)
        dw, dg = 0.3 * dw, 0.3 * dg
    rr, coef = resid(w, g)
    return w, rr / max(math.hypot(coef[0], coef[1]), 1e-300)


def unit_gradients(dim):
    """Upper-triangular unit gradients H (u = a H x): stretches e_ii, then simple shears
    e_ij (i < j)."""
    out = []
    for i in range(dim):
        H = np.zeros((3, 3))
        H[i, i] = 1.0
        out.append(((i, i), H))
    for i in range(dim):
        for j in range(i + 1, dim):
            H = np.zeros((3, 3))
            H[i, j] = 1.0
            out.append(((i, j), H))
    return out


def fit_isotropic_elastic(C, dim):
    """Least-squares fit of C_ijkl (dim^4, minor symmetric) by lam d_ij d_kl +
    G (d_ik d_jl + d_il d_jk); returns lam, G, relative Frobenius residual."""
    I = np.eye(dim)
    A1 = np.einsum("ij,kl->ijkl", I, I).ravel()
    A2 = (np.einsum("ik,jl->ijkl", I, I) + np.einsum("il,jk->ijkl", I, I)).ravel()
    A = np.array([A1, A2]).T
    coef, *_ = np.linalg.lstsq(A, C.ravel(), rcond=None)
    res = np.linalg.norm(A @ coef - C.ravel()) / np.linalg.norm(C.ravel())
    return float(coef[0]), float(coef[1]), float(res)


class Calibration:
    """Probes of one Cell -> tangent constants and diagnostics."""

    def __init__(self, cell, amp=1.0e-7, rot_amp=None, curv_amp=None, modes=(1, 2),
                 chunk=500, max_chunks=80):
        self.c = cell
        self.amp = float(amp)
        self.rot_amp = float(rot_amp) if rot_amp else self.amp
        self.curv_amp = float(curv_amp) if curv_amp else self.amp
        self.modes = tuple(modes)
        cell.chunk, cell.max_chunks = chunk, max_chunks
        self.report = {}
        self.curv_moment_rows = None        # curvature_moment's probes, per field

    def strain(self):
        c, dim, a = self.c, self.c.dim, self.amp
        s0 = c.sigma0
        C = np.zeros((dim, dim, dim, dim))
        slide, conv = [], True
        for (k, l), H in unit_gradients(dim):
            sp, okp, fp = c.probe_strain(H, a)
            sm, okm, fm = c.probe_strain(H, -a)
            ds = (sp - sm) / (2 * a)
            W = 0.5 * (H - H.T)
            ds = ds - (W @ s0 - s0 @ W)          # the rotation of the prestress
            ds = 0.5 * (ds + ds.T)
            C[:, :, k, l] = C[:, :, l, k] = ds[:dim, :dim]
            slide += [fp, fm]
            conv = conv and okp and okm
        lam, G, res = fit_isotropic_elastic(C, dim)
        self.C = C
        self.report.update(lambda_=lam, G=G, iso_residual_elastic=res,
                           sliding_strain=max(x[0] for x in slide),
                           changed_strain=max(x[1] for x in slide), converged_strain=conv)
        return lam, G, res

    def rotation(self):
        c, dim, a = self.c, self.c.dim, self.rot_amp
        V = c.volume()
        axes = [2] if dim == 2 else [0, 1, 2]
        K = np.zeros((3, 3))
        slide, conv = [], True
        for ax in axes:
            e = np.zeros(3)
            e[ax] = 1.0
            fld = (lambda x, e=e: np.tile(e, (len(x), 1)))
            tp, _, okp, fp = c.probe_rotation(fld, a)
            tm, _, okm, fm = c.probe_rotation(fld, -a)
            K[:, ax] = (tp.sum(axis=0) - tm.sum(axis=0)) / (2 * a * V)
            slide += [fp, fm]
            conv = conv and okp and okm
        Ks = K[np.ix_(axes, axes)]
        kappa = -np.trace(Ks) / (2.0 * len(axes))
        res = float(np.linalg.norm(Ks + 2 * kappa * np.eye(len(axes))) / np.linalg.norm(Ks))
        self.report.update(kappa=kappa, iso_residual_kappa=res,
                           sliding_rotation=max(x[0] for x in slide),
                           changed_rotation=max(x[1] for x in slide), converged_rotation=conv)
        return kappa

    def curvature_fields(self):
        """The probe fields phi = a e f(k.(x - lo)): (key, mode m, k, e) with k = 2 pi m times
        the reciprocal vector of cell vector d, key = (polarisation, d, i): e transverse
        (e_z in 2d; two in 3d) or, in 3d, longitudinal (e = k / |k|)."""
        lo, h = self.c.box()
        out = []
        for d in range(self.c.dim):
            for m in self.modes:
                kvec = 2 * math.pi * m * np.linalg.inv(h)[d, :]
                if self.c.dim == 2:
                    pols = [("transverse", np.array([0.0, 0.0, 1.0]))]
                else:
                    khat = kvec / np.linalg.norm(kvec)
                    e1 = np.cross(khat, np.eye(3)[(d + 1) % 3])
                    e1 /= np.linalg.norm(e1)
                    pols = [("transverse", e1), ("transverse", np.cross(khat, e1)),
                            ("longitudinal", khat)]
                for i, (name, e) in enumerate(pols):
                    out.append(((name, d, i), m, kvec, e))
        return lo, out

    def _probe_T(self, probe, kvec, e, f, lo):
        """T = -2 sum_i tau_i.e f(k.x_i) / (a V) from probe(field, +-a) (half difference)."""
        a, V = self.curv_amp, self.c.volume()

        def fld(x):
            return np.outer(f((x - lo) @ kvec), e)
        rp, rm = probe(fld, a), probe(fld, -a)
        proj = ((rp[0] - rm[0]) @ e) @ f((rp[1] - lo) @ kvec) / (2 * a)
        return -proj / (0.5 * V), fld, (rp, rm)

    def curvature_moment(self):
        """The curvature moduli of the moment springs (written to the file): for every probe
        field, T of the moment springs alone (Cell.probe_moment) for f = sin and f = cos; their
        mean is T(k) = (2/V) sum_c w_c (1 - cos k.l_c) whatever the phases of the contacts,
        so T / k^2 = B + C k^2 + O(k^4), B from the two modes, then averaged over the
        directions (and the transverse polarisations); B = beta (transverse) and
        alpha + beta + gamma (longitudinal, 3d).  Checked against the contact sums: the same T
        (Cell.moment_sum_T, to round-off) and the uniform-curvature modulus
        (Cell.curvature_modulus_sum, to O(k^4))."""
        c = self.c
        lo, fields = self.curvature_fields()
        if not c.contact.moment_springs(c.dim):
            out = {name: dict(B=0.0, B_uniform=0.0, max_rel_T_sum=0.0)
                   for name in {f[0][0] for f in fields}}
            self.curv_moment, self.curv_moment_rows = out, {}
            self.report.update(curvature_moment=out, sliding_moment=0.0)
            return out
        rows, slide, worst = {}, [], 0.0
        for key, m, kvec, e in fields:
            row = rows.setdefault(key, {})
            k2 = float(kvec @ kvec)
            rec = dict(k2=k2)
            for fname, f in (("sin", np.sin), ("cos", np.cos)):
                T, fld, probes = self._probe_T(c.probe_moment, kvec, e, f, lo)
                Ts = c.moment_sum_T(fld)
                worst = max(worst, abs(T - Ts) / abs(Ts))
                rec[fname], rec[fname + "_contacts"] = T, Ts
                slide += [probes[0][2], probes[1][2]]
            rec["uniform"] = c.curvature_modulus_sum(kvec / math.sqrt(k2), e)
            row[m] = rec
        m1, m2 = self.modes[0], self.modes[-1]

        def fit(row):
            y = {m: 0.5 * (row[m]["sin"] + row[m]["cos"]) / row[m]["k2"] for m in (m1, m2)}
            x1, x2 = row[m1]["k2"], row[m2]["k2"]
            return (y[m1] * x2 - y[m2] * x1) / (x2 - x1)
        out = {}
        for name in sorted({k[0] for k in rows}):
            keys = [k for k in rows if k[0] == name]
            B = [fit(rows[k]) for k in keys]
            out[name] = dict(
                B=float(np.mean(B)),
                B_uniform=float(np.mean([rows[k][m1]["uniform"] for k in keys])),
                direction_spread=float(np.std(B) / abs(np.mean(B))), max_rel_T_sum=worst,
                probes={"%s %d %d" % k: {str(m): v for m, v in rows[k].items()} for k in keys})
        self.curv_moment, self.curv_moment_rows = out, rows
        self.report.update(curvature_moment=out, sliding_moment=max(slide))
        return out

    def curvature_dispersion(self):
        """The k^2 term of the other springs: the held-rotation probes of the full contact law
        with the translations relaxed (Cell.probe_rotation, f = sin), less the moment springs'
        T of the same field (curvature_moment, which must have run); T0 + B k^2 from the two
        modes, averaged as there.  Reported (the dispersion correction), not written: see the
        doc."""
        c = self.c
        if self.curv_moment_rows is None:
            self.curvature_moment()
        lo, fields = self.curvature_fields()
        rows, slide, conv = {}, [], True
        for key, m, kvec, e in fields:
            T, _, probes = self._probe_T(c.probe_rotation, kvec, e, np.sin, lo)
            mom = self.curv_moment_rows[key][m]["sin"] if self.curv_moment_rows else 0.0
            rows.setdefault(key, {})[m] = dict(k2=float(kvec @ kvec), T=T, T_moment=mom)
            slide += [probes[0][3], probes[1][3]]
            conv = conv and probes[0][2] and probes[1][2]
        m1, m2 = self.modes[0], self.modes[-1]
        out = {}
        for name in sorted({k[0] for k in rows}):
            keys = [k for k in rows if k[0] == name]
            fits = []
            for k in keys:
                r1, r2 = rows[k][m1], rows[k][m2]
                full = (r2["T"] - r1["T"]) / (r2["k2"] - r1["k2"])
                mom = (r2["T_moment"] - r1["T_moment"]) / (r2["k2"] - r1["k2"])
                fits.append((full - mom, r1["T"] - full * r1["k2"], full))
            fits = np.array(fits)
            out[name] = dict(B=float(fits[:, 0].mean()), T0=float(fits[:, 1].mean()),
                             B_full=float(fits[:, 2].mean()),
                             probes={"%s %d %d" % k: {str(m): v for m, v in rows[k].items()}
                                     for k in keys})
        self.curv_dispersion = out
        self.report.update(curvature_dispersion=out, sliding_curvature=max(x[0] for x in slide),
                           changed_curvature=max(x[1] for x in slide), converged_curvature=conv)
        return out

    def run(self):
        c = self.c
        lam, G, _ = self.strain()
        kappa = self.rotation()
        mom = self.curvature_moment()
        disp = self.curvature_dispersion()
        mu = G - 0.5 * kappa
        rho, j, rho_bb = c.inertia()
        const = {"lambda": lam, "mu": mu, "kappa": kappa, "rho": rho, "j": j}
        beta = mom["transverse"]["B"]
        apg = mom["longitudinal"]["B"] - beta if c.dim == 3 else 0.0
        alpha, gamma = split_alpha_gamma(apg, beta) if c.dim == 3 else (0.0, 0.0)
        const.update(alpha=alpha, beta=beta, gamma=gamma)
        self.report.update(alpha_plus_gamma=apg, beta_uniform=mom["transverse"]["B_uniform"],
                           beta_dispersion=disp["transverse"]["B"],
                           max_rel_T_sum=max(v["max_rel_T_sum"] for v in mom.values()))
        if c.dim == 3:
            self.report.update(abg_uniform=mom["longitudinal"]["B_uniform"],
                               abg_dispersion=disp["longitudinal"]["B"])
        self.const = const
        r = self.report
        r.update(constants=const, p=c.p_meas, sigma0=c.sigma0.tolist(), n=c.natoms(),
                 volume=c.volume(), ncontacts=c.ncontacts, mobilised0=c.mobilised0,
                 near_limit0=c.near_limit0,
                 fmax0=c.fmax0, tmax0=c.tmax0, steps=c.nsteps, origin=c.origin,
                 C=self.C.tolist(), G=G, rho_without_rattlers=rho_bb,
                 rattler_fraction=float(np.mean(c.rattlers)),
                 kappa_eff_curvature_predicted=kappa * (2 * mu + kappa) / (mu + kappa))
        return const


# --------------------------------------------------------------------------------------
# many packings, output
# --------------------------------------------------------------------------------------


def split_alpha_gamma(apg, beta):
    """alpha and gamma from their sum (bulk fields determine alpha + gamma only, see the
    doc): gamma = 0, unless that leaves 3 alpha + beta + gamma <= 0 (rolling without twisting
    in 3d); then gamma is the middle of the interval where the energy is positive definite,
    -beta < gamma < (3 (alpha + gamma) + beta) / 2, which is not empty when beta > 0 and
    alpha + beta + gamma > 0."""
    gamma = 0.0 if 3.0 * apg + beta > 0.0 else 0.25 * (3.0 * apg - beta)
    return apg - gamma, gamma


REPORTED = ("lambda", "mu", "kappa", "alpha", "beta", "gamma", "rho", "j")


def summarise(results):
    """results: list of (size, seed, report) -> per size and constant: median, min, max,
    relative spread (max - min) / |median|."""
    out = {}
    for size in sorted(set(r[0] for r in results)):
        rows = [r[2] for r in results if r[0] == size]
        s = {}
        extra = ("G", "alpha_plus_gamma", "beta_uniform", "beta_dispersion") + (
            ("abg_uniform", "abg_dispersion") if "abg_uniform" in rows[0] else ())
        for k in REPORTED + extra:
            v = np.array([(row["constants"][k] if k in row["constants"] else row[k]) for row in rows])
            med = float(np.median(v))
            s[k] = dict(median=med, min=float(v.min()), max=float(v.max()),
                        rel_spread=float((v.max() - v.min()) / abs(med)) if med else 0.0,
                        values=v.tolist())
        for k in ("iso_residual_elastic", "iso_residual_kappa", "sliding_strain",
                  "sliding_rotation", "sliding_curvature", "changed_strain", "changed_rotation",
                  "changed_curvature", "sliding_moment", "max_rel_T_sum", "mobilised0",
                  "near_limit0", "rattler_fraction",
                  "rho_without_rattlers", "p", "n"):
            v = np.array([row[k] for row in rows], float)
            s[k] = dict(median=float(np.median(v)), min=float(v.min()), max=float(v.max()))
        out[str(size)] = s
    return out


def positive_definite(c, dim):
    """The conditions of libdemfem's demfem_material_check; '' or the violated ones."""
    bad = []
    if dim == 3:
        conds = [("3 lambda + 2 mu + kappa > 0", 3 * c["lambda"] + 2 * c["mu"] + c["kappa"]),
                 ("3 alpha + beta + gamma > 0", 3 * c["alpha"] + c["beta"] + c["gamma"]),
                 ("beta + gamma > 0", c["beta"] + c["gamma"]), ("beta - gamma > 0",
                                                                c["beta"] - c["gamma"])]
    else:
        conds = [("lambda + mu + kappa/2 > 0", c["lambda"] + c["mu"] + 0.5 * c["kappa"]),
                 ("beta > 0", c["beta"])]
    conds += [("2 mu + kappa > 0", 2 * c["mu"] + c["kappa"]), ("kappa > 0", c["kappa"])]
    for name, v in conds:
        if not v > 0:
            bad.append("%s: %.6g" % (name, v))
    return "; ".join(bad)


def write_material(path, const, meta):
    lines = ["# DEMFEM micropolar material (key value lines; '#' starts a comment)",
             "# written by src/DEMFEM/tools/demfem_calibrate_packing.py on %s" %
             datetime.datetime.utcnow().strftime("%Y-%m-%d %H:%M UTC")]
    for m in meta:
        if not m.startswith("units "):
            lines.append("# " + m)
    lines += ["# conventions (doc/src/demfem_formulation.rst, section 2):",
              "#   eps_kl = u_l,k + e_lkm phi_m, kap_kl = phi_k,l,",
              "#   sig_kl = lambda eps_mm d_kl + (mu+kappa) eps_kl + mu eps_lk,",
              "#   m_kl = alpha kap_mm d_kl + beta kap_kl + gamma kap_lk",
              "# tangent constants of the prestressed packing (doc/src/demfem_calibrate_packing.rst)"]
    lines.append("units %s" % meta_units(meta))
    for k in KEYS:
        lines.append("%s %.10g" % (k, const[k]))
    text = "\n".join(lines) + "\n"
    if path:
        with open(path, "w") as fh:
            fh.write(text)
    return text


def meta_units(meta):
    for m in meta:
        if m.startswith("units "):
            return m.split()[1]
    return "lj"


NO_MOMENT_SPRINGS = (
    "demfem_calibrate_packing.py: error: the contact law has no %s resistance, so beta cannot be "
    "calibrated: the curvature moduli are the stiffness of the springs on the relative rotation "
    "of the particles, and without them a packing resists a rotation gradient only through the "
    "tangential springs, whose k^2 term is negative (a dispersion, not a modulus; see "
    "doc/src/demfem_calibrate_packing.rst).  fix demfem needs beta > 0.  Calibrate with the "
    "rolling resistance of your DEM simulation (--kr KR --mur MUR%s); a packing without it has "
    "rolling mechanisms and is no micropolar solid.\n")


def calibrate_cell(args, size, seed):
    contact = Contact(args.normal, args.kn, args.kt, args.mu, args.tangential, args.kr,
                      args.mur, args.ktw, args.mutw)
    cell = Cell(args.dim, contact, args.shape, args.units, args.verbose, args.ftol, args.ptol,
                seed)
    try:
        if args.data or args.restart:
            cell.read(args.data or args.restart, "data" if args.data else "restart",
                      args.density_set)
        else:
            cell.build(size, args.p0, args.dmin, args.dmax, args.density)
        msgs = cell.check_base(args.p0)
        if msgs:
            raise PackingError("packing %s: %s" % (cell.origin, "; ".join(msgs)))
        cal = Calibration(cell, args.amp, args.rot_amp, args.curv_amp, args.modes)
        cal.run()
        rep = cal.report
        rep["lammps_version"] = cell.lammps_version
        return rep
    finally:
        cell.close()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dim", type=int, default=2, choices=(2, 3))
    src = ap.add_mutually_exclusive_group()
    src.add_argument("--data", default=None, help="read the packing from a LAMMPS data file")
    src.add_argument("--restart", default=None, help="read the packing from a LAMMPS restart file")
    ap.add_argument("--n", type=int, nargs="+", default=[400],
                    help="particle counts of the built cells (one or more cell sizes)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1], help="packing seeds")
    ap.add_argument("--p0", type=float, default=None, help="target (built) / expected (read) "
                    "virial pressure")
    ap.add_argument("--dmin", type=float, default=0.8)
    ap.add_argument("--dmax", type=float, default=1.2)
    ap.add_argument("--density", type=float, default=1.0, help="particle density (built cells)")
    ap.add_argument("--density-set", type=float, default=None,
                    help="reset the particle density of a read packing")
    ap.add_argument("--shape", choices=("disc", "sphere"), default=None)
    ap.add_argument("--normal", default="hooke", choices=("hooke", "hertz"))
    ap.add_argument("--tangential", default="linear_history", choices=("linear_history", "mindlin"))
    ap.add_argument("--kn", type=float, default=1.0e5)
    ap.add_argument("--kt", type=float, default=None, help="default 0.8 kn")
    ap.add_argument("--mu", type=float, default=0.5, help="Coulomb friction coefficient")
    ap.add_argument("--kr", type=float, default=0.0, help="rolling stiffness (sds), 0 = none")
    ap.add_argument("--mur", type=float, default=0.0, help="rolling friction coefficient")
    ap.add_argument("--ktw", type=float, default=0.0, help="twisting stiffness (sds), 0 = none")
    ap.add_argument("--mutw", type=float, default=0.0, help="twisting friction coefficient")
    ap.add_argument("--amp", type=float, default=1.0e-7, help="probe amplitude (strain; "
                    "rotation and curvature probes too unless given)")
    ap.add_argument("--rot-amp", type=float, default=None, help="rotation probe amplitude")
    ap.add_argument("--curv-amp", type=float, default=None, help="curvature probe amplitude")
    ap.add_argument("--modes", type=int, nargs=2, default=[1, 2],
                    help="the two mode numbers m of the curvature probes (k = 2 pi m / L)")
    ap.add_argument("--ftol", type=float, default=1.0e-7, help="equilibrium: max force over "
                    "the mean contact force")
    ap.add_argument("--ptol", type=float, default=2.0e-3, help="relative pressure tolerance")
    ap.add_argument("--units", default="lj")
    ap.add_argument("--verbose", action="store_true")
    ap.add_argument("--out", default=None, help="material file to write")
    ap.add_argument("--json", default=None, help="JSON report to write")
    args = ap.parse_args(argv)
    if not (args.data or args.restart) and args.p0 is None:
        ap.error("--p0 is needed to build a packing")
    if not (args.kr > 0 or (args.dim == 3 and args.ktw > 0)):
        sys.stderr.write(NO_MOMENT_SPRINGS % (("rolling", "") if args.dim == 2 else
                                              ("rolling or twisting", ", --ktw KTW --mutw MUTW")))
        return 2
    try:
        results = []
        sizes = [0] if (args.data or args.restart) else args.n
        seeds = [0] if (args.data or args.restart) else args.seeds
        for size in sizes:
            for seed in seeds:
                rep = calibrate_cell(args, size, seed)
                results.append((size, seed, rep))
                sys.stderr.write("%d particles, seed %d: %s\n" % (rep["n"], seed, " ".join(
                    "%s=%.6g" % (k, rep["constants"][k]) for k in REPORTED)))
    except PackingError as exc:
        sys.stderr.write("demfem_calibrate_packing.py: error: %s\n" % exc)
        return 2
    summ = summarise(results)
    big = summ[str(max(sizes))]
    const = {k: big[k]["median"] for k in REPORTED}
    if args.dim == 3:     # the medians of the measured beta and alpha + gamma, then the split
        const["alpha"], const["gamma"] = split_alpha_gamma(big["alpha_plus_gamma"]["median"],
                                                           const["beta"])
    meta = ["command: demfem_calibrate_packing.py " + " ".join(argv if argv is not None
                                                              else sys.argv[1:]),
            "LAMMPS version %s" % results[0][2]["lammps_version"],
            "contact: %s" % Contact(args.normal, args.kn, args.kt, args.mu, args.tangential,
                                    args.kr, args.mur, args.ktw, args.mutw).describe(),
            "values: medians over %d packing(s) of the largest cell (%d particles)" %
            (len(seeds), big["n"]["median"])]
    for size, s in summ.items():
        meta.append("cell of %d particles: virial p median %.6g" % (s["n"]["median"],
                                                                   s["p"]["median"]))
        for k in REPORTED:
            meta.append("  %-6s median %.6g  min %.6g  max %.6g  spread %.3g" %
                        (k, s[k]["median"], s[k]["min"], s[k]["max"], s[k]["rel_spread"]))
        meta.append("  G = mu + kappa/2 (classical shear modulus) median %.6g  spread %.3g" %
                    (s["G"]["median"], s["G"]["rel_spread"]))
        meta.append("  beta: the moment springs' (written); their uniform-curvature contact sum "
                    "median %.6g; probe against contact sum max rel. %.2g" %
                    (s["beta_uniform"]["median"], s["max_rel_T_sum"]["max"]))
        meta.append("  dispersion correction (k^2 term of the other springs, not written): "
                    "transverse median %.6g  min %.6g  max %.6g%s" % (
                        s["beta_dispersion"]["median"], s["beta_dispersion"]["min"],
                        s["beta_dispersion"]["max"], "" if args.dim == 2 else
                        ", longitudinal median %.6g" % s["abg_dispersion"]["median"]))
        meta.append("  isotropy residual (elastic) median %.3g%s" %
                    (s["iso_residual_elastic"]["median"], "" if args.dim == 2 else
                     ", (kappa) %.3g" % s["iso_residual_kappa"]["median"]))
        meta.append("  contacts at a Coulomb limit (sliding or rolling): reference %.3g, after the "
                    "probes: strain %.3g, rotation %.3g, curvature %.3g (max over probes and seeds)"
                    % (s["mobilised0"]["median"], s["sliding_strain"]["max"],
                       s["sliding_rotation"]["max"], s["sliding_curvature"]["max"]))
        meta.append("  contacts within 1 %% of a Coulomb limit in the reference state %.3g"
                    % s["near_limit0"]["median"])
        meta.append("  contacts opened or closed by the probes: strain %.3g, rotation %.3g, "
                    "curvature %.3g (max)" % (s["changed_strain"]["max"],
                                               s["changed_rotation"]["max"],
                                               s["changed_curvature"]["max"]))
        meta.append("  rattlers (no contact) %.3g of the particles; rho without them %.6g" %
                    (s["rattler_fraction"]["median"], s["rho_without_rattlers"]["median"]))
    if args.dim == 3:
        meta.append("3d: bulk (periodic) fields determine beta and alpha + gamma = %.6g only; "
                    "written with gamma = %s" % (big["alpha_plus_gamma"]["median"],
                                                 "0" if const["gamma"] == 0.0 else
                                                 "%.6g (gamma = 0 is not positive definite)"
                                                 % const["gamma"]))
    pd = positive_definite(const, args.dim)
    if pd:
        meta.append("WARNING: not positive definite (%s): fix demfem will refuse this material" % pd)
        sys.stderr.write("demfem_calibrate_packing.py: warning: the constants are not positive "
                         "definite (%s)\n" % pd)
    meta.append("units %s" % args.units)
    text = write_material(args.out, const, meta)
    sys.stdout.write(text)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"constants": const, "summary": summ,
                       "cells": [{"size": s, "seed": sd, "report": r} for s, sd, r in results]},
                      fh, indent=1, default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())
