#!/usr/bin/env python3
"""Run the ghost-force patch test cases (in.patch2d, in.patch3d), print the table, check it.

Usage: patch_test.py [--lmp PATH] [--short] [--no-check]
--short: the cases test.sh needs (2d: all weights at W = 8 and 16, translation, rotation at two
amplitudes; segment weights on the box Q4 mesh and on the lattice T3 mesh; 3d: linear at two
widths, step, translation; the random packing: linear at W = 8 and 16, cubic at 16).
--build-packing: make packing2d.data again (in.packing2d) and its affine constants
packing2d_affine.demfem (patch_random.py), then run the cases.
"""
import argparse
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)
from patch_residual import (residual, predicted_free_forces, predicted_node_residual,  # noqa: E402
                            line_node_residual, REF_G, last_block_avetime, last_block_dump,
                            mean_bond_force, tilted_interior, tilted_node_residual)
import patch_random  # noqa: E402

A = 1e-4    # strain amplitude


def run(lmp, dim, tag, wprof, W, G, t, off, under=0, cw="mean", quad=2, msh=None):
    mat = os.path.join(ROOT, "potentials", "hex2d_example.demfem" if dim == 2 else
                       "fcc_example.demfem")
    args = ["-var", "wprof", wprof, "-var", "W", "%.17g" % W, "-var", "off", "%.17g" % off,
            "-var", "under", str(under), "-var", "cw", cw, "-var", "quad", str(quad)]
    if msh:
        args += ["-var", "gmsh", "1", "-var", "msh", msh]
    if tag.startswith("rnd"):
        mat = patch_random.MATERIAL
        args += ["-var", "random", "1", "-var", "packing", patch_random.DATA]
    names = ["G%d%d" % (i + 1, j + 1) for i in range(dim) for j in range(dim)]
    for n, v in zip(names, np.ravel(G)):
        args += ["-var", n, "%.17g" % v]
    for k in range(dim):
        args += ["-var", "t%d" % (k + 1), "%.17g" % t[k]]
    lmp_run(lmp, "in.patch%dd" % dim, tag, args + ["-var", "mat", mat])


def lmp_run(lmp, inp, tag, args):
    """lmp -in HERE/inp with log.tag and -var tag tag"""
    args = [lmp, "-in", os.path.join(HERE, inp), "-log", "log.%s" % tag, "-screen", "none",
            "-var", "tag", tag] + args
    r = subprocess.run(args, capture_output=True, text=True)
    if r.returncode != 0:
        log = open("log.%s" % tag).read() if os.path.exists("log.%s" % tag) else ""
        sys.stderr.write(log[-3000:] + r.stdout[-2000:] + r.stderr[-2000:])
        raise SystemExit("lmp failed: %s" % tag)


OFF = 1.5    # ramp start inside the overlap by more than the bond length (1 d)
OFF_EDGE = 2.0    # ... and on an element edge (2d: h = 2), with s1 = s0 + W on one too
# contact weight rule and quadrature order of a case, if not mean and 2 (the segment cases:
# demfem_formulation.rst, sections 4.1-4.3)
OPTS = {}


