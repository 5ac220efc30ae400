#!/usr/bin/env bash
# Side-by-side timing of kinoretime's dynamics (criterion) and Pinocchio's C++ (the pip wheel),
# in one run on this machine, printed as ratios kinoretime / Pinocchio (< 1: kinoretime faster).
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
"$out/pinocchio-native" "$robots" > "$out/native.txt"
"$out/pinocchio-wheel" "$robots" > "$out/wheel.txt"
(cd "$root" && KINORETIME_ROBOTS="$robots" cargo bench --bench dynamics -- --noplot 2>/dev/null) | tee "$out/criterion.txt" >/dev/null
python3 - "$out/native.txt" "$out/wheel.txt" "$out/criterion.txt" <<'PY'
import re, sys
unit = {"ns": 1.0, "µs": 1e3, "us": 1e3, "ms": 1e6}
def read(path):
    return dict((k, float(v)) for k, v in (l.split() for l in open(path) if l.strip()))
native, wheel = read(sys.argv[1]), read(sys.argv[2])
ours, name = {}, None
for line in open(sys.argv[3]):
    m = re.match(r"^(\S+/\S+)\s", line)
    if m and "/" in m.group(1):
        name = m.group(1)
    m = re.search(r"time:\s+\[\S+ \S+ (\S+) (\S+)", line)
    if m and name:
        ours[name] = float(m.group(1)) * unit[m.group(2)]
print("ratio = kinoretime / Pinocchio (< 1: kinoretime faster); times in ns per call")
print(f"{'algorithm':24s} {'kinoretime':>10s} {'pin native':>10s} {'ratio':>6s} {'pin wheel':>10s} {'ratio':>6s}")
for k in native:
    if k in ours:
        print(f"{k:24s} {ours[k]:10.1f} {native[k]:10.1f} {ours[k] / native[k]:6.2f} {wheel[k]:10.1f} {ours[k] / wheel[k]:6.2f}")
PY
