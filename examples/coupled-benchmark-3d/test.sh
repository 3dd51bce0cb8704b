#!/usr/bin/env bash
# The 3d benchmark (see README.md): band overlap and pure DEM, 5000 steps each (a few seconds);
# prints the table and checks it (exit 1 on a failure). Run by ctest in a scratch directory.
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
LMP=${DEMFEM_LMP:-$HERE/../../build/intree/build/lmp}
/usr/bin/python3 "$HERE/benchmark3d.py" --lmp "$LMP" | tee log.coupled-benchmark-3d
