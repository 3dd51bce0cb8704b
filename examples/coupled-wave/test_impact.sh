#!/bin/bash
# examples/coupled-wave, spurious heating after an impact (impact.py --short: the DEM run, the
# coupling without the band and with the tuned band (step ramp, G = 1.75, b = 80), to t = 10; README, "Spurious
# heating after an impact").  K_f = kinetic energy of the fine-scale motion of the particles in
# x < 59, the same definition in every run.  Checks:
#   1. causality: until t = 4.5 nothing that the overlap (x = 140) sends back can have reached
#      x < 59 (path source -> 140 -> 59 = 181 d at the fastest speed c_L = 36.2), and the band-less
#      coupling has no other effect there: its K_f equals the DEM's to 1e-8 of the pulse energy;
#   2. the spurious heating, K_f(coupled) - K_f(DEM) averaged over 9 <= t <= 10, against the
#      fine-scale kinetic energy that the DEM run carried out of the region (its peak minus its
#      value then): below 5% with the band and above 5% without it.  5% is the issue's target for
#      the reflection of waves the mesh cannot carry, R(lambda = 2h) <= 0.05 (measured: 2.1% with
#      the band, 18% without; causality 1.3e-10).
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
LMP=${DEMFEM_LMP:-lmp}
PY=${DEMFEM_PYTHON:-/usr/bin/python3}
"$PY" "$HERE/impact.py" --short --lmp "$LMP" --json impact.json --table impact.md
cat impact.md
"$PY" - impact.json <<'PY'
import json, sys
import numpy as np
r = json.load(open(sys.argv[1]))
t = np.array(r["t"])
dem = np.array(r["runs"]["DEM"]["Kf"])
fails = []
def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        fails.append(what)
early = t <= 4.5
d = np.abs(np.array(r["runs"]["no band"]["Kf"]) - dem)[early].max()
check(d < 1e-8, "no band, t <= 4.5: |K_f - K_f(DEM)| = %.1e of the pulse energy (< 1e-8)" % d)
late = t >= 9.0
out = dem.max() - dem[late].mean()
for label, below in (("absorb 1.75 step, band 80", True), ("no band", False)):
    heat = (np.array(r["runs"][label]["Kf"]) - dem)[late].mean() / out
    print("spurious heating %s: %.3e" % (label, heat))
    check((heat < 0.05) == below, "%s: heating / fine-scale KE carried out = %.3f %s 0.05"
          % (label, heat, "<" if below else ">"))
sys.exit(1 if fails else 0)
PY
