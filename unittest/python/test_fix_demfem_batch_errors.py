"""fix demfem: every error reaches the user in a plain batch run, and the silent cases of
issue 12 are errors or warnings.

Each case is run as a user runs LAMMPS, ``lmp -in in.x > out 2>&1`` on 1 rank without
mpirun (screen and log are buffered files there: an error->one ends in MPI_Abort, which
dropped both), and, for the cases that depend on the rank count, under mpirun with 2 ranks.
A case passes if LAMMPS exits with an error and its message (the words listed) is in the
output *and* in log.lammps.  The control input, the same without a defect, must run
without an error or a warning.
"""

import os
import re
import subprocess
import tempfile
import unittest

import demfem_testing as dt

HEAD = """
units        lj
dimension    2
atom_style   sphere
boundary     f f p
comm_modify  vel yes
"""

BUILD = """
lattice      sq 1.0 origin 0 0 0
region       box block -1 20 -1 9 -0.5 0.5 units box
create_box   1 box
region       parts block -0.1 11.9 -0.1 6.9 INF INF units box
create_atoms 1 region parts
set          group all diameter 1.0
set          group all mass 1.0
pair_style   demfem/granular weight wdem
pair_coeff   * * hooke 1000.0 0.0 tangential linear_nohistory 0.0 0.0
"""

REGIONS = "region       overlap block 7.75 12.25 INF INF INF INF units box\n"

FIX = """
fix          wprop all property/atom d_wdem ghost yes
{pre}
fix          {fid} all demfem mesh {mesh} &
             material {material} &
             overlap overlap weight {weight} {extra}
timestep     0.001
thermo_style {thermo}
"""

GOOD = dict(pre="", fid="cpl", mesh="box Q4 5 4 4.0 14.0 -0.5 6.5",
            material="lambda 1.0 mu 1.0 kappa 1.0 beta 1.0 rho 1.0 j 0.1",
            weight="linear 1 0 0 7.75 12.25", extra="", thermo="custom step pe f_cpl[6]")

MATERIAL = "lambda 1\nmu 1\nkappa 1\nbeta 1\nrho 1\nj 0.1\n"


def script(tail="run 0\n", **changes):
    p = dict(GOOD)
    p.update(changes)
    return HEAD + BUILD + REGIONS + FIX.format(**p) + tail


def batch(text, workdir, nprocs=1, files=None):
    """Run ``lmp -in in.x > out 2>&1`` (mpirun -np nprocs for nprocs > 1) in workdir;
    return (exit code, output, log.lammps)."""
    os.makedirs(workdir, exist_ok=True)
    for name, body in (files or {}).items():
        with open(os.path.join(workdir, name), "w") as fh:
            fh.write(body)
    pre = dt.preload_plugin()
    if pre:
        text = "plugin load %s\n" % pre + text
    with open(os.path.join(workdir, "in.x"), "w") as fh:
        fh.write(text)
    cmd = [dt.intree_lmp(), "-in", "in.x"]
    if nprocs > 1:
        cmd = dt.mpirun_cmd() + ["-np", str(nprocs)] + cmd
    log = os.path.join(workdir, "log.lammps")
    if os.path.exists(log):
        os.remove(log)
    with open(os.path.join(workdir, "out"), "w") as out:
        rc = subprocess.run(cmd, cwd=workdir, stdout=out, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, env=dt._env(), timeout=300).returncode
    with open(os.path.join(workdir, "out")) as fh:
        output = fh.read()
    logtext = ""
    if os.path.exists(log):
        with open(log) as fh:
            logtext = fh.read()
    return rc, output, logtext


