#!/usr/bin/env python3
"""The random-packing case of the patch test (README.md, "Random bonded packing").

The packing (packing2d.data, made by in.packing2d) is bonded at every pair with gap <= TOL
(pair demfem/granular bond/tol), stress free.  This module computes, from its bond network and
the bond law alone (linear kinematics, microrotation = macro-rotation):
  * the affine (bond-sum) micropolar constants: under a uniform micropolar strain eps_kl every
    bond r = X_j - X_i (length l, direction n) has the contact displacement delta_l = r_k eps_kl
    and carries F = kbn (n.delta) n + kbt (delta - (n.delta) n) (the force on i); the stress
    sigma_kl = V^-1 sum r_k F_l = C_klmn eps_mn defines C, fitted by the isotropic
    lambda d_kl d_mn + (mu + kappa) d_km d_ln + mu d_kn d_lm in the Frobenius norm (the
    isotropy residual |C - C_iso| / |C| is what a finite packing is away from isotropy);
    beta from the rolling springs, V^-1 sum kbr R_eff^2 l^2 n n, isotropic part;
  * the residuals of the coupled strip (in.patch2d with -var packing): the free particles'
    forces sum_j w_c F_ij, and the nodal residual sum_ghosts N_a f_g - int (1-w) grad N_a . sigma,
    as patch_residual.predicted_free_forces / predicted_node_residual do for the lattice;
  * the baseline of the packing without coupling: the non-affine force sum_j F_ij on every
    particle (not zero in a random packing), and its pull-back sum_p N_a(X_p) f_p onto the nodes
    of a periodic Q4 mesh of the same size laid over the whole packing.
"""
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from patch_residual import (weight, segment_mean, last_block_dump, last_block_avetime,  # noqa: E402
                            subtract_continuum_share)

KBN, KBT, KBR = 1e5, 4e4, 2e4    # the bond law of in.patch2d (pair_coeff ... bond kbn kbt kbr)
TOL = 1e-6                       # pair_style ... bond/tol
DATA = os.path.join(HERE, "packing2d.data")
MATERIAL = os.path.join(HERE, "packing2d_affine.demfem")
XO0, HX, HY = 8.25, 2.0, 2.0     # overlap start and element size of the strip's Q4 mesh


def write_data(dump, out):
    """packing2d.data from the dump of in.packing2d (positions wrapped into the box)."""
    lines = open(dump).read().splitlines()
    k = lines.index("ITEM: BOX BOUNDS pp pp pp")
    box = [[float(v) for v in lines[k + 1 + d].split()] for d in range(3)]
    rows = [l.split() for l in lines[lines.index("ITEM: ATOMS id diameter x y") + 1:]]
    rows.sort(key=lambda w: int(w[0]))
    with open(out, "w") as f:
        f.write("random bonded packing of the patch test (in.packing2d): %d discs\n\n" % len(rows))
        f.write("%d atoms\n1 atom types\n\n" % len(rows))
        for (lo, hi), ax in zip(box, "xyz"):
            f.write("%.12g %.12g %slo %shi\n" % (lo, hi, ax, ax))
        f.write("\nAtoms # sphere\n\n")
        for w in rows:
            x, y = (float(v) for v in w[2:4])
            x -= (box[0][1] - box[0][0]) * np.floor((x - box[0][0]) / (box[0][1] - box[0][0]))
            y -= (box[1][1] - box[1][0]) * np.floor((y - box[1][0]) / (box[1][1] - box[1][0]))
            f.write("%s 1 %s 1.0 %.12g %.12g 0.0\n" % (w[0], w[1], x, y))


def read_data(path=DATA):
    """(ids, radii, X [n][2], box ((xlo, xhi), (ylo, yhi)))"""
    lines = open(path).read().splitlines()
    box = []
    for l in lines:
        w = l.split()
        if len(w) == 4 and w[2] in ("xlo", "ylo"):
            box.append((float(w[0]), float(w[1])))
    k = next(i for i, l in enumerate(lines) if l.startswith("Atoms"))
    a = np.array([[float(v) for v in l.split()] for l in lines[k + 1:] if l.strip()])
    return a[:, 0].astype(int), 0.5 * a[:, 2], a[:, 4:6].copy(), tuple(box)


