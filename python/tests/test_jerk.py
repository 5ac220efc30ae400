"""Jerk-limited (third-order) retiming against copp's TOPP3-LP, and its Python surface."""

import json
import subprocess
import sys

import kinoretime
import numpy as np
import pytest
from conftest import humanoid_config, require, retime_command, urdf_path

N = 1000
VMAX, AMAX, JMAX = 3.0, 8.0, 40.0


def spline_case(seed):
    """Five waypoints in ±2 rad at s = 0, 0.25, …, 1 for 6 or 7 joints."""
    rng = np.random.default_rng(seed)
    dof = 6 + seed % 2
    return np.linspace(0, 1, 5), rng.uniform(-2, 2, (5, dof))


def ours(ss, wp, jerk=True, n=N):
    retimer = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), n)
    retimer.joint_velocity_limits(VMAX)
    retimer.joint_acceleration_limits(AMAX)
    if jerk:
        retimer.joint_jerk_limits(JMAX)
    return retimer.solve()


def copp_topp3(ss, wp, n=N):
    """copp's TOPP3-LP linearised at its TOPP2-RA profile on the same spline and grid of `n`
    segments, and its duration by its own third-order integration (None if it fails)."""
    copp = require("copp_py")
    from scipy.interpolate import CubicSpline

    grid = np.linspace(0, 1, n + 1)
    spline, dof = CubicSpline(ss, wp), wp.shape[1]
    robot = copp.Robot(dof)
    robot.append_s(grid)
    robot.set_q(spline(grid), spline(grid, 1), spline(grid, 2), 0, dddq=spline(grid, 3))
    for add, limit in (
        (robot.add_velocity_limits, VMAX),
        (robot.add_acceleration_limits, AMAX),
        (robot.add_jerk_limits, JMAX),
    ):
        add(np.full(dof, limit), -np.full(dof, limit), start_idx_s=0)
    second = copp.solver.topp2_ra.Problem(
        robot.constraints, idx_s_interval=(0, n), a_boundary=(0.0, 0.0)
    )
    a2 = np.maximum(copp.solver.topp2_ra.solve(second), 0.0)
    problem = copp.solver.topp3_lp.Problem(
        robot.constraints, a2, idx_s_start=0, a_boundary=(0.0, 0.0), b_boundary=(0.0, 0.0)
    )
    try:
        profile = copp.solver.topp3_lp.solve(problem)
    except Exception:  # noqa: BLE001 - copp's failures are its own exception types
        return None
    duration, _ = copp.interpolation.s_to_t_topp3(grid, profile)
    return duration


@pytest.mark.parametrize("seed", range(20))
def test_durations_match_or_beat_copp_topp3_and_verify(seed):
    ss, wp = spline_case(seed)
    theirs = copp_topp3(ss, wp)
    result = ours(ss, wp)
    assert theirs is not None, "copp solves every case here"
    assert result.duration <= theirs * 1.001, (result.duration, theirs)
    # Every family at 1 kHz, the jerk between grid points included.
    checks = result.verify(0.001)
    assert set(checks) == {"velocity", "acceleration", "jerk"}
    assert max(checks.values()) <= 1.001, checks
    # Smooth, and slower than the bang-bang optimum by little.
    second = ours(ss, wp, jerk=False)
    assert second.duration < result.duration < 1.1 * second.duration


@pytest.mark.parametrize("n", [777, 999])
def test_the_jerk_holds_at_knots_between_grid_points(n):
    """The spline's knots (s = 0.25, 0.5, 0.75) inside segments, where q⃛ jumps and the
    accelerations kink: the jerk at 1 kHz within 1e-3 of its limit, the accelerations within it
    (on this seed they reached 1.048 and 1.028 times the jerk limit before the jerk rows at the
    knots, 1.0036 and 1.0023 times the acceleration limit before the second-order rows there),
    and the duration against copp's on the same grid."""
    ss, wp = spline_case(15)
    assert all((k * n) % 1 != 0 for k in ss[1:-1])
    result = ours(ss, wp, n=n)
    checks = result.verify(0.001)
    assert 0.999 <= checks["jerk"] <= 1.001
    assert checks["acceleration"] <= 1.001, checks
    theirs = copp_topp3(ss, wp, n=n)
    assert theirs is not None and result.duration <= theirs * 1.001, (result.duration, theirs)


