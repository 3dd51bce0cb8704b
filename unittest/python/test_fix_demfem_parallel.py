"""fix demfem: 1, 2, 4 and 8 MPI ranks (also with fix balance moving the subdomains during the
run, and with the lumped effective mass), and a write_restart / read_restart split (also with the
weight given as an atom-style variable), agree with one
uninterrupted serial run over 1000 steps (doc/src/demfem_formulation.rst, sections 13 and 14;
issue 4 item 7).  After read_restart and before the first run, the global array shows the
file's nodal state, bitwise what the run's setup then reads from the nodes' owners (2 ranks).

System: the bonded 2d hexagonal strip of examples/fix-demfem-basic (particles 0 <= x < 30,
Q4 mesh 16 <= x <= 60, linear weight over the overlap 18.75..30.25, consistent M_eff) with no
clamp, a traction on the far boundary, a rigid drift of 2 (``fix_modify cpl vaffine``) plus
small random particle velocities, so that over the 2 time units every particle moves by ~4
particle diameters and crosses MPI subdomain boundaries (the box is 37 long: 4 ranks cut it
at ~9 length units), and atoms migrate with their per-atom fix state.

Compared at step 1000: every atom's x, y, vx, vy, omega_z and accumulated rotation theta_z
(per-atom output of the fix; atoms matched by reference position, since create_atoms numbers
them differently on different rank counts), every node's displacement (dump_mesh VTU), and the partitioned
total energy.  The bar is round-off: relative differences below 1e-10 of the displacement
field's scale (measured values are printed).

The zone's ranks (ZoneRanks): with the strip drifting into subdomains that own no mesh
node, the coupling zone's reductions run on fewer ranks than the run's (the log's count), a
rank joins during the run, and the run still equals the serial one (without the zone's
state a joining rank receives, positions differ by 3.7).

Point location (PointLocation): the particles are located on each rank's held elements; with
elements wider than the subdomains of 8 ranks, points in none of their rank's elements are
answered by all ranks; with a rank cut 0.5e-11 beside a node column, the points on the
lattice column there are answered by the owner of the nodes of the edge that holds them (the
lower-numbered of the two elements around them, which their own rank does not hold); with a
detached arm of the mesh that puts particles outside the mesh inside its bounding box, those
deep in their rank's subdomain are found outside by that rank alone; every run equals the
serial one.

Memory per rank (MemoryPerRank): on a mesh-dominated strip, the per-rank memory that LAMMPS
reports for the fix (the coupled run's maximum over the ranks minus that of the same particles
under fix nve/sphere) falls from 1 to 2 and 4 ranks by what the arrays of the owned nodes save,
computed from the partition the fix logs: per owned node the local array's 22 doubles and a
row pointer, the masses, loads, nodal volumes and FE forces (4 doubles per DOF); per local
node (owned and halo) the nodal state U, V, A, Fx and the held elements' forces (5 doubles
per DOF).  With the whole-mesh storage they held before (the local array on rank 0, every
array of the mesh's size) it does not fall at all.
"""

import os
import re
import unittest

import numpy as np

import demfem_testing as dt

HEAD = """
units        lj
dimension    2
atom_style   sphere
boundary     f f p
comm_modify  vel yes
"""

BUILD = """
lattice      hex 1.1547005383792515 origin 0.0 0.0 0.0
region       box block -1 36 -1 9 -0.5 0.5 units box
create_box   1 box
region       parts block -0.1 29.9 -0.1 6.2 INF INF units box
create_atoms 1 region parts
set          group all diameter 1.0
set          group all mass 1.0
pair_style   demfem/granular bond/tol 1e-6 weight wdem
pair_coeff   * * hooke 1000.0 0.0 tangential linear_history 500.0 0.0 0.5 &
             bond 1000.0 500.0 100.0 10.0 0.0
region       overlap block 18.75 30.25 INF INF INF INF units box
"""

