"""The comparison of compare.py over an ensemble of beds (examples/coupled-penetration, README.md).

usage: ensemble.py DEM_TAG CPL_TAG DIR... [--b b] [--plot file.png] [--held SUBDIR]
Each DIR holds one bed's DEM run DEM_TAG and coupled run CPL_TAG (headline.sh's files: TAG.force,
TAG.disp, log.TAG, CPL_TAG.*.vtu).  Prints, with compare.py's metrics (force rel. L2 over the
curve and up to the reference's peak, far-field error at the default and the outer points):
  - per bed: the coupled run against its own DEM bed, and the speedup;
  - the DEM-vs-DEM spread, the noise floor of a comparison with one realisation: every DEM bed
    against every other, and against the mean of the other beds (leave one out);
  - paired: each coupled run against its own bed, pooled over the beds, split into the part
    common to the beds (systematic) and the scatter around it;
  - the coupled ensemble mean against the DEM ensemble mean: the force curves averaged at the
    same penetrations, the far-field displacements averaged per point, as they are and
    mirror-symmetrised (x -> -x) on both sides.
--held SUBDIR: each coupled run's far field less that of the coupled run DIR/SUBDIR/CPL_TAG of the
same bed with the punch held (in.punch -var v 1e-8 -var depth 2.4e-7): without the drift of the
coupled reference (the DEM beds' own motion is not subtracted).
--plot: the force curves of every bed (DEM solid, coupled dashed) and the two means.
The last line: ensemble: beds=<n> paired_force=... force_rel_l2=<e> far_field_rel=<f>
far_field_rel_sym=<fs> ... speedup=<s>: the paired errors, the means against each other (far field
as they are and symmetrised, at each point set), and the median speedup.
"""
import os
import sys

import numpy as np

from compare import (asymmetry, far_field, force, force_errors, last_snapshot, loop_time, points, rel, rings,
                     symmetrised, vtu)


def bed(path, dem, cpl, b, held=None):
    """one bed's force curves and far-field displacements (per point set: DEM u, coupled u; with
    held, the coupled u less that of the coupled run path/held/CPL_TAG, the punch held)"""
    t = lambda tag: os.path.join(path, tag)
    d, cd = last_snapshot(t(dem) + ".disp"), last_snapshot(t(cpl) + ".disp")
    xy, u = vtu(t(cpl))
    if held:
        hd, (hxy, hu) = last_snapshot(t(os.path.join(held, cpl)) + ".disp"), vtu(t(os.path.join(held, cpl)))
        assert np.array_equal(cd[:, 0], hd[:, 0]) and np.array_equal(xy, hxy), "the held run must have the same discs and mesh"
    ref = d[:, 1:3] - d[:, 3:5]
    c, ytop = 0.5 * (ref[:, 0].min() + ref[:, 0].max()), xy[:, 1].max()
    far = {}
    for name, s in rings(ref, ytop, b):
        rows = far_field(points(c, ytop, b, s), d, cd, xy, u)[0]
        far[name] = np.array([r[2] for r in rows]), np.array([r[3] for r in rows])
        if held:
            far[name][1][:] -= [r[3] for r in far_field(points(c, ytop, b, s), d, hd, hxy, hu)[0]]
    speedup = loop_time(t(dem))[1] / loop_time(t(cpl))[1]
    return force(t(dem)), force(t(cpl)), far, speedup


def shift(u):
    """the part of ux at POINTS_B that is even in x, averaged: a sideways shift of the bed (the
    DEM bed is periodic in x; the continuum has rollers on its sides)"""
    return (u - symmetrised(u))[:, 0].mean()


def paired(c, d):
    """the relative error of the runs c against the runs d of the same beds (first axis), pooled:
    sqrt(sum |c - d|^2 / sum |d|^2); and its two parts, the mean over the beds of c - d (the
    systematic part; with n beds it holds 1/n of the scatter) and the scatter around that mean"""
    diff, den = c - d, np.sum(d ** 2)
    bias = diff.mean(0)
    return (np.sqrt(np.sum(diff ** 2) / den), np.sqrt(len(d) * np.sum(bias ** 2) / den),
            np.sqrt(np.sum((diff - bias) ** 2) / den))


def stats(x):
    """median [min, max]"""
    return "%.3g [%.3g, %.3g]" % (np.median(x), np.min(x), np.max(x))