def cases(short):
    """(tag, dim, weight, W, G, t, ref amplitude or None, offset of the ramp start)"""
    c = []
    G2 = A * REF_G[2]
    for off in (0, OFF):
        sfx = "" if off == 0 else "_off"
        for w in ("step", "linear", "cubic"):
            for W in (8, 16) if short else (8, 16, 32):
                c.append(("2d_%s_W%d%s" % (w, W, sfx), 2, w, W, G2, (0, 0), None, off))
    c.append(("2d_translation", 2, "linear", 8, np.zeros((2, 2)), (A, -0.5 * A), A, 0))
    for om in (A, 0.1 * A):
        c.append(("2d_rotation_%g" % om, 2, "linear", 8, np.array([[0, -om], [om, 0]]), (0, 0),
                  om, 0))
    G3 = A * REF_G[3]
    for w, W, off in ([("linear", 6, 0), ("linear", 12, 0), ("step", 6, 0), ("cubic", 6, 0),
                       ("cubic", 12, 0), ("linear", 6, OFF), ("linear", 12, OFF)] +
                      ([] if short else [("step", 12, 0), ("cubic", 6, OFF), ("cubic", 12, OFF),
                                         ("step", 6, OFF)])):
        c.append(("3d_%s_W%d%s" % (w, W, "" if off == 0 else "_off"), 3, w, W, G3, (0, 0, 0),
                  None, off))
    c.append(("3d_translation", 3, "linear", 6, np.zeros((3, 3)), (A, -0.5 * A, 0.3 * A), A, 0))
    # the mesh reaching 2 elements under the free particles: prescribed nodes fitted to fit
    # particles (their generalized force is read from the fix's per-atom columns 10-15)
    c.append(("2d_linear_W8_under", 2, "linear", 8, G2, (0, 0), None, 0))
    c.append(("2d_cubic_W8_off_under", 2, "cubic", 8, G2, (0, 0), None, OFF))
    c.append(("3d_linear_W6_under", 3, "linear", 6, G3, (0, 0, 0), None, 0))
    # segment weights (quad 3: exact for the cubic's integrands, and the rule the fitted cut
    # elements need), against the mean rule at the same placement; _cut: band ends inside
    # elements (off 1.5), integrated exactly by the fitted rule
    seg = [("linear", 8), ("linear", 16), ("cubic", 8), ("cubic", 16), ("step", 8)]
    if not short:
        seg = [(w, W) for w in ("step", "linear", "cubic") for W in (8, 16, 32)]
    for w, W in seg:
        for cw in ("segment", "mean"):
            if short and cw == "mean" and (w, W) != ("linear", 16):
                continue
            tag = "2d_%s_W%d_%s" % (w, W, "seg" if cw == "segment" else "mean2")
            c.append((tag, 2, w, W, G2, (0, 0), None, OFF_EDGE))
            OPTS[tag] = (cw, 3)
    for w in ("linear", "cubic") if not short else ("linear",):
        tag = "2d_%s_W16_seg_cut" % w
        c.append((tag, 2, w, 16, G2, (0, 0), None, OFF))
        OPTS[tag] = ("segment", 3)
    # 3d (full set only): FCC on H8 (h = a = sqrt 2), band ends on element faces
    if not short:
        for w in ("linear", "cubic"):
            for n in (4, 8):
                for cw in ("segment", "mean"):
                    tag = "3d_%s_W%da_%s" % (w, n, "seg" if cw == "segment" else "mean2")
                    c.append((tag, 3, w, n * np.sqrt(2.0), G3, (0, 0, 0), None, np.sqrt(2.0)))
                    OPTS[tag] = (cw, 3)
        # and at the widths of the 2d table, W = 8, 16, 32 d (the far band end inside elements)
        for w in ("linear", "cubic"):
            for W in (8, 16, 32):
                for cw in ("segment", "mean"):
                    tag = "3d_%s_W%d_%s" % (w, W, "seg" if cw == "segment" else "mean2")
                    c.append((tag, 3, w, W, G3, (0, 0, 0), None, np.sqrt(2.0)))
                    OPTS[tag] = (cw, 3)
    # free particles next to the ramp (off 0): their forces are the segment rule's
    c.append(("2d_linear_W8_seg_off0", 2, "linear", 8, G2, (0, 0), None, 0))
    OPTS["2d_linear_W8_seg_off0"] = ("segment", 3)
    # the T3 mesh of lattice_mesh.py (vertices on sites, edges on lattice lines)
    for w in ("linear", "cubic") if not short else ("linear",):
        for cw in ("segment", "mean"):
            tag = "2d_%s_W16_%s_T3" % (w, "seg" if cw == "segment" else "mean2")
            c.append((tag, 2, w, 16, G2, (0, 0), None, OFF_EDGE))
            OPTS[tag] = (cw, 3)
    if not short:
        S = A * np.array([[0, 1.0, 0], [1.0, 0, 0], [0, 0, 0]])
        c.append(("3d_shear_linear_W6", 3, "linear", 6, S, (0, 0, 0), None, 0))
    # the random bonded packing (patch_random.py): both rules, the ramp = the overlap band (free
    # particles next to it) and from an element edge 2 d inside (no free particle next to it)
    rnd = [(w, W, cw, off) for w in ("linear", "cubic") for W in (8, 16, 32)
           for cw in ("mean", "segment") for off in (0, OFF_EDGE)]
    if short:
        rnd = [("linear", 8, "mean", 0), ("linear", 16, "mean", 0), ("linear", 8, "segment", 0),
               ("linear", 16, "segment", 0), ("cubic", 16, "segment", OFF_EDGE)]
    for w, W, cw, off in rnd:
        tag = "rnd_%s_W%d_%s_off%d" % (w, W, "seg" if cw == "segment" else "mean", off)
        c.append((tag, 2, w, W, G2, (0, 0), None, off))
        OPTS[tag] = (cw, 3)
    return c


RND_BASE = "rnd_baseline"
# in.affine2d's G: upper triangular with the symmetric part of A REF_G[2] (its box cannot rotate)
G_BASE = A * np.array([[1.0, 0.1], [0.0, 0.5]])