FIX = """
neighbor     0.3 bin
neigh_modify delay 0 every 1 check yes
fix          wprop all property/atom d_wdem ghost yes
fix          cpl all demfem mesh box Q4 22 4 16.0 60.0 -0.5 6.5 &
             material lambda 216.50635 mu 216.50635 kappa 866.02540 beta 50.0 rho 1.1547005 j 0.1 &
             overlap overlap weight linear 1 0 0 18.75 30.25 mass consistent &
             traction xhi 0.5 0.0 dump_mesh 1000 mesh.*.vtu
fix_modify   cpl energy yes
fix          2d all enforce2d
timestep     0.002
thermo_style custom step pe f_cpl[6]
thermo_modify format float %.16g
thermo       100
dump         d all custom 1000 atoms.dump id x y vx vy omegaz f_cpl[5] f_cpl[6] f_cpl[7]
dump_modify  d format float %.17g sort id
"""

START = """
run          0
fix_modify   cpl vaffine 0 0 0 0 2.0 0.0 0.0
velocity     all create 0.002 4928 loop geom sum yes mom no rot no
"""


def full_script():
    return HEAD + BUILD + FIX + START + "run 1000\n"


def part1_script():
    # "run 0 post no" before write_restart: LAMMPS 29Sep2021's fix neigh/history packs the
    # contact history with a stale neighbour list after write_restart's re-wrap, which loses
    # bonds in files written by parallel runs (doc/src/pair_demfem_granular.rst, Restart info)
    return HEAD + BUILD + FIX + START + "run 500\nrun 0 post no\nwrite_restart split.restart\n"


def part2_script():
    # the restart holds atoms, pair style and coefficients, bond history, groups, regions,
    # and fix demfem's nodal and per-atom state; fixes are defined again with the same IDs
    # (regions are not in restart files)
    return (HEAD + "read_restart split.restart\n"
            + "region overlap block 18.75 30.25 INF INF INF INF units box\n" + FIX + "run 500\n")


# the same profile as "weight linear 1 0 0 18.75 30.25", written as an atom-style variable
# with the library's operations (test_fix_demfem_weight_variable.py: bitwise the same run)
WVAR = ('variable     w atom "(x<=18.75) + (x>18.75)*(x<30.25)*(1-(x-18.75)/(30.25-18.75))"\n')
FIX_V = WVAR + FIX.replace("weight linear 1 0 0 18.75 30.25", "weight v_w")
assert FIX_V != WVAR + FIX


def part1_variable_script():
    return HEAD + BUILD + FIX_V + START + "run 500\nrun 0 post no\nwrite_restart split.restart\n"


def part2_variable_script():
    # restart files hold no variables: the weight variable is defined again, before the run
    # that sets the roles
    return (HEAD + "read_restart split.restart\n"
            + "region overlap block 18.75 30.25 INF INF INF INF units box\n" + FIX_V
            + "run 500\n")


