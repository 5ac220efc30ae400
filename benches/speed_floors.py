"""Every figure of the Speed issue in one command, each a ratio taken in its own run, and
whether it meets its floor.

    pip install "./python[test]" pin cmeel-eigen cmeel-urdfdom-headers example-robot-data
    python benches/speed_floors.py [--baseline 0b48052 | --baseline-package DIR]

Runs, one after the other, each printing its own table as it goes:

- `benches/torque_python.py`: velocity + torque, N = 1000, UR5 and xArm7: RNEA-times of
  N + 1 Pinocchio C++ RNEA calls on one thread (floor ≤ 1.2) and toppra / ours with the
  default threads (floor ≥ 60);
- `benches/retiming_python.py --robot ur5` and `xarm7`: velocity + acceleration, N = 1000,
  toppra / ours (≥ 100) and copp / ours (≥ 10);
- `benches/humanoid_python.py --robot g1 --rounds 3`: G1's exact rows with the segment middles
  (≤ 30 RNEA-times a grid point) and paper rows (≤ 15), one thread;
- `benches/pinocchio/verify_state.sh`: one exact verification of a G1 state (≤ 2 RNEA-times);
- the kino4 demo (`python -m kinoretime demo --no-figures`), wall time with imports, taking
  turns with the build of `--baseline` (the commit the issue was measured on: built here
  from a git worktree, a few minutes) or the package in `--baseline-package`: the baseline's
  time over ours (≥ 3).

The installed `kinoretime` (or the one on `PYTHONPATH`) is the one measured. Prints a table
of the figures against their floors at the end; exits 1 if a figure could not be read.
"""

import argparse
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent


def run(args):
    """Runs a bench, echoing its output; returns the output."""
    print(f"\n$ {' '.join(str(a) for a in args)}", flush=True)
    done = subprocess.run([str(a) for a in args], cwd=ROOT, capture_output=True, text=True)
    print(done.stdout, end="", flush=True)
    if done.returncode != 0:
        print(done.stderr, file=sys.stderr)
        done.check_returncode()
    return done.stdout


def table_rows(out, names):
    """The whitespace-split lines of `out` that start with one of `names`."""
    return {
        line.split()[0]: line.split()
        for line in out.splitlines()
        if line.split() and line.split()[0] in names
    }


def torque(figures):
    out = run([sys.executable, HERE / "torque_python.py"])
    for name, f in table_rows(out, ("ur5", "xarm7")).items():
        # robot, RNEA ns, one ms, RNEA-times, default ms, RNEA-times, toppra ms, x1, x default
        figures.append(
            (f"velocity + torque, {name}: RNEA-times, one thread", float(f[3]), "<=", 1.2)
        )
        figures.append(
            (f"velocity + torque, {name}: toppra / ours, default", float(f[8]), ">=", 60)
        )


def acceleration(figures):
    for name in ("ur5", "xarm7"):
        out = run([sys.executable, HERE / "retiming_python.py", "--robot", name])
        first = out.split("With linear")[0]
        f = table_rows(first, ("1000",))["1000"]
        # N, ours ms, µs/point, toppra ms, ratio, copp ms, ratio, ...
        figures.append((f"velocity + acceleration, {name}: toppra / ours", float(f[4]), ">=", 100))
        figures.append((f"velocity + acceleration, {name}: copp / ours", float(f[6]), ">=", 10))


def humanoid(figures):
    out = run([sys.executable, HERE / "humanoid_python.py", "--robot", "g1", "--rounds", "3"])
    for what, floor in (("exact rows", 30), ("paper rows", 15)):
        value = re.search(rf"{what}.*?, ([0-9.]+) RNEA-times per grid point", out).group(1)
        figures.append((f"G1 {what}: RNEA-times a grid point", float(value), "<=", floor))


def verification(figures):
    out = run(["bash", HERE / "pinocchio" / "verify_state.sh"])
    value = re.search(r"median RNEA-times: ([0-9.]+)", out).group(1)
    figures.append(("G1 one exact verification of a state: RNEA-times", float(value), "<=", 2))


def baseline_package(rev, into):
    """The kinoretime package of commit `rev`, built in a git worktree under `into`."""
    tree = into / "tree"
    subprocess.run(["git", "worktree", "add", "--detach", tree, rev], cwd=ROOT, check=True)
    try:
        env = dict(os.environ, CARGO_TARGET_DIR=str(into / "target"))
        print(f"building {rev}'s Python module (a few minutes)...", flush=True)
        subprocess.run(
            ["cargo", "build", "--release", "-q", "-p", "kinoretime-python"],
            cwd=tree,
            env=env,
            check=True,
        )
        package = into / "package" / "kinoretime"
        shutil.copytree(tree / "python" / "kinoretime", package)
        shutil.copy(into / "target" / "release" / "lib_native.so", package / "_native.abi3.so")
    finally:
        subprocess.run(["git", "worktree", "remove", "--force", tree], cwd=ROOT, check=True)
    return package.parent


def demo(figures, baseline):
    def wall(pythonpath):
        env = dict(os.environ)
        if pythonpath is not None:
            env["PYTHONPATH"] = str(pythonpath)
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "kinoretime", "demo", "--no-figures", "--out", out],
                cwd=ROOT,
                env=env,
                check=True,
                capture_output=True,
            )
            return time.perf_counter() - start

    ours_path = os.environ.get("PYTHONPATH")
    ratios = []
    print("\nthe kino4 demo, --no-figures, taking turns with the baseline:")
    for _ in range(2):
        t_ours, t_base = wall(ours_path), wall(baseline)
        ratios.append(t_base / t_ours)
        print(f"  ours {t_ours:.2f} s, baseline {t_base:.2f} s: {t_base / t_ours:.2f}x", flush=True)
    figures.append(("kino4 demo: the baseline's time over ours", min(ratios), ">=", 3))


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--baseline", default="0b48052", help="commit to build and time")
    parser.add_argument("--baseline-package", help="a built kinoretime package's parent dir")
    args = parser.parse_args()
    figures = []
    with tempfile.TemporaryDirectory() as scratch:
        if args.baseline_package:
            baseline = pathlib.Path(args.baseline_package)
        else:
            baseline = baseline_package(args.baseline, pathlib.Path(scratch))
        for bench in (torque, acceleration, humanoid, verification):
            bench(figures)
        demo(figures, baseline)
    print("\nfigure                                                       value  floor  met")
    for what, value, sense, floor in figures:
        met = value <= floor if sense == "<=" else value >= floor
        print(f"{what:58s} {value:7.2f}  {sense} {floor:<4g} {'yes' if met else 'NO'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