def test_the_jerk_holds_at_the_knots_of_a_sampled_path():
    """A path through 150 samples (`Path.from_samples`, a knot at each) on 1000 segments: most
    knots inside segments, some in the rest phases (the jerk reached 1.0066 times its limit
    before the rows at the knots)."""
    rng = np.random.default_rng(3)
    t = np.linspace(0, 4, 150)
    waves = np.sin(np.outer(np.arange(1, 7), t) / 2)
    q = np.cumsum(rng.normal(0, 1, (6, 1)) * waves, axis=0).T * 0.5
    retimer = kinoretime.Retimer(kinoretime.Path.from_samples(t, q), N)
    retimer.joint_velocity_limits(VMAX)
    retimer.joint_acceleration_limits(AMAX)
    retimer.joint_jerk_limits(JMAX)
    assert 0.999 <= retimer.solve().verify(0.001)["jerk"] <= 1.001


@pytest.mark.parametrize("n", [5, 7, 10, 20, 100, 200])
def test_a_coarse_grid_holds_every_limit_between_grid_points(n):
    """On coarse grids the path's derivatives vary along a segment, and the limits, held at its
    ends and middle, were exceeded inside it (on 100 and 200 segments the acceleration by up to
    3.9 % and 1.3 %, the jerk by 0.98 % and 0.26 % on these splines): the result is checked
    inside every segment, and solved again with rows where it exceeds a limit. On 5–10
    segments the speeds and accelerations still peaked between the checks, by up to 0.36 %,
    until a segment given rows was checked at twice as many points the next time, at the two
    points by its ends, and row by row for peaks between the checks."""
    worst = {}
    for seed in range(20):
        for family, ratio in ours(*spline_case(seed), n=n).verify(0.001).items():
            worst[family] = max(worst.get(family, 0.0), ratio)
    assert max(worst.values()) <= 1.001, worst


def test_random_splines_and_grids_retime_within_their_limits():
    """150 seeded random problems: 2–7 joints, 3–8 knots at random `s` (some nearly
    coincident), 8–400 segments, random velocity, acceleration and joint or path jerk limits.
    Each retimes with every family within 1e-3 of its limit at 1 kHz (0.16 % before the
    checks looked between the points held, and row by row; 0.75 % allowed). Before the checks
    inside segments and the whole-segment `ṡ² ≥ 0`, 26 raised and the acceleration reached
    1.76 times its limit; later three, where the second-order profile stops at a grid point
    inside, raised an error naming `s` (the assertion allows none now). One second-order
    profile crawls (two nearly coincident knots: ṡ² down to 4.4e-7 of its largest, 6204 s):
    its jerk-limited profile's `ṡ²` and `s̈` disagree there beyond the LPs' tolerance, and the
    solve raises a `SolverError` naming `s` (it returned a negative duration before)."""
    rng = np.random.default_rng(2)
    worst, stops, crawls = 1.0, 0, 0
    for _ in range(150):
        dof, knots = int(rng.integers(2, 8)), int(rng.integers(3, 9))
        ss = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, knots - 2)]))
        wp = rng.uniform(-2, 2, (knots, dof))
        n, vmax, amax = int(rng.integers(8, 400)), rng.uniform(0.5, 5), rng.uniform(1, 20)
        jmax, joint = 10 ** rng.uniform(0, 3), rng.uniform() < 0.7
        retimer = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), n)
        retimer.joint_velocity_limits(vmax)
        retimer.joint_acceleration_limits(amax)
        try:
            x = retimer.copy().solve().sd ** 2
            stopped, crawling = x[1:-1].min() == 0.0, x[1:-1].min() < 1e-6 * x.max()
        except kinoretime.InfeasibleError:  # ṡ = 0 on a whole segment
            stopped = crawling = True
        if joint:
            retimer.joint_jerk_limits(jmax)
        else:
            retimer.path_jerk_limit(jmax / 10)
        try:
            result = retimer.solve()
        except kinoretime.SolverError as e:
            assert crawling and not stopped and e.s is not None, e
            crawls += 1
            continue
        except kinoretime.InfeasibleError as e:
            assert stopped and e.s is not None, e
            stops += 1
            continue
        if stopped:
            continue
        checks = result.verify(max(0.001, result.duration / 2e5))
        worst = max(worst, *checks.values())
    assert worst <= 1.001 and stops == 0 and crawls <= 1, (worst, stops, crawls)


