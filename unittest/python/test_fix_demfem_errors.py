"""fix demfem: bad input gives a LAMMPS ERROR with a clear message (issue 4, "Bad input").

Each case starts a fresh LAMMPS instance (Python API, LAMMPS_EXCEPTIONS on), runs an input
that is valid except for one defect, and checks that (a) LAMMPS raises, (b) the log has an
``ERROR:`` line, and (c) the message names the defect (the expected words are listed per case).
A control case (the same input without a defect) must run, so that the errors are not caused
by something else in the template.
"""

import os
import re
import tempfile
import unittest

import demfem_testing as dt

try:
    from lammps import lammps
except ImportError:  # pragma: no cover
    lammps = None

TEMPLATE = """
units        lj
dimension    {dimension}
atom_style   {atom_style}
boundary     f f {zb}
comm_modify  vel yes
lattice      {lattice} 1.0 origin 0 0 0
region       box block -1 20 -1 9 {zbox} units box
create_box   1 box
region       parts block -0.1 11.9 -0.1 6.9 {zparts} units box
create_atoms 1 region parts
{setdiam}
fix          wprop all property/atom d_wdem ghost yes
pair_style   {pair_style}
pair_coeff   {pair_coeff}
region       overlap block {olo} {ohi} INF INF INF INF units box
{other_fix}
fix          cpl all demfem mesh {mesh} &
             material lambda 1.0 mu 1.0 kappa 1.0 beta 1.0 rho 1.0 j 0.1 &
             overlap overlap weight linear 1 0 0 {wlo} {whi}
timestep     {dt}
run          0
"""

GOOD = dict(dimension=2, atom_style="sphere", zb="p", lattice="sq", zbox="-0.5 0.5",
            zparts="INF INF", setdiam="set group all diameter 1.0\nset group all mass 1.0",
            pair_style="demfem/granular weight wdem",
            pair_coeff="* * hooke 1000.0 0.0 tangential linear_nohistory 0.0 0.0", olo=7.75, ohi=12.25, other_fix="",
            mesh="box Q4 5 4 4.0 14.0 -0.5 6.5", wlo=7.75, whi=12.25, dt=0.001)

INVERTED_MSH = """$MeshFormat
2.2 0 8
$EndMeshFormat
$Nodes
4
1 4 -0.5 0
2 14 -0.5 0
3 14 6.5 0
4 4 6.5 0
$EndNodes
$Elements
1
1 3 2 1 1 1 4 3 2
$EndElements
"""


def run_input(text, workdir):
    log = os.path.join(workdir, "log.lammps")
    lmp = lammps(cmdargs=["-log", log, "-screen", "none", "-nocite"])
    pre = dt.preload_plugin()
    msg = None
    try:
        if pre:
            lmp.command("plugin load %s" % pre)
        for line in text.replace("&\n", " ").splitlines():
            line = line.strip()
            if line:
                lmp.command(line)
    except Exception as e:  # LAMMPS raises with the error message
        msg = str(e)
    finally:
        lmp.close()
    with open(log) as fh:
        errors = [l for l in fh.read().splitlines() if l.startswith("ERROR")]
    return msg, errors