class BatchErrors(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="demfem_batch_")

    def expect(self, text, words, nprocs=(1,), files=None, warning=False):
        """The run fails (or, warning=True, succeeds with a WARNING) and every regex in
        words matches the ERROR (WARNING) line in the output and in the log."""
        kind = "WARNING" if warning else "ERROR"
        for n in nprocs:
            wd = os.path.join(self.dir, "np%d" % n)
            rc, out, log = batch(text, wd, n, files)
            if warning:
                self.assertEqual(rc, 0, out[-3000:])
            else:
                self.assertNotEqual(rc, 0, out[-3000:])
            for where, body in (("output", out), ("log.lammps", log)):
                lines = [l for l in body.splitlines() if l.startswith(kind)]
                self.assertTrue(lines, "%d rank(s): no %s line in %s:\n%s" % (n, kind, where,
                                                                           body[-3000:]))
                for w in words:
                    self.assertTrue(any(re.search(w, l) for l in lines),
                                    "%d rank(s), %s: %r not in %s" % (n, where, w, lines))
            print("  %d rank(s): %s" % (n, lines[0][:170]))

    # ---- control

    def test_control_runs(self):
        for n in (1, 2):
            rc, out, log = batch(script(), os.path.join(self.dir, "np%d" % n), n)
            self.assertEqual(rc, 0, out[-3000:])
            self.assertNotIn("ERROR", out)
            self.assertNotIn("WARNING", out)

    # ---- errors that an error->one used to lose

    def test_material_file_missing(self):
        self.expect(script(material="no_such_material.demfem"),
                    [r"cannot open material file no_such_material\.demfem"], nprocs=(1, 2))

    def test_material_file_malformed(self):
        self.expect(script(material="bad.demfem"), [r"material file bad\.demfem: .*abc"],
                    files={"bad.demfem": MATERIAL.replace("mu 1", "mu abc")}, nprocs=(1, 2))

    def test_material_file_units(self):
        self.expect(script(material="si.demfem"),
                    [r"material file si\.demfem is for units si, the simulation uses lj"],
                    files={"si.demfem": "units si\n" + MATERIAL}, nprocs=(1, 2))

    def test_dump_mesh_directory(self):
        # checked when the fix is defined, not at the first dump
        self.expect(script(extra="dump_mesh 1000 no_such_dir/mesh.*.vtu"),
                    [r"dump_mesh no_such_dir/mesh\.\*\.vtu: its directory does not exist"],
                    nprocs=(1, 2))

    def test_weight_formula_fails_at_nodes(self):
        # sqrt of a negative number at the nodes x < 9: Variable's own error->one
        self.expect(script(pre='variable w atom "sqrt(x-9)"', weight="v_w"),
                    [r"weight variable w cannot be evaluated at mesh node \d+",
                     r"(?i)sqrt of negative"], nprocs=(1, 2))

    def test_weight_formula_fails_at_one_particle(self):
        # w = 1 everywhere except a division by 0 at x = 3, where particles lie and no node
        # or quadrature point does: the failure is met on one rank only
        self.expect(script(pre='variable w atom "1 + 0/(x-3)"', weight="v_w"),
                    [r"weight variable w cannot be evaluated at particle atom ID \d+",
                     r"(?i)divide by 0"], nprocs=(1, 2))

    # ---- silent cases that are errors or warnings now

    def test_weight_vector_without_ghost(self):
        text = script().replace("property/atom d_wdem ghost yes", "property/atom d_wdem")
        self.expect(text, [r"pair weight vector is not communicated to ghost atoms",
                           r"ghost yes"], nprocs=(2,))

    def test_mesh_does_not_cover_ramp(self):
        # the ramp starts at x = 7.75, the mesh at x = 9: particles at x = 8 carry w < 1
        self.expect(script(mesh="box Q4 5 4 9.0 14.0 -0.5 6.5"),
                    [r"particles of group all have weight w < 1 but lie outside the mesh",
                     r"the first is atom \d+ at reference point \(8, 0, 0\)"], nprocs=(1, 2))

    def test_mesh_not_under_particles_warns(self):
        # the mesh starts inside the overlap: no node is prescribed, no particle fitted
        self.expect(script(mesh="box Q4 6 4 8.0 14.0 -0.5 6.5"),
                    [r"no mesh node is prescribed", r"does not reach under the particles"],
                    nprocs=(1,), warning=True)

    def test_gmsh_coincident_nodes(self):
        # two quads side by side whose shared edge x = 9 has its nodes twice, under other
        # tags (2 = 5, 3 = 6): the halves would be unconnected, a crack
        msh = ("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n8\n1 4 -0.5 0\n2 9 -0.5 0\n"
               "3 9 6.5 0\n4 4 6.5 0\n5 9 -0.5 0\n6 9 6.5 0\n7 14 -0.5 0\n8 14 6.5 0\n"
               "$EndNodes\n$Elements\n2\n1 3 2 1 1 1 2 3 4\n2 3 2 1 1 5 7 8 6\n$EndElements\n")
        self.expect(script(mesh="gmsh crack.msh"),
                    [r"cannot use mesh file crack\.msh: crack\.msh:10: node 5 and node 2 "
                     r"\(line 7\) coincide at \(9, -0.5, 0\)", r"a crack in the mesh"],
                    files={"crack.msh": msh}, nprocs=(1, 2))

    def test_material_duplicate_key(self):
        self.expect(script(material="dup.demfem"),
                    [r"material file dup\.demfem: constant mu is given twice"],
                    files={"dup.demfem": MATERIAL + "mu 2\n"})

    def test_material_inline_duplicate(self):
        self.expect(script(material="lambda 1.0 mu 1.0 kappa 1.0 beta 1.0 rho 1.0 j 0.1 mu 2"),
                    [r"material constant mu given twice"])

    def restart_pair(self, second):
        """write a restart file, then continue it with `second` (a dict of FIX changes)"""
        wd = os.path.join(self.dir, "restart")
        rc, out, _ = batch(script(tail="run 10\nrun 0 post no\nwrite_restart r.restart\n"), wd)
        self.assertEqual(rc, 0, out[-3000:])
        p = dict(GOOD)
        p.update(second)
        return (HEAD + "read_restart %s\n" % os.path.join(wd, "r.restart") + REGIONS
                + FIX.format(**p) + "run 10\n")

    def test_restart_control(self):
        text = self.restart_pair({})
        rc, out, _ = batch(text, os.path.join(self.dir, "restart"))
        self.assertEqual(rc, 0, out[-3000:])

    def test_restart_other_mesh(self):
        text = self.restart_pair(dict(mesh="box Q4 10 4 4.0 14.0 -0.5 6.5"))
        self.expect(text, [r"restart file holds the state of another mesh \(30 nodes x 3 DOFs",
                           r"this fix has 55 x 3"], files=None)

    def test_restart_same_size_other_mesh(self):
        # the same node count, other coordinates: told apart by the checksum
        text = self.restart_pair(dict(mesh="box Q4 5 4 4.0 15.0 -0.5 6.5"))
        self.expect(text, [r"restart file holds the state of another mesh \(30 nodes x 3 DOFs"])

    def test_restart_other_fix_id(self):
        text = self.restart_pair(dict(fid="cpl2", thermo="custom step pe"))
        self.expect(text, [r"Fix demfem cpl2: the restart file holds the state of a fix demfem "
                           r"with another ID"])

    def test_atoms_created_after_roles(self):
        self.expect(script(tail="run 0\ncreate_atoms 1 single 2.5 3.5 0.0 units box\n"
                                "set atom 85 diameter 1.0\nrun 0\n"),
                    [r"1 atoms of group all \(the first is atom 85\) have no role"])

    def test_atoms_deleted_after_roles(self):
        self.expect(script(tail="run 0\ngroup gone id 40\ndelete_atoms group gone\nrun 0\n"),
                    [r"atoms of group all were deleted or lost since the roles were set"])

    def test_stale_pair_energy(self):
        # f_cpl[4] and f_cpl[6] need the pair energy of the step.  LAMMPS 29Sep2021 computes it
        # only when some output asks for pe, so without pe in the thermo line they would be
        # stale on steps 5 and 10: an error.  (At step 0 every pe compute runs.)  A host that
        # computes the energy on every thermo step (4 Jul 2026 does) must print the same
        # values as with pe.  Either way no stale value is printed.
        tail = "velocity all create 0.01 1 loop geom\nthermo 5\nrun 10\n"
        wd = os.path.join(self.dir, "nope")
        rc, out, log = batch(script(thermo="custom step f_cpl[4] f_cpl[6]", tail=tail), wd)
        if rc != 0:
            self.expect(script(thermo="custom step f_cpl[4] f_cpl[6]", tail=tail),
                        [r"f_cpl\[4\] and f_cpl\[6\] .* are valid only on steps where LAMMPS "
                         r"computes the potential energy, and step 5 is not one"])
            return
        rc2, out2, log2 = batch(script(thermo="custom step pe f_cpl[4] f_cpl[6]", tail=tail),
                                os.path.join(self.dir, "pe"))
        self.assertEqual(rc2, 0, out2[-3000:])
        a, b = dt.parse_thermo(log)[-1], dt.parse_thermo(log2)[-1]
        print("  no error: this LAMMPS computes the pair energy on every thermo step; f_cpl[4] "
              "at steps 0, 5, 10 %s, with pe %s" % (a["f_cpl[4]"], b["f_cpl[4]"]))
        self.assertGreater(abs(b["f_cpl[4]"][-1]), 0.0)
        for k in ("f_cpl[4]", "f_cpl[6]"):
            self.assertEqual(list(a[k]), list(b[k]))

    def test_pair_energy_with_pe(self):
        rc, out, log = batch(script(thermo="custom step pe f_cpl[4] f_cpl[6]",
                                    tail="run 20\n"), self.dir)
        self.assertEqual(rc, 0, out[-3000:])

    # ---- clearer messages

    def test_bc_rot_extra_values(self):
        # 2d: rot takes one value (phiz)
        self.expect(script(extra="bc xhi rot 0 0 0"),
                    [r"unexpected value 0 after 'bc xhi rot 0': too many values for that "
                     r"keyword in 2d"])

    def test_unknown_material_constant(self):
        self.expect(script(material="lambda 1.0 nu 0.3 kappa 1.0 beta 1.0 rho 1.0 j 0.1"),
                    [r"unknown material constant nu \(the constants are lambda mu kappa"])



