"""The torque rows alone (`Retimer.torque_limits`) on one thread and on the default threads,
taking turns: how much the second core gives, as a median over many calls.

    pip install example-robot-data
    python benches/torque_threads.py [--calls 100]

On the seeded paths of `benches/torque_python.py` (UR5 and xArm7, N = 1000). That bench
takes the best of five whole calls, which hides a thread that wakes slowly on an idle core;
this one takes medians. Prints per robot the rows' median time (ms) per thread count and
their ratio.
"""

import argparse
import os
import pathlib
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import kinoretime  # noqa: E402
from torque_python import ROBOTS, N, paths, robots_dir  # noqa: E402


def rows_time(robot, ss, wp, threads):
    retimer = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), N)
    start = time.perf_counter()
    retimer.torque_limits(robot, robot.effort_limit, threads=threads)
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--calls", type=int, default=100)
    args = parser.parse_args()
    print(f"N = {N}, the torque rows alone; medians over {args.calls} calls a path and count")
    print(f"{'robot':6s} {'1 thread ms':>12s} {'default ms':>11s} {'1 / default':>12s}")
    for name, urdf in ROBOTS.items():
        robot = kinoretime.Robot.from_urdf(str(robots_dir() / urdf))
        cases = paths(robot, 5)
        times = {1: [], 0: []}
        for call in range(args.calls):
            for threads in (1, 0) if call % 2 else (0, 1):
                for ss, wp in cases:
                    times[threads].append(rows_time(robot, ss, wp, threads))
        one, default = np.median(times[1]), np.median(times[0])
        print(f"{name:6s} {one * 1e3:12.3f} {default * 1e3:11.3f} {one / default:12.2f}")


if __name__ == "__main__":
    main()