@pytest.mark.parametrize("seed,n", [(0, 5), (1, 5), (4, 5), (5, 5), (2, 6), (3, 5), (4, 6), (2, 5)])
def test_a_coarse_grid_profile_keeps_moving_inside_its_segments(seed, n):
    """On 5 or 6 segments the LP's `ṡ²`, quadratic on each segment, dipped below zero inside
    one (a SolverError): in the first four cases until `ṡ² ≥ 0` was held at the segments'
    middles, in the next three until it was held on the whole segment (its middle Bernstein
    coefficient). In the last the second-order profile the LPs start from was at rest
    everywhere (the dynamic-singularity windows, wider than the grid resolves, merged over the
    path) until a windowed profile was kept only where it still moves."""
    result = ours(*spline_case(seed), n=n)
    s, sd, _ = result.state_at(np.linspace(0, result.duration, 2001))
    assert np.all(np.diff(s) > 0) and np.all(sd[1:-1] > 0)
    assert result.verify(0.001)["jerk"] <= 1.001


def test_sampled_jerk_is_the_derivative_of_the_sampled_acceleration():
    ss, wp = spline_case(3)
    result = ours(ss, wp)
    t, q, qd, qdd, qddd = result.sample(1e-4, qddd=True)
    assert qddd.shape == qdd.shape == (len(t), wp.shape[1])
    assert np.abs(qddd).max() <= JMAX * 1.001
    # A finite difference lies between its ends' jerks (q⃛ jumps at grid points).
    difference = np.diff(qdd, axis=0) / np.diff(t)[:, None]
    lo, hi = np.minimum(qddd[:-1], qddd[1:]), np.maximum(qddd[:-1], qddd[1:])
    assert np.all(difference >= lo - 0.04) and np.all(difference <= hi + 0.04)
    # s̈ is continuous: no jump between samples beyond what the jerk allows.
    _, _, sdd = result.state_at(t)
    assert np.abs(np.diff(sdd)).max() < 1e-4 * 100
    assert sdd[0] == pytest.approx(0.0, abs=1e-12) and sdd[-1] == pytest.approx(0.0, abs=1e-9)


def test_a_path_jerk_limit_bounds_the_path_jerk_and_smooths():
    ss, wp = spline_case(4)
    retimer = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), N)
    retimer.joint_velocity_limits(VMAX)
    retimer.joint_acceleration_limits(AMAX)
    retimer.path_jerk_limit(5.0)
    result = retimer.solve()
    checks = result.verify(0.001)
    assert 0.999 < checks["path jerk"] <= 1.001 and checks["acceleration"] <= 1.001
    t = np.arange(0, result.duration, 1e-4)
    _, _, sdd = result.state_at(t)
    assert np.abs(np.diff(sdd) / 1e-4).max() <= 5.0 * 1.001


def test_bad_jerk_limits_are_refused_by_name():
    ss, wp = spline_case(0)
    retimer = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), N)
    for bad in (0.0, -2.0, np.nan, np.inf):
        if bad != np.inf:  # an infinite joint limit leaves that joint free
            with pytest.raises(ValueError, match="joint jerk limit 0"):
                retimer.joint_jerk_limits(np.r_[bad, np.ones(5)])
        with pytest.raises(ValueError, match="path jerk limit"):
            retimer.path_jerk_limit(bad)
    with pytest.raises(ValueError, match=r"jmax has shape \[2\]"):
        retimer.joint_jerk_limits([1.0, 2.0])
    with pytest.raises(ValueError, match="every one is infinite"):
        retimer.joint_jerk_limits(np.inf)