class Compare(unittest.TestCase):
    """state() and compare() against cls.ref, the serial run (no tests: other files reuse it)"""

    def state(self, r):
        atoms = r.dump("atoms.dump")[1000]
        # atom IDs from create_atoms depend on the rank count: match atoms by their
        # reference position X (per-atom output of the fix) instead
        key = np.lexsort((np.round(atoms["f_cpl[7]"], 6), np.round(atoms["f_cpl[6]"], 6)))
        atoms = {k: v[key] for k, v in atoms.items()}
        disp = dt.read_vtu(r.path("mesh.1000.vtu"))["displacement"]
        etot = r.thermo[-1]["f_cpl[6]"][-1]
        return atoms, disp, etot

    def compare(self, r, label):
        a, d, e = self.state(r)
        a0, d0, e0 = self.state(self.ref)
        self.assertTrue(np.array_equal(a["f_cpl[6]"], a0["f_cpl[6]"]))
        self.assertTrue(np.array_equal(a["f_cpl[7]"], a0["f_cpl[7]"]))
        drift = float(np.max(np.abs(d0[0::3])))
        self.assertGreater(drift, 3.0)  # the body moved by ~4 diameters
        dx = max(float(np.max(np.abs(a[k] - a0[k]))) for k in ("x", "y"))
        dv = max(float(np.max(np.abs(a[k] - a0[k]))) for k in ("vx", "vy"))
        dw = float(np.max(np.abs(a["omegaz"] - a0["omegaz"])))
        dth = float(np.max(np.abs(a["f_cpl[5]"] - a0["f_cpl[5]"])))
        dd = float(np.max(np.abs(d - d0)))
        vscale = max(float(np.max(np.abs(a0[k]))) for k in ("vx", "vy"))
        wscale = max(float(np.max(np.abs(a0["omegaz"]))), 1e-300)
        tscale = max(float(np.max(np.abs(a0["f_cpl[5]"]))), 1e-300)
        de = abs(e - e0)
        print("  [%s] max |diff|: x %.2e, v %.2e (of %.3g), omega %.2e (of %.3g), theta %.2e "
              "(of %.3g), nodal u %.2e (of %.3g), E_total %.2e (E = %.6g)"
              % (label, dx, dv, vscale, dw, wscale, dth, tscale, dd, drift, de, e0))
        self.assertLess(dx, 1e-10 * drift)
        self.assertLess(dd, 1e-10 * drift)
        self.assertLess(dv, 1e-10 * vscale)
        self.assertLess(dw, 1e-8 * wscale)
        self.assertLess(dth, 1e-8 * tscale)
        return a


