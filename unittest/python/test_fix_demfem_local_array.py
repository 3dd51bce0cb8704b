"""The nodal field of fix demfem as a numpy view (doc/src/fix_demfem.rst, Output).

LAMMPS's Python module reads a fix's global array one element per call (29Sep2021 and
4 Jul 2026 alike: for global data `lmp.numpy.extract_fix` returns one element).  fix demfem
therefore also offers the rows of its global array as a local array, each rank the nodes it
owns, which `lmp.numpy.extract_fix(ID, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)` returns as a numpy view.
Checked on a Q4 (2d) and an H8 (3d) mesh box:

1. the view has one row per node: (nx+1)(ny+1)[(nz+1)] rows, 22 columns, and the local row
   count equals the global array's (LMP_SIZE_ROWS, the node count); columns 1-3 are the
   box's grid (closed form);
2. after `fix_modify cpl affine G t`: every node's displacement is G Y + t and its
   microrotation the macro-rotation (evaluated here from G and the grid, not by the fix);
3. the view equals the element-by-element path through the global array bitwise, after
   the affine map, after a dynamic run and after a minimization; the numpy object taken at
   the start shows the later values (a view, not a copy);
4. past the last row: the global array's element path gives 0.0 with LAMMPS 29Sep2021 and an
   error with 4 Jul 2026; row -1 gives 0.0 (2021) or the first row's value (2026: the
   library copies the whole column, the module returns its first element); the view simply
   ends at the last node;
5. on 2 MPI ranks, dump local writes each node once, the rows are the grid again; with
   4 Jul 2026, compute reduce sum over the local reference x is the grid's sum;
6. on 2 and 4 ranks, each rank's view holds as many rows as the rank owns nodes (the fix's
   log line), fewer than the mesh's, and together the views hold every node of the grid once:
   no rank keeps a block of the whole mesh.  After an affine map and a run, the global
   array's element path (each row fetched from its owner) is the same on every rank, and
   bitwise each rank's view rows.
"""

import json
import os
import re
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import demfem_testing as dt
from test_fix_demfem_kinematics import SETUP_2D, SETUP_3D, macro_rotation, new_lmp

try:
    from lammps import (lammps, LMP_STYLE_GLOBAL, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY,
                        LMP_SIZE_ROWS, LMP_SIZE_COLS)
except ImportError:  # pragma: no cover
    lammps = None

NCOL = 22
# the mesh boxes of SETUP_2D / SETUP_3D: elements per axis and bounds
BOX = {2: ((5, 4), ((4.0, 14.0), (-0.5, 6.5))),
       3: ((4, 2, 2), ((2.0, 10.0), (-0.5, 3.5), (-0.5, 3.5)))}
G2 = np.array([[0.010, -0.004], [0.006, -0.002]])
G3 = np.array([[0.010, -0.004, 0.002], [0.006, -0.002, 0.001], [-0.003, 0.005, 0.004]])
T = np.array([0.02, -0.01, 0.03])


def grid(dim):
    """The box's node coordinates, sorted (closed form)."""
    n, bounds = BOX[dim]
    axes = [np.linspace(lo, hi, k + 1) for k, (lo, hi) in zip(n, bounds)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, dim)
    return np.array(sorted(map(tuple, pts)))


def element_path(lmp, nrow):
    return np.array([[lmp.extract_fix("cpl", LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY, r, c)
                      for c in range(NCOL)] for r in range(nrow)])


def cols(dim):
    """0-based columns of the global array: reference position, displacement, microrotation."""
    rot = [8] if dim == 2 else [6, 7, 8]
    return list(range(dim)), [3 + d for d in range(dim)], rot