def random_baseline(lmp, data):
    """The uncoupled periodic packing under the affine state (in.affine2d)."""
    g = ("G11", G_BASE[0, 0]), ("G12", G_BASE[0, 1]), ("G22", G_BASE[1, 1])
    lmp_run(lmp, "in.affine2d", RND_BASE, ["-var", "packing", patch_random.DATA] +
            [a for n, v in g for a in ("-var", n, "%.17g" % v)])
    return patch_random.baseline(RND_BASE, G_BASE, data)


# The conforming case (in.tilted2d): the T3 mesh of lattice_mesh.py --tilted, band ends parallel
# to the bond family at 60 degrees, ghosts from site column TILT_IO on.  Each case runs at +A and
# -A: half the difference is the residual of the linearized coupling (the O(A^2) forces of
# geometrically nonlinear contacts, which a small-strain continuum cannot balance, cancel; see the
# rigid rotation rows).  dt 1e-8: the imposing step kicks the particles by dt^2 f/m ~ (omega
# dt)^2 of the imposed field, 4e-8 of F_bar with in.patch2d's 1e-7 (linear in A: it survives the
# difference), 4e-10 here.
TILT_IO, TILT_DT = 10, 1e-8
TILT_LINE = 0.5 * np.sqrt(3.0)    # the spacing of the lattice lines at 60 degrees


def tilted_cases(short):
    """(tag, weight, W, contact weight, ramp start in line spacings): band ends on a lattice
    line (12) and off one (12.5, and s1 = s0 + W anywhere)"""
    c = [("tilt_linear_W16_seg", "linear", 16, "segment", 12),
         ("tilt_linear_W16_mean", "linear", 16, "mean", 12),
         ("tilt_cubic_W16_seg", "cubic", 16, "segment", 12),
         ("tilt_step_seg", "step", 16, "segment", 12.5)]
    if not short:
        c += [("tilt_linear_W%d_seg" % W, "linear", W, "segment", 12) for W in (8, 32)]
        c += [("tilt_cubic_W%d_seg" % W, "cubic", W, "segment", 12.5) for W in (8, 32)]
        c += [("tilt_linear_W16_seg_off", "linear", 16, "segment", 12.5)]
    return c