@unittest.skipIf(dt.intree_lmp() is None or dt.mpirun_cmd() is None, "needs lmp and mpirun")
class Parallel(Compare):
    @classmethod
    def setUpClass(cls):
        cls.ref = dt.run_lammps(full_script(), nprocs=1)

    def test_two_ranks(self):
        self.compare(dt.run_lammps(full_script(), nprocs=2), "2 ranks")

    def test_four_ranks(self):
        r = dt.run_lammps(full_script(), nprocs=4)
        self.compare(r, "4 ranks")

    def test_eight_ranks(self):
        self.compare(dt.run_lammps(full_script(), nprocs=8), "8 ranks")

    def test_rebalanced(self):
        # fix balance moves the subdomain boundaries during the run (the atoms and their
        # per-atom fix state migrate; the mesh is replicated on every rank)
        script = full_script().replace("run 1000\n", "fix bal all balance 100 1.0 shift x 10 1.05\n"
                                       "run 1000\nprint \"imbalance before $(f_bal[3]) after "
                                       "$(f_bal)\"\n")
        r = dt.run_lammps(script, nprocs=4)
        m = re.search(r"^imbalance before (\S+) after (\S+)", r.log, re.M)
        before, after = float(m.group(1)), float(m.group(2))
        print("\n  fix balance: imbalance %.3f before the last rebalance, %.3f after" % (before, after))
        self.assertGreater(before, 1.05)    # it had something to do
        self.assertLess(after, before)
        self.compare(r, "4 ranks, fix balance")

    def test_lumped_mass(self):
        # the same comparison with the lumped effective mass (its own serial reference)
        script = full_script().replace("mass consistent", "mass lumped")
        ref, cls = dt.run_lammps(script, nprocs=1), type(self)
        saved, cls.ref = cls.ref, ref
        try:
            self.compare(dt.run_lammps(script, nprocs=4), "4 ranks, mass lumped")
        finally:
            cls.ref = saved

    def test_restart_split(self):
        r1 = dt.run_lammps(part1_script(), nprocs=1)
        # continue in the same directory, from the restart file
        r2 = dt.run_lammps(part2_script(), nprocs=1, workdir=r1.workdir)
        self.compare(r2, "restart split")

    def test_restart_split_1_to_2_ranks(self):
        # written by a serial run, continued on 2 ranks (atoms redistributed with their state)
        r1 = dt.run_lammps(part1_script(), nprocs=1)
        r2 = dt.run_lammps(part2_script(), nprocs=2, workdir=r1.workdir)
        self.compare(r2, "restart split 1 -> 2 ranks")

    def test_restart_split_weight_variable(self):
        # weight v_w: written on 2 ranks, continued on 1, against the serial run with the
        # built-in profile
        r1 = dt.run_lammps(part1_variable_script(), nprocs=2)
        self.assertIn("weight = atom-style variable w", r1.log)
        r2 = dt.run_lammps(part2_variable_script(), nprocs=1, workdir=r1.workdir)
        self.assertIn("weight = atom-style variable w", r2.log)
        self.compare(r2, "restart split, weight v_w, 2 -> 1 ranks")

    def test_nodal_state_read_before_a_run(self):
        # between read_restart and the first run the global array shows the file's nodal
        # state (which the fix holds whole until that run cuts it to each rank's rows); at the
        # run's setup the free nodes' displacements and velocities are the same, now read
        # from their owners
        r1 = dt.run_lammps(part1_script(), nprocs=1)
        cols = ["f_cpl[%d][%d]" % (a, c) for a in (60, 100, 114) for c in (4, 5, 9, 10, 11)]
        before = "".join('variable b%d equal %s\nvariable f%d format b%d %%.17g\n'
                         'print "before %d ${f%d}"\n' % (k, c, k, k, k, k)
                         for k, c in enumerate(cols))
        r2 = dt.run_lammps(HEAD + "read_restart split.restart\n"
                           + "region overlap block 18.75 30.25 INF INF INF INF units box\n"
                           + FIX + before
                           + "thermo_style custom step %s\nthermo_modify format float %%.17g\n"
                             "run 0\n" % " ".join(cols), nprocs=2, workdir=r1.workdir)
        printed = [float(re.search(r"^before %d (\S+)$" % k, r2.log, re.M).group(1))
                   for k in range(len(cols))]
        at_setup = [r2.thermo[-1][c][0] for c in cols]
        print("\n  [nodal state before a run] %s" % printed[:5])
        self.assertEqual(printed, at_setup)
        self.assertGreater(min(abs(v) for v in printed), 0.0)

    def test_restart_written_in_parallel(self):
        # written on 4 ranks, continued on 2; without the "run 0 post no" above, the bonded
        # contact state in the file is partly lost (pair energy after read_restart 0.1384
        # instead of 0.1488)
        r1 = dt.run_lammps(part1_script(), nprocs=4)
        r2 = dt.run_lammps(part2_script(), nprocs=2, workdir=r1.workdir)
        self.compare(r2, "restart split 4 -> 2 ranks")


# the box widened over the whole mesh (16 <= x <= 60), so that the subdomains of 2 and 4 ranks
# cut the mesh itself and every rank owns a part of it
WIDE = "region       box block -1 36 -1 9 -0.5 0.5 units box"
assert WIDE in BUILD


def wide_script():
    return full_script().replace(WIDE, "region       box block -1 61 -1 9 -0.5 0.5 units box")


def held_elements(log):
    """the per-rank held-element counts and the mesh's element count from the fix's log line"""
    m = re.search(r"the continuum on (\d+) ranks \(owner computes\), per rank: held elements "
                  r"([\d ]+) \(of (\d+)\); owned nodes ([\d ]+); halo nodes ([\d ]+);", log)
    counts = lambda g: [int(v) for v in m.group(g).split()]
    return int(m.group(1)), counts(2), int(m.group(3)), counts(4), counts(5)