@unittest.skipIf(lammps is None, "lammps Python module not found")
class LocalArrayView(unittest.TestCase):
    def setUp(self):
        self.lmp = new_lmp()

    def tearDown(self):
        self.lmp.close()

    def start(self, dim):
        self.lmp.commands_string((SETUP_2D if dim == 2 else SETUP_3D)
                                 .format(etype="Q4" if dim == 2 else "H8", mass="lumped"))
        view = self.lmp.numpy.extract_fix("cpl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        return view

    def check_view(self, dim):
        lmp = self.lmp
        view = self.start(dim)
        nn = int(np.prod([k + 1 for k in BOX[dim][0]]))
        # 1. one row per node; the global array's row count is the node count
        self.assertIsInstance(view, np.ndarray)
        self.assertEqual(view.shape, (nn, NCOL))
        self.assertEqual(lmp.extract_fix("cpl", LMP_STYLE_GLOBAL, LMP_SIZE_ROWS), nn)
        self.assertEqual(lmp.extract_fix("cpl", LMP_STYLE_GLOBAL, LMP_SIZE_COLS), NCOL)
        self.assertEqual(lmp.extract_fix("cpl", LMP_STYLE_LOCAL, LMP_SIZE_ROWS), nn)
        cx, cu, cr = cols(dim)
        Y = view[:, cx].copy()
        np.testing.assert_allclose(np.array(sorted(map(tuple, Y))), grid(dim), rtol=0,
                                   atol=1e-14)
        # 2. affine map, checked against G Y + t and the macro-rotation
        G = G2 if dim == 2 else G3
        t = T[:dim]
        lmp.command("fix_modify cpl affine %s %s"
                    % (" ".join(map(repr, G.ravel())), " ".join(map(repr, t))))
        # (the prescribed nodes by the least-squares fit: round-off, 1e-12 of the scale)
        u, phi = Y @ G.T + t, np.tile(macro_rotation(G, dim), (nn, 1))
        np.testing.assert_allclose(view[:, cu], u, rtol=0, atol=1e-12 * np.abs(u).max())
        np.testing.assert_allclose(view[:, cr], phi, rtol=0, atol=1e-12 * np.abs(phi).max())
        # 3. the view (the same object) equals the element path, bitwise
        np.testing.assert_array_equal(view, element_path(lmp, nn))
        lmp.command("velocity all create 0.05 4928 loop geom")
        lmp.command("run 50")
        self.assertGreater(np.abs(view[:, 9:9 + dim]).max(), 0.0)    # the nodes moved
        np.testing.assert_array_equal(view, element_path(lmp, nn))
        np.testing.assert_array_equal(view, lmp.numpy.extract_fix("cpl", LMP_STYLE_LOCAL,
                                                                  LMP_TYPE_ARRAY))
        # 4. past the last row, and a negative row
        past = lambda: lmp.extract_fix("cpl", LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY, nn, 3)
        negative = lmp.extract_fix("cpl", LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY, -1, 3)
        self.assertNotEqual(view[0, 3], 0.0)
        if lmp.version() < 20220000:
            self.assertEqual(past(), 0.0)       # passed to the fix unchecked
            self.assertEqual(negative, 0.0)
        else:
            with self.assertRaises(Exception):  # bounds checked by the library
                past()
            # row -1: the library copies the whole column; the module returns its first element
            self.assertEqual(negative, view[0, 3])
        return view

    def test_q4_view(self):
        self.check_view(2)

    def test_h8_view(self):
        self.check_view(3)

    def test_view_after_minimize(self):
        """The minimizer's evaluations refresh the rows too (end_of_step does not run there)."""
        lmp = self.lmp
        view = self.start(2)
        nn = view.shape[0]
        lmp.command("fix_modify cpl energy yes")
        lmp.command("fix_modify cpl affine %s %s"
                    % (" ".join(map(repr, G2.ravel())), " ".join(map(repr, T[:2]))))
        before = view.copy()
        lmp.command("minimize 0.0 1.0e-10 200 2000")
        self.assertGreater(np.abs(view[:, 3:5] - before[:, 3:5]).max(), 1e-6)
        np.testing.assert_array_equal(view, element_path(lmp, nn))


# run under mpirun: without mpi4py the lammps module uses MPI_COMM_WORLD, one LAMMPS on 2 ranks
CHILD = r"""
import json, sys
import numpy as np
import demfem_testing as dt
from test_fix_demfem_kinematics import SETUP_2D, new_lmp
from lammps import LMP_STYLE_GLOBAL, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY, LMP_SIZE_ROWS
from lammps import lammps
lmp = lammps(cmdargs=["-log", "log.lammps", "-screen", "none", "-nocite"])
pre = dt.preload_plugin()
if pre:
    lmp.command("plugin load %s" % pre)
lmp.commands_string(SETUP_2D.format(etype="Q4", mass="lumped"))
view = lmp.numpy.extract_fix("cpl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
me = lmp.extract_setting("world_rank")
out = {"shape": list(view.shape), "Y": view[:, :2].tolist()}
lmp.command("fix_modify cpl affine 0.010 -0.004 0.006 -0.002 0.02 -0.01")
lmp.command("velocity all create 0.05 4928 loop geom")
lmp.command("run 20")
# every rank reads every element, in the same order (the reads are collective)
nrow = lmp.extract_fix("cpl", LMP_STYLE_GLOBAL, LMP_SIZE_ROWS)
out["global"] = [[lmp.extract_fix("cpl", LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY, r, c)
                  for c in range(22)] for r in range(nrow)]
out["rows"] = view.tolist()
with open("rank%d.json" % me, "w") as fh:
    json.dump(out, fh)
lmp.close()
# not lmp.finalize(): with 4 Jul 2026 it also calls lammps_python_finalize, i.e. Py_Finalize
# from inside this interpreter (a segfault)
lmp.lib.lammps_mpi_finalize()
"""


def dump_frames(path):
    """dump local file -> {step: rows}"""
    frames, lines = {}, open(path).read().splitlines()
    k = 0
    while k < len(lines):
        if lines[k] == "ITEM: TIMESTEP":
            step = int(lines[k + 1])
            n = int(lines[lines.index("ITEM: NUMBER OF ENTRIES", k) + 1])
            first = next(j for j in range(k, len(lines)) if lines[j].startswith("ITEM: ENTRIES")) + 1
            frames[step] = np.array([list(map(float, l.split())) for l in lines[first:first + n]])
            k = first + n
        else:
            k += 1
    return frames


@unittest.skipIf(lammps is None, "lammps Python module not found")
class LocalArrayDuringRun(unittest.TestCase):
    """By default the rows are refreshed between runs only; dump local needs local_every."""

    def setUp(self):
        self.lmp = new_lmp()
        self.lmp.commands_string(SETUP_2D.format(etype="Q4", mass="lumped"))
        self.lmp.command("velocity all create 0.05 4928 loop geom")
        self.dump = os.path.join(tempfile.mkdtemp(prefix="demfem_test_"), "nodes.dump")

    def tearDown(self):
        self.lmp.close()

    def test_dump_local_needs_local_every(self):
        self.lmp.command("dump d all local 10 %s f_cpl[4]" % self.dump)
        with self.assertRaisesRegex(Exception, "not computed at compatible times"):
            self.lmp.command("run 20")

    def test_dump_local_every_10(self):
        lmp = self.lmp
        lmp.command("fix_modify cpl local_every 10")
        lmp.command("dump d all local 10 %s f_cpl[4] f_cpl[5] f_cpl[10] f_cpl[11]" % self.dump)
        lmp.command("dump_modify d format float %.17g")
        lmp.command("run 20")
        lmp.command("undump d")
        frames = dump_frames(self.dump)
        self.assertEqual(sorted(frames), [0, 10, 20])
        view = lmp.numpy.extract_fix("cpl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        np.testing.assert_array_equal(frames[20], view[:, [3, 4, 9, 10]])
        # step 10 was refreshed during the run: neither the setup's rows nor the last ones
        self.assertGreater(np.abs(frames[10] - frames[0]).max(), 0.0)
        self.assertGreater(np.abs(frames[20] - frames[10]).max(), 0.0)


class LocalArrayRanks(unittest.TestCase):
    def test_dump_local_two_ranks(self):
        """dump local (and, 4 Jul 2026, compute reduce inputs local) count each node once on
        2 ranks: each rank writes the nodes it owns."""
        probe = new_lmp()
        reduce_local = probe.version() >= 20260000     # 29Sep2021 has no "inputs local"
        probe.close()
        script = SETUP_2D.format(etype="Q4", mass="lumped").replace("run          0", "") + """
fix_modify   cpl local_every 1
dump         d all local 1 nodes.dump f_cpl[1] f_cpl[2] f_cpl[19]
"""
        if reduce_local:
            script += """compute      xsum all reduce sum f_cpl[1] inputs local
thermo_style custom step c_xsum
thermo_modify norm no
"""
        script += "run          0\n"
        res = dt.run_lammps(script, nprocs=2)
        with open(os.path.join(res.workdir, "nodes.dump")) as fh:
            lines = fh.read().splitlines()
        n = int(lines[lines.index("ITEM: NUMBER OF ENTRIES") + 1])
        first = next(k for k, l in enumerate(lines) if l.startswith("ITEM: ENTRIES")) + 1
        rows = np.array([list(map(float, l.split())) for l in lines[first:first + n]])
        self.assertEqual(n, len(grid(2)))
        np.testing.assert_allclose(np.array(sorted(map(tuple, rows[:, :2]))), grid(2),
                                   rtol=0, atol=1e-14)
        self.assertTrue(set(rows[:, 2]) <= {0.0, 1.0, 2.0})
        if reduce_local:
            xsum = res.thermo[-1]["c_xsum"][0]
            self.assertAlmostEqual(xsum, grid(2)[:, 0].sum(), delta=1e-12 * xsum)

    def python_views(self, nprocs):
        """each rank's view from Python on nprocs ranks: the rows are the rank's owned nodes"""
        mpi = dt.mpirun_cmd()
        self.assertIsNotNone(mpi, "no mpirun")
        wd = tempfile.mkdtemp(prefix="demfem_test_")
        out = subprocess.run(mpi + ["-np", str(nprocs), sys.executable, "-c", CHILD], cwd=wd,
                             env=dt._env(), capture_output=True, text=True, timeout=300)
        self.assertEqual(out.returncode, 0, out.stderr[-2000:])
        ranks = []
        for me in range(nprocs):
            with open(os.path.join(wd, "rank%d.json" % me)) as fh:
                ranks.append(json.load(fh))
        with open(os.path.join(wd, "log.lammps")) as fh:
            m = re.search(r"on %d ranks \(owner computes\).*?owned nodes ([\d ]+);" % nprocs,
                          fh.read())
        owned = [int(v) for v in m.group(1).split()]
        nn = len(grid(2))
        self.assertEqual([r["shape"] for r in ranks], [[n, NCOL] for n in owned])
        self.assertEqual(sum(owned), nn)
        self.assertLess(max(owned), nn)
        rows = [tuple(y) for r in ranks for y in r["Y"]]
        np.testing.assert_allclose(np.array(sorted(rows)), grid(2), rtol=0, atol=1e-14)
        # the global array: the same on every rank, and each owner's view rows bitwise
        full = np.array(ranks[0]["global"])
        self.assertEqual(full.shape, (nn, NCOL))
        self.assertGreater(np.abs(full[:, 9:11]).max(), 0.0)    # the nodes move
        for r in ranks:
            np.testing.assert_array_equal(np.array(r["global"]), full)
            by_y = {tuple(row[:2]): row for row in full.tolist()}
            for row in r["rows"]:
                self.assertEqual(row, by_y[tuple(row[:2])])

    def test_python_view_two_ranks(self):
        self.python_views(2)

    def test_python_view_four_ranks(self):
        self.python_views(4)


if __name__ == "__main__":
    unittest.main()