def run_tilted(lmp, tag, wprof, W, cw, start):
    s0 = start * TILT_LINE
    ipe = int(np.ceil((s0 + W) / TILT_LINE)) + 2    # every bond of a particle with w > 0
    ihi = 2 * ((ipe + 8) // 2)                         # the mesh 6 d or more past the lattice
    msh = "tilted_T3_%d.msh" % ihi
    if not os.path.exists(msh):
        subprocess.run([sys.executable, os.path.join(HERE, "lattice_mesh.py"), "--tilted",
                        str(TILT_IO), str(ihi), msh], check=True)
    mat = os.path.join(ROOT, "potentials", "hex2d_example.demfem")
    out = {}
    for sign, sfx in ((1, "_p"), (-1, "_m")):
        G = sign * A * REF_G[2]
        args = ["-var", "wprof", wprof, "-var", "W", "%.17g" % W, "-var", "s0", "%.17g" % s0,
                "-var", "cw", cw, "-var", "quad", "3", "-var", "io", str(TILT_IO),
                "-var", "ipe", str(ipe), "-var", "msh", msh, "-var", "mat", mat,
                "-var", "dt", "%g" % TILT_DT]
        for n, v in zip(("G11", "G12", "G21", "G22"), np.ravel(G)):
            args += ["-var", n, "%.17g" % v]
        lmp_run(lmp, "in.tilted2d", tag + sfx, args)
        step, nd = last_block_avetime("nodes.%s%s.txt" % (tag, sfx))
        inner = tilted_interior(nd[:, :2], nd[:, 6])
        step, a = last_block_dump("atoms.%s%s.txt" % (tag, sfx))
        free = (a["f_cpl[1]"] == 0) | (a["f_cpl[1]"] == 1)
        order = np.argsort(a["id"][free])
        out[sign] = (nd[inner, 4:6], np.c_[a["f_cpl[10]"][free], a["f_cpl[11]"][free]][order],
                     int((a["f_cpl[1]"] == 2).sum()), int(free.sum()), int(inner.sum()))
    fbar = mean_bond_force(A * REF_G[2])
    big = lambda f: float(np.linalg.norm(f, axis=1).max() / fbar)
    (np_, pp, ng, nf, nn), (nm, pm) = out[1], out[-1][:2]
    return dict(node=big(0.5 * (np_ - nm)), part=big(0.5 * (pp - pm)), node_single=big(np_),
                part_single=big(pp), nghost=ng, nfree=nf, nnodes=nn,
                pred=tilted_node_residual(wprof, s0, s0 + W, cw, TILT_IO, ipe, ihi))


def print_tilted(tilt):
    print("conforming mesh (in.tilted2d: lattice T3 mesh, band ends parallel to a bond family; "
          "quad 3), the linearized residual (runs at +A and -A) relative to F_bar, the run at +A "
          "alone, and node |f| predicted by patch_residual.tilted_node_residual (linear "
          "kinematics, exact continuum integral):")
    print("  %-24s %6s %5s %5s %10s %10s %10s %10s %10s" % (
        "case", "ghosts", "free", "nodes", "node |f|", "part |f|", "node (+A)", "part (+A)",
        "predicted"))
    for tag, r in tilt.items():
        print("  %-24s %6d %5d %5d %10.3e %10.3e %10.3e %10.3e %10.3e" % (
            tag, r["nghost"], r["nfree"], r["nnodes"], r["node"], r["part"], r["node_single"],
            r["part_single"], r["pred"]))


def checks_tilted(tilt):
    check, failed = checker()

    for tag, r in tilt.items():
        if tag.endswith("_mean"):
            # the mean rule's trapezoid error at a band end inside the bonds (s1 = s0 + 16 lies
            # between lattice lines): predicted 1.2e-2 with the continuum integrated exactly; the
            # fix integrates the elements cut by a band end point by point with the mean rule
            # (demfem_formulation.rst, section 4.2), so only the order of magnitude is checked
            check(0.5 * r["pred"] < r["node"] < 2.0 * r["pred"],
                  "%s: node residual %.3e within a factor 2 of the prediction %.3e" % (
                      tag, r["node"], r["pred"]))
            continue
        check(r["pred"] < 1e-12, "%s: predicted node residual %.2e < 1e-12 (exact)" % (
            tag, r["pred"]))
        check(max(r["node"], r["part"]) < 1e-8,
              "%s: linearized residual %.2e (nodes), %.2e (particles) < 1e-8" % (
                  tag, r["node"], r["part"]))
        # the single run's residual is the O(A) geometric term: below A relative to F_bar
        check(r["node_single"] < A, "%s: the run at +A alone %.2e < A" % (tag, r["node_single"]))
    return len(failed)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lmp", default=os.environ.get("DEMFEM_LMP") or
                    os.path.join(ROOT, "build", "intree", "build", "lmp"))
    ap.add_argument("--short", action="store_true")
    ap.add_argument("--no-check", action="store_true")
    ap.add_argument("--build-packing", action="store_true")
    args = ap.parse_args()
    res, rnd = {}, {}
    t0 = time.time()
    if args.build_packing:
        lmp_run(args.lmp, "in.packing2d", "packing2d", [])
        patch_random.write_data("packing2d.dump", patch_random.DATA)
        ids, R, X, L, V, c = patch_random.load()
        patch_random.write_material(patch_random.MATERIAL, c, V, len(X))
    data = patch_random.load()
    base = random_baseline(args.lmp, data)
    print("%-26s %6s %6s %4s %5s %8s %10s %10s %10s %10s %8s %10s" % (
        "case", "ghosts", "free", "fit", "nodes", "F_bar", "part |f|", "part |t|", "node |f|",
        "node |m|", "x(node)", "|f-pred|"))
    for tag, dim, wprof, W, G, t, ref, off in cases(args.short):
        cw, quad = OPTS.get(tag, ("mean", 2))
        msh = None
        if tag.endswith("_T3"):
            # from x = 9 (the particles at 8.5 stay free: no prescribed node) past the lattice
            msh = "lattice_T3.msh"
            subprocess.run([sys.executable, os.path.join(HERE, "lattice_mesh.py"), "9",
                            str(2 * int((8.25 + off + W + 1.6 + 6.0) / 2) + 1), msh], check=True)
        run(args.lmp, dim, tag, wprof, W, G, t, off, 2 if tag.endswith("_under") else 0, cw, quad,
            msh)
        if tag.startswith("rnd"):
            rnd[tag] = patch_random.strip(tag, G, wprof, 8.25 + off, 8.25 + off + W, cw, data, base)
            rnd[tag]["W"] = W
            continue
        r = residual(dim, tag, G, ref)
        # the free particles' residual predicted from the bond law and the weights alone
        xo0 = 8.25 if dim == 2 else 4.3
        per = (8 * np.sqrt(3.0),) if dim == 2 else (3 * np.sqrt(2.0),) * 2
        meas, pred = predicted_free_forces(dim, tag, G, t, wprof, xo0 + off, xo0 + off + W, per,
                                           cw)
        r["pred_err"] = np.abs(meas - pred).max() / r["fbar"]
        if tag in OPTS and dim == 2 and not tag.endswith("_T3"):    # the nodes (2d box Q4)
            r["node_pred"] = predicted_node_residual(wprof, xo0 + off, xo0 + off + W, cw)
        res[tag] = r
        print("%-26s %6d %6d %4d %5d %8.4g %10.3e %10.3e %10.3e %10.3e %8.2f %10.2e" % (
            tag, r["nghost"], r["nfree"], r["nfit"], r["nnodes"], r["fbar"], r["part_f"],
            r["part_t"], r["node_f"], r["node_t"], r["node_f_x"], r["pred_err"]))
    print("(residuals relative to the mean bond force F_bar of the strain of amplitude %g; "
          "torques to F_bar d/2; %.1f s)" % (A, time.time() - t0))
    print("segment weights against the mean rule, ramp from an element edge 2 d inside the "
          "overlap (quad 3); node |f| measured and predicted (patch_residual."
          "predicted_node_residual, linear kinematics, exact continuum integral):")
    for tag in OPTS:
        if tag in res:
            r = res[tag]
            pred = ("%.3e" % r["node_pred"]) if "node_pred" in r else "      -  "
            print("  %-26s node |f| %.3e  predicted %s  part |f| %.2e" % (
                tag, r["node_f"], pred, r["part_f"]))
    tilt = {c[0]: run_tilted(args.lmp, *c) for c in tilted_cases(args.short)}
    print_tilted(tilt)
    if "2d_linear_W16_seg" in res:
        print("patch residual segment hex2d box Q4: %.3e" % mx_f(res["2d_linear_W16_seg"]))
    r = tilt["tilt_linear_W16_seg"]
    print("patch residual segment hex2d: %.3e" % max(r["node"], r["part"]))
    print_random(data, base, rnd)
    if args.no_check:
        return 0
    n = checks(res) + checks_random(data, base, rnd) + checks_tilted(tilt)
    print("patch test checks (with the random packing's): %d failed" % n)
    return 1 if n else 0