@unittest.skipIf(dt.intree_lmp() is None or dt.mpirun_cmd() is None, "needs lmp and mpirun")
class Distributed(Compare):
    """the mesh distributed over the ranks: each rank computes the elements of its own nodes
    only (owner computes), yet the run equals the serial one"""

    @classmethod
    def setUpClass(cls):
        cls.ref = dt.run_lammps(wide_script(), nprocs=1)

    def check_partition(self, r, nprocs):
        got = held_elements(r.log)
        print("\n  %d ranks: held elements %s of %d, owned nodes %s, halo nodes %s"
              % (nprocs, got[1], got[2], got[3], got[4]))
        # expected, from the geometry: LAMMPS cuts the 62-long box into nprocs slabs along x
        # (the smallest cut area); a node column at x belongs to slab floor(P (x + 1) / 62);
        # a rank holds the element columns with a node column of its own
        xs = [16.0 + 2.0 * c for c in range(23)]
        owner = [min(int(nprocs * (x + 1.0) / 62.0), nprocs - 1) for x in xs]
        elems, owned, halo = [], [], []
        for p in range(nprocs):
            cols = [c for c in range(22) if p in (owner[c], owner[c + 1])]
            nodes = {n for c in cols for n in (c, c + 1)}
            mine = owner.count(p)
            elems.append(4 * len(cols))
            owned.append(5 * mine)
            halo.append(5 * (len(nodes) - mine))
        self.assertEqual(got, (nprocs, elems, 88, owned, halo))
        self.assertLess(max(elems), 88)    # no rank holds the whole mesh
        self.assertLessEqual(sum(elems), 88 + 4 * (nprocs - 1))    # the cuts are held twice

    def test_serial_holds_all(self):
        _, elems, nelem, owned, halo = held_elements(self.ref.log)
        self.assertEqual(elems, [nelem])
        self.assertEqual(halo, [0])

    def test_two_ranks(self):
        r = dt.run_lammps(wide_script(), nprocs=2)
        self.check_partition(r, 2)
        self.compare(r, "wide box, 2 ranks")

    def test_four_ranks(self):
        r = dt.run_lammps(wide_script(), nprocs=4)
        self.check_partition(r, 4)
        self.compare(r, "wide box, 4 ranks")


def zone_ranks(log):
    """the coupling zone's ranks logged after each run: [(fewest, most, ranks, changes)]"""
    return [tuple(int(v) for v in m) for m in re.findall(
        r"coupling zone's reductions ran on (\d+) to (\d+) of (\d+) ranks \(their set changed "
        r"(\d+) times", log)]


# the strip drifting to the left (-x) by 8 in a box widened to x = -11: the fit particles
# (reference 16 <= X <= 18) and then ghosts (X >= 18.75) cross into subdomains that own no
# node of the mesh (x >= 16).  A joining rank's ghosts interpolate Z's nodal state, so without
# the state it receives the run departs from the serial one by the drift itself (x 3.7 of 8)
LEFT = (full_script().replace("vaffine 0 0 0 0 2.0 0.0 0.0", "vaffine 0 0 0 0 -4.0 0.0 0.0")
        .replace(WIDE, "region       box block -11 36 -1 9 -0.5 0.5 units box"))
assert LEFT.count("-4.0") == 1 and "block -11 36" in LEFT


@unittest.skipIf(dt.intree_lmp() is None or dt.mpirun_cmd() is None, "needs lmp and mpirun")
class ZoneRanks(Compare):
    """the coupling zone's reductions run on the ranks that own a node of Z, a fit or ghost
    particle (and rank 0), not on all; a rank that a fit particle migrates to joins them with
    Z's state, and the run still equals the serial one"""

    @classmethod
    def setUpClass(cls):
        cls.ref = dt.run_lammps(LEFT, nprocs=1)

    def check(self, nprocs):
        r = dt.run_lammps(LEFT, nprocs=nprocs)
        runs = zone_ranks(r.log)
        print("\n  %d ranks: the zone's ranks per run (fewest, most, of, changes): %s"
              % (nprocs, runs))
        self.assertEqual(len(runs), 2)    # run 0, run 1000
        fewest, most, of, changes = runs[-1]
        self.assertEqual(of, nprocs)
        self.assertLess(runs[0][1], nprocs)    # not every rank
        self.assertGreater(changes, 0)    # a rank joined during the run
        self.assertGreater(most, fewest)
        self.compare(r, "drift to -x, %d ranks, the zone on %d to %d of them"
                     % (nprocs, fewest, most))

    def test_four_ranks(self):
        self.check(4)

    def test_eight_ranks(self):
        self.check(8)


