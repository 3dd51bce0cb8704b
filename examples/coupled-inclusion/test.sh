#!/usr/bin/env bash
# Run the example in full (6000 steps, a few seconds) with the in-tree LAMMPS and check the
# numbers its README states (check.py). Run by ctest in a scratch directory.
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
LMP=${DEMFEM_LMP:-$HERE/../../build/intree/build/lmp}
cp "$HERE/../../potentials/hex2d_example.demfem" .
"$LMP" -in "$HERE/in.inclusion" -log log.inclusion -screen none
/usr/bin/python3 "$HERE/check.py" log.inclusion atoms.final mesh.6000.vtu