class BuildErrorsOnRanks(unittest.TestCase):
    """The build's checks of nodes, elements and faces run on each rank's own part of the mesh;
    the message must name what the serial run names (the lowest-numbered node, element or
    face at fault), whatever the rank count."""

    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="demfem_build_")

    def same_error(self, text, words):
        lines = {}
        for n in (1, 3):
            rc, out, log = batch(text, os.path.join(self.dir, "np%d" % n), n)
            self.assertNotEqual(rc, 0, out[-3000:])
            for body in (out, log):
                err = [l for l in body.splitlines() if l.startswith("ERROR: Fix demfem")]
                self.assertTrue(err, body[-3000:])
                lines.setdefault(n, re.sub(r" \(\S+:\d+\)$", "", err[0]))
        print("  1 and 3 ranks: %s" % lines[1][:170])
        self.assertEqual(lines[1], lines[3])
        for w in words:
            self.assertRegex(lines[1], w)

    def test_weight_out_of_range_at_a_node(self):
        # w = 2 at the nodes x > 11 (the rows' nodes lie at x = 4, 6, ..., 14): first node 4
        self.same_error(script(pre='variable w atom "1 + (x>11)"', weight="v_w"),
                        [r"mesh node 4\b", r"weight"])

    def test_weight_formula_fails_at_one_node(self):
        # a division by 0 at node 26, (8, 6.5), alone.  After a formula's failure a rank gets
        # NaN for every later point, so a rank must meet its nodes in increasing number: in
        # its local order (owned, then halo) the middle rank of 3 would meet halo node 0 after
        # the failure and name it
        self.same_error(script(pre='variable w atom "1 + 0/((x-8)^2+(y-6.5)^2)"',
                               weight="v_w"),
                        [r"weight variable w cannot be evaluated at mesh node 26, reference "
                         r"point \(8, 6.5, 0\): .*(?i:divide by 0)"])

    def test_bc_selects_no_node(self):
        self.same_error(script(pre="region far block 30 40 INF INF INF INF units box",
                               extra="bc far disp 0.0 0.0"),
                        [r"bc target far selects no node"])

    def test_bc_on_a_prescribed_node(self):
        # the nodes at x = 4 and 6 lie under the particles outside the overlap: prescribed
        self.same_error(script(pre="region left block 5 7 INF INF INF INF units box",
                               extra="bc left disp 0.0 0.0"),
                        [r"bc on left: node 1 is prescribed by the particle fit"])

    def test_traction_where_particles_weigh(self):
        self.same_error(script(extra="traction xlo 0.1 0.0"),
                        [r"traction on face set xlo: node 0 has particle weight 1 > 0"])

    def test_traction_on_held_face(self):
        self.same_error(script(extra="traction xhi 0.1 0.0 bc xhi disp 0.0 NULL"),
                        [r"traction on face set xhi acts on ux of node 5, which a bc holds"])

    def test_material_formula_fails_at_an_element(self):
        # mu = sqrt(10 - x): no value at the centroids x = 11 and 13 of the fourth and fifth
        # columns (LAMMPS's own error line from the variable comes first, on its rank)
        self.same_error(script(pre='variable m atom "sqrt(10-x)"',
                               material="lambda 1.0 mu v_m kappa 1.0 beta 1.0 rho 1.0 j 0.1"),
                        [r"constant mu \(variable m\) cannot be evaluated: .* at the centroid "
                         r"\(11, 0.375, 0\) of element 3\b"])

if __name__ == "__main__":
    unittest.main(verbosity=2)
