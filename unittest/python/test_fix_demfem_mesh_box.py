"""fix demfem mesh box: 'grade <axis> <ratio> lo|hi|both' and 'subset' (the part of a boundary
set inside a box, e.g. a punch face), checked on the mesh the fix writes with dump_mesh:
- node x coordinates against the closed-form geometric progression of the grading
  (core/demfem_mesh.h: sizes h_0 s^k, s = ratio^(1/m), k = min(i, n-1-i) for both ends),
  to 1e-13;
- the nodes of 'subset top yhi x 12 14' are exactly the yhi nodes with 12 <= x <= 14, shown
  by a bc on the subset (role 2 in the mesh output) and nowhere else;
- the old form 'grade g1 g2' still gives its mesh; bad input is an error.
"""
import os
import tempfile
import unittest

import numpy as np

import demfem_testing as dt
import test_fix_demfem_batch_errors as be


def nodes_of(mesh_args, extra=""):
    wd = tempfile.mkdtemp(prefix="demfem_box_")
    text = be.script(mesh=mesh_args, extra=extra + " dump_mesh 1 mesh.*.vtu", tail="run 1\n")
    rc, out, log = be.batch(text, wd)
    if rc != 0:
        raise AssertionError(out[-3000:])
    vtu = os.path.join(wd, "mesh.1.vtu")
    fields = dt.read_vtu(vtu)
    return fields["points"], fields["role"]


def grid_lines(v):
    """the distinct coordinates of a structured mesh's nodes (full precision: the rounding
    only groups them)"""
    keys = np.round(v, 9)
    return np.array([v[keys == k].min() for k in np.unique(keys)])


def progression(lo, hi, n, ratio, side):
    m = (n - 1) // 2 if side == "both" else n - 1
    s = ratio ** (1.0 / m)
    k = [min(i, n - 1 - i) if side == "both" else (i if side == "lo" else n - 1 - i)
         for i in range(n)]
    h = np.array([s ** ki for ki in k])
    h *= (hi - lo) / h.sum()
    return lo + np.concatenate([[0.0], np.cumsum(h)])


class MeshBox(unittest.TestCase):
    def test_grade_both_and_hi(self):
        for side in ("both", "hi", "lo"):
            pts, _ = nodes_of("box Q4 6 4 4.0 14.0 -0.5 6.5 grade x 3.0 %s y 2.0 lo" % side)
            xs, ys = grid_lines(pts[:, 0]), grid_lines(pts[:, 1])
            ex = progression(4.0, 14.0, 6, 3.0, side)
            ey = progression(-0.5, 6.5, 4, 2.0, "lo")
            print("  grade x 3 %-4s: nodes x %s, |x - closed form| %.1e, |y - ...| %.1e"
                  % (side, np.round(xs, 4), abs(xs - ex).max(), abs(ys - ey).max()))
            self.assertEqual(len(xs), 7)
            self.assertLess(abs(xs - ex).max(), 1e-13)
            self.assertLess(abs(ys - ey).max(), 1e-13)
            dx = np.diff(xs)
            self.assertAlmostEqual(dx.max() / dx.min(), 3.0, places=12)

    def test_old_grade_form(self):
        pts, _ = nodes_of("box Q4 5 4 4.0 14.0 -0.5 6.5 grade 2.0 1.0")
        dx = np.diff(grid_lines(pts[:, 0]))
        self.assertAlmostEqual(dx[-1] / dx[0], 2.0, places=12)

    def test_subset_bc(self):
        pts, role = nodes_of("box Q4 5 4 4.0 14.0 -0.5 6.5 subset top yhi x 12 14",
                             extra="bc top disp 0.0 0.0")
        held = role == 2
        want = (abs(pts[:, 1] - 6.5) < 1e-12) & (pts[:, 0] >= 12 - 1e-12)
        print("  subset top: held nodes at x = %s" % np.round(pts[held, 0], 3))
        self.assertTrue(np.array_equal(held, want))
        self.assertEqual(int(held.sum()), 2)

    def test_errors(self):
        cases = [
            ("box Q4 5 4 4.0 14.0 -0.5 6.5 grade x 2.0 middle", r"side must be lo, hi or both"),
            ("box Q4 5 4 4.0 14.0 -0.5 6.5 grade z 2.0 lo", r"grade z: the mesh is 2d"),
            ("box Q4 5 4 4.0 14.0 -0.5 6.5 grade x 0.5 lo", r"mesh box: .*ratio"),
            ("box Q4 5 4 4.0 14.0 -0.5 6.5 subset top yhi x 20 30", r"subset top: "),
            ("box Q4 5 4 4.0 14.0 -0.5 6.5 subset top nosuch x 0 30", r"subset top: "),
        ]
        for mesh, words in cases:
            wd = tempfile.mkdtemp(prefix="demfem_box_")
            rc, out, log = be.batch(be.script(mesh=mesh), wd)
            self.assertNotEqual(rc, 0, mesh)
            lines = [l for l in log.splitlines() if l.startswith("ERROR")]
            self.assertTrue(any(__import__("re").search(words, l) for l in lines), (mesh, lines))
            print("  %-50s -> %s" % (mesh[30:], lines[0][:110]))


if __name__ == "__main__":
    unittest.main(verbosity=2)