def print_random(data, base, rnd):
    c = data[5]
    print("random bonded packing (packing2d.data, %d discs, %d bonds, z = %.3f): affine constants "
          "lambda %.6g mu %.6g kappa %.6g beta %.6g; isotropy residual |C - C_iso|/|C| = %.2e" % (
              len(data[2]), c["nbonds"], c["z"], c["lam"], c["mu"], c["kappa"], c["beta"],
              c["iso_res"]))
    print("  stress of the affine state (xx yy xy): LAMMPS %s, bond sum %s, isotropic fit %s; "
          "LAMMPS - bond sum %.2e, isotropic fit - bond sum %.2e (of max |sigma|)" % (
              np.array2string(base["s_lmp"], precision=6), np.array2string(base["s_bond"], precision=6),
              np.array2string(base["s_iso"], precision=6), base["s_lmp_err"], base["s_iso_err"]))
    print("  baseline (uncoupled, F_bar = %.4g): particle |f| max %.3f rms %.3f, |t| max %.3f; "
          "node (2 x 2 Q4 pull-back, %d nodes) max %.3f rms %.3f; measured - predicted %.1e; "
          "stress fluctuation T_a = |e_x.(sum_p N_a S_p - h^2 sigma)| max %.3f rms %.3f F_bar d" % (
              base["fbar"], base["part_max"], base["part_rms"], base["torque_max"], base["nnodes"],
              base["node_max"], base["node_rms"], base["f_err"], base["T_max"], base["T_rms"]))
    print("%-26s %5s %5s %15s %15s %9s %15s %15s %19s %19s %8s" % (
        "case", "free", "band", "region max/rms", "band max/rms", "band cpl", "node max/rms",
        "own max/rms", "cpl max/rms", "cpl(sig_bond)", "pred err") + " ramp cpl rms x W")
    for tag, r in rnd.items():
        print("%-26s %5d %5d %6.3f / %6.3f %6.3f / %6.3f %9.2e %6.3f / %6.3f %6.3f / %6.3f "
              "%8.2e / %8.2e %8.2e / %8.2e %8.1e %8.3f" % (
                  tag, r["n_region"], r["n_band"], r["region_max"], r["region_rms"], r["band_max"],
                  r["band_rms"], r["band_excess"], r["node_max"], r["node_rms"], r["node_own_max"],
                  r["node_own_rms"], r["node_cpl_max"], r["node_cpl_rms"],
                  r["node_cpl_bondstress_max"], r["node_cpl_bondstress_rms"],
                  max(r["pred_err"], r["node_pred_err"]), r["band_node_cpl_rms_W"]))
    print("(/ F_bar; region: free particles whose bonds all have weight 1, band: the other free "
          "particles, band cpl: their largest |f - f_own|; node: interior free nodes, own: the "
          "pull-back of w times the packing's own non-affine forces, cpl = node - own; "
          "cpl(sig_bond): the same predicted with the packing's bond-sum stress in the continuum; "
          "ramp cpl rms x W: over the nodes inside the ramp, in F_bar d, against T_a rms)")
    r = rnd.get("rnd_linear_W16_seg_off0")
    if r:
        print("patch residual random packing (linear, segment, W = 16 d): node coupling part "
              "rms %.3e max %.3e, packing's own rms %.3e (/ F_bar)" % (
                  r["node_cpl_rms"], r["node_cpl_max"], r["node_own_rms"]))


