"""fix demfem ... mesh gmsh FILE on several ranks: rank 0 alone reads the file, keeps the mesh
and at the first run sends each rank its piece, with the file's physical groups restricted to
it (doc/src/fix_demfem.rst, "Gmsh meshes"; issue 9).

1. Rank 0 alone reads it: 2 ranks started by mpirun in two working directories (MPMD,
   ``-wdir``), the Gmsh file only in rank 0's.  A rank that opened the file itself would fail
   to (when every rank read the file, this run hung: rank 1 waited in its error->all while
   rank 0 went on; the 120 s timeout ends it).  The run must give what the same input gives on 1 rank: the fix's mesh summary line in
   the log, its 13 global outputs over 200 steps of a dynamic run (with a traction on a
   physical line, a material on a physical surface and a bc on a physical point of the file),
   and the nodal displacements and rotations of the last dump_mesh file, to round-off (1e-10
   of each quantity's scale; the measured differences are printed).
2. A bad file (missing, truncated, an inverted element) gives on 2 ranks the same ERROR line,
   in the output and in log.lammps, as on 1 rank, printed once, without an MPI abort.
"""

import os
import shutil
import subprocess
import tempfile
import unittest

import numpy as np

import demfem_testing as dt

NX, NY = 5, 4
X0, X1, Y0, Y1 = 4.0, 14.0, -0.5, 6.5


def q4_msh():
    """MSH 2.2 text: NX x NY distorted Q4 of [X0, X1] x [Y0, Y1] (interior nodes moved by up
    to 0.3), physical surfaces "lower" (j < 2) and "upper", physical line "right" (x = X1),
    physical point "pin" (the node at (X1, Y0)).  Node tags and element tags start at 101 and
    201 so that they differ from the 0-based indices."""
    xs, ys = np.linspace(X0, X1, NX + 1), np.linspace(Y0, Y1, NY + 1)
    tag = lambda i, j: 101 + i + (NX + 1) * j  # noqa: E731
    nodes = []
    for j, y in enumerate(ys):
        for i, x in enumerate(xs):
            inner = 0 < i < NX and 0 < j < NY
            dx = 0.3 * np.sin(1.7 * i + 2.3 * j) if inner else 0.0
            dy = 0.25 * np.cos(2.9 * i - 1.1 * j) if inner else 0.0
            nodes.append("%d %.17g %.17g 0" % (tag(i, j), x + dx, y + dy))
    elems = ["15 2 4 4 %d" % tag(NX, 0)]
    elems += ["1 2 3 3 %d %d" % (tag(NX, j), tag(NX, j + 1)) for j in range(NY)]
    for j in range(NY):
        phys = 1 if j < 2 else 2
        elems += ["3 2 %d %d %d %d %d %d" % (phys, phys, tag(i, j), tag(i + 1, j),
                                             tag(i + 1, j + 1), tag(i, j + 1)) for i in range(NX)]
    return ("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n4\n0 4 \"pin\"\n"
            "1 3 \"right\"\n2 1 \"lower\"\n2 2 \"upper\"\n$EndPhysicalNames\n"
            "$Nodes\n%d\n%s\n$EndNodes\n$Elements\n%d\n%s\n$EndElements\n"
            % (len(nodes), "\n".join(nodes), len(elems),
               "\n".join("%d %s" % (201 + k, e) for k, e in enumerate(elems))))


FIX = """
fix          cpl all demfem mesh gmsh {mesh} &
             material lambda 1.0 mu 1.0 kappa 1.0 beta 1.0 rho 1.0 j 0.1 &
             material lambda 2.0 mu 1.5 kappa 1.0 beta 1.0 rho 1.2 j 0.1 elements upper &
             overlap overlap weight linear 1 0 0 7.75 12.25 &
             traction right 0.01 0.0 bc pin disp NULL 0.0 dump_mesh 200 mesh.*.vtu
fix          2d all enforce2d
timestep     0.002
velocity     all create 0.02 4928 loop geom
thermo_style custom step pe ke {cols}
thermo_modify format float %.16g
thermo       20
run          200
"""
COLS = ["f_cpl[%d]" % k for k in range(1, 14)]


def script(mesh="mesh.msh"):
    return dt.sq_strip_2d(20, 9, 11.9, 6.9) + FIX.format(mesh=mesh, cols=" ".join(COLS))


