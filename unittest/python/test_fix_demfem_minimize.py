"""fix demfem under minimize (doc/src/demfem_formulation.rst, section 12; issue 4 "Minimisation").

What is minimized: thermo pe = sum_c w_c U_c (pair demfem/granular, weighted) + int (1-w) W dV
- F_ext.D (fix demfem, through fix_modify energy yes), over the free particle positions
(LAMMPS's minimizer DOFs) and the free nodal DOFs of the mesh (extra global DOFs); fit nodes and
ghosts are slaved (y = B x) and the generalized forces are B^T f_y.

Setup (the "band" case of examples/coupled-benchmark): a bonded 2d hexagonal block (d = 1,
12 rows, periodic in y, 0 <= X <= 30) coupled to an 18 x 6 Q4 mesh (12.25 .. 48.25) through the
overlap 20.25 .. 31 with a linear weight over 20.25 .. 28.25; the nodes under the free
particles (12.25 .. 18.25) are prescribed by the fit.  Uniaxial strain: roller (u_x = 0) on the
even-row particles at X = 0, u_y = 0 on the free mesh nodes of the faces y = ylo, yhi, a
traction t = (1, 0) on the far face.  The bonds are normal-only (kbn = 1e5, kbt = kbr = 0):
minimize relaxes positions only, with the spring histories as they are (velocities are zero),
so tangential and rolling springs would stay unloaded under minimize but not under dynamics.
The lattice is then a central-force (Cauchy) solid, lambda = mu_c = sqrt(3)/4 kbn
(doc/src/demfem_calibrate.rst with kt = 0); its micropolar kappa = beta = 0 are not positive
definite, so the mesh gets kappa = 0.1 mu_c, mu = mu_c - kappa/2, beta = 100: the same moduli
for every symmetric strain (W = lambda/2 tr^2 + (mu + kappa/2) eps:eps when phi follows the
macro-rotation), which leaves the homogeneous solution u_x = eps X, eps = t/(lambda+2mu+kappa),
phi = 0, unchanged.

Checks (numbers printed):
 1. minimize (cg, ftol 1e-8) against the same setup relaxed by damped dynamics (damp 25, 8000
    steps): all particle and nodal displacements; final force norm small; the energy
    decreases at every iteration with min_modify line backtrack, and with the default
    quadratic line search never rises by more than LAMMPS's EMACH = 1e-8 (which that line
    search accepts); no bond breaks.
 2. against the analytic homogeneous solution: the "full_w0" case (all particles ghosts with
    w = 0, so the continuum carries the whole energy) minimizes to u = eps X exactly (to the
    minimizer's tolerance); the "band" case matches in the interior up to the lattice's end
    offset and the linear blend's ghost forces (examples/coupled-benchmark), reported.
 3. the generalized forces are minus the gradient of the minimized energy: central finite
    differences of thermo pe (minimize 0 0 0 0 as the evaluator) for a fit particle, a free
    particle and a free node (ux, uy, phiz) in the blend, in a deformed, non-equilibrium state;
    the same in 3d (bonded simple-cubic block, H8 mesh, traction; all six nodal DOFs).
 4. 1 and 2 MPI ranks give the same minimum; so does a load 1200 times larger (strain 9e-3),
    under which the minimizer reneighbors, against damped dynamics too.
 5. errors: minimize without fix_modify energy yes, min_style fire / quickmin / hftn;
    fix_modify node on a prescribed node or with an unknown component; the warning for a
    min_modify dmax above a quarter of the skin (a trial step could break bonds).
"""

import os
import re
import tempfile
import unittest

import numpy as np

import demfem_testing as dt

try:
    from lammps import lammps, LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY
except ImportError:  # pragma: no cover
    lammps = None

KBN = 1.0e5
MU_C = np.sqrt(3.0) / 4.0 * KBN        # central-force hex lattice: lambda = mu = sqrt(3)/4 kn
KAPPA = 0.1 * MU_C
LAM, MU, BETA = MU_C, MU_C - 0.5 * KAPPA, 100.0
RHO = 0.90689968211710892              # disc mass pi/4 per cell sqrt(3)/2
TX = 1.0
EPS = TX / (LAM + 2.0 * MU + KAPPA)    # uniaxial strain
NN = 133                               # nodes of the 18 x 6 mesh (band)

