#!/bin/bash
# Regression test for fix demfem (found by examples/coupled-wave; ctest examples.coupled-wave-
# bc-in-blend; it failed before 6b7b9b5, which added the constrained solve: 3.7e-2 -> 5.8e-5):
# a displacement bc on free nodes inside the blended overlap breaks the NVE energy balance
# with mass consistent.  Control: the same run with the bc only beyond the overlap.
#
# Setup: in.wave (linear weight over [100, 120], mass consistent, h = 2), a pulse through the
# overlap, rollers (bc ... disp NULL 0) on the strip-edge nodes with x > rollx.
# Expected: the partitioned total f_cpl[6] is constant after the source has stopped
# (step >= 250) to the velocity-Verlet error, as in the control (measured 3e-5 relative).
# Found (fix before 6b7b9b5): with rollx = 99.99 (rollers on the blended nodes too) f_cpl[6] grows by ~3.7% over
# 6000 steps.  Diagnosis: FixDEMFEM::post_force solves M_eff a = B^T f for all free DOFs and
# then sets A[k] = 0 on the bc DOFs; with a non-diagonal M_eff (smooth weight: ghosts couple
# the nodes of the blended elements) that is not the constrained solution -- the
# accelerations of the DOFs coupled to a held DOF keep the part of the solve that assumed
# the held DOF moves.  The constrained solve must drop the held DOFs' rows and columns (or
# project: a = P (P M_eff P)^-1 P r).  With weight step (M_eff diagonal) the zeroing is exact,
# and the same bc conserves energy (1e-4).
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
LMP=${DEMFEM_LMP:-lmp}
PY=${DEMFEM_PYTHON:-/usr/bin/python3}
fail=0
for case in "control -1" "blend 99.99"; do
  set -- $case
  "$LMP" -in "$HERE/in.wave" -nocite -screen none -log log.bc_$1 -var tag bc_$1 -var rollx $2 \
         -var n1 250 -var n2 6000 -var wprof linear -var mass consistent
  "$PY" - log.bc_$1 $1 <<'PY' || fail=1
import sys
cols, E = None, []
for line in open(sys.argv[1]):
    w = line.split()
    if w[:1] == ["Step"]:
        cols = w
    elif cols and len(w) == len(cols) and w[0].isdigit() and int(w[0]) >= 250:
        E.append(float(w[cols.index("f_cpl[6]")]))
rel = max(abs(e - E[0]) for e in E) / abs(E[0])
print("%-8s max |E - E(250)| / E(250) over steps 250..6000 = %.2e" % (sys.argv[2], rel))
sys.exit(0 if rel < 1e-3 else 1)
PY
done
exit $fail