def test_a_free_joint_has_no_jerk_limit():
    """An infinite limit leaves its joint's jerk free: the others bind, the free one exceeds
    what it would have been held to, and the motion is faster than with every joint held."""
    ss, wp = spline_case(2)
    held = ours(ss, wp)
    # The joint whose jerk reaches the limit most often, left free.
    _, _, _, _, qddd = held.sample(1e-3, qddd=True)
    joint = int(np.argmax((np.abs(qddd) > 0.999 * JMAX).sum(axis=0)))
    free = np.full(wp.shape[1], JMAX)
    free[joint] = np.inf
    retimer = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), N)
    retimer.joint_velocity_limits(VMAX)
    retimer.joint_acceleration_limits(AMAX)
    retimer.joint_jerk_limits(free)
    result = retimer.solve()
    _, _, _, _, qddd = result.sample(1e-3, qddd=True)
    assert np.abs(np.delete(qddd, joint, axis=1)).max() <= JMAX * 1.001
    assert np.abs(qddd[:, joint]).max() > JMAX * 1.01
    assert result.duration < held.duration


def test_third_derivatives_are_scipys():
    """`Path.eval(s, 3)` is scipy's third derivative of the same spline (at a knot the piece
    above it, at the end the last), for a joint-space path and a floating base's joints."""
    from scipy.interpolate import CubicSpline

    ss, wp = spline_case(1)
    s = np.linspace(0.0, 1.0, 101)  # the knots 0.25, 0.5, 0.75 among them
    path = kinoretime.Path.cubic_spline(ss, wp)
    np.testing.assert_allclose(path.eval(s, 3), CubicSpline(ss, wp)(s, 3), rtol=1e-12, atol=1e-9)
    robot = kinoretime.Robot.from_urdf(str(urdf_path("kino4")), floating_base=True)
    t = np.linspace(0.0, 2.0, 9)
    rng = np.random.default_rng(3)
    q = np.tile(robot.neutral(), (len(t), 1))
    q[:, 7:] += 0.3 * rng.uniform(-1, 1, (len(t), robot.nv - 6))
    floating = kinoretime.Path.from_samples(t, q, robot=robot)
    at = np.linspace(0.0, 2.0, 81)
    np.testing.assert_allclose(
        floating.eval(at, 3)[:, 6:], CubicSpline(t, q[:, 7:])(at, 3), rtol=1e-12, atol=1e-8
    )
    with pytest.raises(ValueError, match="order must be 0, 1, 2 or 3"):
        path.eval(0.5, 4)


def test_joint_jerk_limits_on_a_floating_base_path():
    """kino4's P2 through the switches in exact mode with |q⃛| ≤ 500 rad/s³ on the actuated
    joints (the base's six free): verified by the exact contact LP at every state, the joint
    jerks within 1e-3 at 1 kHz (also from `sample`), slower than bang-bang; and the sampled
    q⃛ of the floating path, the base's twist included, is the derivative of its q̈."""
    from kinoretime import experiment

    ref = experiment.reference(experiment.HUMANOIDS["kino4"](), moves=9)
    rows = {}
    bang, _, _ = experiment.retime(ref, "P2", "exact", False, cache=rows)
    record, (smooth, report), _ = experiment.retime(
        ref, "P2", "exact", False, cache=rows, joint_jerk=500.0
    )
    assert record["verified"] and report.grid_margin >= -1e-6 and record["joint_jerk"] == 500.0
    assert bang["duration"] < record["duration"] < 1.5 * bang["duration"]
    checks = smooth.verify(0.001)
    assert 0.99 < checks["jerk"] <= 1.001, checks
    t, q, qd, qdd, qddd = smooth.sample(1e-4, qddd=True)
    assert qddd.shape == qdd.shape == (len(t), ref.robot.nv)
    assert np.abs(qddd[:, 6:]).max() <= 500.0 * 1.001
    # Where no grid point and no knot of the path (where q⃛ jumps) lies between the samples
    # before and after one, the central difference of q̈ there is q⃛ + h² q⁽⁵⁾ / 6, the last
    # from the second difference of q⃛ (the jerk varies fast: without it, 8.6e-4 of its scale).
    jumps = np.r_[smooth.t, smooth.time_at(ref.motion.t)]
    after = np.searchsorted(t, jumps)
    no_jump = np.ones(len(t) - 1, bool)
    no_jump[np.clip(np.r_[after - 1, after], 0, len(t) - 2)] = False
    inside = no_jump[:-1] & no_jump[1:]
    assert inside.mean() > 0.85
    h = t[1] - t[0]
    central = (qdd[2:] - qdd[:-2]) / (2 * h)
    curvature = (qddd[2:] - 2 * qddd[1:-1] + qddd[:-2]) / 6
    error = np.abs(central - qddd[1:-1] - curvature) / (1.0 + np.abs(qddd).max(axis=0))
    assert error[inside].max() <= 1e-6