def mpmd(text, files, workdir):
    """2 ranks: rank 0 in workdir/rank0 with in.x and files, rank 1 in workdir/rank1 with
    nothing; returns (exit code, output, log.lammps of rank 0)."""
    d0, d1 = os.path.join(workdir, "rank0"), os.path.join(workdir, "rank1")
    os.makedirs(d0)
    os.makedirs(d1)
    for name, body in files.items():
        with open(os.path.join(d0, name), "w") as fh:
            fh.write(body)
    pre = dt.preload_plugin()
    with open(os.path.join(d0, "in.x"), "w") as fh:
        fh.write(("plugin load %s\n" % pre if pre else "") + text)
    lmp = [dt.intree_lmp(), "-in", "in.x", "-log", "log.lammps", "-nocite"]
    cmd = dt.mpirun_cmd() + ["-np", "1", "-wdir", d0] + lmp + [":", "-np", "1", "-wdir", d1] + lmp
    p = subprocess.run(cmd, capture_output=True, text=True, stdin=subprocess.DEVNULL,
                       env=dt._env(), timeout=120)
    log = os.path.join(d0, "log.lammps")
    logtext = ""
    if os.path.exists(log):
        with open(log) as fh:
            logtext = fh.read()
    return p.returncode, p.stdout + p.stderr, logtext, d0


def summary(log):
    """The fix's mesh line in the log (nodes by role, elements)."""
    lines = [l for l in log.splitlines() if l.startswith("Fix demfem cpl:") and " mesh, " in l]
    return lines


@unittest.skipIf(dt.mpirun_cmd() is None, "no mpirun")
class GmshBroadcast(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="demfem_gmshbcast_")

    def test_rank0_reads_and_broadcasts(self):
        msh = q4_msh()
        one = dt.run_lammps(script(), files={"mesh.msh": msh},
                            workdir=os.path.join(self.dir, "np1"))
        rc, out, log, d0 = mpmd(script(), {"mesh.msh": msh}, os.path.join(self.dir, "mpmd"))
        self.assertEqual(rc, 0, out[-3000:] + log[-3000:])
        # in rank 1's directory the file does not exist
        self.assertFalse(os.path.exists(os.path.join(self.dir, "mpmd", "rank1", "mesh.msh")))
        s1, s2 = summary(one.log), summary(log)
        print("  1 rank:  %s\n  2 ranks: %s" % (s1, s2))
        self.assertEqual(len(s1), 1)
        self.assertEqual(s1, s2)
        self.assertIn("Q4 mesh, %d nodes" % ((NX + 1) * (NY + 1)), s1[0])

        a, b = one.thermo[-1], dt.parse_thermo(log)[-1]
        self.assertEqual(len(a["Step"]), 11)
        self.assertEqual(list(a["Step"]), list(b["Step"]))
        worst = 0.0
        for c in ["PotEng", "KinEng"] + COLS:
            scale = np.max(np.abs(a[c]))
            if scale == 0.0:
                self.assertTrue(np.all(b[c] == 0.0), c)
                continue
            d = np.max(np.abs(a[c] - b[c])) / scale
            worst = max(worst, d)
            self.assertLess(d, 1e-10, c)
        # the run moved the continuum: the traction and the particles' velocities
        va = dt.read_vtu(one.path("mesh.200.vtu"))
        vb = dt.read_vtu(os.path.join(d0, "mesh.200.vtu"))
        for field in ("points", "displacement", "rotation"):
            scale = np.max(np.abs(va[field]))
            self.assertGreater(scale, 0.0, field)
            d = np.max(np.abs(va[field] - vb[field])) / scale
            worst = max(worst, d)
            self.assertLess(d, 1e-10, field)
        print("  largest relative difference, thermo and nodal fields: %.2e" % worst)

    def test_bad_file_same_error(self):
        msh = q4_msh()
        cases = {
            "missing": ("no_such.msh", {}),
            "truncated": ("cut.msh", {"cut.msh": msh[:msh.index("$EndNodes") - 40]}),
            "inverted": ("inv.msh", {"inv.msh": msh.replace("3 2 1 1 101 102 108 107",
                                                            "3 2 1 1 101 107 108 102")}),
        }
        for what, (name, files) in cases.items():
            got = {}
            for n in (1, 2):
                wd = os.path.join(self.dir, "%s_np%d" % (what, n))
                r = dt.run_lammps(script(name), nprocs=n, files=files, workdir=wd, check=False,
                                  timeout=120)
                self.assertNotEqual(r.returncode, 0, what)
                for where, body in (("output", r.stdout), ("log.lammps", r.log)):
                    lines = [l for l in body.splitlines() if l.startswith("ERROR")]
                    self.assertEqual(len(lines), 1, (what, n, where, lines))
                    self.assertIn("cannot use mesh file %s" % name, lines[0])
                    got[(n, where)] = lines[0]
                self.assertNotIn("MPI_ABORT", r.stdout + r.stderr, (what, n))
            self.assertEqual(len(set(got.values())), 1, got)
            print("  %-9s 1 and 2 ranks: %s" % (what, got[(1, "output")][:150]))


if __name__ == "__main__":
    unittest.main(verbosity=2)