def checks_random(data, base, rnd):
    """The random packing's checks (README.md, "Random bonded packing"); returns the failures."""
    check, failed = checker()

    # the closed forms on the hexagonal lattice against demfem_calibrate.py's file (computed from
    # LAMMPS runs of the lattice), and the committed file against the packing
    h = patch_random.hex_check()
    ref = patch_random.read_material(os.path.join(ROOT, "potentials", "hex2d_example.demfem"))
    key = {"lambda": "lam", "mu": "mu", "kappa": "kappa", "beta": "beta", "rho": "rho", "j": "j"}
    e = max(abs(h[v] - ref[k]) / abs(ref[k]) for k, v in key.items())
    check(e < 1e-9, "affine constants of the hex lattice = potentials/hex2d_example.demfem "
          "(relative %.1e < 1e-9)" % e)
    c, mat = data[5], patch_random.read_material()
    e = max(abs(c[v] - mat[k]) / abs(mat[k]) for k, v in key.items())
    check(e < 1e-12, "packing2d_affine.demfem = the constants of packing2d.data (%.1e)" % e)
    # the bond network: the pair style bonds the pairs the module finds, and no pair is within
    # 1e-9 of the threshold (a position round-off cannot change the network)
    log = open("log.%s" % RND_BASE).read().splitlines()
    k = max(i for i, l in enumerate(log) if l.split()[:2] == ["Step", "PotEng"])
    nb = float(log[k + 1].split()[2]) * len(data[2])    # c_pg[2]: bonds per atom (lj)
    check(abs(nb - c["nbonds"]) < 1e-6 and c["closest"] > 1e-9,
          "bonds: LAMMPS %.0f, patch_random %d; closest gap to bond/tol %.1e" % (
              nb, c["nbonds"], c["closest"]))
    # the stress LAMMPS reports for the affine state = the bond sum, up to the O(A) geometric
    # term (|G| = 1.1 A); the material's isotropic stress is off by about the isotropy residual
    # of the stiffness (3.6e-3 against 3.9e-3 here; 9.8e-3 against 1.15e-2 for a second seed)
    check(base["s_lmp_err"] < 2 * A, "stress: LAMMPS = bond sum to %.2e < 2 A" % base["s_lmp_err"])
    e = np.abs(base["s_iso"] - base["s_lmp"]).max() / np.abs(base["s_lmp"]).max()
    check(e < 2 * c["iso_res"] + 2 * A, "stress: isotropic fit (the material file) = LAMMPS to "
          "%.2e < 2 x the isotropy residual %.2e + 2 A" % (e, c["iso_res"]))
    # the uncoupled packing is not in equilibrium under the affine state, and its forces are
    # the bond law's non-affine forces
    check(base["f_err"] < A and base["part_rms"] > 0.1,
          "baseline: non-affine forces rms %.3f F_bar, = bond-law prediction to %.1e < A" % (
              base["part_rms"], base["f_err"]))
    e = max(max(r["pred_err"], r["node_pred_err"]) for r in rnd.values())
    check(e < A, "random strips: free-particle and node residuals = prediction to %.1e < A" % e)
    e = max(r["region_excess"] for r in rnd.values())
    check(e < A, "random strips: particles with every bond weight 1 carry the packing's own "
          "force (coupled - uncoupled %.1e < A)" % e)
    # next to a linear ramp at the overlap start, what the coupling adds to a free particle is
    # sum_j (w_ij - 1) F_ij, exactly proportional to 1/W for both rules
    for cw in ("mean", "seg"):
        a, b = rnd["rnd_linear_W8_%s_off0" % cw], rnd["rnd_linear_W16_%s_off0" % cw]
        q = b["band_excess"] / a["band_excess"]
        check(0.49 < q < 0.51, "random, linear, %s: free particles next to the band, coupling "
              "part W=16/W=8 = %.4f (theory 1/2)" % (cw, q))
        # the nodes: the coupling's part falls as 1/W (it is grad w times the element-scale
        # fluctuation of the packing's stress; the rms over the band's nodes, ~1/2)
        q = b["node_cpl_rms"] / a["node_cpl_rms"]
        check(0.4 < q < 0.65, "random, linear, %s: nodes, coupling part rms W=16/W=8 = %.3f "
              "(~1/2)" % (cw, q))
    # inside a linear ramp the coupling's nodal part is grad w times the element-scale
    # fluctuation of the packing's stress: rms x W = rms T_a of the uncoupled packing (the
    # sampling error of an rms over 57 .. 285 nodes is 4 .. 9 %, and the ramp's end nodes differ)
    for tag, r in rnd.items():
        if tag.startswith("rnd_linear"):
            q = r["band_node_cpl_rms_W"] / base["T_rms"]
            check(0.75 < q < 1.25, "%s: nodes inside the ramp, coupling part rms x W = %.3f "
                  "F_bar d = %.2f x the stress fluctuation T_a (rms %.3f)" % (
                      tag, r["band_node_cpl_rms_W"], q, base["T_rms"]))
    for tag, r in rnd.items():
        if r["W"] >= 16:
            check(r["node_max"] < base["node_max"] and r["node_cpl_rms"] < 0.2 * r["node_own_rms"],
                  "%s: nodes max %.3f < uncoupled %.3f; coupling part rms %.3f < 0.2 x own %.3f"
                  % (tag, r["node_max"], base["node_max"], r["node_cpl_rms"], r["node_own_rms"]))
    return len(failed)


