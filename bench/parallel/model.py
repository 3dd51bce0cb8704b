#!/usr/bin/env python3
"""bench/parallel: a model of the per-step communication and undivided work of fix demfem's
distributed continuum as built (doc/src/demfem_formulation.rst, section 13; README.md,
"Model"), for a mesh of E elements on P ranks.  Every assumption is an argument.

Halo (every rank): one forward exchange of the halo nodes' displacements per step, ndof
doubles per node, one message to each neighbour rank of a brick decomposition (edge and
corner neighbours too: 8 in 2d, 26 in 3d); no reverse exchange.  A subdomain owning
n_1 x .. x n_dim nodes has prod(n_i + 2) - prod(n_i) halo nodes and sends as many values.
Time: alpha * messages + bytes / beta.

Zone (the P_z ranks of zcomm only): 4 MPI_Allreduce per step, 3 of N_fit ndof doubles (the
fit particles' positions, their velocities after each half kick) and 1 of (N_fit + N_ghost +
N_Z) ndof (the fit and ghost forces and Z's nodal forces), each 2 alpha ceil(log2 P_z) +
2 S / beta (reduce-scatter + allgather; an assumption); and the zone's algebra (fit, ghosts,
pull-back, M_eff solve by sparse factors), replicated: zone_cost per value of the force
reduction, not divided by P.  The zone: a particle region at the top centre of the mesh whose
boundary towards the continuum carries a band of `band` element layers (prescribed + overlap)
where the mesh lies under the particles.

FE work per rank: (E / P) * kernel time per element (bench/fe).  The particles' own LAMMPS
work and communication are not modelled.
"""
import argparse
import itertools
import math

BYTES = 8


