"""Velocity + torque retiming, the whole Python call, against Pinocchio's C++ RNEA and against
toppra calling Pinocchio's RNEA, on UR5 and xArm7 (example-robot-data), in one run.

    pip install pin cmeel-eigen cmeel-urdfdom-headers example-robot-data toppra; g++
    python benches/torque_python.py

Paths: seeded, five waypoints over 80 % of each joint's range (within ±π), a not-a-knot cubic
spline, URDF velocity and effort limits, N = 1000. Pinocchio's RNEA is timed by a small C++
program built against the pip wheel (`benches/pinocchio/rnea.cpp`, `build.sh`: its templates
compiled here with -O3 -march=native, Pinocchio at its best). The three take turns in each of
five rounds, and the ratios are taken within a round: this 2-core machine is shared and its
speed swings from minute to minute.

Prints per robot: Pinocchio's RNEA (ns), kinoretime's call on one thread and with its default
threads (ms, median over the paths of the best of five calls) and that as RNEA-times of N + 1
points, toppra's call (ms) and toppra / kinoretime.
"""

import os
import pathlib
import subprocess
import sys
import tempfile
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "python" / "tests"))
import kinoretime  # noqa: E402
from conftest import _robots_dir as robots_dir  # noqa: E402

N = 1000
ROUNDS = 5
HERE = pathlib.Path(__file__).resolve().parent
ROBOTS = {
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "xarm7": "xarm_description/urdf/xarm7.urdf",
}


def paths(robot, count, seed=0):
    lo = np.maximum(robot.lower_position_limit, -np.pi)
    hi = np.minimum(robot.upper_position_limit, np.pi)
    mid, half = (lo + hi) / 2, (hi - lo) / 2 * 0.8
    rng = np.random.default_rng(seed)
    return [
        (np.linspace(0, 1, 5), mid + half * rng.uniform(-1, 1, (5, robot.nq))) for _ in range(count)
    ]


def ours(robot, ss, wp, threads):
    r = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), N)
    r.joint_velocity_limits(robot.velocity_limit)
    r.torque_limits(robot, robot.effort_limit, threads=threads)
    return r.solve().duration


def toppra_call(urdf, robot, ss, wp):
    import pinocchio as pin
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    model = pin.buildModelFromUrdf(urdf)
    data = model.createData()
    vmax, tau = robot.velocity_limit, robot.effort_limit
    cons = [
        constraint.JointVelocityConstraint(np.c_[-vmax, vmax]),
        constraint.JointTorqueConstraint(
            lambda q, v, a: pin.rnea(model, data, q, v, a),
            np.c_[-tau, tau],
            np.zeros(robot.nv),
            discretization_scheme=constraint.DiscretizationType.Interpolation,
        ),
    ]
    path = ta.SplineInterpolator(ss, wp, bc_type="not-a-knot")
    instance = algo.TOPPRA(
        cons, path, gridpoints=np.linspace(0, 1, N + 1), parametrizer="ParametrizeConstAccel"
    )
    return instance.compute_trajectory(0, 0).duration


def best_ms(f, cases, repeat):
    """Median over the cases of the best of `repeat` calls (ms), after one untimed call."""
    times = []
    for case in cases:
        f(*case)
        best = np.inf
        for _ in range(repeat):
            t0 = time.perf_counter()
            f(*case)
            best = min(best, time.perf_counter() - t0)
        times.append(best)
    return 1e3 * float(np.median(times))


def main():
    import logging

    logging.disable(logging.CRITICAL)
    root = robots_dir()
    out = pathlib.Path(tempfile.mkdtemp())
    print("building Pinocchio's RNEA timing program (about a minute)...", flush=True)
    subprocess.run(
        ["bash", str(HERE / "pinocchio/build.sh"), str(HERE / "pinocchio/rnea.cpp"), str(out)],
        check=True,
    )
    robots = {name: kinoretime.Robot.from_urdf(str(root / path)) for name, path in ROBOTS.items()}
    cases = {name: paths(robot, 10) for name, robot in robots.items()}
    rounds = []
    for _ in range(ROUNDS):
        for name, robot in robots.items():
            urdf = str(root / ROBOTS[name])
            line = subprocess.run(
                [str(out / "rnea-native"), f"{name}={urdf}"],
                check=True,
                capture_output=True,
                text=True,
            ).stdout.split()
            one = best_ms(lambda ss, wp: ours(robot, ss, wp, 1), cases[name], 5)
            many = best_ms(lambda ss, wp: ours(robot, ss, wp, 0), cases[name], 5)
            them = best_ms(lambda ss, wp: toppra_call(urdf, robot, ss, wp), cases[name][:3], 1)
            rounds.append((name, float(line[1]), one, many, them))
    print(
        f"N = {N}, velocity + torque limits; {os.cpu_count()} cores; median over {ROUNDS}"
        " rounds of the figures and of the ratios within each round"
    )
    print(
        f"{'robot':6s} {'pin RNEA ns':>11s} {'ours 1 thread ms':>17s} {'RNEA-times':>10s}"
        f" {'ours default ms':>16s} {'RNEA-times':>10s} {'toppra ms':>10s}"
        f" {'toppra/ours 1':>13s} {'toppra/ours':>11s}"
    )
    for name in robots:
        r = np.array([x[1:] for x in rounds if x[0] == name])
        rnea, one, many, them = r.T
        per_point = rnea * (N + 1) * 1e-6
        m = np.median
        print(
            f"{name:6s} {m(rnea):11.1f} {m(one):17.3f} {m(one / per_point):10.2f}"
            f" {m(many):16.3f} {m(many / per_point):10.2f} {m(them):10.1f}"
            f" {m(them / one):13.0f} {m(them / many):11.0f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
