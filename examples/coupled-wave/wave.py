#!/usr/bin/env python3
"""examples/coupled-wave: reflected energy of a broadband pulse at the DEM -> FE overlap.

For each configuration (weight profile, mass option, element size h, overlap width W) it
runs in.wave once coupled and uses one pure-DEM reference run (the same lattice continued
to x = xend, no fix demfem).  Method (README):

  * the system is linear (bonded contacts, amplitude 1e-4 d), so the coupled field minus
    the reference field in the particle region x < xw is exactly the wave scattered back
    by the coupling: the measurement's own artefacts (the source, the lattice's dispersion
    tail, the window) are the same in both runs and cancel;
  * incident spectrum: the reference field at step n1 (pulse inside the window, right-going);
    reflected spectrum: the difference field at step n2 (the reflection back inside the
    window, the transmitted pulse far in the continuum);
  * compute demfem/spectrum (in in.wave) gives the energy per wavenumber of u_x and v_x
    binned on the atom columns; E_L(k) = E_v(k) + omega_L(k)^2 E_u(k) is the energy of the
    longitudinal plane mode (README, "Method"); R(k) = E_refl(k) / E_inc(k); band values at lambda/h = 2, 4, 8, 16 are energy ratios
    summed over |ln(k/k0)| < 0.1.

  * absorbing band (fix demfem absorb G 1 0 0 s0-band s0): configurations with G > 0 also
    book the absorbed work f_cpl[14]; the energy balance (E + W at the end against E after
    the source, f_cpl[6] + f_cpl[14]) and the absorbed fraction W / E_inc are reported;
  * --loss: narrow-band (tone) pulses at lambda = 8h and 16h through the damped overlap; the
    absorbed work over the right-going half of the pulse energy is the loss of that band
    (the source radiates the same energy to each side; both halves are checked);
  * --sweep: R and the loss over a grid of G and band widths (README, "Tuning").
  * --ramp: the shape of the band's ramp of gamma (cubic, linear, step); --damped G:b,...:
    only those bands (linear weight, consistent mass, h = 2, W = 20; README, "Ramp shape").

Usage: wave.py [--short] [--sweep] [--loss] [--ramp SHAPE] [--damped G:b,...] [--lmp LMP]
               [--outdir DIR] [--plot file.png] [--table file.md]
"""
import argparse
import json
import math
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
KN, KT, M, I = 1000.0, 500.0, 1.0, 0.1  # in.wave's bonds, mass and sphere inertia 0.4 m r^2
S0, XEND, XW = 100.0, 300.0, 95.0        # overlap start, far end, window end
XLEFT, XL = -200.0, -190.0               # lattice start, left end of the reflection window
N1, N2 = 800, 5000                       # snapshot steps (dt = 0.002)
SQ3 = math.sqrt(3.0)
C_L = math.sqrt(3.0 * (3.0 * KN + KT) / (8.0 * M))  # long-wave speed, lattice = continuum

# (wprof, mass, h, W[, absorb gamma, band, mesh under the particles]); band and under in d
RAMP = "cubic"  # the band's ramp shape (--ramp; fix demfem absorb ... ramp)
TUNED = {"cubic": (3.5, 80.0), "step": (1.75, 80.0)}  # the tuned bands (README, "Tuning", "Ramp shape")
ABSORB_G, ABSORB_BAND = TUNED[RAMP]
DAMPED = [
    ("linear", "consistent", 2.0, 20.0, ABSORB_G, ABSORB_BAND),
    ("linear", "consistent", 2.0, 20.0, 0.0, ABSORB_BAND, ABSORB_BAND + 2.0),  # same mesh, G = 0
]
FULL = [
    ("step", "consistent", 2.0, 20.0),
    ("linear", "consistent", 2.0, 20.0),
    ("linear", "lumped", 2.0, 20.0),
    ("cubic", "consistent", 2.0, 20.0),
    ("cubic", "lumped", 2.0, 20.0),
    ("linear", "consistent", 2.0, 4.0),
    ("linear", "consistent", 2.0, 10.0),
    ("linear", "consistent", 2.0, 40.0),
    ("step", "consistent", 4.0, 20.0),
    ("linear", "consistent", 4.0, 20.0),
    ("linear", "consistent", 4.0, 40.0),
    ("linear", "lumped", 4.0, 40.0),
    ("linear", "consistent", 1.0, 20.0),
] + DAMPED + [
    ("linear", "lumped", 2.0, 20.0, ABSORB_G, ABSORB_BAND),
    ("linear", "consistent", 4.0, 20.0, ABSORB_G, ABSORB_BAND),
]
SHORT = [
    ("step", "consistent", 2.0, 20.0),
    ("linear", "consistent", 2.0, 20.0),
    ("linear", "lumped", 2.0, 20.0),
    DAMPED[0],
]
SWEEP = [("linear", "consistent", 2.0, 20.0, g, b) + (() if g else (b + 2.0,))
         for b in (20.0, 40.0, 60.0) for g in (0.0, 5.0, 10.0, 20.0, 40.0)] + [
    ("linear", "consistent", 2.0, 20.0, g, b) for b in (60.0, 80.0) for g in (2.5, 3.5)] + [
    ("linear", "consistent", 2.0, 20.0, 3.0, 100.0),  # --geometry 150 350 7000
    ("linear", "consistent", 2.0, 20.0, 2.5, 120.0)]
