#!/bin/bash
# examples/coupled-minimize, short form: minimize, and damped dynamics over 5000 steps (the
# README's table: 4000 steps agree with minimize to 1.5e-8), then compare.py checks
# minimize vs damped < 1e-6, the interior strain and the continuum against the homogeneous
# solution, and the final force norm.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
LMP=${DEMFEM_LMP:-lmp}
PY=${DEMFEM_PYTHON:-/usr/bin/python3}
{
  if [ -n "${DEMFEM_TEST_LOAD_PLUGIN:-}" ]; then echo "plugin load $DEMFEM_TEST_LOAD_PLUGIN"; fi
  cat "$HERE/in.minimize"
} > in.minimize.test
"$LMP" -in in.minimize.test -var mode min -log log.min -nocite > screen.min
"$LMP" -in in.minimize.test -var mode damp -var nsteps 5000 -log log.damp -nocite > screen.damp
"$PY" "$HERE/compare.py" .
