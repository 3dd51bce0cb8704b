#!/bin/sh
# Reruns the calibration study of bench/calibrate-packing/README.md (two streams, about 60 min
# on 2 cores).  Environment as for the tests: PYTHONPATH=<LAMMPS python dir>,
# LD_LIBRARY_PATH=<in-tree build dir> (e.g. build/intree/build).  Results (JSON, .demfem, logs)
# go to the current directory.
HERE=$(cd "$(dirname "$0")" && pwd)
T="/usr/bin/python3 $HERE/../../src/DEMFEM/tools/demfem_calibrate_packing.py"
LAW="--kt 8e4 --mu 0.5 --kr 2e4 --mur 0.2"
(
  # 2d Hooke, p0 = 100 (mean overlap ~1e-3 d), two cell sizes x five seeds
  $T --n 150 400 --seeds 1 2 3 4 5 --p0 100 --kn 1e5 $LAW --out hooke_p100.demfem \
     --json hooke_p100.json > hooke_p100.log 2>&1
  # waves in a long strip against those constants
  /usr/bin/python3 "$HERE/waves.py" --n 1200 --aspect 8 --seed 11 --ref hooke_p100.json \
     --json waves.json > waves.log 2>&1
) &
(
  # 2d Hertz (kn in F/L^2: about the same overlap as Hooke at p0 = 100), two pressures
  for p in 100 1000; do
    $T --normal hertz --n 150 --seeds 1 2 3 4 5 --p0 $p --kn 6e6 $LAW --out hertz_p$p.demfem \
       --json hertz_p$p.json > hertz_p$p.log 2>&1
  done
  # 3d spheres, Hooke with rolling and twisting resistance
  $T --dim 3 --n 150 --seeds 1 2 3 --p0 100 --kn 1e5 $LAW --ktw 1e3 --mutw 0.1 \
     --out hooke3d_p100.demfem --json hooke3d_p100.json > hooke3d_p100.log 2>&1
) &
wait