BANDS = [2, 4, 8, 16]


def tag_of(c):
    t = "%s_%s_h%g_W%g" % c[:4]
    if len(c) > 4:
        t += "_G%g_b%g" % c[4:6]
        if RAMP != "cubic" and c[4] > 0:
            t += "_" + RAMP
    if len(c) > 6:
        t += "_u%g" % c[6]
    return t


def lmp_vars(c):
    v = {"wprof": c[0], "mass": c[1], "h": c[2], "W": c[3]}
    if len(c) > 4:
        v.update(absorb=c[4], band=c[5], ramp=RAMP)
    if len(c) > 6:
        v["under"] = c[6]
    return v


def run_lmp(lmp, tag, extra, log):
    cmd = [lmp, "-in", os.path.join(HERE, "in.wave"), "-nocite", "-screen", "none", "-log", log]
    for k, v in dict({"tag": tag, "s0": S0, "xend": XEND, "xleft": XLEFT, "n1": N1, "n2": N2},
                     **extra).items():
        cmd += ["-var", k, str(v)]
    pre = os.environ.get("DEMFEM_TEST_LOAD_PLUGIN")
    if pre:  # plugin builds: load the plugin first
        with open(tag + ".in", "w") as f:
            f.write("plugin load %s\n" % pre)
            f.write(open(os.path.join(HERE, "in.wave")).read())
        cmd[2] = tag + ".in"
    subprocess.run(cmd, check=True)


