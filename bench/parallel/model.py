#!/usr/bin/env python3
"""bench/parallel: a model of the per-step communication of a distributed continuum
(README.md, "Model"), for a mesh of E elements on P ranks.  Every assumption is an argument.

Continuum (every step): one forward exchange of the halo nodes' displacements and one
reverse exchange of their partial nodal forces, ndof doubles per halo node each, with the
neighbours of a brick decomposition in stages (LAMMPS's comm brick: 2 messages per dimension
and exchange).  Halo nodes of a subdomain of n^dim elements: 4 n (2d), 6 n^2 (3d).
Coupling (mass consistent only): per step `solves` PCG solves of `iters` iterations, each
iteration one halo exchange of the coupling zone (small; not counted) and 2 scalar
allreduces among the `pc` ranks that hold coupling DOFs, at alpha * ceil(log2 pc) each.
FE work per rank: (E / P) * kernel time per element (bench/fe).
"""
import argparse
import math


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--elements", type=float, default=1e7)
    ap.add_argument("--alpha", type=float, default=2e-6, help="latency per message (s)")
    ap.add_argument("--beta", type=float, default=1e10, help="bandwidth per rank (bytes/s)")
    ap.add_argument("--iters", type=int, default=19, help="PCG iterations per solve")
    ap.add_argument("--pc", type=int, default=16, help="ranks holding coupling DOFs")
    ap.add_argument("--kernel", type=float, nargs=2, default=[0.09e-6, 0.9e-6],
                    help="FE kernel time per element, Q4 and H8 (s)")
    args = ap.parse_args()
    print("| mesh | P | elements/rank | halo nodes | bytes/step | messages/step | exchange (us) "
          "| FE work (ms) | exchange / FE | PCG reductions (us) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, dim, ndof, kernel in (("Q4", 2, 3, args.kernel[0]), ("H8", 3, 6, args.kernel[1])):
        for P in (64, 128, 256, 512, 1024):
            local = args.elements / P
            n = local ** (1.0 / dim)
            halo = 4 * n if dim == 2 else 6 * n * n
            nbytes = 2 * 8 * ndof * halo
            messages = 2 * 2 * dim
            t_ex = messages * args.alpha + nbytes / args.beta
            t_fe = local * kernel
            t_pcg = ndof * args.iters * 2 * args.alpha * math.ceil(math.log2(args.pc))
            print("| %s | %d | %.3g | %.0f | %.3g | %d | %.1f | %.3g | %.2g | %.0f |" %
                  (name, P, local, halo, nbytes, messages, t_ex * 1e6, t_fe * 1e3,
                   t_ex / t_fe, t_pcg * 1e6))


if __name__ == "__main__":
    main()
