"""Shared helpers for the DEMFEM Python tests (pair physics, energy, consistency).

Environment (set by ctest; every one has a fallback for running a test by hand):

  DEMFEM_ROOT          repository root              (default: two levels above this file)
  DEMFEM_LMP           in-tree lmp with DEMFEM      (default: $ROOT/build/intree/build/lmp,
                                                     else the pristine lmp)
  DEMFEM_PRISTINE_LMP  pristine lmp (no DEMFEM)     (default: newest ~/.cache/demfem/build/lammps-*/lmp)
  DEMFEM_PLUGIN        demfemplugin.so              (default: $ROOT/build/plugin/ or
                                                     $ROOT/build/demfem/demfemplugin.so)
  DEMFEM_MPIRUN        mpirun command line          (default: "mpirun --oversubscribe", with the
                                                     OMPI_ALLOW_RUN_AS_ROOT variables set)
  DEMFEM_TEST_LOAD_PLUGIN  if set, every run starts with "plugin load <this path>" (to test a
                       plugin with the pristine lmp: DEMFEM_LMP=<pristine lmp>)
  DEMFEM_TEST_STYLES   pair styles to test, space separated
                       (default: "granular demfem/granular"; a style the lmp binary does not
                       know is reported as a skipped test, except when DEMFEM_REQUIRE_DEMFEM=1,
                       which turns a missing demfem/granular into a failure)

The tests run LAMMPS as a subprocess (``lmp -in ...``) so that the same code path serves
1, 2 or 4 MPI ranks, the in-tree build and the pristine build with ``plugin load``.
"""

import glob
import math
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.environ.get("DEMFEM_ROOT") or os.path.abspath(os.path.join(HERE, "..", ".."))


def _newest(pattern):
    hits = sorted(glob.glob(os.path.expanduser(pattern)), key=os.path.getmtime)
    return hits[-1] if hits else None


def pristine_lmp():
    p = os.environ.get("DEMFEM_PRISTINE_LMP")
    if p:
        return p
    return _newest("~/.cache/demfem/build/lammps-*/lmp")


def intree_lmp():
    p = os.environ.get("DEMFEM_LMP")
    if p:
        return p
    cand = os.path.join(ROOT, "build", "intree", "build", "lmp")
    if os.path.exists(cand):
        return cand
    return pristine_lmp()


def plugin_path():
    p = os.environ.get("DEMFEM_PLUGIN")
    if p:
        return p
    for sub in (("build", "plugin"), ("build", "demfem")):
        cand = os.path.join(ROOT, *sub, "demfemplugin.so")
        if os.path.exists(cand):
            return cand
    return None


def mpirun_cmd():
    m = os.environ.get("DEMFEM_MPIRUN")
    if m:
        return shlex.split(m)
    exe = shutil.which("mpirun") or shutil.which("mpiexec")
    if exe is None:
        return None
    return [exe, "--oversubscribe"]


def _env():
    env = dict(os.environ)
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    env.setdefault("OMP_NUM_THREADS", "1")
    # keep Open MPI quiet and local on shared CI machines
    env.setdefault("OMPI_MCA_btl_base_warn_component_unused", "0")
    env.setdefault("OMPI_MCA_rmaps_base_oversubscribe", "1")
    return env


_STYLE_CACHE = {}


def known_pair_styles(lmp, plugin=None):
    """Pair styles the given lmp binary knows (from ``lmp -h``), plus the plugin's if given."""
    key = (lmp, plugin)
    if key in _STYLE_CACHE:
        return _STYLE_CACHE[key]
    styles = set()
    try:
        out = subprocess.run([lmp, "-h"], capture_output=True, text=True, env=_env(),
                             timeout=60).stdout
        m = re.search(r"\* Pair styles:\s*\n(.*?)\n\s*\*", out, re.S)
        if m:
            styles.update(m.group(1).split())
    except (OSError, subprocess.SubprocessError):
        pass
    if plugin:
        # a plugin's styles are not in -h; ask LAMMPS after loading it
        r = run_lammps("plugin load %s\nplugin list\n" % plugin, lmp=lmp, check=False)
        for line in r.log.splitlines():
            m = re.match(r"\d+: pair style plugin (\S+)", line.strip())
            if m:
                styles.add(m.group(1))
    _STYLE_CACHE[key] = styles
    return styles


def test_styles():
    return os.environ.get("DEMFEM_TEST_STYLES", "granular demfem/granular").split()