def bonds(X, R, periods, tol=TOL):
    """Bonded pairs (gap <= tol): (i, j, r = X_j - X_i), each pair once; periods (Lx or None,
    Ly or None): minimum image along the periodic directions.  Also returns the smallest
    |gap - tol| over all pairs, how close a pair comes to the bonding threshold."""
    I, J, Rv, closest = [], [], [], np.inf
    for i in range(len(X) - 1):
        d = X[i + 1:] - X[i]
        for p, L in enumerate(periods):
            if L:
                d[:, p] -= L * np.round(d[:, p] / L)
        gap = np.hypot(d[:, 0], d[:, 1]) - R[i] - R[i + 1:]
        near = np.abs(gap - tol)
        closest = min(closest, near.min())
        k = np.where(gap <= tol)[0]
        I += [i] * len(k)
        J += list(i + 1 + k)
        Rv.append(d[k])
    return np.array(I), np.array(J), np.concatenate(Rv), closest


def bond_force(r, eps):
    """The force on i of every bond r = X_j - X_i under the micropolar strain eps (linear)."""
    delta = r @ eps                      # delta_l = r_k eps_kl
    ln = np.linalg.norm(r, axis=1)
    n = r / ln[:, None]
    dn = np.sum(n * delta, axis=1)
    return KBN * dn[:, None] * n + KBT * (delta - dn[:, None] * n)


def stiffness(r, V):
    """C_klmn of sigma_kl = V^-1 sum r_k F_l (bond_force of eps_mn = 1)."""
    C = np.zeros((2, 2, 2, 2))
    for m in range(2):
        for nn in range(2):
            e = np.zeros((2, 2))
            e[m, nn] = 1.0
            C[:, :, m, nn] = r.T @ bond_force(r, e) / V
    return C


def iso_fit(C):
    """lambda, mu, kappa of the isotropic tensor nearest to C (Frobenius), and |C - C_iso|/|C|."""
    d = np.eye(2)
    B = [np.einsum("kl,mn->klmn", d, d), np.einsum("km,ln->klmn", d, d),
         np.einsum("kn,lm->klmn", d, d)]
    A = np.column_stack([b.ravel() for b in B])
    a = np.linalg.lstsq(A, C.ravel(), rcond=None)[0]
    res = np.linalg.norm(C.ravel() - A @ a) / np.linalg.norm(C.ravel())
    return a[0], a[2], a[1] - a[2], res


def iso_stress(lam, mu, kap, eps):
    return lam * np.trace(eps) * np.eye(2) + (mu + kap) * eps + mu * eps.T


def constants(X, R, periods, V):
    """The affine constants of a bonded packing (dict), with its bond list."""
    I, J, r, closest = bonds(X, R, periods)
    C = stiffness(r, V)
    lam, mu, kap, res = iso_fit(C)
    ln2 = np.sum(r * r, axis=1)
    Reff = R[I] * R[J] / (R[I] + R[J])
    beta = np.sum(KBR * Reff ** 2 * ln2) / V / 2.0    # isotropic part of V^-1 sum kbr Reff^2 r r
    m = np.pi * R ** 2                                 # density/disc 1
    return dict(lam=lam, mu=mu, kappa=kap, beta=beta, rho=m.sum() / V,
                j=np.sum(0.5 * m * R ** 2) / m.sum(), iso_res=res, C=C, nbonds=len(I),
                closest=closest, z=2.0 * len(I) / len(X), bonds=(I, J, r))


def mean_bond_force(r, eps):
    return float(np.mean(np.linalg.norm(bond_force(r, eps), axis=1)))


def write_material(path, c, V, n):
    with open(path, "w") as f:
        f.write("# DEMFEM micropolar material (key value lines; '#' starts a comment)\n"
                "# affine (bond-sum) constants of the random bonded packing of\n"
                "# examples/coupled-patch-test (packing2d.data: %d discs, d uniform in [0.8, 1.2],\n"
                "# area %.6g, %d bonds, coordination %.4f), written by patch_random.py:\n"
                "# sigma = V^-1 sum r (x) F of the bonds under a uniform strain, no relaxation,\n"
                "# fitted by the isotropic micropolar law (doc/src/demfem_formulation.rst,\n"
                "# section 2); isotropy residual |C - C_iso|/|C| = %.3e.  These are the\n"
                "# constants of the patch test (an imposed affine state), not the relaxed\n"
                "# moduli of the packing (demfem_calibrate_packing.py computes those).\n"
                "# bonds: kbn %g kbt %g kbr %g (pair_coeff ... bond); discs of density 1;\n"
                "# beta: rolling springs only, isotropic part of V^-1 sum kbr Reff^2 r r\n"
                "units lj\n" % (n, V, c["nbonds"], c["z"], c["iso_res"], KBN, KBT, KBR))
        for k in ("lambda", "mu", "kappa"):
            f.write("%s %.17g\n" % (k, c["lam" if k == "lambda" else k]))
        f.write("alpha 0\nbeta %.17g\ngamma 0\nrho %.17g\nj %.17g\n" % (c["beta"], c["rho"], c["j"]))


