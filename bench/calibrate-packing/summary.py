#!/usr/bin/python3
"""Markdown tables of the calibration study from the JSON files that run.sh writes
(bench/calibrate-packing/README.md): summary.py hooke_p100.json hertz_p100.json ..."""
import json
import sys

KEYS = ("lambda", "G", "mu", "kappa", "beta", "beta_uniform", "beta_dispersion",
        "alpha_plus_gamma", "alpha", "gamma", "abg_dispersion", "rho", "rho_without_rattlers",
        "j")
DIAG = ("iso_residual_elastic", "iso_residual_kappa", "sliding_strain", "sliding_rotation",
        "sliding_curvature", "sliding_moment", "max_rel_T_sum", "changed_strain",
        "changed_rotation", "changed_curvature", "mobilised0", "near_limit0", "rattler_fraction",
        "p")


def main(paths):
    for path in paths:
        with open(path) as fh:
            d = json.load(fh)
        print("\n%s\n" % path)
        sizes = sorted(d["summary"], key=int)
        print("| constant | " + " | ".join("n = %s: median [min, max] (spread)" % s
                                          for s in sizes) + " |")
        print("|---|" + "---|" * len(sizes))
        for k in KEYS:
            cells = []
            for s in sizes:
                v = d["summary"][s].get(k)
                if v is None:
                    cells.append("")
                    continue
                sp = v.get("rel_spread")
                cells.append("%.5g [%.5g, %.5g]%s" % (v["median"], v["min"], v["max"],
                                                      " (%.1f %%)" % (100 * sp) if sp is not None
                                                      else ""))
            print("| %s | %s |" % (k, " | ".join(cells)))
        for k in DIAG:
            cells = []
            for s in sizes:
                v = d["summary"][s].get(k)
                cells.append("" if v is None else "%.3g [%.3g, %.3g]" % (v["median"], v["min"],
                                                                         v["max"]))
            print("| %s | %s |" % (k, " | ".join(cells)))


if __name__ == "__main__":
    main(sys.argv[1:])