def styles_from_argv():
    """Pair styles named by --style S / --style=S on the command line (removed from sys.argv,
    so that unittest.main() does not see them); test_styles() if none."""
    styles, argv = [], [sys.argv[0]]
    it = iter(sys.argv[1:])
    for a in it:
        if a == "--style":
            styles.append(next(it))
        elif a.startswith("--style="):
            styles.append(a.split("=", 1)[1])
        else:
            argv.append(a)
    sys.argv[:] = argv
    return styles or test_styles()


def preload_plugin():
    return os.environ.get("DEMFEM_TEST_LOAD_PLUGIN") or None


def style_available(style, lmp=None):
    lmp = lmp or intree_lmp()
    return lmp is not None and style in known_pair_styles(lmp, preload_plugin())


def skip_reason(style, lmp=None):
    """None if the style can be run; else a message. Fails hard when required but missing."""
    lmp = lmp or intree_lmp()
    if lmp is None or not os.path.exists(lmp):
        return "no lmp executable found (set DEMFEM_LMP)"
    if style_available(style, lmp):
        return None
    msg = "pair style %s not in %s" % (style, lmp)
    if style.startswith("demfem") and os.environ.get("DEMFEM_REQUIRE_DEMFEM") == "1":
        raise AssertionError(msg + " but DEMFEM_REQUIRE_DEMFEM=1")
    return msg


class LammpsError(RuntimeError):
    pass


class Result:
    """Outcome of one LAMMPS run: workdir, log text, thermo tables."""

    def __init__(self, workdir, log, returncode, stdout, stderr):
        self.workdir = workdir
        self.log = log
        self.returncode = returncode
        self.stdout = stdout
        self.stderr = stderr
        self._thermo = None

    @property
    def thermo(self):
        if self._thermo is None:
            self._thermo = parse_thermo(self.log)
        return self._thermo

    def path(self, name):
        return os.path.join(self.workdir, name)

    def dump(self, name):
        return read_dump(self.path(name))

    def errors(self):
        return [l for l in (self.log + "\n" + self.stdout).splitlines() if l.startswith("ERROR")]


def run_lammps(script, nprocs=1, lmp=None, workdir=None, check=True, files=None,
               args=(), timeout=600, loop_time=False):
    """Run ``script`` (input text) with ``nprocs`` MPI ranks; return a Result.

    files: dict name -> text written into the work directory before the run.
    A fresh temporary directory is used unless workdir is given.
    """
    lmp = lmp or intree_lmp()
    if workdir is None:
        workdir = tempfile.mkdtemp(prefix="demfem_test_")
    os.makedirs(workdir, exist_ok=True)
    for name, text in (files or {}).items():
        with open(os.path.join(workdir, name), "w") as fh:
            fh.write(text)
    inp = os.path.join(workdir, "in.test")
    pre = preload_plugin()
    if pre and "plugin load" not in script:
        script = "plugin load %s\n" % pre + script
    with open(inp, "w") as fh:
        fh.write(script)
    # screen output is kept (captured): with "-screen none" an ERROR can be lost when
    # LAMMPS aborts before the log file is flushed
    cmd = [lmp, "-in", "in.test", "-log", "log.lammps", "-nocite"]
    cmd += list(args)
    if nprocs > 1:
        mpi = mpirun_cmd()
        if mpi is None:
            raise LammpsError("no mpirun for an %d-rank run" % nprocs)
        cmd = mpi + ["-np", str(nprocs)] + cmd
    p = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, env=_env(),
                       timeout=timeout)
    logf = os.path.join(workdir, "log.lammps")
    log = ""
    if os.path.exists(logf):
        with open(logf) as fh:
            log = fh.read()
    r = Result(workdir, log, p.returncode, p.stdout, p.stderr)
    if check and (p.returncode != 0 or r.errors()):
        tail = "\n".join(log.splitlines()[-25:]) + "\n" + "\n".join(r.errors())
        raise LammpsError("LAMMPS failed (rc=%d) in %s\n%s\n%s\n%s"
                          % (p.returncode, workdir, tail, p.stdout[-2000:], p.stderr[-2000:]))
    return r


def parse_thermo(log):
    """List of thermo tables (one per run): dict column -> numpy array (float)."""
    runs = []
    lines = log.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("Per MPI rank memory") or line.startswith("  Time step"):
            pass
        toks = line.split()
        if toks and toks[0] == "Step" and i + 1 < len(lines):
            cols = toks
            rows = []
            i += 1
            while i < len(lines):
                t = lines[i].split()
                if len(t) != len(cols):
                    break
                try:
                    rows.append([float(x) for x in t])
                except ValueError:
                    break
                i += 1
            arr = np.array(rows, dtype=float).reshape(-1, len(cols))
            runs.append({c: arr[:, k] for k, c in enumerate(cols)})
            continue
        i += 1
    return runs


