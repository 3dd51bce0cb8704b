#!/usr/bin/env bash
# Short form of the example (2000 steps, both runs, about 8 s) with the in-tree LAMMPS: the
# packing stays put with "prestress particles" and pushes the stress-free continuum back
# without it.  The full 10^4-step comparison, 2 ranks and restart are in
# unittest/python/test_fix_demfem_prestress.py.  Run by ctest in a scratch directory.
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
LMP=${DEMFEM_LMP:-$HERE/../../build/intree/build/lmp}
cp "$HERE/data.packing" .
for p in particles none; do
  "$LMP" -in "$HERE/in.prestress" -var prestress $p -var nsteps 2000 -log log.$p -screen none
done
/usr/bin/python3 - <<'PY'
import re
q = {}
for p in ("particles", "none"):
    text = open("log." + p).read()
    m = re.search(r"prestress %s: max particle displacement (\S+) after 2000 steps, "
                  r"contacts (\d+) of (\d+)" % p, text)
    q[p] = float(m.group(1))
    print(m.group(0))
ok = q["particles"] < 0.01 and q["none"] > 5 * q["particles"]
print("1 passed, 0 failed" if ok else "0 passed, 1 failed")
raise SystemExit(0 if ok else 1)
PY
