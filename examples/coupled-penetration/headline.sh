#!/usr/bin/env bash
# The comparison of examples/coupled-penetration (README.md): builds the bed (in.bed, unless
# data.bed<W> exists), runs the DEM reference and the coupled run of in.punch, and compares
# them (compare.py).  Last line:
#   headline: dem_particles=<n> force_rel_l2=<e> far_field_rel=<f> speedup=<s>
# Usage: bash headline.sh [W] [H] [extra in.punch -var options for the coupled run]
# e.g. bash headline.sh 160 80 -var rp 32   (13440 discs; about 3.5 min of CPU with the bed)
# (default W = 80, H = 40: 3392 discs; about 50 s of CPU with the bed, 77 s to 5 min of wall time
# on the shared machine).  Run in a scratch
# directory; DEMFEM_LMP names the LAMMPS binary (default: the in-tree build).
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
LMP=${DEMFEM_LMP:-$HERE/../../build/intree/build/lmp}
W=${1:-80}
H=${2:-40}
shift $(( $# < 2 ? $# : 2 ))
if [ ! -f data.bed$W ]; then
  # (the deeper bed needs a longer fall: 30000 settling steps, as measured for 160 x 80)
  "$LMP" -in "$HERE/in.bed" -var W $W -var H $H -var nsettle $(( H >= 80 ? 30000 : 20000 )) \
    -var data data.bed$W -log log.bed$W -screen none
fi
"$LMP" -in "$HERE/in.punch" -var data data.bed$W -var mode dem -var tag dem$W -log log.dem$W -screen none
"$LMP" -in "$HERE/in.punch" -var data data.bed$W -var mode coupled -var tag cpl$W "$@" \
  -log log.cpl$W -screen none
n=$(grep -m1 -o "[0-9]* atoms in group bed" log.dem$W | cut -d' ' -f1)
out=$(/usr/bin/python3 "$HERE/compare.py" dem$W cpl$W --plot force$W.png)
echo "$out"
eval "$(echo "$out" | tail -1 | sed 's/ /;/g')"
grep -o "Q4 mesh, .*fit, [0-9]* free" log.cpl$W | head -1 || true
echo "headline: dem_particles=$n force_rel_l2=$force_rel_l2 far_field_rel=$far_field_rel speedup=$speedup"