def read_material(path=MATERIAL):
    d = {}
    for l in open(path):
        w = l.split("#")[0].split()
        if len(w) == 2 and w[0] != "units":
            d[w[0]] = float(w[1])
    return d


def hex_check():
    """The closed forms above on the hexagonal lattice of in.patch2d (d = 1, touching), for the
    comparison with potentials/hex2d_example.demfem (demfem_calibrate.py, from LAMMPS runs)."""
    nx, ny = 8, 8
    X = np.array([[i + 0.5 * (k % 2), k * np.sqrt(3.0) / 2] for k in range(ny) for i in range(nx)])
    R = np.full(len(X), 0.5)
    V = nx * ny * np.sqrt(3.0) / 2
    return constants(X, R, (nx, ny * np.sqrt(3.0) / 2), V)



def load():
    """The packing, its box periods, volume, affine constants and bonds (periodic in x and y)."""
    ids, R, X, box = read_data()
    L = (box[0][1] - box[0][0], box[1][1] - box[1][0])
    V = L[0] * L[1]
    return ids, R, X, L, V, constants(X, R, L, V)


def particle_forces(n, I, J, F):
    """f_i = sum over the bonds of i of the force on i (F on I, -F on J)."""
    f = np.zeros((n, 2))
    np.add.at(f, I, F)
    np.add.at(f, J, -F)
    return f


def scatter_q4(Xp, v, xo0, hx, nx, hy, ny, periodic_x=False):
    """R[ix][iy] += N_a(X_p) v_p over the Q4 grid with nodes xo0 + ix hx, iy hy (y periodic with
    ny elements; x periodic too with periodic_x: node nx is node 0)."""
    R = np.zeros((nx + 1, ny + 1, 2))
    ux, uy = (Xp[:, 0] - xo0) / hx, Xp[:, 1] / hy
    if periodic_x:
        ux %= nx
    uy %= ny
    ex, ey = np.minimum(ux.astype(int), nx - 1), np.minimum(uy.astype(int), ny - 1)
    xi, eta = ux - ex, uy - ey
    for dx, dy in ((0, 0), (1, 0), (0, 1), (1, 1)):
        N = (xi if dx else 1 - xi) * (eta if dy else 1 - eta)
        np.add.at(R, (ex + dx, ey + dy), N[:, None] * v)
    if periodic_x:
        R[0] += R[nx]
        R[nx] = R[0]
    R[:, 0] += R[:, ny]
    R[:, ny] = R[:, 0]
    return R