@unittest.skipIf(lammps is None, "lammps Python module not found")
class Errors(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="demfem_err_")

    def expect(self, words, **changes):
        p = dict(GOOD)
        p.update(changes)
        msg, errors = run_input(TEMPLATE.format(**p), self.dir)
        self.assertIsNotNone(msg, "no error raised for %s" % changes)
        self.assertTrue(errors, "no ERROR line in the log for %s" % changes)
        # the Python exception carries the (possibly truncated) message; the log has it whole
        self.assertTrue(msg.startswith("ERROR"), msg)
        for w in words:
            self.assertTrue(any(re.search(w, e) for e in errors), (w, errors))
        print("  %-28s -> %s" % (",".join(changes) or "-", errors[0][:160]))

    def test_control_runs(self):
        msg, errors = run_input(TEMPLATE.format(**GOOD), self.dir)
        self.assertIsNone(msg, msg)
        self.assertFalse(errors)

    def test_atom_style(self):
        self.expect([r"requires atom style sphere", r"atomic"], atom_style="atomic",
                    setdiam="mass 1 1.0", pair_style="zero 1.0", pair_coeff="* *")

    def test_pair_style_other(self):
        self.expect([r"requires pair_style demfem/granular", r"granular"],
                    pair_style="granular")

    def test_pair_without_weight(self):
        self.expect([r"requires the weight keyword of pair_style demfem/granular"],
                    pair_style="demfem/granular")

    def test_overlap_without_particles(self):
        self.expect([r"overlap region overlap contains no particles"], olo=15.0, ohi=16.0)

    def test_overlap_outside_mesh(self):
        # particles in the overlap (x = 0..3) but the mesh starts at x = 4
        self.expect([r"lies outside the mesh", r"none of its 28 particles"], olo=-0.5, ohi=3.25,
                    wlo=-0.5, whi=3.25)

    def test_too_few_fit_particles(self):
        # elements of 0.25 x 0.25 under unit-spaced particles: prescribed nodes without fit
        # particles; the message names the node and its count
        self.expect([r"prescribed node \d+", r"touched by \d+ fit particle"],
                    mesh="box Q4 40 28 4.0 14.0 -0.5 6.5")

    def test_mesh_file_missing(self):
        self.expect([r"cannot use mesh file .*no_such\.msh"], mesh="gmsh no_such.msh")

    def test_mesh_inverted(self):
        path = os.path.join(self.dir, "inverted.msh")
        with open(path, "w") as fh:
            fh.write(INVERTED_MSH)
        self.expect([r"cannot use mesh file", r"(?i)(jacobian|inverted)"], mesh="gmsh " + path)

    def test_material_file_units(self):
        path = os.path.join(self.dir, "si.demfem")
        with open(path, "w") as fh:
            fh.write("units si\nlambda 1\nmu 1\nkappa 1\nbeta 1\nrho 1\nj 0.1\n")
        p = dict(GOOD)
        text = TEMPLATE.format(**p).replace(
            "material lambda 1.0 mu 1.0 kappa 1.0 beta 1.0 rho 1.0 j 0.1", "material " + path)
        msg, errors = run_input(text, self.dir)
        self.assertIsNotNone(msg)
        self.assertTrue(any(re.search(r"is for units si, the simulation uses lj", e)
                            for e in errors), errors)

    def test_material_not_positive_definite(self):
        p = dict(GOOD)
        text = TEMPLATE.format(**p).replace("kappa 1.0", "kappa -1.0")
        msg, errors = run_input(text, self.dir)
        self.assertIsNotNone(msg)
        self.assertTrue(any(re.search(r"material: .*kappa > 0", e) for e in errors), errors)

    def test_2d_mesh_in_3d(self):
        self.expect([r"the mesh is 2d .* but the simulation is 3d"], dimension=3, zb="f",
                    lattice="sc", zbox="-1 1", zparts="-0.1 0.1")

    def test_3d_mesh_in_2d(self):
        self.expect([r"the mesh is 3d .* but the simulation is 2d"],
                    mesh="box H8 5 4 1 4.0 14.0 -0.5 6.5 -0.5 0.5")

    def test_other_integrator(self):
        self.expect([r"fix nve \(nve/sphere\) also integrates 84 atoms of group all"],
                    other_fix="fix nve all nve/sphere")

    def test_free_particle_without_mass(self):
        # the weight ramps down before the overlap: free particles x > 6 get w = 0
        self.expect([r"free particles \(the first is atom \d+\) have weight 0"], wlo=5.0,
                    whi=6.0)


if __name__ == "__main__":
    unittest.main(verbosity=2)