def test_the_jerk_between_its_checks_is_held_on_g1():
    """G1's P2 through the switches with |q⃛| ≤ 100 on the actuated joints: near a segment's
    end the jerk peaked between two sixteenths at 1.00102 times its limit (1 kHz), checked
    below it at both; with the peak of the parabola through the checks held too, within 1e-3."""
    from kinoretime import experiment

    ref = experiment.reference(experiment.HUMANOIDS["g1"]())
    record, (result, report), _ = experiment.retime(ref, "P2", "exact", False, joint_jerk=100.0)
    assert record["verified"] and report.grid_margin >= -1e-6
    assert 0.99 < result.verify(0.001)["jerk"] <= 1.001


def test_retime_command_takes_jerk_limits(tmp_path):
    """A fixed-base motion through the command line with a joint jerk limit in the config."""
    urdf = str(urdf_path("ur5"))
    robot = kinoretime.Robot.from_urdf(urdf, floating_base=False)
    t = np.linspace(0.0, 20.0, 9)
    rng = np.random.default_rng(1)
    q = 0.5 * rng.uniform(-1, 1, (len(t), robot.nv))
    config = {"urdf": urdf, "floating_base": False, "gridpoints": 400, "jerk_limit": 30.0}
    cmd = retime_command(tmp_path, {"t": t, "q": q}, config)
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report["duration"] < report["reference_duration"]
    assert max(report["verify"].values()) <= 1.001 and report["verify"]["jerk"] > 0.99, report
    config["jerk_limit"] = -1.0
    (tmp_path / "config.json").write_text(json.dumps(config))
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 1 and "joint jerk limit" in done.stderr


def test_retime_command_takes_a_humanoids_joint_jerk_limit(tmp_path):
    """A floating-base motion with contacts through the command line, `jerk_limit` a float:
    the actuated joints' jerks within it (written to retimed.npz), the base's left free."""
    from kinoretime import experiment

    ref = experiment.reference(experiment.kino4(), moves=3, chunk=2.0, dt=0.1)
    config = {**humanoid_config(ref), "jerk_limit": 50.0}
    cmd = retime_command(tmp_path, {"t": ref.motion.t, "q": ref.motion.q}, config)
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report["duration"] < report["reference_duration"]
    assert 0.99 < report["verify"]["jerk"] <= 1.001 and report["contacts"]["grid_margin"] >= -1e-6
    retimed = np.load(tmp_path / "out" / "retimed.npz")
    assert retimed["qddd"].shape == retimed["qdd"].shape
    assert np.abs(retimed["qddd"][:, 6:]).max() <= 50.0 * 1.001


