#!/usr/bin/env bash
# Side-by-side timing of kinoretime's dynamics and Pinocchio's C++ (the pip wheel), with the same
# timing loop on the same models, alternated on this machine, as ratios kinoretime / Pinocchio.
# (`cargo bench --bench dynamics` gives criterion's statistics for kinoretime alone.)
# Needs: pip install pin cmeel-eigen cmeel-urdfdom-headers example-robot-data; g++.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
prefix=$(python3 -c "import sys,pathlib
for p in map(pathlib.Path, sys.path):
    d = p / 'cmeel.prefix'
    if (d / 'include/pinocchio').is_dir(): print(d); break")
[ -n "$prefix" ] || { echo "Pinocchio's wheel not found: pip install pin cmeel-eigen cmeel-urdfdom-headers" >&2; exit 1; }
robots="$prefix/share/example-robot-data/robots"
out=$(mktemp -d)
defs="-DPINOCCHIO_WITH_URDFDOM -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0"
incs="-I$prefix/include -I$prefix/include/eigen3 -I$prefix/include/urdfdom_headers -I$prefix/include/urdfdom"
libs="-L$prefix/lib -Wl,-rpath,$prefix/lib -lpinocchio_default -lpinocchio_parsers -lurdfdom_model -lboost_filesystem -lboost_serialization"
# 1. Pinocchio at its best: algorithms compiled here with -O3 -march=native (and the wheel's
#    16-byte Eigen alignment ABI). 2. The pip build as shipped: the wheel's precompiled
#    algorithms (PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION), -O3 without -march=native.
g++ -std=c++17 -O3 -march=native -DNDEBUG -DEIGEN_MAX_ALIGN_BYTES=16 -DEIGEN_MALLOC_ALREADY_ALIGNED=1 $defs $incs \
  "$here/bench.cpp" -o "$out/pinocchio-native" $libs 2>/dev/null
g++ -std=c++17 -O3 -DNDEBUG -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION $defs $incs \
  "$here/bench.cpp" -o "$out/pinocchio-wheel" $libs 2>/dev/null
# The machine is shared: alternate the three programs three times and keep each one's best.
(cd "$root" && cargo build --release --quiet --example dynamics_timing)
ours_bin="$root/target/release/examples/dynamics_timing"
for round in 1 2 3; do
  "$out/pinocchio-native" "$robots" >> "$out/native.txt"
  "$out/pinocchio-wheel" "$robots" >> "$out/wheel.txt"
  "$ours_bin" "$robots" >> "$out/ours.txt"
done
python3 - "$out/native.txt" "$out/wheel.txt" "$out/ours.txt" <<'PY'
import sys
def read(path):
    best = {}
    for line in open(path):
        if line.strip():
            k, v = line.split()
            best[k] = min(best.get(k, float("inf")), float(v))
    return best
native, wheel, ours = (read(p) for p in sys.argv[1:4])
print("best of 3 alternating runs; ratio = kinoretime / Pinocchio (< 1: kinoretime faster); ns per call")
print(f"{'algorithm':24s} {'kinoretime':>10s} {'pin native':>10s} {'ratio':>6s} {'pin wheel':>10s} {'ratio':>6s}")
for k in native:
    print(f"{k:24s} {ours[k]:10.1f} {native[k]:10.1f} {ours[k] / native[k]:6.2f} {wheel[k]:10.1f} {ours[k] / wheel[k]:6.2f}")
PY
