"""Side-by-side timing of one whole retiming call (path, rows, solve, duration) against
toppra and copp, on seeded random paths (five waypoints over 80 % of the joint ranges), in one
run on this machine.

    pip install copp-py      # optional: copp is skipped when missing
    python benches/retiming_python.py [--robot panda|ur5|xarm7] [--cold]

Panda's 7 arm joints take its datasheet's acceleration limits; UR5 and xArm7 have none in
their URDFs and take 2 × their velocity limits (rad/s²).

Prints the median ms per call for N = 100, 1000, 10000 with velocity + acceleration limits,
and the ratios toppra / kinoretime and copp / kinoretime (> 1: kinoretime faster). Beware copp's
names: its `a` is ṡ² (our x) and its `b` is s̈ (our u).

Each solver warms up on each path (untimed calls for WARM_UP seconds) before its timed calls:
after other work this machine runs the next few milliseconds of a call slowly (a 0.3 ms call
takes 0.44 ms right after a toppra call, and about 2 ms pass before calls are back to their
speed), which a best of three short calls does not absorb. `--cold` times without it.
"""

import logging
import os
import sys
import time
from pathlib import Path as FsPath

# OpenBLAS's worker threads spin after numpy starts them and take a core from the timed
# thread on a small machine; none of the timed calls needs a parallel BLAS.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import resource  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(FsPath(__file__).resolve().parents[1] / "python" / "tests"))
import kinoretime  # noqa: E402
from conftest import _robots_dir  # noqa: E402

logging.disable(logging.CRITICAL)
URDFS = {
    "panda": "panda_description/urdf/panda.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "xarm7": "xarm_description/urdf/xarm7.urdf",
}
ROBOT = sys.argv[sys.argv.index("--robot") + 1] if "--robot" in sys.argv else "panda"
PANDA_AMAX = np.array([15, 7.5, 10, 12.5, 15, 20, 20.0])
#: The acceleration limits of the robot being timed (set by `main`).
AMAX = PANDA_AMAX
# Untimed calls of each solver on each path before its timed ones (s); 0 with `--cold`.
WARM_UP = 0.0 if "--cold" in sys.argv else 3e-3


def paths(count, seed=0):
    """Velocity limits, acceleration limits and `count` seeded `(ss, waypoints)` of `ROBOT`."""
    robot = kinoretime.Robot.from_urdf(str(_robots_dir() / URDFS[ROBOT]))
    dof = 7 if ROBOT == "panda" else robot.nq
    lo, hi = robot.lower_position_limit[:dof], robot.upper_position_limit[:dof]
    mid, half = (lo + hi) / 2, (hi - lo) / 2 * 0.8
    rng = np.random.default_rng(seed)
    vmax = robot.velocity_limit[:dof]
    amax = PANDA_AMAX if ROBOT == "panda" else 2 * vmax
    return (
        vmax,
        amax,
        [(np.linspace(0, 1, 5), mid + half * rng.uniform(-1, 1, (5, dof))) for _ in range(count)],
    )


def ours(ss, wp, n, vmax, sdd="constant"):
    r = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), n)
    r.joint_velocity_limits(vmax)
    r.joint_acceleration_limits(AMAX)
    return r.solve(sdd=sdd).duration


def ours_linear(ss, wp, n, vmax):
    return ours(ss, wp, n, vmax, sdd="linear")


def toppra_call(ss, wp, n, vmax):
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    path = ta.SplineInterpolator(ss, wp, bc_type="not-a-knot")
    cons = [
        constraint.JointVelocityConstraint(np.c_[-vmax, vmax]),
        constraint.JointAccelerationConstraint(np.c_[-AMAX, AMAX]),
    ]
    instance = algo.TOPPRA(
        cons, path, gridpoints=np.linspace(0, 1, n + 1), parametrizer="ParametrizeConstAccel"
    )
    return instance.compute_trajectory(0, 0).duration


def copp_call(ss, wp, n, vmax):
    import copp_py as copp
    from scipy.interpolate import CubicSpline

    grid = np.linspace(0, 1, n + 1)
    spline = CubicSpline(ss, wp)
    robot = copp.Robot(len(vmax))
    robot.append_s(grid)
    robot.set_q(spline(grid), spline(grid, 1), spline(grid, 2), 0)
    robot.add_velocity_limits(vmax, -vmax, start_idx_s=0)
    robot.add_acceleration_limits(AMAX, -AMAX, start_idx_s=0)
    problem = copp.solver.topp2_ra.Problem(
        robot.constraints, idx_s_interval=(0, n), a_boundary=(0.0, 0.0)
    )
    x = np.maximum(copp.solver.topp2_ra.solve(problem), 0.0)
    sd = np.sqrt(x)
    return float(np.sum(2 * np.diff(grid) / (sd[:-1] + sd[1:])))


