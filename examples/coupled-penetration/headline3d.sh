#!/usr/bin/env bash
# The 3d comparison of examples/coupled-penetration (README.md, "3d"): builds the bed (in.bed3d,
# unless data.bed<W> exists), runs the DEM reference and the coupled run (in.punch3d, each unless
# its complete log from an earlier call is there; the coupled run's tag holds W, rp and ramp, not
# other options) on mesh3d.py's graded H8 mesh, and compares them (compare3d.py).  Last line:
#   headline3d: dem_particles=<n> force_rel_l2=<e> far_field_rel=<f> speedup=<s>
# Usage: bash headline3d.sh [W] [H] [extra in.punch3d -var options for the coupled run]
#   bash headline3d.sh 48 24 -var rp 12 -var ramp 3
# The mesh: elements of 2 x 2 x 2 within rp + 4 of the punch, growing by GROWTH (default 1.25)
# per element outside; with HOLE=1 (default) the elements within rp - ramp - 4 of the punch are
# left out (their spheres are plain DEM particles).  rho: the bed's own packing fraction.
# Run in a scratch directory; DEMFEM_LMP names the LAMMPS binary (default: the in-tree build).
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
LMP=${DEMFEM_LMP:-$HERE/../../build/intree/build/lmp}
PY=/usr/bin/python3
W=${1:-48}
H=${2:-24}
shift $(( $# < 2 ? $# : 2 ))
GROWTH=${GROWTH:-1.25}
HOLE=${HOLE:-1}
b=4 rp=12 ramp=4
args=("$@")
for ((k = 0; k + 2 < ${#args[@]}; k++)); do
  [ "${args[k]}" = -var ] && [ "${args[k+1]}" = rp ] && rp=${args[k+2]}
  [ "${args[k]}" = -var ] && [ "${args[k+1]}" = ramp ] && ramp=${args[k+2]}
  [ "${args[k]}" = -var ] && [ "${args[k+1]}" = b ] && b=${args[k+2]}
done
if [ ! -f data.bed3d$W ]; then
  "$LMP" -in "$HERE/in.bed3d" -var W $W -var H $H -var nsettle 30000 -var nrelax 12000 \
    -var data data.bed3d$W -log log.bed3d$W -screen none
fi
if ! grep -q "^Total wall time" log.dem3d$W 2>/dev/null; then
  "$LMP" -in "$HERE/in.punch3d" -var data data.bed3d$W -var mode dem -var tag dem3d$W -log log.dem3d$W -screen none
fi
tag=cpl3d${W}_rp${rp}_ramp${ramp}
rho=$($PY -c "import sys; sys.path.insert(0, '$HERE'); import mesh3d
print('%.4f' % mesh3d.packing_fraction('data.bed3d$W'))")
hole=$( [ "$HOLE" = 1 ] && awk "BEGIN {print $rp - $ramp - 4}" || true )
$PY "$HERE/mesh3d.py" $tag.msh data.bed3d$W $b $(awk "BEGIN {print $rp + 4}") 2 2 $GROWTH $hole
if ! grep -q "^Total wall time" log.$tag 2>/dev/null; then
  "$LMP" -in "$HERE/in.punch3d" -var data data.bed3d$W -var mode coupled -var tag $tag -var meshfile $tag.msh \
    -var rho $rho "$@" -log log.$tag -screen none
fi
n=$(grep -m1 -o "[0-9]* atoms in group bed" log.dem3d$W | cut -d' ' -f1)
out=$($PY "$HERE/compare3d.py" dem3d$W $tag --b $b --plot force3d$W.png)
echo "$out"
eval "$(echo "$out" | tail -1 | sed 's/ /;/g')"
grep -o "H8 mesh, .*fit, [0-9]* free" log.$tag | head -1 || true
echo "headline3d: dem_particles=$n force_rel_l2=$force_rel_l2 far_field_rel=$far_field_rel speedup=$speedup"
