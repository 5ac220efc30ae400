#!/usr/bin/env bash
# Side-by-side timing of kinoretime's dynamics and Pinocchio's C++ (the pip wheel), with the same
# timing loop on the same models, alternated on this machine, as ratios kinoretime / Pinocchio.
# (`cargo bench --bench dynamics` gives criterion's statistics for kinoretime alone.)
# Needs: pip install pin cmeel-eigen cmeel-urdfdom-headers example-robot-data; g++.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
prefix=$("$here/prefix.sh")
robots="$prefix/share/example-robot-data/robots"
out=$(mktemp -d)
"$here/build.sh" "$here/bench.cpp" "$out"   # Pinocchio native (at its best) and as shipped
# The machine is shared: alternate the three programs three times and keep each one's best.
(cd "$root" && cargo build --release --quiet --example dynamics_timing)
ours_bin="$root/target/release/examples/dynamics_timing"
for round in 1 2 3; do
  "$out/bench-native" "$robots" >> "$out/native.txt"
  "$out/bench-wheel" "$robots" >> "$out/wheel.txt"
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
