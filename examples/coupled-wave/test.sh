#!/bin/bash
# examples/coupled-wave, short form (reference + 4 coupled runs + 2 tone runs, ~2 minutes): runs
# wave.py --short --loss and checks (README, "Checks"):
#   1. the measurement: spectral energy of the pulse (both halves) = LAMMPS pe + ke to 1e-4
#      (linearisation error at strain ~5e-5);
#   2. lambda = 2h is not carried by the mesh (lattice frequency 52 > Q4 lumped cutoff 2c/h = 36):
#      R > 0.5 for every configuration without the absorbing band;
#   3. lambda >= 8h: R < 2e-2 for linear + consistent and linear + lumped (measured <= 1.3e-3,
#      doc/src/demfem_formulation.rst, section 15.4);
#   4. lambda = 4h: linear + consistent reflects less than linear + lumped and than step
#      (doc/src/demfem_formulation.rst, sections 9 and 15.4);
#   5. the absorbing band (linear + consistent, the tuned band: absorb 1.75 with ramp step over
#      80 d; README, "Ramp shape"): the issue's targets R(2h) <= 0.05, R(8h) <= 5e-3 and a loss
#      of tone pulses <= 0.5% at lambda = 8h and 16h, and with consistent mass the energy balance
#      E + absorbed work closes to 1e-3 of E (section 10.1: the O(dt^2) error of the explicit
#      scheme, 1.3e-4 measured; lumped conserves another energy).
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
LMP=${DEMFEM_LMP:-lmp}
PY=${DEMFEM_PYTHON:-/usr/bin/python3}
"$PY" "$HERE/wave.py" --short --loss --ramp step --lmp "$LMP" --table table.md
cat table.md
"$PY" - wave_results.json <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
c = r["configs"]
s, lc, ll = c["step_consistent_h2_W20"], c["linear_consistent_h2_W20"], c["linear_lumped_h2_W20"]
fails = []
def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        fails.append(what)
check(abs(r["energy_check"]) < 1e-4, "spectral energy vs thermo: %.2e (< 1e-4)" % r["energy_check"])
for name, x in c.items():
    if x["absorb"] == 0:
        check(x["valid"]["2"] and x["R"]["2"] > 0.5, "%s: R(2h) = %.3f > 0.5" % (name, x["R"]["2"]))
for name, x in (("linear consistent", lc), ("linear lumped", ll)):
    for b in ("8", "16"):
        check(x["valid"][b] and x["R"][b] < 2e-2, "%s: R(%sh) = %.2e < 2e-2" % (name, b, x["R"][b]))
check(lc["R"]["4"] < ll["R"]["4"], "R(4h): linear consistent %.2e < linear lumped %.2e" % (lc["R"]["4"], ll["R"]["4"]))
check(lc["R"]["4"] < s["R"]["4"], "R(4h): linear consistent %.2e < step %.2e" % (lc["R"]["4"], s["R"]["4"]))
(dtag, d), = [(t, x) for t, x in c.items() if x["absorb"] > 0]
for b in ("2", "8"):
    print("reflection damped lambda=%sh: %.3e" % (b, d["R"][b]))
for b in ("8", "16"):
    print("loss damped lambda=%sh: %.3e" % (b, r["loss"][dtag][b]["loss"]))
check(d["valid"]["2"] and d["R"]["2"] <= 0.05, "damped: R(2h) = %.3f <= 0.05" % d["R"]["2"])
check(d["valid"]["8"] and d["R"]["8"] <= 5e-3, "damped: R(8h) = %.2e <= 5e-3" % d["R"]["8"])
for b in ("8", "16"):
    L = r["loss"][dtag][b]
    check(L["loss"] <= 5e-3, "damped: loss at %sh = %.2e <= 5e-3" % (b, L["loss"]))
    if b == "8":  # at 16h the right window cuts the pulse's front (README)
        check(abs(L["sym"] - 1) < 1e-3, "tone %sh: the two halves of the pulse agree, %.5f" % (b, L["sym"]))
for name, x in c.items():  # lumped conserves another energy (formulation, section 10)
    if x["mass"] == "consistent":
        check(abs(x["balance"]) < 1e-3, "%s: (E + W)(t2)/(E + W)(t1) - 1 = %.1e (< 1e-3)"
              % (name, x["balance"]))
sys.exit(1 if fails else 0)
PY