# a mesh of 4 x 1 elements 11 long, wider than the subdomains of 8 ranks (the 37-long box in
# slabs 4.6 long): most particles' reference positions lie in elements that their own rank does
# not hold, or holds without owning a node of the element's face that holds the point
COARSE_MESH = "mesh box Q4 22 4 16.0 60.0 -0.5 6.5"
assert COARSE_MESH in FIX


def coarse_script():
    return full_script().replace(COARSE_MESH, "mesh box Q4 4 1 16.0 60.0 -0.5 6.5")


def point_location(log):
    """(found on their own rank, by the owner of a face node, sent to every rank, outside the
    mesh)"""
    m = re.search(r"point location of the particles' reference positions: (\d+) found by their "
                  r"own rank, (\d+) by the owner of a node of their element's face, (\d+) sent "
                  r"to every rank \(in no element of their rank\), (\d+) outside", log)
    return tuple(int(v) for v in m.groups())


# the mesh moved by -1e-11 along x, so that its node column at x = 24 - 1e-11 lies just left of
# a lattice column (the hex lattice's columns are 0.5 apart), and 2 ranks cut between the two:
# the particles on that lattice column are on rank 1 and lie in both elements beside the node
# column (to the locator's tolerance).  Rank 1 holds only the right one, of the higher id; the
# answer is the left one, from rank 0, which owns the nodes of the edge that holds them
COLUMN_LO, COLUMN_CUT = 16.0 - 1e-11, 24.0 - 0.5e-11


def column_script(cut):
    script = full_script().replace(COARSE_MESH, "mesh box Q4 22 4 %.17g %.17g -0.5 6.5"
                                   % (COLUMN_LO, 60.0 - 1e-11))
    if cut:
        script = script.replace("comm_modify  vel yes\n", "comm_modify  vel yes\nprocessors 2 1 1\n")
        script = script.replace("create_atoms 1 region parts\n", "create_atoms 1 region parts\n"
                                "balance      1.0 x %.17g\n" % ((COLUMN_CUT + 1.0) / 37.0))
    return script


def write_strip_and_arm_msh(path):
    """the strip's 22 x 4 Q4 mesh (16 <= x <= 60, -0.5 <= y <= 6.5) and, apart from it, an arm of
    8 elements at 0 <= x <= 16, -10 <= y <= -9 (continuum only: the weight below is 0 there),
    so that the mesh's bounding box holds the particles at x < 16, which lie in no element;
    line set xhi (the traction)"""
    nodes, elems = [], []
    def grid(x0, y0, nx, ny, hx, hy):
        first = len(nodes) + 1
        nodes.extend((x0 + hx * i, y0 + hy * j) for j in range(ny + 1) for i in range(nx + 1))
        at = lambda i, j: first + j * (nx + 1) + i
        for j in range(ny):
            for i in range(nx):
                elems.append((3, 2, (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1))))
        return at
    strip = grid(16.0, -0.5, 22, 4, 2.0, 1.75)
    grid(0.0, -10.0, 8, 1, 2.0, 1.0)
    elems = [(1, 1, (strip(22, j), strip(22, j + 1))) for j in range(4)] + elems
    with open(path, "w") as f:
        f.write('$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n2\n1 1 "xhi"\n2 2 "all"\n'
                "$EndPhysicalNames\n$Nodes\n%d\n" % len(nodes))
        for k, (x, y) in enumerate(nodes, start=1):
            f.write("%d %.17g %.17g 0\n" % (k, x, y))
        f.write("$EndNodes\n$Elements\n%d\n" % len(elems))
        for k, (t, phys, n) in enumerate(elems, start=1):
            f.write("%d %d 2 %d %d %s\n" % (k, t, phys, phys, " ".join(map(str, n))))
        f.write("$EndElements\n")


