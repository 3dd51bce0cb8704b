#!/usr/bin/env python3
"""The bridging-scale time-history kernel (Wagner & Liu 2003) against the absorbing band, on a
1d chain: what each reflects, on a regular lattice and on a disordered one.

The kernel is the exact boundary of a semi-infinite *uniform* harmonic chain: the first
eliminated atom follows u_N(t) = sum_j theta_j u_{N-1}(t - j dt).  Its transform is the root
lambda of lambda + 1/lambda = 2 - 4 sin^2(omega dt / 2) / (k dt^2) with |lambda| <= 1 that
carries energy out (the velocity-Verlet chain's own dispersion, so the kernel is exact for the
time-discrete chain); theta is its inverse FFT, checked against the closed form of the
continuous-time chain, theta(t) = 2 J_2(2 t) / t dt (k = m = 1).  The band is the local one of
fix demfem's *absorb* keyword: f = -gamma(x) m v over the last L atoms of the kept chain, gamma
ramped from 0 to G by the cubic 3 t^2 - 2 t^3 (in the coupled method v is the fine-scale
velocity v - sum N_a v_a, which is v for these short waves).

Each run launches a Gaussian tone burst (wavelength lam, envelope 4 lam) towards the end of a
kept chain of N atoms and compares with a reference chain long enough that nothing returns
within the window: the spurious reflection is the energy of (u - u_ref) over the kept atoms
(less the band), once the burst has left, over the burst's energy.  The chains are uniform
(k = 1) or disordered (k_n = 1 + delta xi_n, xi uniform in [-1, 1], the same springs in the kept
part and the reference): the kernel assumes the uniform chain beyond the boundary, the band
assumes nothing.

Usage: bsm_eval.py [--check] (prints the table; --check asserts the figures README.md quotes)
"""
import argparse
import sys

import numpy as np

DT = 0.05                 # omega_max = 2, so omega_max dt = 0.1
N_KEPT = 500
HISTORY = 4096            # steps of history the kernel keeps (t = 205: its tail is t^-3/2)