def grid(P, dim):
    """A brick of px x py (x pz) ranks over a square (cube) box: the factorization with the
    least subdomain surface, as LAMMPS's processor grid for a cubic box."""
    divisors = [d for d in range(1, P + 1) if P % d == 0]
    best = None
    for g in itertools.product(divisors, repeat=dim - 1):
        if P % math.prod(g):
            continue
        f = g + (P // math.prod(g),)
        surf = sum(math.prod(1.0 / f[j] for j in range(dim) if j != i) for i in range(dim))
        if best is None or surf < best[0] - 1e-12:
            best = (surf, f)
    return best[1]


def halo_nodes(n):
    """Halo nodes of an interior subdomain owning prod(n) nodes (owner computes)."""
    return math.prod(x + 2 for x in n) - math.prod(n)


def allreduce(nbytes, pz, alpha, beta):
    if pz == 1:
        return 0.0
    return 2 * alpha * math.ceil(math.log2(pz)) + 2 * nbytes / beta


def zone(dim, N, region, band, per_elem, fit_share):
    """The particle region: s^dim elements at the top centre; the band: its w outer element
    layers except at the free top surface.  Returns (s, slots, fit, ghosts, Z nodes)."""
    s, w = max(1, round(region * N)), band
    inner = max(s - 2 * w, 0) ** (dim - 1) * max(s - w, 0)
    band_elems = s ** dim - inner
    z_nodes = (s + 1) ** dim - max(s - 2 * w - 1, 0) ** (dim - 1) * max(s - w, 0)
    slots = per_elem * band_elems
    return s, slots, fit_share * slots, (1 - fit_share) * slots, z_nodes


def zone_ranks(dim, N, f, s, w):
    """Subdomains of the brick f that meet the band (a positive-measure overlap with the
    region not inside its inner box), plus rank 0 (the subdomain at the origin)."""
    lo = [N / 2 - s / 2] * (dim - 1) + [N - s]
    hi = [N / 2 + s / 2] * (dim - 1) + [N]
    ilo = [x + w for x in lo]
    ihi = [x - w for x in hi[:-1]] + [N]
    count, origin_in = 0, False
    for cell in itertools.product(*(range(p) for p in f)):
        a = [cell[i] * N / f[i] for i in range(dim)]
        b = [(cell[i] + 1) * N / f[i] for i in range(dim)]
        clo = [max(a[i], lo[i]) for i in range(dim)]
        chi = [min(b[i], hi[i]) for i in range(dim)]
        if any(chi[i] <= clo[i] for i in range(dim)):
            continue
        if all(clo[i] >= ilo[i] and chi[i] <= ihi[i] for i in range(dim)):
            continue
        count += 1
        origin_in |= not any(cell)
    return count + (0 if origin_in else 1)


def check_bench():
    """The formulas against bench/parallel's measured counts (Q4 strip 1980 x 28 elements,
    2 ranks cut across it; 512 fit, 768 ghosts, Z a band of 10 x 28 elements)."""
    ndof = 3
    halo = 28 + 1                        # one node column of the cut: 1 neighbour
    assert halo * ndof * BYTES == 696    # measured: 1 MPI_Isend of 696 bytes per step
    z_nodes = (10 + 1) * (28 + 1)
    assert z_nodes == 319
    values = 3 * 512 * ndof + (512 + 768 + z_nodes) * ndof
    assert values * BYTES + 4 == 75244   # measured (+ LAMMPS's own 4-byte reduction)
    return (512 + 768 + z_nodes) * ndof


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--elements", type=float, default=1e7)
    ap.add_argument("--ranks", type=int, nargs="+", default=[64, 128, 256, 512, 1024])
    ap.add_argument("--alpha", type=float, default=2e-6, help="latency per message (s)")
    ap.add_argument("--beta", type=float, default=1e10, help="bandwidth per rank (bytes/s)")
    ap.add_argument("--kernel", type=float, nargs=2, default=[0.09e-6, 0.9e-6],
                    help="FE kernel time per element and step, Q4 and H8 (s)")
    ap.add_argument("--region", type=float, default=0.1,
                    help="side of the particle region / side of the mesh")
    ap.add_argument("--band", type=int, default=10,
                    help="element layers of the zone's band (prescribed + overlap)")
    ap.add_argument("--per-element", type=float, nargs=2, default=[1280 / 280, 8 * math.sqrt(2)],
                    help="ghost + fit particles per element of the band, 2d and 3d")
    ap.add_argument("--fit-share", type=float, default=512 / 1280,
                    help="fit particles / (fit + ghost particles)")
    ap.add_argument("--zone-cost", type=float, default=80e-9,
                    help="replicated zone work per value of the force reduction and step (s)")
    args = ap.parse_args()
    bench_values = check_bench()

    rows, zones = [], []
    for name, dim, ndof, kernel, per_elem in (("Q4", 2, 3, args.kernel[0], args.per_element[0]),
                                              ("H8", 3, 6, args.kernel[1], args.per_element[1])):
        N = args.elements ** (1.0 / dim)
        s, slots, nfit, nghost, nz = zone(dim, N, args.region, args.band, per_elem, args.fit_share)
        values = (slots + nz) * ndof
        s_fit, s_force = nfit * ndof * BYTES, values * BYTES
        t_zone = values * args.zone_cost
        zones.append((name, s, slots, nfit, nghost, nz, values, 3 * s_fit + s_force, t_zone))
        base = None
        for P in args.ranks:
            f = grid(P, dim)
            halo = halo_nodes([N / p for p in f])
            nbytes = halo * ndof * BYTES
            if min(f) < 3:
                raise SystemExit("a brick with fewer than 3 ranks in a direction: no interior "
                                 "subdomain, not modelled")
            messages = 3 ** dim - 1    # (the edge and corner neighbours too)
            t_halo = messages * args.alpha + nbytes / args.beta
            t_fe = args.elements / P * kernel
            pz = zone_ranks(dim, N, f, s, args.band)
            t_red = 3 * allreduce(s_fit, pz, args.alpha, args.beta) + \
                allreduce(s_force, pz, args.alpha, args.beta)
            t_out = t_fe + t_halo
            t_in = t_out + t_red + t_zone
            base = base or (P, t_in)
            rows.append((name, P, "x".join(map(str, f)), args.elements / P, halo, nbytes, messages,
                         t_halo * 1e6, t_fe * 1e3, pz, t_red * 1e6, t_zone * 1e3, t_out * 1e3,
                         t_in * 1e3, base[1] * base[0] / (t_in * P)))

    print("Zone (per step, on each of the P_z ranks; bench: %d values of the force reduction)"
          % bench_values)
    print()
    print("| mesh | region (elements per side) | fit | ghosts | Z nodes | values of the force "
          "reduction | bytes of the 4 reductions | zone work (ms) |")
    print("|---|---|---|---|---|---|---|---|")
    for z in zones:
        print("| %s | %d | %.3g | %.3g | %.3g | %.3g | %.3g | %.3g |" %
              (z[0], z[1], z[3], z[4], z[5], z[6], z[7], z[8] * 1e3))
    print()
    print("| mesh | P | grid | elements/rank | halo nodes | halo bytes | messages | halo (us) "
          "| FE work (ms) | P_z | zone reductions (us) | zone work (ms) | rank outside zcomm (ms) "
          "| zcomm rank (ms) | efficiency vs %d ranks |" % args.ranks[0])
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print("| %s | %d | %s | %.3g | %.0f | %.3g | %d | %.1f | %.3g | %d | %.0f | %.3g | %.3g "
              "| %.3g | %.2f |" % r)


if __name__ == "__main__":
    main()
