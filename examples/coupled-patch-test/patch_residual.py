#!/usr/bin/env python3
"""Residual forces of one patch-test run (in.patch2d / in.patch3d), relative to the mean bond
force of the imposed homogeneous strain.

Usage: patch_residual.py DIM TAG G11 G12 .. Gdd [--ref-amp A]

Reads atoms.TAG.txt (the dump of step 1) and nodes.TAG.txt (fix ave/time of the fix's nodal
array at step 1).  Free DOFs: free particles (role 0; the frame is not in the fix group, role -1)
and free mesh nodes (array role 0) that are not on the outer mesh boundary (y, z faces and the
far x face carry the traction (1-w) sigma.n of a finite continuum, which is no ghost force).
The normalisation is computed here from the bond law, not read from the run:
  mean over the bond families n of |F| = d sqrt((kbn n.eps.n)^2 + kbt^2 |eps.n - (n.eps.n) n|^2),
eps = sym(G) (microrotation = macro-rotation: the skew part loads no bond), d = 1, kbn = 1e5,
kbt = 4e4; with --ref-amp A the strain G is replaced by the reference strain of amplitude A
(used for translations and rotations, whose own mean bond force is 0).  Torques are divided by
F R (R = d/2, the lever arm of a bond force).  Prints one line of key=value pairs.
"""
import sys

import numpy as np

KBN, KBT, D = 1e5, 4e4, 1.0
REF_G = {2: np.array([[1.0, 0.3], [-0.2, 0.5]]), 3: np.eye(3)}


def families(dim):
    if dim == 2:
        return [np.array([np.cos(t), np.sin(t)]) for t in (0.0, np.pi / 3, 2 * np.pi / 3)]
    v = [(1, 1, 0), (1, -1, 0), (1, 0, 1), (1, 0, -1), (0, 1, 1), (0, 1, -1)]
    return [np.array(n, float) / np.sqrt(2.0) for n in v]


def bond_force(eps, n):
    """the force on i of the bond along the unit vector n to j under the strain eps, with the
    microrotation the macro-rotation (linear kinematics): kbn d (n.eps.n) n + kbt d (eps n -
    (n.eps.n) n)"""
    en = eps @ n
    return KBN * D * (n @ en) * n + KBT * D * (en - (n @ en) * n)


def mean_bond_force(G):
    eps = 0.5 * (G + G.T)
    fs = []
    for n in families(G.shape[0]):
        en = eps @ n
        fn = KBN * D * (n @ en)
        ft = KBT * D * np.linalg.norm(en - (n @ en) * n)
        fs.append(np.hypot(fn, ft))
    return float(np.mean(fs))