def test_a_smooth_humanoid_retiming_through_the_switches_verifies():
    """The demo's P2 in exact mode through the support switches, bang-bang and with
    |s⃛| ≤ 1000: both verified by the exact contact LP at every state; the smooth one is
    slower by less than half, its s̈ continuous and within the limit between grid points."""
    from kinoretime import experiment

    ref = experiment.reference(experiment.HUMANOIDS["kino4"](), moves=9)
    rows = {}
    bang, (bang_result, _), _ = experiment.retime(ref, "P2", "exact", False, cache=rows)
    record, (result, report), _ = experiment.retime(
        ref, "P2", "exact", False, cache=rows, path_jerk=1000.0
    )
    assert bang["verified"] and record["verified"] and report.grid_margin >= -1e-6
    assert record["path_jerk"] == 1000.0 and bang["path_jerk"] is None
    assert bang["duration"] < record["duration"] < 1.5 * bang["duration"]
    checks = result.verify(0.001)
    assert checks["path jerk"] <= 1.001, checks
    t = np.arange(0.0, result.duration, 1e-4)
    _, _, sdd = result.state_at(t)
    assert np.abs(np.diff(sdd)).max() <= 1000.0 * 1e-4 * 1.001
    _, _, bang_sdd = bang_result.state_at(np.arange(0.0, bang_result.duration, 1e-4))
    assert np.abs(np.diff(bang_sdd)).max() > 100.0  # the bang-bang one jumps
    # With the windows (ṡ = 1 around each switch): s̈ = 0 on the windows' segments, and the
    # first LP linearised again at half the second-order profile (from the coarse profile it
    # does not converge). This failed, and at other limits came out timed through a stop.
    windowed, (smooth, report), _ = experiment.retime(
        ref, "P2", "exact", True, cache=rows, path_jerk=1000.0
    )
    assert windowed["verified"] and report.grid_margin >= -1e-6, windowed
    assert smooth.verify(0.001)["path jerk"] <= 1.001
    assert record["duration"] < windowed["duration"] < 2.0 * record["duration"]
    # At |s⃛| ≤ 100 with the windows: a verified retiming, never a duration timed through a
    # stop (with `ṡ² ≥ 0` held at the segments' middles only, its first profile stopped
    # between a middle and an end, a SolverError).
    slow, (smooth, report), _ = experiment.retime(
        ref, "P2", "exact", True, cache=rows, path_jerk=100.0
    )
    assert slow["verified"] and smooth.verify(0.001)["path jerk"] <= 1.001, slow
    assert np.isfinite(slow["duration"]) and slow["duration"] > windowed["duration"]
    # ṡ² = x + 2 a σ + k σ² on each segment stays positive inside it.
    x, a = smooth.sd[:-1] ** 2, smooth.sdd_start
    k = (smooth.sdd_end - a) / np.diff(smooth.grid)
    inside = (k > 0) & (a < 0) & (-a < k * np.diff(smooth.grid))
    assert np.all(x[inside] - a[inside] ** 2 / k[inside] > 0)


def test_the_humanoid_with_windows_retimes_smooth_at_any_path_jerk():
    """kino4's P2 with windows at |s⃛| ≤ 30, 3000 and 3·10⁴: each verified by the exact
    contact LP, slower as the limit falls. With `ṡ² ≥ 0` held at the segments' middles only,
    all three raised a SolverError (a profile stopping between a middle and an end)."""
    from kinoretime import experiment

    ref = experiment.reference(experiment.HUMANOIDS["kino4"]())
    rows, durations = {}, []
    for limit in (3e4, 3000.0, 30.0):
        record, (result, report), _ = experiment.retime(
            ref, "P2", "exact", True, cache=rows, path_jerk=limit
        )
        assert record["verified"] and report.grid_margin >= -1e-6, (limit, record)
        assert result.verify(0.001)["path jerk"] <= 1.001, limit
        durations.append(record["duration"])
    assert durations == sorted(durations), durations


def test_demo_command_with_a_path_jerk(tmp_path):
    out = tmp_path / "demo"
    cmd = [sys.executable, "-m", "kinoretime", "demo", "--moves", "2", "--chunk", "2.0"]
    cmd += ["--gridpoints", "200", "--path-jerk", "1000", "--out", str(out)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    records = json.loads((out / "results.json").read_text())
    smooth = [r for r in records if r.get("path_jerk") is not None]
    assert len(records) == 9 and len(smooth) == 1
    (r,) = smooth
    assert (r["set"], r["mode"], r["windows"], r["verified"]) == ("P2", "exact", False, True)
    assert "against" in done.stdout and "bang-bang" in done.stdout
    require("matplotlib")
    assert (out / "smooth_kino4_P2.png").stat().st_size > 1000


def test_an_end_that_forbids_zero_acceleration_is_named():
    """A jerk limit holds s̈ = 0 at both ends: a row there that forbids it is named with s."""
    ss, wp = spline_case(0)
    retimer = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), 100)
    retimer.joint_velocity_limits(VMAX)
    a, b, c = np.zeros((101, 1)), np.zeros((101, 1)), np.zeros((101, 1))
    a[0, 0], b[0, 0] = -1.0, 1.0  # s̈ ≥ ṡ² at s = 0
    retimer.rows(a, b, c, "push")
    assert retimer.solve(sd_start=0.05).duration > 0
    retimer.path_jerk_limit(10.0)
    with pytest.raises(kinoretime.InfeasibleError, match="s̈ = 0 at the ends") as err:
        retimer.solve(sd_start=0.05)
    assert err.value.s == 0.0 and err.value.index == 0 and "push" in err.value.constraint