INPUT = """
variable  mode   index min
variable  case   index band
variable  nsteps index 8000
units        lj
dimension    2
atom_style   sphere
atom_modify  map array
boundary     f p p
comm_modify  vel yes
newton       off
variable  r3   equal sqrt(3.0)
variable  ylo  equal -0.25*${{r3}}
variable  yhi  equal 6.0*${{r3}}-0.25*${{r3}}
lattice      hex 1.1547005383792515 origin 0.0 0.0 0.0
region       box block -1.0 50.0 ${{ylo}} ${{yhi}} -0.5 0.5 units box
create_box   1 box
region       parts block -0.1 30.1 INF INF INF INF units box
create_atoms 1 region parts
set          group all diameter 1.0
set          group all density/disc 1.0
fix          wprop all property/atom d_wdem ghost yes
pair_style   demfem/granular bond/tol 1e-6 weight wdem
pair_coeff   * * hooke {kbn} 0.0 tangential linear_history {kbn} 0.0 0.0 bond {kbn} 0.0 0.0 0.0 0.0
neighbor     0.3 bin
neigh_modify delay 0 every 1 check yes
timestep     5e-4
region       roller block INF 0.25 INF INF INF INF units box
group        roller region roller
region       yb1 block 20.0 INF INF $(v_ylo+0.01) INF INF units box
region       yb2 block 20.0 INF $(v_yhi-0.01) INF INF INF units box
region       ybc union 2 yb1 yb2
variable     mat string "material lambda {lam:.17g} mu {mu:.17g} kappa {kappa:.17g} beta {beta:.17g} rho {rho:.17g} j 0.125"
if "${{case}} == band" then &
  "region overlap block 20.25 31.0 INF INF INF INF units box" &
  "fix cpl all demfem mesh box Q4 18 6 12.25 48.25 ${{ylo}} ${{yhi}} ${{mat}} overlap overlap weight linear 1 0 0 20.25 28.25 mass consistent inertia disc damp 25.0 traction xhi {tx} 0.0 bc ybc disp NULL 0.0" &
  "fix roll roller setforce 0.0 NULL NULL" &
else &
  "region overlap block INF 31.0 INF INF INF INF units box" &
  "fix cpl all demfem mesh box Q4 24 6 0.0 48.25 ${{ylo}} ${{yhi}} ${{mat}} overlap overlap weight step 1 0 0 -1.0 0.0 mass consistent inertia disc damp 25.0 traction xhi {tx} 0.0 bc xlo disp 0.0 NULL bc ylo disp NULL 0.0 bc yhi disp NULL 0.0"
{energy}
fix          2d all enforce2d
compute      dsp all displace/atom
compute      pg all pair demfem/granular
thermo_style custom step ke pe fnorm f_cpl f_cpl[4] c_pg[2] c_pg[3]
thermo_modify format float %.17g norm no
"""

TAIL = """
thermo       {thermo}
min_modify   dmax 0.01
if "${{mode}} == min" then "minimize 0.0 1e-8 20000 100000" else "run ${{nsteps}}"
dump         d all custom 1 atoms.txt id x y c_dsp[1] c_dsp[2] f_cpl[1] f_cpl[6]
dump_modify  d format float %.17g
fix          nodes all ave/time 1 1 1 f_cpl[1] f_cpl[2] f_cpl[4] f_cpl[5] f_cpl[9] f_cpl[19] &
             mode vector file nodes.txt format " %.17g"
run          0
"""


def script(energy="fix_modify cpl energy yes", thermo=1, tx=TX):
    return (INPUT.format(kbn=KBN, lam=LAM, mu=MU, kappa=KAPPA, beta=BETA, rho=RHO, tx=tx,
                         energy=energy)
            + TAIL.format(thermo=thermo))


def read_nodes(path):
    rows = []
    with open(path) as fh:
        for line in fh:
            t = line.split()
            if len(t) == 7 and not line.startswith("#"):
                rows.append([float(v) for v in t[1:]])
    # X Y ux uy phiz role
    return np.array(rows)


