#!/bin/sh
# Build the coupling benchmarks against a built libdemfem, and run one of them.
# Usage: bench/coupling/run.sh [consistent|lumped] [n ...]        bench_coupling (the default)
#        bench/coupling/run.sh ranks [2d|3d|2dband|3dband] [schur|gmres] n P1 P2 ...   bench_part_ranks
# (the library: build/coupling, see README.md, or DEMFEM_LIB)
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$here/../..
lib=${DEMFEM_LIB:-$root/build/coupling/libdemfem.a}
out=$root/build/bench
mkdir -p "$out"
for b in bench_coupling bench_part_ranks; do
  ${CC:-gcc} -std=c11 -O2 -DNDEBUG -I"$root/src/DEMFEM/core" -I"$root/unittest/core" -I/usr/include/suitesparse \
    "$here/$b.c" "$lib" -lcholmod -lklu -lfftw3 -lm -fopenmp -lpthread -o "$out/$b"
done
if [ "${1:-}" = ranks ]; then
  shift
  exec "$out/bench_part_ranks" "$@"
fi
mode=${1:-consistent}
[ $# -gt 0 ] && shift
[ $# -gt 0 ] || set -- 32 64 128
"$out/bench_coupling" "$mode" "$@"
