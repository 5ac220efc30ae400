#!/usr/bin/env bash
# One exact verification of a G1 state (`cargo bench --bench humanoid -- verify_one_state`: the
# margin LP warm-started, with the state's inverse dynamics and contact Jacobians) against
# Pinocchio's C++ RNEA on G1 with a free-flyer base (`rnea.cpp`), the two alternated three
# times, as RNEA-times (issue 20's figure, ≤ 2 asked).
# Needs: pip install pin cmeel-eigen cmeel-urdfdom-headers example-robot-data; g++.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
prefix=$("$here/prefix.sh")
urdf="$prefix/share/example-robot-data/robots/g1_description/urdf/g1_29dof_rev_1_0.urdf"
out=$(mktemp -d)
"$here/build.sh" "$here/rnea.cpp" "$out"
(cd "$root" && cargo bench --quiet --bench humanoid --no-run)
for round in 1 2 3; do
  "$out/rnea-native" "g1=free:$urdf" >> "$out/rnea.txt"
  (cd "$root" && cargo bench --quiet --bench humanoid -- verify_one_state --warm-up-time 1 \
    --measurement-time 3 2>/dev/null) | grep "time:" >> "$out/verify.txt"
done
python3 - "$out/rnea.txt" "$out/verify.txt" <<'PY'
import statistics, sys
scale = {"ns": 1.0, "µs": 1e3, "us": 1e3, "ms": 1e6}
rnea = [float(line.split()[1]) for line in open(sys.argv[1]) if line.strip()]
# criterion: "time:   [low unit median unit high unit]"
verify = []
for line in open(sys.argv[2]):
    fields = line.replace("[", " ").replace("]", " ").split()
    verify.append(float(fields[3]) * scale[fields[4]])
print("round  Pinocchio RNEA (ns)  verification (ns)  RNEA-times")
for k, (r, v) in enumerate(zip(rnea, verify), 1):
    print(f"{k:5d}  {r:19.1f}  {v:17.1f}  {v / r:10.2f}")
ratios = [v / r for r, v in zip(rnea, verify)]
print(f"median RNEA-times: {statistics.median(ratios):.2f}")
PY
