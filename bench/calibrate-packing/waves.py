#!/usr/bin/python3
"""P and S standing waves in a long periodic strip of frictional discs (bench/calibrate-packing).

Builds the strip with demfem_calibrate_packing's protocol, measures its own tangent (strain
probes), the standing-wave speeds at two modes (P: k L_x = 2 pi, 4 pi; S: 2 pi, 6 pi; +- loading,
damped-cosine fit)
and their k -> 0 extrapolation, and compares them with the long-wave speeds of the tangent
of the strip and of the calibrated isotropic constants of a separate study (--ref JSON of
demfem_calibrate_packing.py: medians of lambda, G and rho without rattlers).

    waves.py --n 1200 --aspect 8 --seed 11 --ref hooke_p100.json --json waves.json
"""
import argparse
import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "src", "DEMFEM", "tools"))
import demfem_calibrate_packing as cp  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1200)
    ap.add_argument("--aspect", type=float, default=8.0)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--p0", type=float, default=100.0)
    ap.add_argument("--kn", type=float, default=1e5)
    ap.add_argument("--kt", type=float, default=8e4)
    ap.add_argument("--mu", type=float, default=0.5)
    ap.add_argument("--kr", type=float, default=2e4)
    ap.add_argument("--mur", type=float, default=0.2)
    ap.add_argument("--amp", type=float, default=1e-6)
    ap.add_argument("--ref", default=None)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    c = cp.Contact("hooke", a.kn, a.kt, a.mu, kr=a.kr, mur=a.mur)
    cell = cp.Cell(2, c, seed=a.seed)
    cell.build(a.n, a.p0, aspect=a.aspect)
    msgs = cell.check_base(a.p0)
    if msgs:
        sys.exit("strip: " + "; ".join(msgs))
    cal = cp.Calibration(cell)
    lam, G, res = cal.strain()
    C, s0 = cal.C, cell.sigma0
    rho, _, rho_b = cell.inertia()
    own = {"P": math.sqrt(C[0, 0, 0, 0] / rho_b),
           "S": math.sqrt((C[0, 1, 0, 1] + 0.5 * (s0[0, 0] - s0[1, 1])) / rho_b)}
    out = {"n": a.n, "box": [float(x) for x in cell.box()[1].diagonal()], "lambda": lam, "G": G,
           "iso_residual": res, "rho": rho, "rho_without_rattlers": rho_b,
           "C1111": C[0, 0, 0, 0], "C1212": C[0, 1, 0, 1], "own": own, "waves": {}}
    ref = None
    if a.ref:
        with open(a.ref) as fh:
            summ = json.load(fh)["summary"]
        big = summ[str(max(int(k) for k in summ))]
        lr, Gr, rb = (big["lambda"]["median"], big["G"]["median"],
                      big["rho_without_rattlers"]["median"])
        ref = {"P": math.sqrt((lr + 2 * Gr) / rb), "S": math.sqrt(Gr / rb)}
        out["ref"] = ref
    # c_P ~ 1.9 c_S: the P mode m and the S mode 2m have nearly the same frequency and the
    # disorder couples them, so S takes modes 1 and 3
    for name, pol, modes in (("P", [1.0, 0.0, 0.0], (1, 2)), ("S", [0.0, 1.0, 0.0], (1, 3))):
        cs = []
        for m in modes:
            k, w, fres, slide = cell.standing_wave(0, pol, a.amp, own[name], mode=m)
            cs.append(dict(k=k, kd=k * cell.dmean, c=w / k, fit_residual=fres, sliding=slide))
        (k1, c1), (k2, c2) = [(x["k"], x["c"]) for x in cs]
        c0 = (c1 * k2 ** 2 - c2 * k1 ** 2) / (k2 ** 2 - k1 ** 2)
        out["waves"][name] = dict(modes=cs, c0=c0, rel_own=c0 / own[name] - 1,
                                  rel_ref=(c0 / ref[name] - 1) if ref else None)
        print("%s: c(kd=%.3f) = %.5g, c(kd=%.3f) = %.5g, k->0: %.5g; strip tangent %.5g (%+.2f %%)%s"
              % (name, cs[0]["kd"], c1, cs[1]["kd"], c2, c0, own[name], 100 * (c0 / own[name] - 1),
                 "; calibrated constants %.5g (%+.2f %%)" % (ref[name], 100 * (c0 / ref[name] - 1))
                 if ref else ""), flush=True)
    cell.close()
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=1, default=float)


if __name__ == "__main__":
    main()