def last_block_dump(path):
    lines = open(path).read().splitlines()
    start = max(i for i, l in enumerate(lines) if l.startswith("ITEM: TIMESTEP"))
    step = int(lines[start + 1])
    hdr = max(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    cols = lines[hdr].split()[2:]
    data = np.array([[float(x) for x in l.split()] for l in lines[hdr + 1:] if l.strip()])
    return step, {c: data[:, k] for k, c in enumerate(cols)}


def last_block_avetime(path):
    rows, blocks = [], []
    for l in open(path):
        if l.startswith("#"):
            continue
        w = l.split()
        if len(w) == 2:
            blocks.append((int(w[0]), []))
        elif blocks:
            blocks[-1][1].append([float(x) for x in w[1:]])
    step, rows = blocks[-1]
    return step, np.array(rows)


def residual(dim, tag, G, ref=None):
    G = np.asarray(G, float).reshape(dim, dim)
    Gn = ref * REF_G[dim] if ref else G
    fbar = mean_bond_force(Gn)

    step, a = last_block_dump("atoms.%s.txt" % tag)
    assert step == 1, step
    role = a["f_cpl[1]"]
    # free DOFs among the particles: free (role 0) and fit (role 1) particles; their generalized
    # force B^T f_y is per-atom columns 10-15 of the fix (force[3], torque[3])
    free = (role == 0) | (role == 1)
    gf = {k: a["f_cpl[%d]" % (10 + k)] for k in range(6) if "f_cpl[%d]" % (10 + k) in a}
    if dim == 2:
        F = np.hypot(gf[0][free], gf[1][free])
        T = np.abs(gf[5][free])
        xf = a["f_cpl[6]"][free]
    else:
        F = np.sqrt(gf[0][free] ** 2 + gf[1][free] ** 2 + gf[2][free] ** 2)
        T = np.sqrt(gf[3][free] ** 2 + gf[4][free] ** 2 + gf[5][free] ** 2)
        xf = a["x"][free]
    nfit = int(np.sum(role == 1))
    nghost = int(np.sum(role == 2))

    step_n, nd = last_block_avetime("nodes.%s.txt" % tag)
    assert step_n == 1, step_n
    # columns: Y[dim] (2d: u[2]) f[dim] role moment[nrot]
    Y = nd[:, :dim]
    Fn = nd[:, 6 - dim:6]
    nrole = nd[:, 6]
    Mn = nd[:, 7:]
    lo, hi = Y.min(axis=0), Y.max(axis=0)
    tol = 1e-9
    interior = (nrole == 0) & (np.abs(Y[:, 0] - hi[0]) > tol)
    for k in range(1, dim):
        interior &= (np.abs(Y[:, k] - lo[k]) > tol) & (np.abs(Y[:, k] - hi[k]) > tol)
    FN = np.linalg.norm(Fn[interior], axis=1)
    MN = np.linalg.norm(Mn[interior], axis=1)
    Xn = Y[interior, 0]
    ip, iN = int(np.argmax(F)), int(np.argmax(FN))
    out = dict(fbar=fbar, nfree=int(free.sum()), nfit=nfit, nghost=nghost,
               nnodes=int(interior.sum()),
               part_f=F[ip] / fbar, part_f_x=xf[ip], part_t=T.max() / (fbar * 0.5 * D),
               node_f=FN[iN] / fbar, node_f_x=Xn[iN], node_t=MN.max() / (fbar * 0.5 * D),
               max_f=max(F[ip], FN[iN]) / fbar)
    return out


def main():
    dim, tag = int(sys.argv[1]), sys.argv[2]
    G = [float(x) for x in sys.argv[3:3 + dim * dim]]
    ref = None
    if "--ref-amp" in sys.argv:
        ref = float(sys.argv[sys.argv.index("--ref-amp") + 1])
    out = residual(dim, tag, G, ref)
    print(" ".join("%s=%s" % (k, ("%.4g" % v) if isinstance(v, float) else v) for k, v in out.items()))


if __name__ == "__main__":
    main()


def weight(profile, s, s0, s1):
    """The weight profiles of demfem_formulation.rst, section 4 (w = 1 particle side, 0 continuum side)."""
    if profile == "step":
        return np.where(s < s0, 1.0, 0.0)
    t = np.clip((s - s0) / (s1 - s0), 0.0, 1.0)
    return 1.0 - t if profile == "linear" else (1.0 - t) ** 2 * (1.0 + 2.0 * t)


def antiderivative(profile, s, s0, s1):
    """P(s) = int_0^s w: the closed forms of the three profiles."""
    W = s1 - s0
    if s <= s0:
        return s
    if profile == "step":
        return s0
    t = min((s - s0) / W, 1.0)
    return s0 + W * ((t - 0.5 * t * t) if profile == "linear" else (t - t ** 3 + 0.5 * t ** 4))


def segment_mean(profile, sa, sb, s0, s1):
    """The mean of w over [sa, sb] (the segment weight of demfem_formulation.rst, section 4.1)."""
    if abs(sb - sa) < 1e-12:
        return float(weight(profile, np.array(sa), s0, s1))
    return (antiderivative(profile, sb, s0, s1) - antiderivative(profile, sa, s0, s1)) / (sb - sa)


def predicted_free_forces(dim, tag, G, t, profile, s0, s1, periods, rule="mean"):
    """Force on every free and fit particle predicted from the bond law alone: sum over its bonds of
    w_c [kbn d (n.eps.n) n + kbt d (eps n - (n.eps.n) n)], w_c = (w_i + w_j)/2 (the contact weight
    of demfem_formulation.rst, section 4; frame particles outside the fix group have weight 1) or,
    with rule "segment", the mean of w along the bond when both are in the group, eps = sym(G), linear
    kinematics.  Reference positions from the dumped ones, X = (I + G)^-1 (x - t).  periods: the
    periodic lengths of y (and z).  Returns (measured [n][dim], predicted [n][dim])."""
    G = np.asarray(G, float).reshape(dim, dim)
    eps = 0.5 * (G + G.T)
    _, a = last_block_dump("atoms.%s.txt" % tag)
    cols = ["x", "y", "z"][:dim]
    x = np.column_stack([a[c] for c in cols])
    X = np.linalg.solve(np.eye(dim) + G, (x - np.asarray(t, float)).T).T
    role = a["f_cpl[1]"]
    w = np.where(role < 0, 1.0, weight(profile, X[:, 0], s0, s1))
    free = np.where((role == 0) | (role == 1))[0]    # free and fit particles
    pred = np.zeros((len(free), dim))
    for k, i in enumerate(free):
        dX = X - X[i]
        for p, L in enumerate(periods):
            dX[:, p + 1] -= L * np.round(dX[:, p + 1] / L)
        r = np.linalg.norm(dX, axis=1)
        for j in np.where((r > 0.5) & (r < 1.2))[0]:
            n = dX[j] / r[j]
            f = bond_force(eps, n)
            if rule == "segment" and role[i] >= 0 and role[j] >= 0:
                wc = segment_mean(profile, X[i, 0], X[i, 0] + dX[j, 0], s0, s1)
            else:
                wc = 0.5 * (w[i] + w[j])
            pred[k] += wc * f
    # measured: the generalized force B^T f_y (per-atom columns 10-12 of the fix)
    meas = np.column_stack([a["f_cpl[%d]" % (10 + k)] for k in range(dim)])[free]
    return meas, pred


def subtract_continuum_share(R, sig, profile, s0, s1, xo0, hx, nx, hy, ny):
    """R[a] -= int (1 - w) grad N_a . sigma dA over the Q4 box mesh (x from xo0, nx x ny
    elements of hx x hy): w depends on x only, so each element is split at the ramp ends and
    integrated by 10 x 4 Gauss points, exactly for the linear and cubic profiles"""
    gx, gwx = np.polynomial.legendre.leggauss(10)
    gy, gwy = np.polynomial.legendre.leggauss(4)
    for ex in range(nx):
        xa = xo0 + ex * hx
        cuts = [xa] + [c for c in (s0, s1) if xa < c < xa + hx] + [xa + hx]
        for p, q in zip(cuts[:-1], cuts[1:]):
            xs = 0.5 * (p + q) + 0.5 * (q - p) * gx
            wx = 0.5 * (q - p) * gwx * (1.0 - weight(profile, xs, s0, s1))
            xi = (xs - xa) / hx
            eta, wy = 0.5 + 0.5 * gy, 0.5 * hy * gwy
            for ey in range(ny):
                for dx, dy in ((0, 0), (1, 0), (0, 1), (1, 1)):
                    fx, fy = (xi if dx else 1 - xi), (eta if dy else 1 - eta)
                    g0 = np.sum(wx * (1 if dx else -1) / hx) * np.sum(wy * fy)
                    g1 = np.sum(wx * fx) * np.sum(wy * (1 if dy else -1) / hy)
                    R[ex + dx, ey + dy] -= g0 * sig[0] + g1 * sig[1]


def predicted_node_residual(profile, s0, s1, rule, xo0=8.25, xpe=None, nrow=16, hx=2.0, ny=8):
    """The 2d nodal residual predicted from the lattice, the bond law (linear kinematics), the
    weights and the Q4 mesh of in.patch2d alone (not from a run): on free node a,
    R_a = sum_ghosts N_a(X_g) f_g - int (1 - w) grad N_a . sigma dA, with f_g = sum_j w_gj F_gj
    the weighted bond forces on ghost g (w_gj by `rule`: mean or segment) and sigma the lattice's
    stress (1/V_cell) sum_n n (x) F_n, the continuum integral exact (pieces between the band
    ends, 10 x 4 Gauss).  The lattice is periodic in y; the nodes of the first and last mesh rows
    and of the far x face are left out, as in residual().  Returns max |R_a| / F_bar."""
    r3 = np.sqrt(3.0)
    G = REF_G[2]
    eps = 0.5 * (G + G.T)
    xpe = s1 + 1.6 if xpe is None else xpe
    nx = int(np.ceil((xpe + 6.0 - xo0) / hx))
    ylo, Ly = -0.25 * r3, nrow * r3 / 2
    hy = Ly / ny
    fam = families(2)

    sites = {}
    for m in range(nrow):
        for k in range(-2, int(xpe) + 3):
            x = k + 0.5 * (m % 2)
            if -0.1 <= x <= xpe:
                sites[(round(2 * x), m)] = x
    R = np.zeros((nx + 1, ny + 1, 2))
    for (k2, m), x in sites.items():
        if x < xo0:
            continue
        X = np.array([x, m * r3 / 2])
        f = np.zeros(2)
        for n in fam:
            for sg in (1, -1):
                j = (k2 + round(2 * sg * n[0]), (m + round(sg * n[1] / (r3 / 2))) % nrow)
                if j not in sites:
                    continue
                xj = x + sg * n[0]
                if rule == "segment":
                    wc = segment_mean(profile, x, xj, s0, s1)
                else:
                    wc = 0.5 * float(weight(profile, np.array(x), s0, s1) +
                                     weight(profile, np.array(sites[j]), s0, s1))
                f += wc * bond_force(eps, sg * n)
        ex = min(int((x - xo0) // hx), nx - 1)
        ey = int((X[1] - ylo) // hy)
        xi, eta = (x - xo0) / hx - ex, (X[1] - ylo) / hy - ey
        for dx, dy in ((0, 0), (1, 0), (0, 1), (1, 1)):
            N = (xi if dx else 1 - xi) * (eta if dy else 1 - eta)
            R[ex + dx, ey + dy] += N * f
    sig = sum(np.outer(n, bond_force(eps, n)) for n in fam) / (r3 / 2)
    subtract_continuum_share(R, sig, profile, s0, s1, xo0, hx, nx, hy, ny)
    return float(np.abs(R[:nx, 1:ny]).max() / mean_bond_force(G))


def line_node_residual(profile, s0, s1, xo0=8.25, nrow=16, hx=2.0, ny=8):
    """Term (a) of demfem_formulation.rst, section 4.3, on the mesh of predicted_node_residual:
    the nodal residual if every bond of the blend saw the continuum field along its segment,
    R_a = sum_c F_c int_0^1 w d_s N_a ds - int w grad N_a . sigma dA (the ghost kinematics that
    section describes, not implemented in the code).  Bonds with an end outside the mesh have
    w = 1 along them (the ramp starts inside the overlap) and keep the form of
    predicted_node_residual.  Returns max |R_a| / F_bar over the same nodes."""
    r3 = np.sqrt(3.0)
    G = REF_G[2]
    eps = 0.5 * (G + G.T)
    xpe = s1 + 1.6
    nx = int(np.ceil((xpe + 6.0 - xo0) / hx))
    ylo, Ly = -0.25 * r3, nrow * r3 / 2
    hy = Ly / ny
    fam = families(2)
    gx, gwx = np.polynomial.legendre.leggauss(10)

    def scatter(X, v, R):
        """R[a] += N_a(X) v and the element's nodes"""
        ex = min(int((X[0] - xo0) // hx), nx - 1)
        ey = int((X[1] - ylo) // hy) % ny
        xi, eta = (X[0] - xo0) / hx - ex, ((X[1] - ylo) / hy) % ny - ey
        for dx, dy in ((0, 0), (1, 0), (0, 1), (1, 1)):
            R[ex + dx, ey + dy] += (xi if dx else 1 - xi) * (eta if dy else 1 - eta) * v

    def grad_scatter(X, n, v, R):
        """R[a] += (grad N_a(X) . n) v"""
        ex = min(int((X[0] - xo0) // hx), nx - 1)
        ey = int((X[1] - ylo) // hy) % ny
        xi, eta = (X[0] - xo0) / hx - ex, ((X[1] - ylo) / hy) % ny - ey
        for dx, dy in ((0, 0), (1, 0), (0, 1), (1, 1)):
            gxN = (1 if dx else -1) / hx * (eta if dy else 1 - eta)
            gyN = (xi if dx else 1 - xi) * (1 if dy else -1) / hy
            R[ex + dx, ey + dy] += (gxN * n[0] + gyN * n[1]) * v

    R = np.zeros((nx + 1, ny + 1, 2))
    for m in range(nrow):
        for k in range(-2, int(xpe) + 3):
            Xi = np.array([k + 0.5 * (m % 2), m * r3 / 2])
            if not -0.1 <= Xi[0] <= xpe:
                continue
            for n in fam:    # each bond once, from i along +n
                Xj = Xi + n
                if not -0.1 <= Xj[0] <= xpe or (Xi[0] < xo0 and Xj[0] < xo0):
                    continue
                F = bond_force(eps, n)    # the force on i from j (tension along +n)
                if Xi[0] < xo0 or Xj[0] < xo0:
                    # w = 1 on it: the ghost end carries its force, the free end has no N_a
                    if Xi[0] >= xo0:
                        scatter(Xi, F, R)
                    else:
                        scatter(Xj, -F, R)
                    continue
                # the force on i is -d/d(u_i) of U(r): d/d(d_a) of the energy is F . (N_a(j) -
                # N_a(i)) with the sign of F; along the segment: -F int w d_s N_a ds
                ts = {0.0, 1.0}
                for c in list(xo0 + hx * np.arange(nx + 1)) + [s0, s1]:
                    t = (c - Xi[0]) / n[0] if n[0] != 0 else -1.0
                    if 0 < t < 1:
                        ts.add(t)
                for c in ylo + hy * np.arange(-1, 2 * ny + 2):
                    t = (c - Xi[1]) / n[1] if n[1] != 0 else -1.0
                    if 0 < t < 1:
                        ts.add(t)
                ts = sorted(ts)
                for p, q in zip(ts[:-1], ts[1:]):
                    for g, wg in zip(gx, gwx):
                        t = 0.5 * (p + q) + 0.5 * (q - p) * g
                        X = Xi + t * n
                        wv = float(weight(profile, np.array(X[0]), s0, s1))
                        grad_scatter(X, n, -0.5 * (q - p) * wg * wv * F, R)
    sig = sum(np.outer(n, bond_force(eps, n)) for n in fam) / (r3 / 2)
    subtract_continuum_share(R, sig, profile, s0, s1, xo0, hx, nx, hy, ny)
    return float(np.abs(R[:nx, 1:ny]).max() / mean_bond_force(G))


# the tilted patch test (in.tilted2d): site (i, m) at (i + m/2, m sqrt(3)/2), 16 rows, the ramp
# along n = (sqrt(3)/2, -1/2), so s = (sqrt(3)/2) i
TILT_N = np.array([0.5 * np.sqrt(3.0), -0.5])
TILT_ROWS = 16


def tilted_site(i, m):
    return np.array([i + 0.5 * m, 0.5 * np.sqrt(3.0) * m])


def tilted_interior(Y, role):
    """free nodes off the three faces that carry a finite continuum's traction: y = 0, y = top
    (the lattice is periodic across them, the mesh is not) and the far end (largest s)"""
    s = Y @ TILT_N
    return ((role == 0) & (Y[:, 1] > 1e-9) & (Y[:, 1] < Y[:, 1].max() - 1e-9) &
            (s < s.max() - 1e-9))


def tilted_node_residual(profile, s0, s1, rule, io, ipe, ihi):
    """The nodal residual of in.tilted2d predicted from the lattice, the bond law (linear
    kinematics), the weights and the mesh of lattice_mesh.py --tilted io ihi alone: on free node
    a, R_a = sum_ghosts N_a(X_g) f_g - int (1 - w) grad N_a . sigma dA (as
    predicted_node_residual), the ghosts the sites io <= i <= ipe, the continuum integral exact
    (each triangle clipped at the band ends, w a polynomial on every piece).  Returns
    max |R_a| / F_bar over tilted_interior()."""
    G = REF_G[2]
    eps = 0.5 * (G + G.T)
    offs = [(1, 0), (0, 1), (-1, 1)]
    fam = [tilted_site(*o) for o in offs]

    # the mesh: vertices (2 I, 2 J), triangles as lattice_mesh.tilted()
    cols = range(io // 2, ihi // 2 + 1)
    ids, Y = {}, []
    for J in range(TILT_ROWS // 2 + 1):
        for I in cols:
            ids[(I, J)] = len(Y)
            Y.append(tilted_site(2 * I, 2 * J))
    Y = np.array(Y)
    tris = []
    for J in range(TILT_ROWS // 2):
        for I in cols[:-1]:
            tris.append((ids[(I, J)], ids[(I + 1, J)], ids[(I, J + 1)]))
            tris.append((ids[(I + 1, J)], ids[(I + 1, J + 1)], ids[(I, J + 1)]))
    inv = [np.linalg.inv(np.c_[np.ones(3), Y[list(t)]]) for t in tris]    # N = (1, x, y) inv

    def element_of(i, m):
        """the triangle holding site (i, m), from its macro cell (I, J) and the side of its
        diagonal"""
        I, J = i // 2, m // 2
        a, b = (i % 2) / 2.0, (m % 2) / 2.0
        up = a + b <= 0.5 + 1e-12 or I == cols[-1]
        e = 2 * ((J if J < TILT_ROWS // 2 else J - 1) * (len(cols) - 1) + min(I, cols[-1] - 1) -
                 cols[0]) + (0 if up else 1)
        N = np.r_[1.0, tilted_site(i, m)] @ inv[e]
        assert N.min() > -1e-9, (i, m, N)
        return e, N

    w = lambda s: weight(profile, np.array(s), s0, s1)
    R = np.zeros((len(Y), 2))
    for i in range(io, ipe + 1):
        for m in range(TILT_ROWS):
            si = (0.5 * np.sqrt(3.0)) * i
            f = np.zeros(2)
            for o, n in zip(offs, fam):
                for sg in (1, -1):
                    if not 0 <= i + sg * o[0] <= ipe:
                        continue
                    sj = si + sg * n @ TILT_N
                    wc = (segment_mean(profile, si, sj, s0, s1) if rule == "segment" else
                          0.5 * float(w(si) + w(sj)))
                    f += wc * bond_force(eps, sg * n)
            e, N = element_of(i, m)
            for k in range(3):
                R[tris[e][k]] += N[k] * f
    sig = sum(np.outer(n, bond_force(eps, n)) for n in fam) / (0.5 * np.sqrt(3.0))

    def clip(poly, c, side):
        """the part of polygon poly with side (s - c) >= 0"""
        out = []
        for k in range(len(poly)):
            A, B = poly[k], poly[(k + 1) % len(poly)]
            da, db = side * (A @ TILT_N - c), side * (B @ TILT_N - c)
            if da >= 0:
                out.append(A)
            if (da >= 0) != (db >= 0):
                out.append(A + (B - A) * (da / (da - db)))
        return out

    gx, gw = np.polynomial.legendre.leggauss(6)
    gx, gw = 0.5 * (gx + 1.0), 0.5 * gw

    def share(poly):
        """int (1 - w) dA over a convex polygon on which w is a polynomial: a fan of triangles,
        each by the collapsed (Duffy) 6 x 6 Gauss rule, exact to degree 10"""
        total = 0.0
        for k in range(1, len(poly) - 1):
            P0, P1, P2 = poly[0], poly[k], poly[k + 1]
            det = abs((P1[0] - P0[0]) * (P2[1] - P0[1]) - (P2[0] - P0[0]) * (P1[1] - P0[1]))
            for u, wu in zip(gx, gw):
                for v, wv in zip(gx, gw):
                    X = P0 + u * (P1 - P0) + u * v * (P2 - P1)
                    total += wu * wv * u * det * (1.0 - float(w(X @ TILT_N)))
        return total

    for e, t in enumerate(tris):
        poly = [Y[k] for k in t]
        pieces = [clip(poly, s0, -1), clip(clip(poly, s0, 1), s1, -1), clip(poly, s1, 1)]
        cont = sum(share(p) for p in pieces if len(p) >= 3)
        for k in range(3):
            R[t[k]] -= cont * (inv[e][1:, k] @ sig)
    inner = tilted_interior(Y, np.zeros(len(Y)))
    return float(np.abs(R[inner]).max() / mean_bond_force(G))
