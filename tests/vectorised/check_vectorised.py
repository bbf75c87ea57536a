#!/usr/bin/env python3
"""Guards the vectorisation of the compiled 3D loops: each function below must keep, in its AVX-512
clone (GCC target_clones, "arch=x86-64-v4"), at least the given number of packed double-precision
arithmetic instructions on zmm registers. A loop that GCC stops vectorising (a bool select in a loop
body, a by-reference local under omp simd: docs/benchmarks.md, "Fast 3D") loses them all, and the
results do not change, so no other test notices. The floors are about a third of what GCC 12 emits
today; the scalar build of the same files emits none.

    check_vectorised.py OBJDUMP LIBRARY...        exit 0 pass, 1 fail, 77 skip (no objdump output)
"""
import re
import subprocess
import sys

FLOORS = {  # function: least packed zmm FP arithmetic instructions in its v4 clone
    "gsph_block": 600,       # sph/gsph_block.cpp: the GSPH pair passes
    "sph_block_accel": 20,   # sph/sph_block.cpp: standard SPH, first pass
    "sph_block_work": 120,   # sph/sph_block.cpp: standard SPH, second pass
    "density_sums": 40,      # sph/kernel_sums.cpp
    "gradient_sums": 70,
    "separations": 8,
    "add_particles": 35,     # gravity/interactions.cpp
    "add_cells": 12,
}
PACKED = re.compile(r"\bv(add|sub|mul|div|sqrt|max|min|f[n]?m(add|sub)\d+)pd\b.*%zmm")
FUNC = re.compile(r"^[0-9a-f]+ <(?:[\w:]*::)?(?:\(anonymous namespace\)::)?(\w+)\(.*\[clone \.arch_x86_64_v4\]>:$")


def count(objdump, libs):
    counts, name = {}, None
    for lib in libs:
        out = subprocess.run([objdump, "-d", "--no-show-raw-insn", "-C", lib], capture_output=True, text=True,
                             check=True).stdout
        for line in out.splitlines():
            if line and line[0] in "0123456789abcdef" and line.endswith(">:"):
                m = FUNC.match(line)
                name = m.group(1) if m else None
                continue
            if name and PACKED.search(line):
                counts[name] = counts.get(name, 0) + 1
    return counts


def main(argv):
    if len(argv) < 3:
        print(__doc__)
        return 2
    counts = count(argv[1], argv[2:])
    if not counts:
        print("no AVX-512 clones found (not GCC target_clones on x86-64?): skipped")
        return 77
    bad = 0
    for fn, floor in FLOORS.items():
        n = counts.get(fn, 0)
        ok = n >= floor
        bad += 0 if ok else 1
        print(f"{'ok  ' if ok else 'FAIL'} {fn}: {n} packed zmm FP instructions in the v4 clone (floor {floor})")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
