#!/usr/bin/env bash
# The comparison of examples/coupled-penetration (README.md): builds the bed (in.bed, unless
# data.bed<W> exists), runs the DEM reference and the coupled run (in.punch, each unless its
# complete log from an earlier call is there: the coupled run's tag holds W, rp, ramp and the
# mesh, not other options), and compares them (compare.py).  Last line:
#   headline: dem_particles=<n> force_rel_l2=<e> far_field_rel=<f> speedup=<s>
# Usage: bash headline.sh [W] [H] [extra in.punch -var options for the coupled run]
#   bash headline.sh                                 80 x 40, 3392 discs, box mesh, rp = 24
#   bash headline.sh 160 80 -var rp 32               13440 discs, box mesh
#   bash headline.sh 620 310 -var rp 40              202864 discs, graded mesh with a hole
# The mesh (MESH=box, graded or hole; default box for W < 320, else hole): box is in.punch's
# (element width 2, graded in y only); graded and hole are mesh.py's, elements of 2 x 2 within
# rp + 4 of the punch, growing by GROWTH (default 1.2) per element outside; hole leaves out the
# elements within rp - ramp - 5 of the punch (an element diagonal inside the overlap's inner
# radius rp - ramp - 2, so that every prescribed node has fit discs): the discs there are plain
# DEM discs.  The bed: in.bed with its defaults for H < 80; 30000 settling steps for H >= 80;
# for W >= 320 (H >= 160) dt = 0.005 with 30000 settling and 12000 relaxation steps (dt = 0.002
# would take 2.5 times as long), and for H > 160 14000 more relaxation steps from the data file.
# SEED=<n> builds the bed with in.bed's seed n (default 4711); SEEDS="n1 n2 ..." runs the whole
# comparison for each seed in a subdirectory seed<n> and then compares the ensembles (ensemble.py):
# the last line is then the headline of the means (the coupled mean force curve and far field
# against the DEM mean's) with the median speedup.
# Run in a scratch directory; DEMFEM_LMP names the LAMMPS binary (default: the in-tree build).
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
LMP=${DEMFEM_LMP:-$HERE/../../build/intree/build/lmp}
PY=/usr/bin/python3
W=${1:-80}
H=${2:-40}
shift $(( $# < 2 ? $# : 2 ))
if [ -n "${SEEDS:-}" ]; then
  dirs=()
  for s in $SEEDS; do
    mkdir -p seed$s
    (cd seed$s && SEEDS= SEED=$s bash "$HERE/headline.sh" $W $H "$@" > headline.out)
    tail -1 seed$s/headline.out
    dirs+=(seed$s)
  done
  tag=$(sed -n 's/^tag=//p' seed${SEEDS%% *}/headline.out)
  out=$($PY "$HERE/ensemble.py" dem$W $tag "${dirs[@]}" --plot force${W}ensemble.png)
  echo "$out"
  eval "$(echo "$out" | tail -1 | sed 's/^ensemble: //; s/ /;/g')"
  n=$(grep -m1 -o "[0-9]* atoms in group bed" seed${SEEDS%% *}/log.dem$W | cut -d' ' -f1)
  echo "headline: dem_particles=$n force_rel_l2=$force_rel_l2 far_field_rel=$far_field_rel speedup=$speedup"
  exit 0
fi
MESH=${MESH:-$( [ "$W" -ge 320 ] && echo hole || echo box )}
GROWTH=${GROWTH:-1.2}
# rp and ramp as the coupled run gets them (in.punch's defaults unless given)
rp=24 ramp=5
args=("$@")
for ((k = 0; k + 2 < ${#args[@]}; k++)); do
  [ "${args[k]}" = -var ] && [ "${args[k+1]}" = rp ] && rp=${args[k+2]}
  [ "${args[k]}" = -var ] && [ "${args[k+1]}" = ramp ] && ramp=${args[k+2]}
done
if [ ! -f data.bed$W ]; then
  if [ "$W" -ge 320 ]; then bedvars="-var dt 0.005 -var nsettle 30000 -var nrelax 12000"
  elif [ "$H" -ge 80 ]; then bedvars="-var nsettle 30000"
  else bedvars=""; fi
  if [ -n "${SEED:-}" ]; then bedvars="$bedvars -var seed $SEED"; fi
  "$LMP" -in "$HERE/in.bed" -var W $W -var H $H $bedvars -var data data.bed$W -log log.bed$W -screen none
  if [ "$H" -gt 160 ]; then
    # the deeper bed is still rebounding from the settling gravity: 14000 more relaxation steps
    "$LMP" -in "$HERE/in.bed" -var nsettle 0 -var from data.bed$W -var dt 0.005 -var nrelax 14000 \
      -var data data.bed$W -log log.bed${W}relax -screen none
  fi
fi
if ! grep -q "^Total wall time" log.dem$W 2>/dev/null; then
  "$LMP" -in "$HERE/in.punch" -var data data.bed$W -var mode dem -var tag dem$W -log log.dem$W -screen none
fi
tag=cpl${W}_rp${rp}_ramp${ramp}_$MESH
echo "tag=$tag"
# the continuum's rho: in.punch's 0.85 (measured on the 80 x 40 bed), else the bed's own packing
# fraction (the deep beds are denser: 0.861 at 320 x 160); K0 = 1 there (fix demfem's report of
# the packing stress, sxx/syy = 1.01 at 320 x 160); an option given to headline.sh wins
cvars=()
if [ "$W" -ge 320 ]; then
  cvars=(-var rho $($PY -c "import sys; sys.path.insert(0, '$HERE'); import mesh
print('%.4f' % mesh.packing_fraction('data.bed$W'))") -var K0 1.0)
fi
meshvars=()
if [ "$MESH" != box ]; then
  hole=$( [ "$MESH" = hole ] && awk "BEGIN {print $rp - $ramp - 5}" || true )
  $PY "$HERE/mesh.py" $tag.msh data.bed$W 8 $(awk "BEGIN {print $rp + 4}") 2 2 $GROWTH $hole
  meshvars=(-var mesh gmsh -var meshfile $tag.msh)
fi
if ! grep -q "^Total wall time" log.$tag 2>/dev/null; then
  "$LMP" -in "$HERE/in.punch" -var data data.bed$W -var mode coupled -var tag $tag "${meshvars[@]}" "$@" \
    "${cvars[@]}" -log log.$tag -screen none
fi
n=$(grep -m1 -o "[0-9]* atoms in group bed" log.dem$W | cut -d' ' -f1)
out=$($PY "$HERE/compare.py" dem$W $tag --plot force$W.png)
echo "$out"
eval "$(echo "$out" | tail -1 | sed 's/ /;/g')"
grep -o "Q4 mesh, .*fit, [0-9]* free" log.$tag | head -1 || true
echo "headline: dem_particles=$n force_rel_l2=$force_rel_l2 far_field_rel=$far_field_rel speedup=$speedup"