def read_dump(fn):
    with open(fn) as f:
        lines = f.readlines()
    i = next(k for k, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    cols = lines[i].split()[2:]
    a = np.loadtxt(lines[i + 1:])
    return {c: a[:, j] for j, c in enumerate(cols)}


def thermo_value(log, step, names):
    """the sum of thermo columns `names` at a thermo step"""
    cols = None
    for line in open(log):
        w = line.split()
        if w[:1] == ["Step"]:
            cols = w
        elif cols and len(w) == len(cols) and w[0] == str(step):
            return sum(float(w[cols.index(n)]) for n in names)
    raise RuntimeError("no thermo line for step %d in %s" % (step, log))


def thermo_energy(log, step):
    """unnormalised pe + ke of the reference run at a thermo step"""
    return thermo_value(log, step, ("PotEng", "KinEng"))


class Field:
    """lattice field keyed by (column 2X, row) from the step-0 reference positions"""

    def __init__(self, tag, step):
        d0 = read_dump("%s.0.dump" % tag)
        d = read_dump("%s.%d.dump" % (tag, step))
        assert np.array_equal(d0["id"], d["id"])
        X, Y = d0["xu"], d0["yu"]
        col = np.rint(2.0 * X).astype(int)
        row = np.rint(Y / (0.5 * SQ3) - 0.25).astype(int)
        assert np.allclose(col, 2.0 * X, atol=1e-9) and np.allclose(row, Y / (0.5 * SQ3) - 0.25, atol=1e-9)
        self.vals = {}
        for k in range(len(X)):
            self.vals[(col[k], row[k])] = np.array([d["xu"][k] - X[k], d["vx"][k], d["vy"][k], d["omegaz"][k]])
        self.nrows = row.max() + 1

    def other_modes(self, xw, xl):
        """the energy not in the plane longitudinal mode for xl <= X < xw, 2 x its kinetic
        energy (v_x minus the column mean, v_y, omega_z: mode-converted travelling waves,
        kinetic = potential; columns x = c d/2)"""
        cols = sorted({c for (c, r) in self.vals if 2 * xl <= c < 2 * xw})
        assert cols == list(range(cols[0], cols[0] + len(cols)))
        other = 0.0
        for c in cols:
            a = np.array([self.vals[(c, r)] for r in range(self.nrows) if (c, r) in self.vals])
            other += M * ((a[:, 1] - a[:, 1].mean()) ** 2).sum() + M * (a[:, 2] ** 2).sum() + I * (a[:, 3] ** 2).sum()
        return other


def write_reference(tag, s0):
    """u_x and v_x of run `tag` at n2 as the atomfiles tag.u, tag.v (a count line, then
    "ID value"), for the atoms x < s0, which every run of in.wave has with the same IDs"""
    d0, d = read_dump("%s.0.dump" % tag), read_dump("%s.2.dump" % tag)
    assert np.array_equal(d0["id"], d["id"])
    sel = d0["xu"] < s0
    for ext, val in (("u", d["xu"] - d0["xu"]), ("v", d["vx"])):
        with open("%s.%s" % (tag, ext), "w") as f:
            f.write("%d\n" % sel.sum())
            for i, x in zip(d["id"][sel], val[sel]):
                f.write("%d %.17g\n" % (i, x))


def check_reference_ids(tag, s0):
    """the atoms x < s0 of run `tag` have the IDs of the reference run (the difference in
    in.wave subtracts per atom ID)"""
    d, r = read_dump("%s.0.dump" % tag), read_dump("ref.0.dump")
    pos = {i: (x, y) for i, x, y in zip(r["id"], r["xu"], r["yu"]) if x < s0}
    mine = {i: (x, y) for i, x, y in zip(d["id"], d["xu"], d["yu"]) if x < s0}
    assert pos == mine, "%s: atom IDs differ from the reference run's" % tag


def spectrum(fn, step):
    """k, E_L and its kinetic part E_v from a fix ave/time file of compute demfem/spectrum
    (columns k, E_u, E_v) at `step`"""
    with open(fn) as f:
        lines = [l.split() for l in f if not l.startswith("#")]
    i = 0
    while int(lines[i][0]) != step:
        i += 1 + int(lines[i][1])
    a = np.array(lines[i + 1:i + 1 + int(lines[i][1])], dtype=float)
    k, Eu, Ev = a[:, 1], a[:, 2], a[:, 3]
    return k, Ev + omega_vg(k)[0] ** 2 * Eu, Ev


def omega_vg(k):
    """longitudinal plane mode of the lattice: omega(k), group velocity"""
    f = (2 * KN * (1 - np.cos(k)) + (KN + 3 * KT) * (1 - np.cos(k / 2))) / M
    fp = (2 * KN * np.sin(k) + 0.5 * (KN + 3 * KT) * np.sin(k / 2)) / M
    with np.errstate(divide="ignore", invalid="ignore"):  # k = 0: vg undefined, not used
        return np.sqrt(f), fp / (2 * np.sqrt(f))


def window_end(c):
    """the reflection window ends before the overlap, and with an absorbing band (or the mesh
    reaching under it) before the band: what comes back out of it into the particles"""
    return XW if len(c) == 4 else S0 - c[5] - 1.0


def band_valid(k0, W, t2, xw):
    """the band's slowest component, reflected at the far end of the overlap, must be back
    inside the window (x < xw - 12, 12 = the pulse length) at t2, and its fastest
    component, reflected at s0, must not have left the window at its left end XL"""
    _, vg_slow = omega_vg(k0 * math.exp(0.1))
    t_in = 0.44 + (S0 + W + (S0 + W - (xw - 12.0))) / vg_slow
    _, vg_fast = omega_vg(k0 * math.exp(-0.1))
    t_out = (S0 + S0 - XL) / vg_fast
    return t_in <= t2 <= t_out


def band(k, Er, Ei, k0):
    sel = (k > 0) & (np.abs(np.log(np.where(k > 0, k, 1.0) / k0)) < 0.1)
    return Er[sel].sum() / Ei[sel].sum()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--short", action="store_true")
    ap.add_argument("--sweep", action="store_true", help="the (G, band) grid only")
    ap.add_argument("--loss", action="store_true", help="also the tone runs (loss at 8h, 16h)")
    ap.add_argument("--geometry", nargs=3, type=float, metavar=("S0", "XEND", "N2"),
                    help="another overlap start, continuum end and snapshot step (wider bands)")
    ap.add_argument("--only", help="only the configurations whose tag contains one of these "
                    "comma-separated strings")
    ap.add_argument("--ramp", default="cubic", choices=("cubic", "linear", "step"),
                    help="the band's ramp shape; with --short the tuned band of that shape")
    ap.add_argument("--damped", help="only the bands G:b,G:b,... (linear, consistent, h = 2, W = 20)")
    ap.add_argument("--lmp", default=os.environ.get("DEMFEM_LMP", "lmp"))
    ap.add_argument("--outdir", default=".")
    ap.add_argument("--plot")
    ap.add_argument("--table")
    ap.add_argument("--replot", help="only redraw the plot from this wave_results.json")
    args = ap.parse_args()
    global RAMP
    RAMP = args.ramp
    if args.geometry:
        global S0, XEND, N2
        S0, XEND, N2 = args.geometry[0], args.geometry[1], int(args.geometry[2])
    if args.replot:
        plot(json.load(open(args.replot)), args.plot)
        return None
    os.makedirs(args.outdir, exist_ok=True)
    os.chdir(args.outdir)

    if args.short and RAMP in TUNED:
        SHORT[-1] = DAMPED[0][:4] + TUNED[RAMP]
    configs = SWEEP if args.sweep else SHORT if args.short else FULL
    if args.only:
        configs = [c for c in configs if any(o in tag_of(c) for o in args.only.split(","))]
    if args.damped:
        configs = [("linear", "consistent", 2.0, 20.0) + tuple(float(x) for x in gb.split(":"))
                   for gb in args.damped.split(",")]
    dt = 0.002
    run_lmp(args.lmp, "ref", {"mode": "ref"}, "log.ref")
    k, Ei, Eik = spectrum("ref.inc.spec", N1)
    _, Eleft, _ = spectrum("ref.left.spec", N1)
    ref2 = Field("ref", 2)
    write_reference("ref", S0)
    E_thermo = thermo_energy("log.ref", N1)  # both halves of the pulse
    res = {"c_L": C_L, "E_inc_spectral": float(Ei.sum()), "E_left_spectral": float(Eleft.sum()),
           "E_thermo": E_thermo, "configs": {}}
    res["energy_check"] = float((Ei.sum() + Eleft.sum()) / E_thermo - 1)
    print("pulse at step %d (reference run): spectral energy right-going %.10e + left-going %.10e vs "
          "thermo pe+ke %.10e (rel. diff %.2e); kinetic/total of the incident in the bands %s"
          % (N1, Ei.sum(), Eleft.sum(), E_thermo, res["energy_check"],
             " ".join("%.3f" % (band(k, Eik, Ei, 2 * math.pi / lam)) for lam in (4, 8, 16, 32))))

    if not args.short and not args.sweep and not args.damped:
        # check of the pipeline: a mass step (m -> 4m at x >= s0) in the pure lattice;
        # long-wave impedance ratio 2, R -> (1/3)^2 = 1/9
        run_lmp(args.lmp, "mstep", {"mode": "ref", "mfar": 4.0, "refl": "ref", "rl": XL, "rr": XW},
                "log.mstep")
        check_reference_ids("mstep", S0)
        _, Er, _ = spectrum("mstep.refl.spec", N2)
        res["mass_step"] = {lam: band(k, Er, Ei, 2 * math.pi / lam) for lam in (8, 16, 24, 32, 48, 64)}
        print("check, mass step m -> 4m (long-wave R = 1/9 = 0.1111): "
              + "  ".join("lambda %d d: %.4f" % (lam, v) for lam, v in res["mass_step"].items()))

    for c in configs:
        wprof, mass, h, W = c[:4]
        tag = tag_of(c)
        xw = window_end(c)
        run_lmp(args.lmp, tag, dict(mode="coupled", refl="ref", rl=XL, rr=xw, **lmp_vars(c)), "log." + tag)
        check_reference_ids(tag, S0)
        kk, Er, Erk = spectrum(tag + ".refl.spec", N2)
        cf = Field(tag, 2)
        cf.vals = {key: cf.vals[key] - ref2.vals[key] for key in cf.vals if key[0] < 2 * xw}
        other = cf.other_modes(xw, XL)
        assert np.allclose(kk, k)
        R, ok, oneway = {}, {}, {}
        for lh in BANDS:
            k0 = 2 * math.pi / (lh * h)
            R[lh] = band(k, Er, Ei, k0)
            oneway[lh] = 2 * band(k, Erk, Er, k0)  # 1 for a wave travelling one way
            ok[lh] = bool(band_valid(k0, W, N2 * dt, xw) and k0 * math.exp(0.1) < 2 * math.pi)
        tot = float(Er.sum() / Ei.sum())
        totc = float(other / Ei.sum())
        # energy balance after the source: E + absorbed work at n2 against the same at n1
        # (a wide band holds part of the incident pulse at n1 already)
        E1, EW2 = (thermo_value("log." + tag, n, ("f_cpl[6]", "f_cpl[14]")) for n in (N1, N2))
        absorbed = thermo_value("log." + tag, N2, ("f_cpl[14]",))
        res["configs"][tag] = {"wprof": wprof, "mass": mass, "h": h, "W": W, "R": R, "valid": ok,
                               "absorb": c[4] if len(c) > 4 else 0.0,
                               "band": c[5] if len(c) > 4 else 0.0,
                               "ramp": RAMP,
                               "under": c[6] if len(c) > 6 else None,
                               "balance": EW2 / E1 - 1.0, "absorbed": absorbed / float(Ei.sum()),
                               "oneway": oneway, "R_total": tot, "R_other": totc, "k": k.tolist(),
                               "Rk": (Er / np.maximum(Ei, 1e-300)).tolist(), "Eik": Ei.tolist()}
        print("%-30s " % tag + "  ".join("R(%2dh)=%.2e%s [2T/E %.2f]" % (lh, R[lh], "" if ok[lh] else "(n/a)",
                                                                        oneway[lh]) for lh in BANDS)
              + "  broadband %.2e  other modes %.1e  absorbed W/E_inc %.3e  (E+W)(n2)/(E+W)(n1)-1 %.1e"
              % (tot, totc, res["configs"][tag]["absorbed"], res["configs"][tag]["balance"]))
        sys.stdout.flush()
    if args.loss:
        res["loss"] = loss_runs(args.lmp, [c for c in configs if len(c) > 4 and c[4] > 0])
    with open("wave_results.json", "w") as f:
        json.dump(res, f)

    if args.table:
        with open(args.table, "w") as f:
            f.write("| weight | mass | h/d | W/d | W/h | absorb G | band/d | "
                    + " | ".join("R(λ=%dh)" % b for b in BANDS)
                    + " | broadband | other modes | absorbed | balance |\n")
            f.write("|---" * (8 + len(BANDS) + 3) + "|\n")
            for tag, r in res["configs"].items():
                btxt = ("%g" % r["band"] + ("" if r.get("ramp", "cubic") == "cubic" else
                                            " " + r["ramp"])) if r["absorb"] > 0 else (
                    "(mesh %g)" % r["under"] if r["under"] else "-")
                f.write("| %s | %s | %g | %g | %g | %g | %s | " % (
                    r["wprof"], r["mass"], r["h"], r["W"], r["W"] / r["h"], r["absorb"], btxt)
                        + " | ".join(("%.2e" % r["R"][b]) if r["valid"][b] else "n/a" for b in BANDS)
                        + " | %.2e | %.1e | %.2e | %.1e |\n" % (r["R_total"], r["R_other"],
                                                                r["absorbed"], r["balance"]))
            for tag, L in res.get("loss", {}).items():
                f.write("\nloss %s: " % tag + ", ".join(
                    "λ=%gh: %.2e (halves %.4f)" % (lh, v["loss"], v["sym"]) for lh, v in L.items()))
            f.write("\n")
    if args.plot:
        plot(res, args.plot)
    return res


def loss_runs(lmp, configs):
    """narrow-band pulses (tone bursts, energy spectrum exp(-(om - om0)^2 tau^2 / 2), relative
    bandwidth 1/(om0 tau) = 0.2) at lambda = 8h and 16h through each damped configuration;
    loss = absorbed work / energy of the right-going half.  The overlap at s0 = 200, a lattice
    from x = -300 and the continuum to x = 500 keep the left-going half and the far end's
    reflection away from the band until the end of the run."""
    out = {}
    dt, s0 = 0.002, 200.0
    for c in configs:
        h = c[2]
        out[tag_of(c)] = {}
        for lh in (8, 16):
            k0 = 2 * math.pi / (lh * h)
            om0, vg = omega_vg(k0)
            om0 = float(om0)
            tau = 5.0 / om0
            t0 = 3.0 * tau
            # the pulse energy (E + W) once the source is off (envelope e^-9), the absorbed work
            # once the tail is past the overlap
            n_mid = int(math.ceil((t0 + 3 * tau) / dt / 50.0)) * 50
            n_end = int(math.ceil((t0 + 3 * tau + (s0 + c[3] + 6 * tau * vg) / vg) / dt / 50.0)) * 50
            tag = tag_of(c) + "_tone%d" % lh
            v = dict(lmp_vars(c), mode="coupled", src="tone", om0=om0, tau=tau, t0=t0, F0=0.05,
                     xleft=-300.0, s0=s0, xend=500.0, n1=n_mid, n2=n_end, wr=s0 - c[5] - 1.0, wl=-299.0)
            run_lmp(lmp, tag, v, "log." + tag)
            E = thermo_value("log." + tag, n_mid, ("f_cpl[6]", "f_cpl[14]"))
            W = thermo_value("log." + tag, n_end, ("f_cpl[14]",))
            EW = thermo_value("log." + tag, n_end, ("f_cpl[6]", "f_cpl[14]"))
            # the halves: spectral energy right of / left of the source at n_mid
            _, Er, _ = spectrum(tag + ".inc.spec", n_mid)
            _, El, _ = spectrum(tag + ".left.spec", n_mid)
            out[tag_of(c)][lh] = {"loss": W / (0.5 * E), "sym": float(Er.sum() / El.sum()),
                                  "balance": EW / E - 1.0, "W": W, "E": E}
            print("loss %s lambda=%dh: absorbed %.4e of the right-going half %.4e = %.3e; halves "
                  "right/left %.4f; (E+W)/E - 1 = %.1e" % (tag_of(c), lh, W, 0.5 * E, W / (0.5 * E),
                                                          Er.sum() / El.sum(), EW / E - 1.0))
            sys.stdout.flush()
    return out


def plot(res, fn):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, 3, figsize=(13, 4.0), sharey=True)
    Eik0 = None
    for tag, r in res["configs"].items():
        k = np.array(r["k"])
        Rk = np.array(r["Rk"])
        Ei = np.array(r["Eik"])
        # where the incident pulse carries energy, and lambda <= 64 d (the range the
        # mass-step check covers: README, "Check of the measurement")
        good = (k > 2 * np.pi / 64.0) & (Ei > 1e-3 * Ei.max())
        lh = 2 * np.pi / k[good] / r["h"]
        lab = "%s %s W=%g" % (r["wprof"], r["mass"], r["W"])
        if r["h"] == 2.0 and r["W"] == 20.0:
            axs[0].loglog(lh, np.maximum(Rk[good], 1e-9), label=lab)
        if r["wprof"] == "linear" and r["mass"] == "consistent" and r["h"] == 2.0:
            axs[1].loglog(lh, np.maximum(Rk[good], 1e-9), label="W = %g d = %g h" % (r["W"], r["W"] / r["h"]))
        if r["wprof"] in ("linear", "step") and (r["W"] == 20.0 or r["h"] == 4.0):
            if r["mass"] == "consistent":
                axs[2].loglog(lh, np.maximum(Rk[good], 1e-9), label="%s h=%g W=%g" % (r["wprof"], r["h"], r["W"]))
    axs[0].set_title("h = 2d, overlap W = 20d = 10h")
    axs[1].set_title("linear + consistent, h = 2d: overlap width")
    axs[2].set_title("element size (consistent)")
    for a in axs:
        a.set_xlabel("wavelength / element size  λ/h")
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7)
        a.axvline(2.0, color="k", lw=0.5)
    axs[0].set_ylabel("reflected energy fraction R")
    fig.tight_layout()
    fig.savefig(fn, dpi=60)


if __name__ == "__main__":
    main()