def baseline(tag, G, data):
    """The uncoupled packing (in.affine2d, run with tag): its measured forces against the
    non-affine forces predicted from the bonds, the stress LAMMPS reports against the bond sum
    and the isotropic fit, and the pull-back of the forces onto a periodic 2 x 2 Q4 grid."""
    ids, R, X, L, V, c = data
    G = np.asarray(G, float).reshape(2, 2)
    eps = 0.5 * (G + G.T)
    I, J, r = c["bonds"]
    fbar = mean_bond_force(r, eps)
    fpred = particle_forces(len(X), I, J, bond_force(r, eps))
    step, a = last_block_dump("atoms.%s.txt" % tag)
    assert step == 1, step
    order = np.argsort(a["id"])
    assert np.array_equal(a["id"][order].astype(int), ids)
    fmeas = np.column_stack([a["fx"][order], a["fy"][order]])
    tmeas = a["tqz"][order]
    # the stress: -P of compute pressure NULL virial at step 1 (xx, yy, xy = sum dx_x f_y / V)
    log = open("log.%s" % tag).read().splitlines()
    k = max(i for i, l in enumerate(log) if l.split()[:2] == ["Step", "PotEng"])
    p = [float(v) for v in log[k + 2].split()[3:6]]
    # LAMMPS divides by the deformed area, V (1 + G11)(1 + G22)
    s_lmp = -np.array([p[0], p[1], p[2]]) * (1.0 + G[0, 0]) * (1.0 + G[1, 1])
    sb = r.T @ bond_force(r, eps) / V
    s_bond = np.array([sb[0, 0], sb[1, 1], sb[0, 1]])
    si = iso_stress(c["lam"], c["mu"], c["kappa"], eps)
    s_iso = np.array([si[0, 0], si[1, 1], si[0, 1]])
    nx, ny = int(round(L[0] / HX)), int(round(L[1] / HY))
    Rn = scatter_q4(X, fmeas, XO0, L[0] / nx, nx, L[1] / ny, ny, periodic_x=True)
    fn = np.linalg.norm(Rn[:nx, :ny], axis=2).ravel() / fbar
    # the x row of the particles' stresses S_p = 1/2 sum_bonds r (x) F (so that sum_p S_p = V
    # sigma), pulled back, less that of the mean stress: T_a = |e_x.(sum_p N_a S_p - h^2 sigma)|
    # is what a node inside a ramp of gradient -e_x/W receives from the coupling, divided by W
    F = bond_force(r, eps)
    Sx = 0.5 * r[:, 0:1] * F
    S = np.zeros((len(X), 2))
    np.add.at(S, I, Sx)
    np.add.at(S, J, Sx)
    Tn = scatter_q4(X, S - (sb[0] * V / len(X)), XO0, L[0] / nx, nx, L[1] / ny, ny,
                    periodic_x=True)
    tn = np.linalg.norm(Tn[:nx, :ny], axis=2).ravel() / fbar
    fp = np.linalg.norm(fmeas, axis=1) / fbar
    return dict(fbar=fbar, f=fmeas, t=tmeas, f_err=np.abs(fmeas - fpred).max() / fbar,
                part_max=fp.max(), part_rms=np.sqrt(np.mean(fp ** 2)),
                torque_max=np.abs(tmeas).max() / (0.5 * fbar),
                node_max=fn.max(), node_rms=np.sqrt(np.mean(fn ** 2)), nnodes=len(fn),
                T_max=tn.max(), T_rms=np.sqrt(np.mean(tn ** 2)),
                s_lmp=s_lmp, s_bond=s_bond, s_iso=s_iso,
                s_lmp_err=np.abs(s_lmp - s_bond).max() / np.abs(s_bond).max(),
                s_iso_err=np.abs(s_iso - s_bond).max() / np.abs(s_bond).max(),
                s_skew=abs(sb[0, 1] - sb[1, 0]) / np.abs(s_bond).max())


