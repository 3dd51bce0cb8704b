#!/usr/bin/python3
"""Drive a coupled fix demfem run from Python through the `lammps` module, read the FE
nodal field into numpy arrays, and plot it with matplotlib.

The run is examples/fix-demfem-basic/in.strip (a bonded hex strip coupled to a 22 x 4 Q4
mesh, traction on the far face).  Nodal data come from the fix's local array, a numpy view of
the rows of its global array (one row per node, doc/src/fix_demfem.rst): columns 1-2
reference position, 4-5 displacement, 9 microrotation, 10-11 velocity, 16-17 pulled-back
nodal force.

    /usr/bin/python3 demfem_python.py [nsteps]     (writes fe_field.png)
"""
import os
import sys

import numpy as np
from lammps import lammps, LMP_STYLE_GLOBAL, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY, LMP_TYPE_VECTOR

HERE = os.path.dirname(os.path.abspath(__file__))
STRIP = os.path.join(HERE, "..", "fix-demfem-basic", "in.strip")


def nodal_array(lmp, fix_id, cols):
    """Columns `cols` (1-based as in the doc) of the fix's nodal rows, one row per node: a
    copy of the numpy view (rank 0 holds all rows), which later runs keep updating."""
    view = lmp.numpy.extract_fix(fix_id, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
    return view[:, [c - 1 for c in cols]].copy()


def run(nsteps):
    lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite",
                          "-var", "nsteps", str(nsteps), "-var", "out", str(nsteps)])
    lmp.file(STRIP)
    field = {
        "X": nodal_array(lmp, "cpl", (1, 2)),
        "u": nodal_array(lmp, "cpl", (4, 5)),
        "phi": nodal_array(lmp, "cpl", (9,))[:, 0],
        "v": nodal_array(lmp, "cpl", (10, 11)),
        "f": nodal_array(lmp, "cpl", (16, 17)),
        "energy": lmp.extract_fix("cpl", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 5),   # f_cpl[6]
    }
    # the last node's u_x through LAMMPS's own variable evaluator (the global array), and
    # through the element-by-element path of the lammps module, as cross-checks
    nnodes = len(field["X"])
    lmp.command(f"variable ulast equal f_cpl[{nnodes}][4]")
    field["u_last_var"] = lmp.extract_variable("ulast", None, 0)
    field["u_last_elem"] = lmp.extract_fix("cpl", LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY, nnodes - 1, 3)
    lmp.close()
    return field


def plot(field, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    X, u, phi = field["X"], field["u"], field["phi"]
    scale = 0.2 * (X[:, 0].max() - X[:, 0].min()) / max(np.abs(u).max(), 1e-300)
    fig, ax = plt.subplots(figsize=(8, 2.4))
    sc = ax.scatter(X[:, 0] + scale * u[:, 0], X[:, 1] + scale * u[:, 1], c=phi, cmap="coolwarm", s=18)
    ax.scatter(X[:, 0], X[:, 1], s=2, c="0.7")
    fig.colorbar(sc, ax=ax, label="microrotation $\\varphi_z$")
    ax.set_aspect("equal")
    ax.set_title(f"fix demfem FE nodes, displacement x {scale:.3g} (grey: reference)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    nsteps = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
    field = run(nsteps)
    print(f"{len(field['X'])} nodes; max |u| = {np.abs(field['u']).max():.6g}, max |phi| = "
          f"{np.abs(field['phi']).max():.6g}, max |v| = {np.abs(field['v']).max():.6g}; "
          f"partitioned energy {field['energy']:.10g}")
    plot(field, "fe_field.png")
    print("wrote fe_field.png")