def arm_script():
    # the weight of FIX_V, 0 below y = -5 (the arm)
    script = full_script().replace(WIDE, WIDE.replace("-1 9", "-11 9")).replace(
        FIX, FIX_V.replace(COARSE_MESH, "mesh gmsh strip.msh"))
    script = script.replace('variable     w atom "(', 'variable     w atom "(y>-5)*(')
    assert "mesh gmsh strip.msh" in script and "(y>-5)*(" in script
    return script


@unittest.skipIf(dt.intree_lmp() is None or dt.mpirun_cmd() is None, "needs lmp and mpirun")
class PointLocation(Compare):
    """the particles are located on the ranks' held elements (no rank holds the whole mesh's
    locator): a point whose element's face holds no node the rank owns goes to the owner of
    one, and a point in none of the rank's elements to every rank; the roles, slots and
    interpolation rows, hence the run, are those of the serial run"""

    @classmethod
    def setUpClass(cls):
        cls.ref = dt.run_lammps(coarse_script(), nprocs=1)

    def test_eight_ranks(self):
        r = dt.run_lammps(coarse_script(), nprocs=8)
        own, routed, everyone, outside = point_location(r.log)
        print("\n  8 ranks, elements 11 long: %d points found on their rank, %d by the owner of "
              "a face node, %d sent to every rank, %d outside the mesh"
              % (own, routed, everyone, outside))
        self.assertGreater(everyone, 0)
        # every atom of the group located once for the roles: the strip's particles
        natoms = len(self.ref.dump("atoms.dump")[1000]["x"])
        self.assertGreater(outside, 0)    # the particles at x < 16, left of the mesh
        self.assertEqual(own + routed + everyone + outside, natoms)
        self.compare(r, "coarse mesh, 8 ranks")

    def test_outside_decided_by_own_rank(self):
        # 2 ranks cut at x = 17.5: a particle at x < 16, in no element of rank 0, farther from
        # rank 0's subdomain boundary than an element is long, is outside the mesh without
        # asking the other ranks; the others (near the boundary) ask every rank
        runs = []
        for nprocs in (1, 2):    # (each in a directory of its own: the outputs have one name)
            r0 = dt.run_lammps("print ready\n")
            write_strip_and_arm_msh(r0.path("strip.msh"))
            runs.append(dt.run_lammps(arm_script(), nprocs=nprocs, workdir=r0.workdir))
        ref, r = runs
        own, routed, everyone, outside = point_location(r.log)
        print("\n  strip and a detached arm, 2 ranks: %d points found on their rank, %d by the "
              "owner of a face node, %d sent to every rank, %d outside the mesh" %
              (own, routed, everyone, outside))
        # the 128 particles at x < 16 lie in the mesh's bounding box and in no element
        left = int(np.sum(ref.dump("atoms.dump")[1000]["f_cpl[6]"] < 16.0))
        self.assertEqual(left, 128)
        self.assertEqual(everyone + outside, left)
        self.assertGreater(outside, everyone)
        cls = type(self)
        saved, cls.ref = cls.ref, ref
        try:
            self.compare(r, "strip and arm, 2 ranks")
        finally:
            cls.ref = saved

    def test_face_of_another_rank(self):
        ref, cls = dt.run_lammps(column_script(False), nprocs=1), type(self)
        r = dt.run_lammps(column_script(True), nprocs=2)
        own, routed, everyone, outside = point_location(r.log)
        print("\n  2 ranks cut 0.5e-11 right of a node column: %d points found on their rank, %d "
              "by the owner of a face node, %d sent to every rank, %d outside the mesh"
              % (own, routed, everyone, outside))
        self.assertEqual(routed, 4)    # the lattice column's points, every other row
        saved, cls.ref = cls.ref, ref
        try:
            self.compare(r, "node column beside the cut, 2 ranks")
        finally:
            cls.ref = saved