def strip(tag, G, wprof, s0, s1, rule, data, base, mat=None):
    """The coupled strip (in.patch2d -var random 1, run with tag): residuals of the free
    particles in the particle region (every bond weight 1) and next to the band, and of the
    interior free nodes, measured and predicted (linear kinematics), relative to F_bar and to
    the uncoupled baseline."""
    ids, R, X, L, V, c = data
    m = read_material(mat or MATERIAL)
    G = np.asarray(G, float).reshape(2, 2)
    eps = 0.5 * (G + G.T)
    fbar = base["fbar"]
    step, a = last_block_dump("atoms.%s.txt" % tag)
    assert step == 1, step
    idx = np.searchsorted(ids, a["id"].astype(int))    # rows of the packing
    Xs, Rs, role = X[idx], R[idx], a["f_cpl[1]"]
    I, J, r, _ = bonds(Xs, Rs, (None, L[1]))
    w = np.where(role < 0, 1.0, weight(wprof, Xs[:, 0], s0, s1))
    if rule == "segment":
        wc = np.array([segment_mean(wprof, Xs[i, 0], Xs[i, 0] + d, s0, s1)
                       if role[i] >= 0 and role[j] >= 0 else 0.5 * (w[i] + w[j])
                       for i, j, d in zip(I, J, r[:, 0])])
    else:
        wc = 0.5 * (w[I] + w[J])
    F = bond_force(r, eps)
    fpred = particle_forces(len(Xs), I, J, wc[:, None] * F)
    # the particles whose bonds all have weight 1
    full = np.ones(len(Xs), bool)
    np.logical_and.at(full, I, wc == 1.0)
    np.logical_and.at(full, J, wc == 1.0)
    free = role == 0
    meas = np.column_stack([a["f_cpl[10]"], a["f_cpl[11]"]])
    fm = np.linalg.norm(meas, axis=1) / fbar
    dbase = np.linalg.norm(meas - base["f"][idx], axis=1) / fbar
    out = dict(fbar=fbar, nfree=int(free.sum()), nghost=int(np.sum(role == 2)),
               pred_err=np.abs(meas - fpred)[free].max() / fbar,
               part_t=np.abs(a["f_cpl[15]"][free]).max() / (0.5 * fbar))
    for name, sel in (("region", free & full), ("band", free & ~full)):
        out["n_" + name] = int(sel.sum())
        out[name + "_max"] = fm[sel].max() if sel.any() else 0.0
        out[name + "_rms"] = np.sqrt(np.mean(fm[sel] ** 2)) if sel.any() else 0.0
        # what the coupling adds to the packing's own non-affine force
        out[name + "_excess"] = dbase[sel].max() if sel.any() else 0.0
    # nodes: measured (fix's global array, columns 16-17) and predicted
    _, nd = last_block_avetime("nodes.%s.txt" % tag)
    ix = np.rint((nd[:, 0] - XO0) / HX).astype(int)
    iy = np.rint(nd[:, 1] / HY).astype(int)
    nx, ny = ix.max(), iy.max()
    inner = (nd[:, 6] == 0) & (ix < nx) & (iy > 0) & (iy < ny)
    ghost = role == 2
    Rp = scatter_q4(Xs[ghost], fpred[ghost], XO0, HX, nx, HY, ny)
    sig = iso_stress(m["lambda"], m["mu"], m["kappa"], eps)
    subtract_continuum_share(Rp, sig, wprof, s0, s1, XO0, HX, nx, HY, ny)
    # the same with the packing's own mean bond-sum stress (no isotropy error)
    Rb = scatter_q4(Xs[ghost], fpred[ghost], XO0, HX, nx, HY, ny)
    subtract_continuum_share(Rb, c["C"].reshape(4, 4).dot(eps.ravel()).reshape(2, 2), wprof, s0,
                             s1, XO0, HX, nx, HY, ny)
    # the packing's own share: the pull-back of w_g times the ghosts' non-affine forces (the
    # baseline's, measured); what is left is the coupling's residual
    Rs = scatter_q4(Xs[ghost], w[ghost, None] * base["f"][idx][ghost], XO0, HX, nx, HY, ny)
    Fn = nd[inner, 4:6]
    Pn, Bn, Sn = (Q[ix[inner], iy[inner]] for Q in (Rp, Rb, Rs))

    def stats(v):
        n = np.linalg.norm(v, axis=1) / fbar
        return n.max(), np.sqrt(np.mean(n ** 2))

    out.update(nnodes=int(inner.sum()), node_pred_err=np.abs(Fn - Pn).max() / fbar,
               node_max_x=nd[inner, 0][np.argmax(np.linalg.norm(Fn, axis=1))])
    for name, v in (("node", Fn), ("node_own", Sn), ("node_cpl", Fn - Sn),
                    ("node_cpl_bondstress", Bn - Sn)):
        out[name + "_max"], out[name + "_rms"] = stats(v)
    # the coupling's part on the nodes inside the ramp (s0 < X < s1), times W
    band = (nd[inner, 0] > s0 + 1e-9) & (nd[inner, 0] < s1 - 1e-9)
    out["n_band_nodes"] = int(band.sum())
    out["band_node_cpl_rms_W"] = stats((Fn - Sn)[band])[1] * (s1 - s0)
    return out


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--write-data":
        write_data(sys.argv[2], DATA)
    ids, R, X, box = read_data()
    L = (box[0][1] - box[0][0], box[1][1] - box[1][0])
    c = constants(X, R, L, L[0] * L[1])
    print({k: v for k, v in c.items() if k not in ("C", "bonds")})
    if "--material" in sys.argv:
        write_material(MATERIAL, c, L[0] * L[1], len(X))
    h = hex_check()
    print({k: v for k, v in h.items() if k not in ("C", "bonds")})
