#!/usr/bin/env python3
"""bench/parallel: the peak snapshot of a massif file, charged to the innermost fix demfem or
libdemfem frames (up to three, innermost first) of each allocation.

  mpirun -np P valgrind --tool=massif --depth=40 --threshold=0.2 \\
      --massif-out-file=massif.%q{OMPI_COMM_WORLD_RANK} lmp -in ../coupled/in.bench ...
  massif_attrib.py massif.0
"""
import collections
import re
import sys


def main(path):
    lines = open(path).read().splitlines()
    snaps = []
    for i, line in enumerate(lines):
        if line.startswith("snapshot="):
            snaps.append({"i": i})
        elif line.startswith("mem_heap_B="):
            snaps[-1]["heap"] = int(line.split("=")[1])
        elif line.startswith("heap_tree=peak"):
            snaps[-1]["peak"] = True
    peak = [s for s in snaps if s.get("peak")][0]
    print("peak heap %.2f MB" % (peak["heap"] / 1e6))
    i = peak["i"]
    while not lines[i].startswith("heap_tree="):
        i += 1
    node = re.compile(r"^( *)n(\d+): (\d+) (.*)$")
    frame = re.compile(r"(FixDEMFEM::\w+|demfem_\w+)\s*\(.*?\(([\w.]+:\d+)\)")
    stack, bytes_by = [], collections.Counter()
    for line in lines[i + 1:]:
        m = node.match(line)
        if not m:
            break
        depth, nchild, nbytes = len(m.group(1)), int(m.group(2)), int(m.group(3))
        stack = stack[:depth] + [m.group(4)]
        if nchild or depth == 0:
            continue
        names = []
        for desc in stack[1:]:    # innermost first
            f = frame.search(desc)
            if f and "demfem_error" not in desc:
                names.append(f.group(1) + "@" + f.group(2))
        bytes_by[" <- ".join(names[:3]) if names else "(not fix demfem)"] += nbytes
    for what, nbytes in bytes_by.most_common():
        print("%8.2f MB  %s" % (nbytes / 1e6, what))


if __name__ == "__main__":
    main(sys.argv[1])
