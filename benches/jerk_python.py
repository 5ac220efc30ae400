"""Jerk-limited retiming against copp's TOPP3-LP, side by side in one run.

    pip install "./python[test]"     # kinoretime, copp-py, scipy
    python benches/jerk_python.py [--cases 20] [--repeat 3]

On the seeded 6- and 7-joint splines of `python/tests/test_jerk.py` (five waypoints in ±2 rad,
|q̇| ≤ 3 rad/s, |q̈| ≤ 8 rad/s², |q⃛| ≤ 40 rad/s³, N = 1000), per case and taking turns: our
whole third-order call (path, rows, solve), copp's TOPP2-RA plus TOPP3-LP linearised on it
(its whole pipeline from the sampled spline), and our second-order call. Prints per case the
durations (copp's by its own third-order integration) and the best of `--repeat` calls, then
the medians of the ratios: copp / ours (> 1: ours faster) and ours / our second order.
"""

import argparse
import os
import sys
import time
from pathlib import Path as FsPath

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(FsPath(__file__).resolve().parents[1] / "python" / "tests"))
from test_jerk import copp_topp3, ours, spline_case  # noqa: E402


def best_of(f, repeat):
    best, value = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        value = f()
        best = min(best, time.perf_counter() - t0)
    return best, value


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--cases", type=int, default=20)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    print(
        f"{'case':>4s} {'dof':>3s} {'ours s':>8s} {'copp s':>8s} {'ratio':>7s}"
        f" {'ours ms':>8s} {'copp ms':>8s} {'2nd ms':>7s}"
    )
    against_copp, against_second, ratios = [], [], []
    for seed in range(args.cases):
        ss, wp = spline_case(seed)
        ours(ss, wp)  # warm
        t_ours, result = best_of(lambda: ours(ss, wp), args.repeat)
        t_copp, theirs = best_of(lambda: copp_topp3(ss, wp), args.repeat)
        t_second, _ = best_of(lambda: ours(ss, wp, jerk=False), args.repeat)
        ratio = result.duration / theirs
        ratios.append(ratio)
        against_copp.append(t_copp / t_ours)
        against_second.append(t_ours / t_second)
        print(
            f"{seed:4d} {wp.shape[1]:3d} {result.duration:8.4f} {theirs:8.4f} {ratio:7.5f}"
            f" {1e3 * t_ours:8.2f} {1e3 * t_copp:8.1f} {1e3 * t_second:7.2f}"
        )
    print(f"duration ours / copp: worst {max(ratios):.5f}, median {np.median(ratios):.5f}")
    print(
        f"time copp / ours: median {np.median(against_copp):.1f}x"
        f" (range {min(against_copp):.1f}-{max(against_copp):.1f})"
    )
    print(f"time ours / our second order: median {np.median(against_second):.0f}x")


if __name__ == "__main__":
    main()