def read_dump(path):
    """Read a LAMMPS text custom dump. Returns dict timestep -> dict col -> array, sorted by id."""
    frames = {}
    with open(path) as fh:
        lines = fh.read().splitlines()
    i = 0
    while i < len(lines):
        if lines[i].startswith("ITEM: TIMESTEP"):
            step = int(lines[i + 1])
            n = int(lines[i + 3])
            j = i + 4
            while not lines[j].startswith("ITEM: ATOMS"):
                j += 1
            cols = lines[j].split()[2:]
            data = np.array([[float(x) for x in l.split()] for l in lines[j + 1:j + 1 + n]],
                            dtype=float).reshape(n, len(cols))
            if "id" in cols:
                data = data[np.argsort(data[:, cols.index("id")])]
            frames[step] = {c: data[:, k] for k, c in enumerate(cols)}
            i = j + 1 + n
        else:
            i += 1
    return frames


def read_vtu(path):
    """The fields of a dump_mesh VTU file: dict name -> flat array, and "points" (n x 3)."""
    with open(path) as fh:
        text = fh.read()
    out = {}
    for m in re.finditer(r'<DataArray[^>]*Name="([^"]+)"[^>]*>(.*?)</DataArray>', text, re.S):
        out[m.group(1)] = np.array([float(v) for v in m.group(2).split()])
    m = re.search(r'<Points>\s*<DataArray[^>]*>(.*?)</DataArray>', text, re.S)
    out["points"] = np.array([float(v) for v in m.group(1).split()]).reshape(-1, 3)
    return out



def sq_strip_2d(box_x, box_y, parts_x, parts_y):
    """The 2d square-lattice strip several fix demfem tests couple to a mesh: units lj,
    spheres of diameter 1 and mass 1 on the lattice sites of [0, parts_x] x [0, parts_y] in a
    box [-1, box_x] x [-1, box_y] (f f p), the pair style with the weight vector wdem (Hooke,
    no friction) and the overlap region 7.75 <= x <= 12.25.  The fix and the run follow."""
    return """
units        lj
dimension    2
atom_style   sphere
boundary     f f p
comm_modify  vel yes
lattice      sq 1.0 origin 0 0 0
region       box block -1 %g -1 %g -0.5 0.5 units box
create_box   1 box
region       parts block -0.1 %g -0.1 %g INF INF units box
create_atoms 1 region parts
set          group all diameter 1.0
set          group all mass 1.0
fix          wprop all property/atom d_wdem ghost yes
pair_style   demfem/granular weight wdem
pair_coeff   * * hooke 1000.0 0.0 tangential linear_nohistory 0.0 0.0
region       overlap block 7.75 12.25 INF INF INF INF units box
""" % (box_x, box_y, parts_x, parts_y)

def pair_header(style, plugin=None):
    """Lines that select the pair style (with ``plugin load`` if needed); pair_coeff follows."""
    s = ""
    if plugin:
        s += "plugin load %s\n" % plugin
    return s + "pair_style %s\n" % style