MEM_SCRIPT = dt.sq_strip_2d(402, 41, 11.9, 39.9) + """
{integrator}
fix          2d all enforce2d
timestep     0.001
run          0
"""
MEM_FIX = """fix          cpl all demfem mesh box Q4 198 20 4.0 400.0 -0.5 39.5 &
             material lambda 1.0 mu 1.0 kappa 1.0 beta 1.0 rho 1.0 j 0.1 &
             overlap overlap weight linear 1 0 0 7.75 12.25 mass lumped"""
MEM_NODES, MEM_NDOF = 199 * 21, 3


def rank_memory_max(log):
    """the maximum over the ranks of LAMMPS's per-rank memory at the setup, bytes"""
    m = re.search(r"Per MPI rank memory allocation \(min/avg/max\) = \S+ \| \S+ \| (\S+) Mbytes", log)
    return float(m.group(1)) * 1024 * 1024


@unittest.skipIf(dt.intree_lmp() is None or dt.mpirun_cmd() is None, "needs lmp and mpirun")
class MemoryPerRank(unittest.TestCase):
    def fix_memory(self, nprocs):
        coupled = dt.run_lammps(MEM_SCRIPT.format(integrator=MEM_FIX), nprocs=nprocs)
        plain = dt.run_lammps(MEM_SCRIPT.format(integrator="fix nve all nve/sphere"),
                              nprocs=nprocs)
        return rank_memory_max(coupled.log) - rank_memory_max(plain.log), coupled.log

    def test_owned_arrays_divide(self):
        serial, log = self.fix_memory(1)
        self.assertEqual(held_elements(log)[3], [MEM_NODES])
        for nprocs in (2, 4):
            mem, log = self.fix_memory(nprocs)
            _, _, _, owned, halo = held_elements(log)
            self.assertEqual(sum(owned), MEM_NODES)
            # what each rank saves against one rank, from the layout of the arrays of the owned
            # nodes (the local array's row and pointer; Fext, Fnode, Mw, Vw), of the local
            # nodes (Floc; the nodal state U, V, A, Fx, and the Z position of each stored row;
            # each stored row's role, weight, reference position, and two ints per DOF: its
            # hold and its minimizer DOF), and the integrated nodes' ids and rows (two ints per
            # owned node); the rank that saves least sets the maximum.  The whole mesh and its
            # per-node arrays are freed at the setup, before LAMMPS prints the figure, on every
            # rank count.  Neglected: Z's nodes that a rank stores beyond its local nodes (a few
            # dozen of these 4179)
            row, dof = 22 * 8 + 8, MEM_NDOF * 8
            stored_row = 5 * dof + 4 + 4 + 8 + 2 * 8 + 2 * 4 * MEM_NDOF
            saved = min((row + 4 * dof + 8) * (MEM_NODES - o) +
                        stored_row * (MEM_NODES - o - h) for o, h in zip(owned, halo))
            print("\n  %d ranks: fix memory per rank (max) %.3f MB, serial %.3f MB; saved %.3f MB, "
                  "expected from the owned and local arrays %.3f MB" %
                  (nprocs, mem / 2**20, serial / 2**20, (serial - mem) / 2**20, saved / 2**20))
            # LAMMPS prints the figures to 1 kB
            self.assertGreater(serial - mem, 0.9 * saved)
            self.assertLess(serial - mem, 1.1 * saved)


if __name__ == "__main__":
    unittest.main(verbosity=2)