def minimizer_stats(log):
    m = re.search(r"Force two-norm initial, final = (\S+) (\S+)", log)
    it = re.search(r"Iterations, force evaluations = (\d+) (\d+)", log)
    stop = re.search(r"Stopping criterion = (.*)", log)
    return float(m.group(1)), float(m.group(2)), int(it.group(1)), stop.group(1).strip()


def rel_l2(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


class Case:
    """One run: final particle and nodal displacements, thermo of the relaxation."""

    def __init__(self, mode, case="band", nprocs=1, thermo=1, tx=TX):
        self.r = dt.run_lammps(script(thermo=thermo, tx=tx), nprocs=nprocs,
                               args=("-var", "mode", mode, "-var", "case", case))
        fr = self.r.dump("atoms.txt")
        a = fr[max(fr)]
        # create_atoms numbers the atoms by subdomain, so IDs differ between 1 and 2 ranks:
        # order the sites by reference position instead
        X, Y = a["x"] - a["c_dsp[1]"], a["y"] - a["c_dsp[2]"]
        order = np.lexsort((np.round(Y, 6), np.round(X, 6)))
        self.atoms = {k: v[order] for k, v in a.items()}
        self.nodes = read_nodes(self.r.path("nodes.txt"))
        self.thermo = self.r.thermo[0]
        log = self.r.log
        self.stats = minimizer_stats(log) if mode == "min" else None
        self.energy = float(self.r.thermo[-1]["PotEng"][-1])
        self.nbuilds = int(re.findall(r"Neighbor list builds = (\d+)", log)[0])


def shared_displacements(c):
    """Particle displacements (ux, uy) of all 366 sites, and nodal (ux, uy) of all nodes."""
    a = c.atoms
    return np.concatenate([a["c_dsp[1]"], a["c_dsp[2]"], c.nodes[:, 2], c.nodes[:, 3]])


@unittest.skipIf(dt.skip_reason("demfem/granular") is not None,
                 str(dt.skip_reason("demfem/granular")))
class Minimize(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.mn = Case("min")
        cls.dy = Case("dyn", thermo=1000)

    def test_minimize_vs_damped_dynamics(self):
        mn, dy = self.mn, self.dy
        f0, f1, niter, stop = mn.stats
        self.assertEqual(stop, "force tolerance")
        # all 1074 bonds intact (a line-search trial step must not break any)
        self.assertEqual(int(mn.thermo["c_pg[3]"][-1]), 0)
        self.assertEqual(int(mn.thermo["c_pg[2]"][-1]), 1074)
        e = mn.thermo["PotEng"]
        # monotone decrease: LAMMPS's quadratic line search (min_linesearch.cpp) accepts a
        # step whose energy rises by less than EMACH = 1e-8 (absolute, its "machine accuracy
        # limit of energy changes"); nothing larger may appear
        de_it = np.diff(e)
        rise = float(np.max(de_it))
        nrise = int(np.sum(de_it > 0.0))
        self.assertLess(rise, 1e-8, "energy rose by %g" % rise)
        self.assertTrue(np.all(e[1:] >= e[-1] - 1e-8))
        d_part = rel_l2(np.concatenate([mn.atoms["c_dsp[1]"], mn.atoms["c_dsp[2]"]]),
                        np.concatenate([dy.atoms["c_dsp[1]"], dy.atoms["c_dsp[2]"]]))
        d_node = rel_l2(mn.nodes[:, 2:5], dy.nodes[:, 2:5])
        d_max = dt.rel_diff(shared_displacements(mn), shared_displacements(dy))
        de = abs(mn.energy - dy.energy) / abs(dy.energy)
        print("\n  minimize: %d iterations, stop '%s', force norm %.3e -> %.3e, energy %.15g;"
              " energy rose in %d of %d iterations, by at most %.2e (< EMACH 1e-8)"
              % (niter, stop, f0, f1, mn.energy, nrise, len(de_it), rise))
        ke = dy.thermo["KinEng"]
        print("  damped dynamics (damp 25, 8000 steps of 5e-4): energy %.15g, KE_end/KE_max "
              "%.2e" % (dy.energy, ke[-1] / np.max(ke)))
        print("  minimize vs damped: particles rel L2 %.2e, nodes rel L2 %.2e, max %.2e, "
              "energy %.2e" % (d_part, d_node, d_max, de))
        self.assertLess(f1, 1e-8)
        self.assertLess(d_part, 1e-6)
        self.assertLess(d_node, 1e-6)
        self.assertLess(d_max, 1e-6)
        self.assertLess(de, 1e-10)

    def test_monotone_with_backtracking(self):
        # min_modify line backtrack accepts only steps with a sufficient decrease: the
        # energy must fall at every iteration (it stops at the energy round-off, not at ftol)
        r = dt.run_lammps(script().replace("min_modify   dmax 0.01",
                                           "min_modify   dmax 0.01 line backtrack"),
                          args=("-var", "mode", "min"))
        e = r.thermo[0]["PotEng"]
        f0, f1, niter, stop = minimizer_stats(r.log)
        rises = int(np.sum(np.diff(e) > 0.0))
        print("\n  line backtrack: %d iterations, stop '%s', force norm %.2e -> %.2e, energy "
              "%.15g (quadratic: %.15g); energy rose in %d iterations"
              % (niter, stop, f0, f1, e[-1], self.mn.energy, rises))
        self.assertEqual(rises, 0)
        self.assertLess(abs(e[-1] - self.mn.energy), 1e-3 * abs(self.mn.energy))

    def test_large_load_reneighbor(self):
        # t = 1200: the far end moves 0.45 and the particles up to 0.28, more than half the
        # skin, so the minimizer reneighbors (atoms may change rank); strain 9e-3, in the
        # geometrically nonlinear range of the bonds (the same model in both relaxations)
        mn = Case("min", tx=1200.0)
        m2 = Case("min", tx=1200.0, nprocs=2) if dt.mpirun_cmd() else None
        dy = Case("dyn", tx=1200.0, thermo=1000)
        d = dt.rel_diff(shared_displacements(mn), shared_displacements(dy))
        de = abs(mn.energy - dy.energy) / abs(dy.energy)
        umax = float(np.max(np.abs(mn.atoms["c_dsp[1]"])))
        print("\n  t = 1200: %d iterations, force norm %.2e -> %.2e, %d neighbor list builds, "
              "largest particle displacement %.3f; minimize vs damped: displacements %.2e (max), "
              "energy %.2e" % (mn.stats[2], mn.stats[0], mn.stats[1], mn.nbuilds, umax, d, de),
              end="")
        self.assertEqual(mn.stats[3], "force tolerance")
        self.assertGreaterEqual(mn.nbuilds, 1)
        self.assertEqual(int(mn.thermo["c_pg[3]"][-1]), 0)
        self.assertLess(d, 1e-9)
        self.assertLess(de, 1e-12)
        if m2 is not None:
            d2 = dt.rel_diff(shared_displacements(m2), shared_displacements(mn))
            print("; 2 ranks vs 1: %d iterations, displacements %.2e, energy %.2e"
                  % (m2.stats[2], d2, abs(m2.energy - mn.energy) / abs(mn.energy)), end="")
            self.assertGreaterEqual(m2.nbuilds, 1)
            self.assertLess(d2, 1e-9)
        print()

    def test_band_vs_analytic(self):
        a = self.mn.atoms
        X = a["x"] - a["c_dsp[1]"]
        ux = a["c_dsp[1]"]
        inner = (X >= 6.0) & (X <= 20.0)
        slope, icpt = dt.linfit(X[inner], ux[inner])
        offset = icpt / EPS
        n = self.mn.nodes
        cont = n[:, 0] > 30.0
        uc = n[cont, 2]
        an = EPS * n[cont, 0]
        raw = rel_l2(uc, an)
        off_c = np.mean(uc - an)
        after = rel_l2(uc - off_c, an)
        print("\n  band vs analytic (eps = %.6e): particle interior strain (6 <= X <= 20) "
              "%.3e relative, end offset %.3f d; continuum nodes x > 30: rel L2 %.2e, "
              "%.2e after removing the mean offset; phi max %.1e"
              % (EPS, slope / EPS - 1.0, offset, raw, after, np.max(np.abs(n[:, 4]))))
        self.assertLess(abs(slope / EPS - 1.0), 5e-3)
        self.assertLess(after, 1e-3)

    def test_full_w0_vs_analytic(self):
        c = Case("min", case="full_w0")
        n = c.nodes
        d_nodes = rel_l2(n[:, 2], EPS * n[:, 0])
        uy = float(np.max(np.abs(n[:, 3])) / (EPS * 48.25))
        a = c.atoms
        X = a["x"] - a["c_dsp[1]"]
        d_ghost = rel_l2(a["c_dsp[1]"], EPS * X)
        f0, f1, niter, stop = c.stats
        print("\n  full overlap, w = 0: %d iterations, force norm %.2e; nodes vs u = eps X: "
              "rel L2 %.2e (uy %.1e), ghosts %.2e" % (niter, f1, d_nodes, uy, d_ghost))
        self.assertLess(d_nodes, 1e-7)
        self.assertLess(d_ghost, 1e-7)
        self.assertLess(uy, 1e-7)

    def test_two_ranks(self):
        if dt.mpirun_cmd() is None:
            self.skipTest("no mpirun")
        c2 = Case("min", nprocs=2)
        d = dt.rel_diff(shared_displacements(c2), shared_displacements(self.mn))
        dn = rel_l2(c2.nodes[:, 2:5], self.mn.nodes[:, 2:5])
        de = abs(c2.energy - self.mn.energy) / abs(self.mn.energy)
        print("\n  2 ranks vs 1: %d vs %d iterations, displacements max %.2e, nodes rel L2 "
              "%.2e, energy %.2e" % (c2.stats[2], self.mn.stats[2], d, dn, de))
        self.assertEqual(c2.stats[3], "force tolerance")
        self.assertLess(d, 1e-7)
        self.assertLess(de, 1e-11)


def lammps_instance(workdir):
    lmp = lammps(cmdargs=["-log", os.path.join(workdir, "log.lammps"), "-screen", "none",
                          "-nocite"])
    pre = dt.preload_plugin()
    if pre:
        lmp.command("plugin load %s" % pre)
    return lmp


# 3d: a bonded simple-cubic block (normal-only bonds) in an H8 mesh, all six nodal DOFs
INPUT_3D = """
units        lj
atom_style   sphere
atom_modify  map array
boundary     f f f
comm_modify  vel yes
lattice      sc 1.0 origin 0 0 0
region       box block -1 12 -1 5 -1 5 units box
create_box   1 box
region       parts block -0.1 7.9 -0.1 3.9 -0.1 3.9 units box
create_atoms 1 region parts
set          group all diameter 1.0
set          group all density 1.0
fix          wprop all property/atom d_wdem ghost yes
pair_style   demfem/granular bond/tol 1e-6 weight wdem
pair_coeff   * * hooke 1000.0 0.0 tangential linear_history 1000.0 0.0 0.0 bond 1000.0 0.0 0.0 0.0 0.0
region       overlap block 5.75 8.25 INF INF INF INF units box
fix          cpl all demfem mesh box H8 4 2 2 2.0 10.0 -0.5 3.5 -0.5 3.5 &
             material lambda 300.0 mu 250.0 kappa 100.0 alpha 10.0 beta 40.0 gamma 20.0 rho 1.0 j 0.1 &
             overlap overlap weight linear 1 0 0 5.75 8.25 traction xhi 2.0 1.0 0.5
fix_modify   cpl energy yes
thermo_style custom step pe
thermo_modify format float %.17g norm no
"""


@unittest.skipIf(lammps is None, "lammps Python module not found")
@unittest.skipIf(dt.skip_reason("demfem/granular") is not None,
                 str(dt.skip_reason("demfem/granular")))
class Gradient(unittest.TestCase):
    """-dPi/dx by central differences of the minimized energy vs the generalized forces."""

    def fd_check(self, head, affine, comps, blend, nn):
        d = tempfile.mkdtemp(prefix="demfem_minfd_")
        lmp = lammps_instance(d)
        dim = 3 if len(comps) == 6 else 2
        try:
            lmp.commands_string(head.replace("&\n", " "))
            # a deformed, non-equilibrium state: affine field with a microrotation that is not
            # the macro-rotation, plus a random perturbation of the particles (after the bonds
            # formed at the first run)
            lmp.commands_string("run 0\nfix_modify cpl affine %s\n"
                                "displace_atoms all random 0.002 0.002 %s 4711 units box\n"
                                % (affine, "0.002" if dim == 3 else "0"))

            def energy():
                lmp.command("minimize 0 0 0 0")
                return lmp.get_thermo("pe")

            energy()
            n = lmp.extract_global("nlocal")
            f = lmp.numpy.extract_atom("f")[:n].copy()
            tag = lmp.numpy.extract_atom("id")[:n].copy()
            x = lmp.numpy.extract_atom("x")
            role = lmp.numpy.extract_fix("cpl", 1, 2)[:, 0].copy()
            worst = 0.0
            h = 1e-6
            for want, name in ((1, "fit"), (0, "free")):
                idx = [i for i in range(len(tag)) if role[i] == want and x[i, 0] > 1.0]
                i = idx[len(idx) // 2]
                t = int(tag[i])
                for k in range(dim):
                    x0 = float(x[i, k])
                    e = []
                    for sg in (1.0, -1.0):
                        lmp.command("set atom %d %s %.17g" % (t, "xyz"[k], x0 + sg * h))
                        e.append(energy())
                    lmp.command("set atom %d %s %.17g" % (t, "xyz"[k], x0))
                    fd = -(e[0] - e[1]) / (2.0 * h)
                    rel = abs(fd - f[i, k]) / abs(f[i, k])
                    worst = max(worst, rel)
                    print("\n  %dd %s particle %d %s: generalized force %.10e, -dPi/dx %.10e, "
                          "rel %.1e" % (dim, name, t, "xyz"[k], f[i, k], fd, rel), end="")
            energy()
            nodes = [[lmp.extract_fix("cpl", LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY, a, c)
                      for c in range(22)] for a in range(nn)]
            nodes = np.array(nodes)
            # columns: value (u: 3 + k, phi: 6 + k), generalized force (15 + k, moment 19 + k)
            ucol = {"ux": 3, "uy": 4, "uz": 5, "phix": 6, "phiy": 7, "phiz": 8}
            fcol = {"ux": 15, "uy": 16, "uz": 17, "phix": 19, "phiy": 20, "phiz": 21}
            # the free node in the blend whose smallest generalized force component is largest
            cand = [j for j in range(len(nodes)) if nodes[j, 18] == 0 and blend(nodes[j, 0])]
            a = max(cand, key=lambda j: min(abs(nodes[j, fcol[c]]) for c in comps))
            for comp in comps:
                val, F = nodes[a, ucol[comp]], nodes[a, fcol[comp]]
                e = []
                for sg in (1.0, -1.0):
                    lmp.command("fix_modify cpl node %d %s %.17g" % (a, comp, val + sg * h))
                    e.append(energy())
                lmp.command("fix_modify cpl node %d %s %.17g" % (a, comp, val))
                fd = -(e[0] - e[1]) / (2.0 * h)
                rel = abs(fd - F) / abs(F)
                worst = max(worst, rel)
                print("\n  %dd free node %d (X = %.2f) %s: generalized force %.10e, -dPi/dD "
                      "%.10e, rel %.1e" % (dim, a, nodes[a, 0], comp, F, fd, rel), end="")
            print("\n  worst relative difference %.1e" % worst)
            self.assertLess(worst, 1e-6)
        finally:
            lmp.close()

    def test_finite_differences(self):
        head = INPUT.format(kbn=KBN, lam=LAM, mu=MU, kappa=KAPPA, beta=BETA, rho=RHO, tx=TX,
                            energy="fix_modify cpl energy yes")
        self.fd_check(head, "1e-3 2e-4 -3e-4 -5e-4 0 0 1e-3", ("ux", "uy", "phiz"),
                      lambda X: 22.0 < X < 28.0, NN)

    def test_finite_differences_3d(self):
        self.fd_check(INPUT_3D, "1e-3 2e-4 -1e-4 -3e-4 -5e-4 2e-4 1e-4 3e-4 4e-4 0 0 0 "
                      "1e-3 -2e-3 5e-4", ("ux", "uy", "uz", "phix", "phiy", "phiz"),
                      lambda X: 5.9 < X < 8.1, 45)


@unittest.skipIf(lammps is None, "lammps Python module not found")
@unittest.skipIf(dt.skip_reason("demfem/granular") is not None,
                 str(dt.skip_reason("demfem/granular")))
class Errors(unittest.TestCase):
    def run_error(self, energy="fix_modify cpl energy yes", extra=""):
        d = tempfile.mkdtemp(prefix="demfem_minerr_")
        lmp = lammps_instance(d)
        msg = None
        try:
            lmp.commands_string(INPUT.format(kbn=KBN, lam=LAM, mu=MU, kappa=KAPPA, beta=BETA,
                                             rho=RHO, tx=TX, energy=energy).replace("&\n", " "))
            for line in extra.strip().splitlines():
                lmp.command(line)
        except Exception as e:  # LAMMPS raises with the error message
            msg = str(e)
        finally:
            lmp.close()
        with open(os.path.join(d, "log.lammps")) as fh:
            lines = fh.read().splitlines()
        self.warnings = [l for l in lines if l.startswith("WARNING")]
        return msg, [l for l in lines if l.startswith("ERROR")]

    def expect(self, words, **kw):
        msg, errors = self.run_error(**kw)
        self.assertIsNotNone(msg, "no error raised")
        self.assertTrue(errors, "no ERROR line in the log")
        for w in words:
            self.assertTrue(any(re.search(w, e) for e in errors), (w, errors))
        print("\n  -> %s" % errors[0][:200], end="")

    def test_control(self):
        msg, errors = self.run_error(extra="minimize 0.0 1e-6 10 100")
        self.assertIsNone(msg, msg)
        self.assertFalse(errors)

    def test_no_fix_modify_energy(self):
        self.expect([r"minimize needs 'fix_modify cpl energy yes'"], energy="",
                    extra="minimize 0.0 1e-6 10 100")

    def test_min_style_fire(self):
        self.expect([r"min_style fire is not supported; use min_style cg or sd"],
                    extra="min_style fire\nminimize 0.0 1e-6 10 100")

    def test_min_style_quickmin(self):
        self.expect([r"min_style quickmin is not supported"],
                    extra="min_style quickmin\nminimize 0.0 1e-6 10 100")

    def test_min_style_hftn(self):
        self.expect([r"min_style hftn is not supported"],
                    extra="min_style hftn\nminimize 0.0 1e-6 10 100")

    def test_dmax_warning(self):
        # the default dmax 0.1 is more than a quarter of the skin 0.3: a warning
        msg, errors = self.run_error(extra="minimize 0.0 1e-6 0 0")
        self.assertIsNone(msg, msg)
        warn = [l for l in self.warnings
                if l.startswith("WARNING: Fix demfem: min_modify dmax 0.1 exceeds")]
        self.assertTrue(warn, self.warnings)
        print("\n  -> %s" % warn[0][:200], end="")

    def test_moving_particles_warning(self):
        # after dynamics the particles move: a warning naming fix_modify vaffine, which then
        # zeroes particle and nodal velocities together (no warning)
        msg, errors = self.run_error(extra="run 50\nminimize 0.0 1e-6 0 0")
        self.assertIsNone(msg, msg)
        warn = [l for l in self.warnings if "particles of group all move" in l]
        self.assertTrue(warn and "fix_modify cpl vaffine 0 0 0 0 0 0" in warn[0], self.warnings)
        print("\n  -> %s" % warn[0][:220], end="")
        msg, errors = self.run_error(extra="run 50\nfix_modify cpl vaffine 0 0 0 0 0 0\n"
                                     "minimize 0.0 1e-6 0 0")
        self.assertIsNone(msg, msg)
        self.assertFalse([l for l in self.warnings if "move" in l], self.warnings)

    def test_node_prescribed(self):
        # node 0 (X = 12.25) lies under the free particles: prescribed by the fit
        self.expect([r"fix_modify cpl node: node 0 is prescribed by the particle fit"],
                    extra="run 0\nfix_modify cpl node 0 ux 1e-3")

    def test_node_held(self):
        # node 18 (X = 48.25, the bottom row) is in region ybc, whose bc holds uy
        self.expect([r"fix_modify cpl node: uy of node 18 is held by a bc"],
                    extra="run 0\nfix_modify cpl node 18 uy 1e-3")

    def test_node_component(self):
        self.expect([r"fix_modify cpl node: unknown component uz \(ux, uy or phiz\)"],
                    extra="run 0\nfix_modify cpl node 60 uz 1e-3")


if __name__ == "__main__":
    unittest.main(verbosity=2)
