#!/bin/bash
# The bridging-scale kernel against the absorbing band on a 1d chain (README, "The
# bridging-scale kernel"; no LAMMPS, ~20 s): bsm_eval.py --check asserts that the FFT kernel
# equals the closed form 2 J_2(2t)/t dt to 1e-2 (O(dt^2)), that it is exact on the uniform chain
# (error < 1e-6 for lambda <= 16 spacings), and that on chains with 10% and 30% spring disorder
# the kernel and the band have the same error (within a factor 2 at every wavelength), 100
# times or more above the uniform kernel's.  Run by ctest in a scratch directory.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
PY=${DEMFEM_PYTHON:-/usr/bin/python3}
"$PY" "$HERE/bsm_eval.py" --check
