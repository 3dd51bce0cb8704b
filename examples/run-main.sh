#!/usr/bin/env bash
# `make run`: run the main example with the in-tree LAMMPS and show what it prints.
set -euo pipefail
BUILD=${1:-build}
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
MAIN=coupled-penetration
LMP="$ROOT/$BUILD/intree/build/lmp"
OUT="$ROOT/$BUILD/run/$MAIN"
mkdir -p "$OUT"
cd "$OUT"
echo "make run: examples/$MAIN (see examples/$MAIN/README.md), output in $OUT"
DEMFEM_LMP="$LMP" bash "$ROOT/examples/$MAIN/test.sh"
