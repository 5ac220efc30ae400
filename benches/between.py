"""Second-order retimings between grid points, on the seeded Panda paths of the tests.

    pip install "./python[test]"
    python benches/between.py [--paths 20]

Prints, sampled at 1 kHz (`result.verify(0.001)`), the worst ratio of any joint limit to the
limit over the paths:

- with the spline's knots inside segments (N = 777, 999) and on grid points (N = 1000), for
  both `sdd` schemes (the rows at the knots: `docs/method.md` §7);
- on coarse grids, without and with `solve(hold_between=True)`;
- then the time of `solve(hold_between=True)` against `solve()` on the same retimer, the two
  calls taking turns (best of `--repeat` each, median and range of the ratio over the paths),
  with velocity and acceleration limits and, on Panda's 9 joints, velocity and torque limits
  (the whole call then: the retimer, its torque rows on one thread and the solve).
"""

import argparse
import sys
import time
from pathlib import Path as FsPath

import numpy as np

sys.path.insert(0, str(FsPath(__file__).resolve().parents[1] / "python" / "tests"))
import kinoretime  # noqa: E402
from test_retimer import PANDA9_PATHS, PANDA_PATHS, panda_retimer  # noqa: E402


def worst(result):
    return max(result.verify(0.001).values())


def torque_retimer(ss, wp, robot, n):
    retimer = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), n)
    retimer.joint_velocity_limits(robot.velocity_limit)
    retimer.torque_limits(robot, robot.effort_limit, threads=1)
    return retimer


def turns(calls, repeat):
    """The best time of each call, taking turns."""
    best = [np.inf] * len(calls)
    for _ in range(repeat):
        for k, call in enumerate(calls):
            t0 = time.perf_counter()
            call()
            best[k] = min(best[k], time.perf_counter() - t0)
    return best


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--paths", type=int, default=20)
    parser.add_argument("--repeat", type=int, default=10)
    args = parser.parse_args()
    paths = PANDA_PATHS[: args.paths]
    print("knots inside segments: worst ratio at 1 kHz")
    for n in (777, 999, 1000):
        ratios = [
            max(worst(panda_retimer(*p, n).solve(sdd=sdd)) for p in paths)
            for sdd in ("constant", "linear")
        ]
        print(f"  N = {n:4d}: constant {ratios[0]:.5f}, linear {ratios[1]:.5f}")
    print("coarse grids, constant s̈: worst ratio at 1 kHz")
    for n in (30, 40, 50, 100, 200, 1000):
        free = max(worst(panda_retimer(*p, n).solve()) for p in paths)
        held = max(worst(panda_retimer(*p, n).solve(hold_between=True)) for p in paths)
        print(f"  N = {n:4d}: {free:.5f}, held between grid points {held:.5f}")
    print("time of solve(hold_between=True) / solve(), taking turns")
    for n in (100, 1000):
        ratios = []
        for p in paths:
            retimer = panda_retimer(*p, n)
            free, held = turns(
                [retimer.solve, lambda r=retimer: r.solve(hold_between=True)], args.repeat
            )
            ratios.append(held / free)
        print(
            f"  velocity + acceleration, N = {n:4d}: median {np.median(ratios):.2f}"
            f" ({min(ratios):.2f}-{max(ratios):.2f})"
        )
    for n in (100, 1000):
        ratios = []
        for p in PANDA9_PATHS[: max(1, args.paths // 2)]:
            free, held = turns(
                [
                    lambda: torque_retimer(*p, n).solve(),
                    lambda: torque_retimer(*p, n).solve(hold_between=True),
                ],
                max(1, args.repeat // 3),
            )
            ratios.append(held / free)
        print(
            f"  velocity + torque (whole call, one thread), N = {n:4d}:"
            f" median {np.median(ratios):.2f} ({min(ratios):.2f}-{max(ratios):.2f})"
        )


if __name__ == "__main__":
    main()
