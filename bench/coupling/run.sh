#!/bin/sh
# Build and run the coupling-operator benchmark against a built libdemfem.
# Usage: bench/coupling/run.sh [consistent|lumped] [n ...]   (needs build/coupling: see README.md)
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$here/../..
lib=${DEMFEM_LIB:-$root/build/coupling/libdemfem.a}
out=$root/build/bench
mkdir -p "$out"
${CC:-gcc} -std=c11 -O2 -DNDEBUG -I"$root/src/DEMFEM/core" -I"$root/unittest/core" -I/usr/include/suitesparse \
  "$here/bench_coupling.c" "$lib" -lcholmod -lklu -lfftw3 -lm -fopenmp -o "$out/bench_coupling"
mode=${1:-consistent}
[ $# -gt 0 ] && shift
[ $# -gt 0 ] || set -- 32 64 128
"$out/bench_coupling" "$mode" "$@"
