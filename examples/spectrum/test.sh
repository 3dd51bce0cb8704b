#!/bin/bash
# examples/spectrum: runs in.spectrum (2000 steps, ~1 s) and checks its spectra (check.py, README).
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
LMP=${DEMFEM_LMP:-lmp}
PY=${DEMFEM_PYTHON:-/usr/bin/python3}
{
  if [ -n "${DEMFEM_TEST_LOAD_PLUGIN:-}" ]; then echo "plugin load $DEMFEM_TEST_LOAD_PLUGIN"; fi
  cat "$HERE/in.spectrum"
} > in.spectrum.test
"$LMP" -in in.spectrum.test -log log.spectrum -nocite > screen.spectrum
"$PY" "$HERE/check.py" spectrum.txt log.spectrum
