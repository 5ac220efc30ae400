"""How far a greedy third-order profile is from the LP's optimum (issue 22's 5x floor).

    pip install "./python[test]"     # kinoretime, scipy (HiGHS)
    python benches/jerk_greedy.py [--cases 20] [--segments 200]

The second-order retiming is fast because the fastest profile is the greatest feasible one, so a
forward and a backward pass find it. A third-order method as fast would have to be greedy too:
from the start, each grid point's `ṡ²` as large as the points before it allow while the rest of
the path can still be finished (what a pass over controllable sets computes). This bench measures
that profile's duration against the optimum of the same LP, on the splines of
`python/tests/test_jerk.py`: the unknowns `x_i = ṡ²` and `b_i = s̈` at the grid points,
`x_{i+1} = x_i + Δ (b_i + b_{i+1})`, the velocity and acceleration rows at the grid points, the
jerk rows at both ends of every segment linearised at our second-order optimum (as copp's TOPP3-LP
is at its TOPP2 profile), from and to rest. The greedy profile is computed by one HiGHS LP per
grid point (maximise `x_i` with the points before it held), forward and, mirrored, backward.
Prints per case the durations' ratios greedy / LP, forward and backward, and the better of the
two.
"""

import argparse
import sys
from pathlib import Path as FsPath

import kinoretime
import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import linprog
from scipy.sparse import coo_matrix

sys.path.insert(0, str(FsPath(__file__).resolve().parents[1] / "python" / "tests"))
from test_jerk import AMAX, JMAX, VMAX, spline_case  # noqa: E402


def program(ss, wp, n):
    """The LP's rows `G z ≤ h`, equalities `E z = 0` and bounds, `z = (x_0..x_n, b_0..b_n)`,
    and the point of linearisation."""
    retimer = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), n)
    retimer.joint_velocity_limits(VMAX)
    retimer.joint_acceleration_limits(AMAX)
    x_bar = np.maximum(retimer.solve().sd ** 2, 1e-3)
    grid = np.linspace(0, 1, n + 1)
    delta = grid[1] - grid[0]
    spline = CubicSpline(ss, wp)
    q1, q2 = spline(grid, 1), spline(grid, 2)
    q3 = spline(grid[:-1] + delta / 2, 3)  # per segment (the knots are on grid points)
    points = n + 1
    rows, cols, vals, h = [], [], [], []

    def row(entries, bound):
        for col, val in entries:
            rows.append(len(h))
            cols.append(col)
            vals.append(val)
        h.append(bound)

    for i in range(points):
        for j in range(q1.shape[1]):
            row([(i, q1[i, j] ** 2)], VMAX**2)
            for sign in (1, -1):
                row([(points + i, sign * q1[i, j]), (i, sign * q2[i, j])], AMAX)
    # |q_s k + 3 q_ss s̈ + q_sss x| ≤ J (3 x̄ − x) / (2 x̄^{3/2}) at both ends of each segment.
    for i in range(n):
        for end in (i, i + 1):
            slope = JMAX / (2 * x_bar[end] ** 1.5)
            for j in range(q1.shape[1]):
                for sign in (1, -1):
                    k = sign * q1[end, j] / delta
                    row(
                        [
                            (points + i + 1, k),
                            (points + i, -k),
                            (points + end, sign * 3 * q2[end, j]),
                            (end, sign * q3[i, j] + slope),
                        ],
                        3 * x_bar[end] * slope,
                    )
    g = coo_matrix((vals, (rows, cols)), shape=(len(h), 2 * points)).tocsr()
    e = coo_matrix(
        (
            np.tile([1.0, -1.0, -delta, -delta], n),
            (
                np.repeat(np.arange(n), 4),
                np.column_stack(
                    [
                        np.arange(1, points),
                        np.arange(n),
                        points + np.arange(n),
                        points + 1 + np.arange(n),
                    ]
                ).ravel(),
            ),
        ),
        shape=(n, 2 * points),
    ).tocsr()
    bounds = [(0, None)] * points + [(None, None)] * points
    for v in (0, n, points, points + n):
        bounds[v] = (0, 0)
    return g, np.array(h), e, bounds, x_bar, delta


def duration(x, delta):
    """`Σ 2 Δ / (ṡ_i + ṡ_{i+1})`, exact for a constant `s̈` per segment."""
    sd = np.sqrt(np.maximum(x, 0))
    return float(np.sum(2 * delta / (sd[1:] + sd[:-1])))


def greedy(g, h, e, bounds, order):
    """Each `x_i` in `order` as large as the ones before it allow; the profile's `x`."""
    points = len(bounds) // 2
    bounds = list(bounds)
    x = None
    for i in order:
        cost = np.zeros(2 * points)
        cost[i] = -1.0
        lp = linprog(cost, A_ub=g, b_ub=h, A_eq=e, b_eq=np.zeros(e.shape[0]), bounds=bounds)
        if lp.status != 0:
            return None
        # Held within 1e-6 below its largest value: held at it, the next LP can lose its
        # interior to round-off.
        bounds[i] = (lp.x[i] * (1 - 1e-6), lp.x[i])
        x = lp.x[:points]
    return x


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--cases", type=int, default=20)
    parser.add_argument("--segments", type=int, default=200)
    args = parser.parse_args()
    n = args.segments
    worst = 0.0
    for seed in range(args.cases):
        g, h, e, bounds, x_bar, delta = program(*spline_case(seed), n)
        points = n + 1
        cost = np.zeros(2 * points)
        weights = np.full(points, delta)
        weights[[0, -1]] = delta / 2
        cost[:points] = -weights / (2 * x_bar**1.5)  # the duration's first-order model at x̄
        lp = linprog(cost, A_ub=g, b_ub=h, A_eq=e, b_eq=np.zeros(n), bounds=bounds)
        optimum = duration(lp.x[:points], delta)
        ratios = []
        for order in (range(1, n), range(n - 1, 0, -1)):
            x = greedy(g, h, e, bounds, order)
            ratios.append(np.inf if x is None else duration(x, delta) / optimum)
        worst = max(worst, min(ratios))
        print(
            f"seed {seed:2d}: LP {optimum:.5f} s, greedy / LP forward {ratios[0]:.5f},"
            f" backward {ratios[1]:.5f}, the better {min(ratios):.5f}",
            flush=True,
        )
    print(f"worst of the better: {worst:.5f}")


if __name__ == "__main__":
    main()