def median_ms(f, cases, n, vmax, repeat=3):
    (result,) = side_by_side([(f, repeat)], cases, n, vmax)
    return result


def side_by_side(solvers, cases, n, vmax):
    """Per solver `(f, repeat)`: the median over the cases of the best of `repeat` calls (ms),
    after calls for `WARM_UP` seconds, and the durations. The solvers take turns on each case,
    so that all of them see the same state of a shared, noisy machine."""
    times = [[] for _ in solvers]
    durations = [[] for _ in solvers]
    for ss, wp in cases:
        for k, (f, repeat) in enumerate(solvers):
            warm = time.perf_counter() + WARM_UP
            while time.perf_counter() < warm:
                f(ss, wp, n, vmax)
            best = np.inf
            for _ in range(repeat):
                t0 = time.perf_counter()
                d = f(ss, wp, n, vmax)
                best = min(best, time.perf_counter() - t0)
            times[k].append(best)
            durations[k].append(d)
    return [(1e3 * float(np.median(t)), np.array(d)) for t, d in zip(times, durations)]


def main():
    global AMAX
    vmax, AMAX, cases = paths(20)
    print(f"{ROBOT}: {len(vmax)} joints")
    print(
        f"warm-up: {1e3 * WARM_UP:g} ms of untimed calls per solver and path"
        + (" (--cold)" if WARM_UP == 0 else "")
    )
    try:
        import copp_py  # noqa: F401

        have_copp = True
    except ImportError:
        have_copp = False
    print(
        f"{'N':>6s} {'ours ms':>9s} {'µs/point':>9s} {'toppra ms':>10s} {'ratio':>6s}"
        f" {'copp ms':>8s} {'ratio':>6s}  duration vs toppra / copp"
    )
    for n in (100, 1000, 10000):
        median_ms(ours, cases, n, vmax, repeat=1)  # warm-up (buffers sized for this grid)
        faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        median_ms(ours, cases, n, vmax, repeat=1)
        faults = (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - faults) / len(cases)
        solvers = [(ours, 3), (toppra_call, 3 if n <= 1000 else 1)] + (
            [(copp_call, 3)] if have_copp else []
        )
        (t_ours, d_ours), (t_toppra, d_toppra), *copp = side_by_side(solvers, cases, n, vmax)
        line = (
            f"{n:6d} {t_ours:9.3f} {1e3 * t_ours / n:9.3f}"
            f" {t_toppra:10.2f} {t_toppra / t_ours:6.0f}"
        )
        rel_t = np.max(np.abs(d_ours / d_toppra - 1))
        if have_copp:
            ((t_copp, d_copp),) = copp
            rel_c = np.max(np.abs(d_ours / d_copp - 1))
            line += f" {t_copp:8.3f} {t_copp / t_ours:6.1f}  {rel_t:.1e} / {rel_c:.1e}"
        else:
            line += f" {'-':>8s} {'-':>6s}  {rel_t:.1e}"
        print(line + f"  ({faults:.0f} page faults per call of ours)")
    print("\nWith linear s̈ per segment (sdd='linear', second order): the whole call, and how far")
    print("each duration is from the linear-s̈ value at N = 10000 (median / worst over the paths).")
    print(
        f"{'N':>6s} {'ms':>9s} {'µs/point':>9s} {'toppra/ours':>12s}  {'linear':>17s} "
        f" {'constant':>17s}  {'toppra':>17s}"
    )
    _, reference = median_ms(ours_linear, cases, 10000, vmax, repeat=1)
    for n in (100, 1000):
        (t_linear, d_linear), (t_toppra, d_toppra) = side_by_side(
            [(ours_linear, 3), (toppra_call, 3)], cases, n, vmax
        )
        _, d_constant = median_ms(ours, cases, n, vmax, repeat=1)
        errors = [np.abs(d / reference - 1) for d in (d_linear, d_constant, d_toppra)]
        columns = "  ".join(f"{np.median(e):8.1e}/{e.max():8.1e}" for e in errors)
        print(
            f"{n:6d} {t_linear:9.3f} {1e3 * t_linear / n:9.3f} {t_toppra / t_linear:12.0f} "
            f" {columns}"
        )


if __name__ == "__main__":
    main()