def checker():
    """check(ok, msg) prints the outcome and appends failures to the list returned with it"""
    failed = []

    def check(ok, msg):
        print("%s: %s" % ("ok    " if ok else "FAILED", msg))
        if not ok:
            failed.append(msg)
    return check, failed


def mx(r):
    return max(r["part_f"], r["part_t"], r["node_f"], r["node_t"])


def mx_f(r):
    """the largest residual force (free particles and free nodes)"""
    return max(r["part_f"], r["node_f"])


def checks(res):
    check, failed = checker()

    for d in ("2d", "3d"):
        # a uniform translation loads no bond and no element: round-off only (the normal stretch
        # is a difference of distances ~|X| ~ 30 d: 1e-16 * 30 / A ~ 3e-11 of F_bar)
        r = res["%s_translation" % d]
        check(mx(r) < 1e-9, "%s translation: residual %.2e < 1e-9" % (d, mx(r)))
    # a rigid rotation: zero in the linear theory; the imposed field X + Omega x X stretches
    # bonds at O(Omega^2) (and the springs' rate uses the rotated normal), so the residual
    # relative to F_bar(Omega) is O(Omega): at most a few Omega, and 10x smaller at Omega/10
    r1, r2 = res["2d_rotation_%g" % A], res["2d_rotation_%g" % (0.1 * A)]
    check(mx(r1) < 10 * A, "2d rigid rotation %g: residual %.2e < 10 Omega" % (A, mx(r1)))
    check(mx(r2) < 0.2 * mx(r1) and mx(r2) < 10 * 0.1 * A,
          "2d rigid rotation: residual falls with Omega (%.2e -> %.2e)" % (mx(r1), mx(r2)))
    # the free particles' residual is what the bond law and the contact weights predict,
    # sum_bonds (w_i + w_j)/2 F_b (patch_residual.predicted_free_forces, computed in Python from
    # the lattice and the weight profile), up to the O(A) geometric nonlinearity: < A
    for tag in [k for k in res if "rotation" not in k and "translation" not in k and
                "shear" not in k]:
        e = res[tag]["pred_err"]
        if e >= A:
            check(False, "%s: free-particle forces differ from the bond-law prediction by %.2e"
                  % (tag, e))
    check(all(res[k]["pred_err"] < A for k in res if "rotation" not in k and
              "translation" not in k and "shear" not in k),
          "free-particle residuals = bond-law prediction sum (w_i+w_j)/2 F_b to < A (max %.2e)" %
          max(res[k]["pred_err"] for k in res if "rotation" not in k and "translation" not in k
              and "shear" not in k))
    # the sharp split is not ghost-force free (~1 contact force: demfem_formulation.rst, section 15.1)
    s8 = res["2d_step_W8"]
    check(mx(s8) > 0.1, "2d step: residual %.3f of a bond force is O(1)" % mx(s8))
    # linear blend: the residual falls roughly as d / W (ratio 1/2 from W = 8 to 16)
    l8, l16 = res["2d_linear_W8"], res["2d_linear_W16"]
    q = mx(l16) / mx(l8)
    check(0.3 < q < 0.75, "2d linear: residual(W=16)/residual(W=8) = %.3f, ~ 1/2 (0.3 .. 0.75)" % q)
    check(mx(l8) < 0.25 * mx(s8), "2d linear W=8 (%.3g) well below step (%.3g)" % (mx(l8), mx(s8)))
    l6, l12 = res["3d_linear_W6"], res["3d_linear_W12"]
    q3 = mx(l12) / mx(l6)
    check(0.3 < q3 < 0.75, "3d linear: residual(W=12)/residual(W=6) = %.3f, ~ 1/2" % q3)
    check(mx(l6) < 0.5 * mx(res["3d_step_W6"]), "3d linear W=6 below step")
    # ramp starting > 1 bond length inside the overlap: every bond of a free particle has weight
    # 1 and the lattice is in exact equilibrium there; what is left on the free particles is the
    # O(A) geometric term of imposing the linear field on nonlinear bonds: < 10 A
    for d, ws in (("2d", ("step", "linear", "cubic")), ("3d", ("linear",))):
        for w in ws:
            r = res["%s_%s_W8_off" % (d, w)] if d == "2d" else res["3d_linear_W6_off"]
            p = max(r["part_f"], r["part_t"])
            check(p < 10 * A, "%s %s, ramp inside the overlap: free-particle residual %.2e < 10 A"
                  % (d, w, p))
    # ... and the nodal residual of the linear blend still falls as d / W (kinks of w at s0, s1)
    for d, (a, b) in (("2d", ("2d_linear_W8_off", "2d_linear_W16_off")),
                      ("3d", ("3d_linear_W6_off", "3d_linear_W12_off"))):
        q = mx(res[b]) / mx(res[a])
        check(0.3 < q < 0.75, "%s linear, ramp inside the overlap: ratio %.3f ~ 1/2" % (d, q))
    # the cubic weight (continuous gradient): the kink error is gone, the residual falls
    # faster than d / W -- theory (d / W)^2, ratio 1/4 when W doubles
    for a, b in (("2d_cubic_W8_off", "2d_cubic_W16_off"), ("3d_cubic_W6", "3d_cubic_W12")):
        q = mx(res[b]) / mx(res[a])
        check(q < 0.4, "%s -> %s: ratio %.3f < 0.4 (theory 1/4)" % (a, b, q))
    # prescribed nodes under the free particles: the fit of an affine field is exact, the
    # continuum share there is 0 and no ghost lies in their elements, so the fit particles'
    # generalized force is their own contact force and the residuals are those of the mesh
    # that starts at the overlap, to round-off
    for a, b in (("2d_linear_W8_under", "2d_linear_W8"), ("2d_cubic_W8_off_under", "2d_cubic_W8_off"),
                 ("3d_linear_W6_under", "3d_linear_W6")):
        ok = res[a]["nfit"] > 0 and abs(mx(res[a]) - mx(res[b])) < 1e-9
        check(ok, "%s (%d fit particles): max residual %.6e = that of %s (%.6e)" % (
            a, res[a]["nfit"], mx(res[a]), b, mx(res[b])))
    # segment weights: the measured nodal residual is the one predicted from the lattice, the
    # bond law and the mesh alone (linear kinematics, exact continuum integral), up to the O(A)
    # geometric nonlinearity (relative 10 A), with the band ends on element edges and, fitted,
    # inside elements (_cut); the mean rule at the same placement too
    for tag in [k for k in res if "node_pred" in res[k]]:
        r = res[tag]
        e = abs(r["node_f"] - r["node_pred"]) / r["node_pred"]
        check(e < 10 * A, "%s: node residual %.4e = prediction %.4e (relative %.1e < 10 A)" % (
            tag, r["node_f"], r["node_pred"], e))
    # the segment rule halves the mean rule's nodal residual of the linear ramp (prediction:
    # exactly 1/2 in linear kinematics), and it falls as d / W
    q = res["2d_linear_W16_seg"]["node_f"] / res["2d_linear_W16_mean2"]["node_f"]
    check(0.45 < q < 0.55, "2d linear W=16: segment / mean = %.3f (theory 1/2)" % q)
    q = res["2d_linear_W16_seg"]["node_f"] / res["2d_linear_W8_seg"]["node_f"]
    check(0.4 < q < 0.6, "2d linear segment: residual(W=16)/residual(W=8) = %.3f (d / W: 1/2)" % q)
    # on the lattice T3 mesh the shape functions are affine along every bond: the segment rule
    # removes the product term and leaves 1/19 of the mean rule's residual (the band ends)
    q = res["2d_linear_W16_seg_T3"]["node_f"] / res["2d_linear_W16_mean2_T3"]["node_f"]
    check(q < 0.1, "2d linear W=16, lattice T3 mesh: segment / mean = %.3f < 0.1" % q)
    # what section 4.3 says would make it exact on this Q4 mesh: bonds that see the field along
    # their segment (term (a) alone, computed from the lattice, bond law and mesh): round-off
    for w in ("linear", "cubic"):
        a = line_node_residual(w, 8.25 + OFF_EDGE, 8.25 + OFF_EDGE + 16)
        check(a < 1e-12, "2d %s W=16, Q4, bonds integrated along their segment (not "
              "implemented; computed): node residual %.1e < 1e-12" % (w, a))
    print("patch test checks: %d failed" % len(failed))
    return len(failed)


if __name__ == "__main__":
    sys.exit(main())
