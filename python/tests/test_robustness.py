"""1000 seeded random retiming instances: each ends in a verified solution or an
InfeasibleError naming s and the constraint; no panic, no NaN; whenever toppra solves an
instance, kinoretime does too. Each is solved with constant and with linear s̈ per segment."""

import logging

import kinoretime
import numpy as np
import pytest
from conftest import require, urdf_path

INSTANCES = 1000
BATCHES = 10


@pytest.fixture(scope="module")
def panda():
    return kinoretime.Robot.from_urdf(str(urdf_path("panda")))


def instance(robot, k):
    rng = np.random.default_rng(10_000 + k)
    lo, hi = robot.lower_position_limit, robot.upper_position_limit
    mid, half = (lo + hi) / 2, (hi - lo) / 2 * 0.8
    wp = mid + half * rng.uniform(-1, 1, (5, robot.nq))
    ss = np.linspace(0, rng.uniform(0.5, 3.0), 5)
    tau_max = robot.effort_limit * (0.5 if k % 3 == 0 else 1.0)
    sd_start, sd_end = rng.uniform(0, 0.5, 2) if k % 5 == 0 else (0.0, 0.0)
    return ss, wp, tau_max, float(sd_start), float(sd_end)


def toppra_worst_ratio(robot, path, grid, sd, sdd, tau_max):
    """Worst velocity or torque ratio of a toppra profile at its grid points."""
    q, qs, qss = path(grid), path(grid, 1), path(grid, 2)
    u = np.r_[sdd, sdd[-1]]
    vel = np.max(np.abs(sd[:, None] * qs) / robot.velocity_limit)
    tau = robot.rnea(q, sd[:, None] * qs, u[:, None] * qs + (sd**2)[:, None] * qss)
    return max(vel, np.max(np.abs(tau) / tau_max))


@pytest.mark.parametrize("batch", range(BATCHES))
def test_random_instances(batch, panda):
    ta = require("toppra")
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    logging.getLogger("toppra").setLevel(logging.CRITICAL)
    solved = infeasible = 0
    for k in range(batch * INSTANCES // BATCHES, (batch + 1) * INSTANCES // BATCHES):
        ss, wp, tau_max, sd_start, sd_end = instance(panda, k)
        n = 1000
        r = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), n)
        r.joint_velocity_limits(panda.velocity_limit)
        r.torque_limits(panda, tau_max)
        method = "mvc" if k % 2 == 0 else "ra"
        try:
            res = r.solve(sd_start, sd_end, method=method)
        except kinoretime.InfeasibleError as e:
            infeasible += 1
            assert ss[0] <= e.s <= ss[-1] and r.grid[e.index] == e.s, k
            assert e.constraint, k
            # toppra must not solve what we call infeasible.
            path = ta.SplineInterpolator(ss, wp, bc_type="not-a-knot")
            cons = [
                constraint.JointVelocityConstraint(
                    np.c_[-panda.velocity_limit, panda.velocity_limit]
                ),
                constraint.JointTorqueConstraint(
                    lambda q, v, a: panda.rnea(q, v, a),
                    np.c_[-tau_max, tau_max],
                    np.zeros(panda.nv),
                ),
            ]
            grid = np.linspace(ss[0], ss[-1], n + 1)
            toppra = algo.TOPPRA(cons, path, gridpoints=grid)
            sdd, sd, _ = toppra.compute_parameterization(sd_start, sd_end)
            if sd is not None:
                # toppra does not check the end point against the constraints: an answer that
                # breaks a limit at a grid point is not a solution.
                worst = toppra_worst_ratio(panda, path, grid, sd, sdd, tau_max)
                assert worst > 1.001, (
                    f"instance {k}: toppra solved it (worst ratio {worst}), we said {e}"
                )
            continue
        solved += 1
        linear = r.solve(sd_start, sd_end, method=method, sdd="linear")
        for out in (res, linear):
            assert np.isfinite(out.duration) and out.duration > 0, k
            assert (
                np.all(np.isfinite(out.sd))
                and np.all(np.isfinite(out.sdd_start))
                and np.all(np.isfinite(out.sdd_end))
            ), k
            assert out.sd[0] == pytest.approx(sd_start, abs=1e-9) and out.sd[-1] == pytest.approx(
                sd_end, abs=1e-9
            ), k
            report = out.verify(0.001)
            # The README's figures: 1.00064 for torques, 1.00034 for velocities.
            assert report["torque"] <= 1 + 6.4e-4, (k, report)
            assert report["velocity"] <= 1 + 3.4e-4, (k, report)
        # Second order reaches further on the same grid than first order, never less far (the
        # README's figure: up to 1.01 % shorter).
        assert res.duration * (1 - 1.01e-2) <= linear.duration <= res.duration * (1 + 1e-6), k
    assert solved + infeasible == INSTANCES // BATCHES