def kernel(n=1 << 16, dt=DT, k=1.0):
    """theta_j, j = 0..n-1, of the time-discrete uniform chain (k, m = 1), by inverse FFT of
    its transform on the unit circle z = exp(i omega dt) (numpy's FFT)"""
    w = 2.0 * np.pi * np.fft.fftfreq(n, d=dt)
    a = 2.0 - 4.0 * np.sin(0.5 * w * dt) ** 2 / (k * dt * dt)
    lam = np.empty(n, complex)
    band = np.abs(a) <= 2.0
    # propagating: |lambda| = 1, the sign of the imaginary part that carries energy outwards
    lam[band] = 0.5 * a[band] - 1j * np.sign(w[band]) * np.sqrt(1.0 - 0.25 * a[band] ** 2)
    out = ~band
    lam[out] = 0.5 * a[out] - np.sign(a[out]) * np.sqrt(0.25 * a[out] ** 2 - 1.0)
    # u(z) = sum_j u_j z^-j: theta_j = (1/2 pi) int lambda exp(i omega j dt) d(omega dt), the
    # inverse DFT; its causal half (the other half is the periodic image of the t^-3/2 tail)
    theta = np.fft.ifft(lam).real[: n // 2]
    return theta[:HISTORY]


def closed_form(nt, dt=DT):
    """2 J_2(2 t) / t dt at t = j dt (the continuous-time chain), j >= 1"""
    from scipy.special import jv
    t = dt * np.arange(1, nt)
    return 2.0 * jv(2, 2.0 * t) / t * dt


def burst(n, x0, lam):
    """displacement and velocity of a right-going Gaussian burst of the discrete chain"""
    q = 2.0 * np.pi / lam
    om = 2.0 * np.sin(0.5 * q)
    x = np.arange(n, dtype=float)
    env = np.exp(-0.5 * ((x - x0) / (4.0 * lam)) ** 2)
    u = env * np.cos(q * (x - x0))
    # v = -du/dt for u(x - c t): the carrier's phase velocity om/q and the envelope's group
    # velocity are the same to the order of the envelope's width (the burst is narrow-band)
    v = env * om * np.sin(q * (x - x0))
    return 1e-3 * u, 1e-3 * v


def energy(u, v, k, lo, hi):
    """kinetic + spring energy of atoms lo..hi-1 and the springs between them"""
    s = u[lo + 1:hi] - u[lo:hi - 1]
    return 0.5 * np.sum(v[lo:hi] ** 2) + 0.5 * np.sum(k[lo:hi - 1] * s * s)


def run(k, n, lam, nsteps, boundary=None, theta=None, band=None):
    """velocity Verlet on atoms 0..n-1 (k[j] the spring j-(j+1)); left end free; right end:
    'kernel' (theta), 'band' ((L, G)) or free.  Returns u, v at the end."""
    u, v = burst(n, 0.4 * N_KEPT, lam)
    g = np.zeros(n)
    if boundary == "band":
        L, G = band
        t = np.clip((np.arange(n) - (n - L)) / (L - 1.0), 0.0, 1.0)
        g = G * t * t * (3.0 - 2.0 * t)
    hist = np.zeros(len(theta) if theta is not None else 1)    # u_{n-1} history, newest first

    def force(u):
        s = k[: n - 1] * (u[1:] - u[:-1])
        f = np.zeros(n)
        f[:-1] += s
        f[1:] -= s
        if boundary == "kernel":
            uN = theta @ hist            # hist[0] = u_{n-1} now
            f[-1] += k[n - 1] * (uN - u[-1])
        return f

    if boundary == "kernel":
        hist[0] = u[-1]
    f = force(u)
    for _ in range(nsteps):
        v += 0.5 * DT * (f - g * v)
        u += DT * v
        if boundary == "kernel":
            hist[1:] = hist[:-1]
            hist[0] = u[-1]
        f = force(u)
        v += 0.5 * DT * (f - g * v)
    return u, v


def reflection(delta, lam, how, seed=1, L=40, G=0.5):
    """(error, e_ref): the energy of u - u_ref over the kept chain (less the band) once the
    burst has left, and the energy the reference itself has there then (what the disorder
    beyond the end scatters back, and what it localizes), both over the burst's energy"""
    rng = np.random.default_rng(seed)
    nref = 4 * N_KEPT
    k = 1.0 + delta * rng.uniform(-1.0, 1.0, nref)
    # the burst (group velocity cos(pi / lam)) starts at 0.4 N: it has reached the end and its
    # reflection has crossed the kept chain back once it has run 1.6 N
    nsteps = int(1.6 * N_KEPT / np.cos(np.pi / lam) / DT)
    uref, vref = run(k, nref, lam, nsteps)
    keep = N_KEPT - (L if how == "band" else 0)
    if how == "kernel":
        u, v = run(k, N_KEPT, lam, nsteps, "kernel", theta=kernel())
    else:
        u, v = run(k, N_KEPT, lam, nsteps, "band", band=(L, G))
    u0, v0 = burst(nref, 0.4 * N_KEPT, lam)
    e0 = energy(u0, v0, k, 0, nref)
    return (energy(u - uref[:N_KEPT], v - vref[:N_KEPT], k, 0, keep) / e0,
            energy(uref, vref, k, 0, keep) / e0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    th = kernel()
    cf = closed_form(len(th))
    err = np.abs(th[1:] - cf).max() / np.abs(cf).max()
    print("kernel: %d steps of history; FFT against the closed form 2 J_2(2t)/t dt of the "
          "continuous chain: largest difference %.2e of its largest term (O(dt^2))" % (
              len(th), err))
    lams = (3, 4, 8, 16, 32)
    err_of, ref_of = {}, {}
    print("%-30s" % "lambda (spacings)" + "".join("%10d" % l for l in lams))
    for delta in (0.0, 0.1, 0.3):
        for how in ("kernel", "band"):
            r = [reflection(delta, l, how) for l in lams]
            err_of[(delta, how)] = [e for e, _ in r]
            ref_of[(delta, how)] = [x for _, x in r]
            print("%-30s" % ("%s error, disorder %.1f" % (how, delta)) +
                  "".join("%10.2e" % e for e, _ in r))
        print("%-30s" % ("reference, disorder %.1f" % delta) +
              "".join("%10.2e" % x for x in ref_of[(delta, "kernel")]))
    print("(error: the energy of u - u_ref over the kept chain, less the band, once the burst has "
          "left, over the burst's energy; reference: the energy the long chain itself has there "
          "then; band: L = 40 atoms, G = 0.5)")
    if not args.check:
        return 0
    ok = err < 1e-2
    # exact on the uniform chain, up to the history cut (the longest waves feel it)
    ok &= max(err_of[(0.0, "kernel")][:4]) < 1e-6
    # on a disordered chain both miss what the disorder beyond the end scatters back: the same
    # error within a factor 2 at every wavelength, orders of magnitude above the uniform kernel's
    for delta in (0.1, 0.3):
        for ek, eb in zip(err_of[(delta, "kernel")], err_of[(delta, "band")]):
            ok &= 0.5 < ek / eb < 2.0
        ok &= min(err_of[(delta, "kernel")]) > 100 * max(err_of[(0.0, "kernel")][:4])
    print("bsm_eval checks: %s" % ("ok" if ok else "FAILED"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