def main(argv):
    b = float(argv[argv.index("--b") + 1]) if "--b" in argv else 8.0
    args = [a for k, a in enumerate(argv[1:], 1) if a[:2] != "--" and argv[k - 1][:2] != "--"]
    dem, cpl, dirs = args[0], args[1], args[2:]
    held = argv[argv.index("--held") + 1] if "--held" in argv else None
    beds = [bed(p, dem, cpl, b, held) for p in dirs]
    names = [n for n in beds[0][2] if all(n in x[2] for x in beds)]
    # the curves at the penetrations of the first DEM run, up to the shortest curve's end
    p = beds[0][0][0]
    p = p[p <= min(min(x[0][0][-1], x[1][0][-1]) for x in beds) + 1e-12]
    fd = np.array([np.interp(p, *x[0]) for x in beds])
    fc = np.array([np.interp(p, *x[1]) for x in beds])
    ud = {n: np.array([x[2][n][0] for x in beds]) for n in names}
    uc = {n: np.array([x[2][n][1] for x in beds]) for n in names}
    n = len(beds)
    rest = lambda k: [j for j in range(n) if j != k]

    print("%d beds, %d force points to penetration %.4g (%.3g b)" % (n, len(p), p[-1], p[-1] / b))
    print("per bed: coupled against its own DEM: force (to the DEM peak), far field%s (both sides "
          "mirror-symmetrised); "
          "DEM peak force at penetration/b; speedup; the DEM's sideways shift (ux even in x) at "
          "each point set" % "".join(", far field" + m for m in names[1:]))
    e_own = {"force": [], "peak": [], **{m + t: [] for m in names for t in ("", "_sym")}}
    for k, (path, x) in enumerate(zip(dirs, beds)):
        e, ep = force_errors(*x[0], *x[1])[:2]
        e_own["force"].append(e)
        e_own["peak"].append(ep)
        for m in names:
            e_own[m].append(rel(uc[m][k], ud[m][k]))
            e_own[m + "_sym"].append(rel(symmetrised(uc[m][k]), symmetrised(ud[m][k])))
        print("  %-12s %.3g (%.3g) %s  peak %.4g at %.3g; speedup %.3g; DEM sideways shift %s"
              % (path, e, ep, " ".join("%.3g (%.3g)" % (e_own[m][-1], e_own[m + "_sym"][-1]) for m in names),
                 fd[k].max(),
                 p[np.argmax(fd[k])] / b, x[3], " ".join("%.4f" % shift(ud[m][k]) for m in names)))
    print("  median [min, max]: force %s, to the peak %s, %s; speedup %s"
          % (stats(e_own["force"]), stats(e_own["peak"]),
             ", ".join("far field%s %s (symm. %s)" % (m, stats(e_own[m]), stats(e_own[m + "_sym"])) for m in names),
             stats([x[3] for x in beds])))

    print("DEM against DEM (the noise floor of one realisation), median [min, max]:")
    pair = [(i, j) for i in range(n) for j in range(n) if i != j]
    out = {"dem_pair_force": np.median([force_errors(p, fd[j], p, fd[i])[0] for i, j in pair]),
           "dem_pair_far_field": np.median([rel(ud[""][i], ud[""][j]) for i, j in pair])}
    sym = lambda v: np.array([symmetrised(w) for w in v])
    uds = {m: sym(ud[m]) for m in names}
    far = lambda f: ", ".join("far field%s %s (symm. %s)" % (m, stats(f(ud[m])), stats(f(uds[m]))) for m in names)
    print("  bed against bed (%d ordered pairs): force %s, to the peak %s, %s"
          % (len(pair), stats([force_errors(p, fd[j], p, fd[i])[0] for i, j in pair]),
             stats([force_errors(p, fd[j], p, fd[i])[1] for i, j in pair]),
             far(lambda v: [rel(v[i], v[j]) for i, j in pair])))
    print("  bed against the mean of the others: force %s, to the peak %s, %s"
          % (stats([force_errors(p, fd[rest(k)].mean(0), p, fd[k])[0] for k in range(n)]),
             stats([force_errors(p, fd[rest(k)].mean(0), p, fd[k])[1] for k in range(n)]),
             far(lambda v: [rel(v[k], v[rest(k)].mean(0)) for k in range(n)])))
    print("  bed against the mean of all: force %s, %s"
          % (stats([force_errors(p, fd.mean(0), p, fd[k])[0] for k in range(n)]),
             far(lambda v: [rel(v[k], v.mean(0)) for k in range(n)])))
    print("  DEM bed's left-right asymmetry (compare.py's): %s"
          % ", ".join("far field%s %s" % (m, stats([asymmetry(ud[m][k]) for k in range(n)])) for m in names))
    print("  coupled against coupled: force %s, %s"
          % (stats([force_errors(p, fc[j], p, fc[i])[0] for i, j in pair]),
             ", ".join("far field%s %s" % (m, stats([rel(uc[m][i], uc[m][j]) for i, j in pair])) for m in names)))

    print("paired (each coupled run against its own bed, pooled over the beds): total = the systematic "
          "part (the mean over the beds of coupled - DEM) (+) the scatter around it, in quadrature")
    for m, c, d in [("force", fc, fd)] + [("far field" + m, uc[m], ud[m]) for m in names]:
        t, sy, sc = paired(c, d)
        out["paired_" + m.replace(" ", "_")] = t
        print("  %-17s total %.3g = systematic %.3g (+) scatter %.3g; the systematic part less the scatter's "
              "share in it (scatter / sqrt(n - 1)): %.3g" % (m, t, sy, sc, np.sqrt(max(0.0, sy ** 2 - sc ** 2 / (n - 1)))))
    print("each coupled run against the DEM mean: force %s, %s"
          % (stats([force_errors(p, fd.mean(0), p, fc[k])[0] for k in range(n)]),
             ", ".join("far field%s %s (symm. %s)"
                       % (m, stats([rel(uc[m][k], ud[m].mean(0)) for k in range(n)]),
                          stats([rel(uc[m][k], symmetrised(ud[m].mean(0))) for k in range(n)])) for m in names)))
    e, ep = force_errors(p, fd.mean(0), p, fc.mean(0))[:2]
    print("coupled mean against DEM mean: force %.4g (to the DEM mean's peak %.4g; peak %.4g at %.3g b, "
          "coupled mean's %.4g at %.3g b)" % (e, ep, fd.mean(0).max(), p[np.argmax(fd.mean(0))] / b,
                                            fc.mean(0).max(), p[np.argmax(fc.mean(0))] / b))
    out["force_rel_l2"] = e
    for m in names:
        dm, cm = ud[m].mean(0), uc[m].mean(0)
        ds, cs = symmetrised(dm), symmetrised(cm)
        out["far_field_rel" + m], out["far_field_rel%s_sym" % m] = rel(cm, dm), rel(cs, ds)
        print("  far field%s: %.4g, symmetrised %.4g; the DEM mean's asymmetry %.3g; point, DEM mean u "
              "(spread over the beds), coupled mean u (spread), symmetrised: DEM, coupled"
              % (m, rel(cm, dm), rel(cs, ds), asymmetry(dm)))
        for k in range(len(dm)):
            print("    %2d  (% .4f, % .4f) (%.4f, %.4f)  (% .4f, % .4f) (%.4f, %.4f)  (% .4f, % .4f) (% .4f, % .4f)"
                  % (k, *dm[k], *ud[m][:, k].std(0, ddof=1), *cm[k], *uc[m][:, k].std(0, ddof=1), *ds[k], *cs[k]))
    if "--plot" in argv:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 4))
        for k in range(n):
            line = ax.plot(p / b, fd[k], lw=0.8, label="DEM, %s" % dirs[k])[0]
            ax.plot(p / b, fc[k], "--", lw=0.8, color=line.get_color())
        ax.plot(p / b, fd.mean(0), "k", lw=2, label="DEM mean")
        ax.plot(p / b, fc.mean(0), "k--", lw=2, label="coupled mean (dashed: coupled)")
        ax.set_xlabel("penetration / punch width")
        ax.set_ylabel("punch force (per unit thickness)")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(argv[argv.index("--plot") + 1], dpi=120)
    out["speedup"] = np.median([x[3] for x in beds])
    print("ensemble: beds=%d %s" % (n, " ".join("%s=%.4g" % kv for kv in out.items() if "dem_pair" not in kv[0])))
    return out


if __name__ == "__main__":
    main(sys.argv)