def rel_diff(a, b, scale=None):
    """max |a-b| / max(|b|) (or / scale)."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    s = scale if scale is not None else max(np.max(np.abs(b)), 1e-300)
    return float(np.max(np.abs(a - b)) / s)


def crossings(t, y):
    """Times where y changes sign (linear interpolation), as a list."""
    out = []
    for k in range(1, len(y)):
        if (y[k - 1] <= 0.0 < y[k]) or (y[k - 1] > 0.0 >= y[k]):
            f = y[k - 1] / (y[k - 1] - y[k])
            out.append(t[k - 1] + f * (t[k] - t[k - 1]))
    return out


def linfit(x, y):
    """Least-squares slope and intercept."""
    A = np.vstack([x, np.ones_like(x)]).T
    (m, c), *_ = np.linalg.lstsq(A, y, rcond=None)
    return float(m), float(c)


def packing_data(n=(8, 8, 8), spacing=1.0, rmin=0.5, rmax=0.56, jitter=0.03, vmax=0.1,
                 wmax=0.2, seed=12345, density=1.0, ntypes=1, dim=3):
    """LAMMPS data file (atom_style sphere) for a dense, polydisperse, randomly perturbed
    simple-cubic packing in a periodic box: neighbours overlap (rmin+rmax > spacing), atoms
    move and spin.  Deterministic for a given seed.  Returns the text."""
    rng = np.random.RandomState(seed)
    nx, ny, nz = n if dim == 3 else (n[0], n[1], 1)
    L = [nx * spacing, ny * spacing, nz * spacing if dim == 3 else 1.0]
    lines = ["DEMFEM test packing (seed %d)" % seed, "",
             "%d atoms" % (nx * ny * nz), "%d atom types" % ntypes, "",
             "0 %.17g xlo xhi" % L[0], "0 %.17g ylo yhi" % L[1],
             ("0 %.17g zlo zhi" % L[2]) if dim == 3 else "-0.5 0.5 zlo zhi",
             "", "Atoms # sphere", ""]
    vel = ["", "Velocities", ""]
    k = 0
    for i in range(nx):
        for j in range(ny):
            for l in range(nz):
                k += 1
                d = 2.0 * rng.uniform(rmin, rmax)
                p = np.array([i + 0.5, j + 0.5, l + 0.5]) * spacing
                p += rng.uniform(-jitter, jitter, 3)
                if dim == 2:
                    p[2] = 0.0
                t = 1 + (k - 1) % ntypes
                lines.append("%d %d %.17g %.17g %.17g %.17g %.17g"
                             % (k, t, d, density, p[0], p[1], p[2]))
                v = rng.uniform(-vmax, vmax, 3)
                w = rng.uniform(-wmax, wmax, 3)
                if dim == 2:
                    v[2] = 0.0
                    w[0] = w[1] = 0.0
                vel.append("%d %.17g %.17g %.17g %.17g %.17g %.17g" % ((k,) + tuple(v) + tuple(w)))
    return "\n".join(lines + vel) + "\n"


def compare_frames(a, b, keys=("x", "y", "z"), scale=None):
    """max |a-b| over keys / (scale or max |b| over keys); both frames sorted by id."""
    assert np.array_equal(a["id"], b["id"]), "different atom ids"
    num = max(float(np.max(np.abs(a[k] - b[k]))) for k in keys)
    den = scale if scale is not None else max(float(np.max(np.abs(b[k]))) for k in keys)
    return num / max(den, 1e-300)


def marshall_twist(style, lmp=None):
    """Twisting marshall with tangential mindlin on one Hertz contact, against its closed form.

    Two spheres of radius 1/2 (E = 1e5, nu = 0.3, friction mu_t = 0.5, no damping) at a fixed
    overlap d = 0.01 along x spin about x at +1 and -1; with no integrator the positions and
    spins stay put and the twist angle grows by 2 dt per step.  Marshall (J. Comput. Phys.
    228 (2009) 1541), eq. 32 and 44: k_tw = k_t a^2 / 2 with the Mindlin stiffness
    k_t = 8 G* a, and the torque is capped at (2/3) mu_t a F_n, with a = sqrt(R* d),
    F_n = (4/3) E* a d, R* = 1/4, E* = E / (2 (1 - nu^2)), G* = E / (4 (2 - nu)(1 + nu)).

    Returns (torque about x on atom 1 at steps 1..n (the smaller of the two, which are -+), twist angle at those steps, k_tw, the
    torque cap, a): the closed form is -min(k_tw angle, cap).
    """
    E, nu, mu, d, tstep, nsteps = 1.0e5, 0.3, 0.5, 0.01, 1.0e-3, 100
    a = math.sqrt(0.25 * d)
    estar, gstar = E / (2.0 * (1.0 - nu * nu)), E / (4.0 * (2.0 - nu) * (1.0 + nu))
    ktw = 0.5 * 8.0 * gstar * a * a * a
    mcrit = 2.0 / 3.0 * mu * a * (4.0 / 3.0 * estar * a * d)
    theta = 2.0 * tstep * np.arange(1, nsteps + 1)
    script = """units lj
atom_style sphere
atom_modify map array
boundary f f f
comm_modify vel yes
region box block -2 2 -2 2 -2 2
create_box 1 box
create_atoms 1 single {x1} 0 0
create_atoms 1 single {x2} 0 0
set group all diameter 1.0 density 1.0
set atom 1 omega 1 0 0
set atom 2 omega -1 0 0
{pair}pair_coeff * * hertz/material {E} 0.0 {nu} tangential mindlin NULL 0.0 {mu} twisting marshall damping viscoelastic
timestep {dt}
compute tq all property/atom tqx
compute tq1 all reduce min c_tq
thermo_style custom step c_tq1
thermo_modify format float %.17g
thermo 1
run {n}
""".format(x1=-0.5 + 0.5 * d, x2=0.5 - 0.5 * d, pair=pair_header(style), E=E, nu=nu, mu=mu,
           dt=tstep, n=nsteps)
    th = run_lammps(script, lmp=lmp).thermo[-1]
    return th["c_tq1"][1:], theta, ktw, mcrit, a
