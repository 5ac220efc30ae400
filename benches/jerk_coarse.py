"""How far a jerk-limited retiming exceeds its limits between grid points, by grid size.

    pip install "./python[test]"
    python benches/jerk_coarse.py [--segments 20 50 100 200 500 1000] [--path-jerk J]

On the 20 seeded splines of `python/tests/test_jerk.py` (|q̇| ≤ 3 rad/s, |q̈| ≤ 8 rad/s² and
|q⃛| ≤ 40 rad/s³, or `--path-jerk J` instead of the joint jerk limit), per number of segments:
the worst of `result.verify(0.001)` over the splines for every family (1 is at the limit) and
the total time of the calls. The figures of `docs/method.md` §10, "Checked inside segments".
"""

import argparse
import sys
import time
from pathlib import Path as FsPath

import kinoretime

sys.path.insert(0, str(FsPath(__file__).resolve().parents[1] / "python" / "tests"))
from test_jerk import AMAX, JMAX, VMAX, spline_case  # noqa: E402


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--segments", type=int, nargs="+", default=[20, 50, 100, 200, 500, 1000])
    parser.add_argument("--path-jerk", type=float, default=None)
    args = parser.parse_args()
    for n in args.segments:
        worst, seconds = {}, 0.0
        for seed in range(20):
            ss, wp = spline_case(seed)
            retimer = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), n)
            retimer.joint_velocity_limits(VMAX)
            retimer.joint_acceleration_limits(AMAX)
            if args.path_jerk is None:
                retimer.joint_jerk_limits(JMAX)
            else:
                retimer.path_jerk_limit(args.path_jerk)
            start = time.perf_counter()
            result = retimer.solve()
            seconds += time.perf_counter() - start
            for family, ratio in result.verify(0.001).items():
                worst[family] = max(worst.get(family, 0.0), ratio)
        figures = ", ".join(f"{family} {ratio:.5f}" for family, ratio in worst.items())
        print(f"N = {n:5d}: worst over the splines {figures}; {seconds * 1e3:.0f} ms", flush=True)


if __name__ == "__main__":
    main()
