"""kinoretime.Retimer: analytic cases, errors, and toppra on random Panda paths."""

import json
import subprocess
import sys

import kinoretime
import numpy as np
import pytest
from conftest import require, urdf_path


def line(length):
    return kinoretime.Path.cubic_spline(np.array([0.0, length]), np.array([[0.0], [length]]))


#: Sampled at 1 kHz, between grid points included, the output exceeds no limit by more than this
#: (relative), the README's figure.
OVERSHOOT = 3.4e-4

#: Durations against toppra's with its interpolation discretisation (the same as ours): never
#: shorter, and at most this much longer (ours also holds the velocity limits at segment
#: middles), the README's figure.
TOPPRA_LONGER = 5e-5


def toppra_interpolation(ta):
    """toppra's interpolation discretisation: rows at both ends of each segment, as ours."""
    return {"discretization_scheme": ta.constraint.DiscretizationType.Interpolation}


def check_linear_sdd(retimer, constant, families):
    """The same problem with linear s̈ per segment: both solvers agree, the duration is at most
    the constant-s̈ one (second order reaches closer to the optimum on the same grid), and the
    output stays within the limits."""
    mvc, ra = retimer.solve(method="mvc", sdd="linear"), retimer.solve(method="ra", sdd="linear")
    assert mvc.duration == pytest.approx(ra.duration, rel=1e-9)
    assert constant.duration * (1 - 5e-3) <= mvc.duration <= constant.duration * (1 + 1e-6)
    report = mvc.verify(0.001)
    assert all(report[f] <= 1 + OVERSHOOT for f in families), report
    return mvc


def test_double_integrator():
    r = kinoretime.Retimer(line(2.0), 1000)
    r.joint_acceleration_limits(0.5)
    for method in ("mvc", "ra"):
        res = r.solve(method=method)
        assert res.duration == pytest.approx(2 * np.sqrt(2.0 / 0.5), rel=1e-9)
    t, q, qd, qdd = res.sample(0.01)
    assert q.shape == (len(t), 1) and qd.shape == qdd.shape == q.shape
    assert q[-1, 0] == pytest.approx(2.0, abs=1e-12) and t[-1] == pytest.approx(res.duration)
    assert np.abs(qdd).max() <= 0.5 * (1 + 1e-9)
    assert res.verify(0.001)["acceleration"] <= 1 + 1e-9
    assert res.sd.shape == (1001,) and res.sdd.shape == (1000,) and res.grid.shape == (1001,)
    # s(t) and t(s) are inverse; for the double integrator s(t) = a t² / 2 on the first half.
    t_half = res.duration / 2
    s, sd, sdd = res.state_at(np.array([0.0, 0.3 * t_half, t_half]))
    np.testing.assert_allclose(s, [0.0, 0.25 * (0.3 * t_half) ** 2, 1.0], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(res.time_at(s), [0.0, 0.3 * t_half, t_half], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(res.t[-1], res.duration)


def test_user_rows_and_fixed_velocity():
    r = kinoretime.Retimer(line(1.0), 200)
    n = len(r.grid)
    # |s̈| ≤ 1 written as user rows.
    r.rows(np.tile([1.0, -1.0], (n, 1)), np.zeros((n, 2)), -np.ones((n, 2)), "bang")
    r.fix_velocity(0.4, 0.6, 0.5)
    res = r.solve()
    inside = (res.grid >= 0.4) & (res.grid <= 0.6)
    np.testing.assert_allclose(res.sd[inside], 0.5, rtol=1e-9)
    assert res.verify(0.001)["bang"] <= 1e-9
    assert res.verify(0.001)["fixed_velocity"] <= 1 + 1e-9
    # Edges inside segments: the window holds from its first grid point to its last, and is
    # checked there (on the segments across its edges ṡ moves to and from it).
    r.fix_velocity(0.7013, 0.8022, 0.5)
    res = r.solve()
    held = (res.grid >= 0.705) & (res.grid <= 0.8)
    np.testing.assert_allclose(res.sd[held], 0.5, rtol=1e-9)
    assert res.sd[np.searchsorted(res.grid, 0.7013) - 1] > 0.505
    assert res.verify(0.001)["fixed_velocity"] <= 1 + 1e-9


def test_infeasible_error_names_the_row():
    r = kinoretime.Retimer(line(1.0), 100)
    r.joint_velocity_limits(1.0)
    r.fix_velocity(0.3, 0.5, 3.0)
    with pytest.raises(kinoretime.InfeasibleError) as info:
        r.solve()
    e = info.value
    assert 0.3 <= e.s <= 0.5 and r.grid[e.index] == e.s
    assert "velocity" in e.constraint and "infeasible at s =" in str(e)
    with pytest.raises(ValueError, match="method"):
        r.solve(method="fast")
    with pytest.raises(ValueError, match="sdd must be 'linear' or 'constant'"):
        r.solve(sdd="cubic")
    with pytest.raises(ValueError, match="gridpoints"):
        kinoretime.Retimer(line(1.0), "many")


def panda_paths(count, seed=0):
    robot = kinoretime.Robot.from_urdf(str(urdf_path("panda")))
    lo, hi = robot.lower_position_limit[:7], robot.upper_position_limit[:7]
    mid, half = (lo + hi) / 2, (hi - lo) / 2 * 0.8
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield np.linspace(0, 1, 5), mid + half * rng.uniform(-1, 1, (5, 7)), robot


PANDA_PATHS = list(panda_paths(100))


@pytest.mark.parametrize("case", range(100))
def test_velocity_and_acceleration_limits_match_toppra(case):
    """100 seeded 7-DoF Panda paths (5 waypoints in 80 % of the joint range), N = 1000."""
    ta = require("toppra")
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    ss, wp, robot = PANDA_PATHS[case]
    vmax = robot.velocity_limit[:7]
    amax = np.array([15, 7.5, 10, 12.5, 15, 20, 20.0])
    n = 1000
    ours = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), n)
    ours.joint_velocity_limits(vmax)
    ours.joint_acceleration_limits(amax)
    mvc, ra = ours.solve(method="mvc"), ours.solve(method="ra")
    path = ta.SplineInterpolator(ss, wp, bc_type="not-a-knot")
    cons = [
        constraint.JointVelocityConstraint(np.c_[-vmax, vmax]),
        constraint.JointAccelerationConstraint(np.c_[-amax, amax], **toppra_interpolation(ta)),
    ]
    instance = algo.TOPPRA(
        cons, path, gridpoints=np.linspace(0, 1, n + 1), parametrizer="ParametrizeConstAccel"
    )
    theirs = instance.compute_trajectory(0, 0).duration
    assert mvc.duration == pytest.approx(ra.duration, rel=1e-9)
    assert 1 - 1e-9 <= mvc.duration / theirs <= 1 + TOPPRA_LONGER, (mvc.duration, theirs)
    report = mvc.verify(0.001)
    assert report["acceleration"] <= 1 + OVERSHOOT and report["velocity"] <= 1 + OVERSHOOT
    check_linear_sdd(ours, mvc, ["acceleration", "velocity"])


PANDA_AMAX = np.array([15, 7.5, 10, 12.5, 15, 20, 20.0])


def panda_retimer(ss, wp, robot, n):
    retimer = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), n)
    retimer.joint_velocity_limits(robot.velocity_limit[:7])
    retimer.joint_acceleration_limits(PANDA_AMAX)
    return retimer


@pytest.mark.parametrize("sdd", ["constant", "linear"])
@pytest.mark.parametrize("n", [777, 999])
def test_the_limits_hold_at_knots_inside_segments(n, sdd):
    """With N = 777 or 999 the spline's knots (s = 0.25, 0.5, 0.75) fall inside segments, where
    `q_ss` kinks: rows there hold the limits at the knots too. On 20 Panda paths at 1 kHz, no
    limit is exceeded by more than OVERSHOOT (the acceleration by up to 1.2e-3 with a constant
    s̈ and 2.6e-3 with a linear one without them)."""
    worst = {}
    for ss, wp, robot in PANDA_PATHS[:20]:
        result = panda_retimer(ss, wp, robot, n).solve(sdd=sdd)
        for family, ratio in result.verify(1e-3).items():
            worst[family] = max(worst.get(family, 0.0), ratio)
    assert max(worst.values()) <= 1 + OVERSHOOT, worst


#: With `hold_between=True`, on 20 Panda paths at 1 kHz: no limit is exceeded by more than
#: HELD from 30 segments up (the README's figure).
HELD = 8.5e-4


@pytest.mark.parametrize("n", [30, 50, 100, 200, 1000])
def test_hold_between_keeps_coarse_grids_within_the_limits(n):
    """Without it a constant s̈ exceeds the limits between grid points by up to 3.4 % on 30
    segments and 0.62 % on 100 (both checked here); with it the result is checked at eighths of
    every segment and solved again with rows where it exceeds (on 30–50 segments within 1.8e-3
    until a segment given rows was checked between them the next time). Never shorter on
    these paths (where a profile passes a dynamic singularity, its window of one s̈ can move
    with the rows, and the duration either way); the same where nothing is exceeded
    (N = 1000)."""
    free, held = [], []
    for ss, wp, robot in PANDA_PATHS[:20]:
        retimer = panda_retimer(ss, wp, robot, n)
        for hold, out in [(False, free), (True, held)]:
            result = retimer.solve(hold_between=hold)
            out.append((result.duration, max(result.verify(1e-3).values())))
    (free_t, free_worst), (held_t, held_worst) = np.array(free).T, np.array(held).T
    assert held_worst.max() <= 1 + HELD, held_worst
    assert np.all(held_t >= free_t * (1 - 1e-12)), held_t / free_t
    if n <= 100:
        assert free_worst.max() > 1 + 5e-3, free_worst
    if n == 1000:
        assert np.array_equal(held_t, free_t)


def test_retime_command_holds_the_limits_between_grid_points(tmp_path):
    """`"hold_between": true` in the retime command's config: a UR5 motion on 40 segments
    exceeds its speed limits by 1.5 % and its torque limits by 3.1 % between grid points without
    it, by 8.6e-4 and 3.2e-4 with it (the torque rows, made on the grid, are computed at the
    points checked and held)."""
    urdf = str(urdf_path("ur5"))
    robot = kinoretime.Robot.from_urdf(urdf, floating_base=False)
    t = np.linspace(0.0, 20.0, 9)
    q = 0.5 * np.random.default_rng(1).uniform(-1, 1, (len(t), robot.nv))
    np.savez(tmp_path / "motion.npz", t=t, q=q)
    worst, reports = {}, {}
    for hold, optimal in [(False, False), (True, False), (False, True)]:
        config = {"urdf": urdf, "floating_base": False, "gridpoints": 40, "hold_between": hold}
        config["optimal"] = optimal
        (tmp_path / "config.json").write_text(json.dumps(config))
        cmd = [sys.executable, "-m", "kinoretime", "retime", str(tmp_path / "motion.npz")]
        cmd += ["--config", str(tmp_path / "config.json"), "--out", str(tmp_path / "out")]
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        reports[hold, optimal] = json.loads((tmp_path / "out" / "report.json").read_text())
        worst[hold] = reports[hold, optimal]["verify"]
    for family in ("velocity", "torque"):
        assert worst[False][family] > 1.01 and worst[True][family] <= 1 + 1e-3, worst
    # `"optimal": true`: never slower than the greedy pass, shorter where it met a steep top.
    greedy, optimal = reports[False, False], reports[False, True]
    assert optimal["steep"] == greedy["steep"]
    assert optimal["duration"] <= greedy["duration"] * (1 + 1e-9)
    if greedy["steep"]:
        assert optimal["duration"] < greedy["duration"] * (1 - 1e-6), (optimal, greedy)
    assert not greedy["optimum"] and optimal["optimum"] == greedy["steep"]


def rows_violation(retimer, result):
    """The largest violation of the grid rows by a constant-s̈ result, relative to the size of
    each row's terms: point i's rows at (s̈_i, ṡ_i²) and point i + 1's at (s̈_i, ṡ_{i+1}²)."""
    table, grid, x = retimer.row_table(), np.asarray(result.grid), np.asarray(result.sd) ** 2
    u = np.diff(x) / (2 * np.diff(grid))
    worst = 0.0
    for point, xs in [(slice(0, -1), x[:-1]), (slice(1, None), x[1:])]:
        a, b, c = table.a[point], table.b[point], table.c[point]
        terms = np.abs(a * u[:, None]) + np.abs(b * xs[:, None]) + np.abs(c)
        value = a * u[:, None] + b * xs[:, None] + c
        worst = max(worst, float(np.max(value / np.maximum(terms, 1e-300))))
    return worst


@pytest.mark.parametrize("n", [20, 30, 100, 1000])
def test_optimal_finds_the_discretisations_optimum_where_a_top_is_steep(n):
    """On 20 Panda paths, `solve(optimal=True)` against the default: never slower, the same
    where the greedy pass met no steep top (`Retimed.steep`), the grid rows held as tightly;
    shorter where it met one (N = 20: by 0.3–35 %; N = 30: up to 3.2 %; N = 100: up to
    0.15 %; N = 1000: up to 4e-6, where every path meets one), and monotone in the rows: held
    between grid points, never shorter. Where the greedy profile stops inside the path the
    default is the cone program's too (`Retimed.optimum`; four paths at N = 20, two of them
    nearly at rest on a segment at 3.8e7 s before, now 8.4 s and 6.5 s; one at N = 30, 6.8 %
    shorter than it was). It can still differ from `optimal=True`'s where the greedy and the
    optimal first profile ask for different singular windows (one path at N = 20, 0.8 %)."""
    gains, stopped = [], 0
    for ss, wp, robot in PANDA_PATHS[:20]:
        retimer = panda_retimer(ss, wp, robot, n)
        default, optimal = retimer.solve(), retimer.solve(optimal=True)
        assert optimal.steep == default.steep
        assert rows_violation(retimer, optimal) <= 1e-9
        assert default.duration < 20 and np.min(default.sd[1:-1]) > 0, default.duration
        if not default.steep:
            assert optimal.duration == default.duration
            continue
        assert optimal.duration <= default.duration * (1 + 1e-9)
        if default.optimum:  # the greedy profile stopped inside the path
            stopped += 1
        elif optimal.duration < default.duration:
            assert optimal.optimum
            gains.append(1 - optimal.duration / default.duration)
        if n == 30:
            held = retimer.solve(hold_between=True, optimal=True)
            assert held.duration >= optimal.duration * (1 - 1e-9)
    print(f"N = {n}: {len(gains)} shorter by up to {max(gains, default=0):.2%}, {stopped} stopped")
    if n <= 30:
        assert len(gains) + stopped >= 15 and max(gains) > 0.03, gains
    if n == 20:
        assert stopped >= 3


def test_optimal_needs_a_constant_sdd():
    retimer = panda_retimer(*PANDA_PATHS[0], 100)
    with pytest.raises(ValueError, match="constant"):
        retimer.solve(sdd="linear", optimal=True)


def test_hold_between_needs_a_constant_sdd():
    retimer = panda_retimer(*PANDA_PATHS[0], 100)
    with pytest.raises(ValueError, match="constant"):
        retimer.solve(sdd="linear", hold_between=True)


def test_linear_sdd_converges_at_second_order():
    """On 20 of those paths: with linear s̈, N = 1000 is within 2e-4 of the N = 8000 value
    (1e-4 worst, 3e-5 typical here); constant s̈ is 2-7e-4 off, always longer."""
    ours, theirs = [], []
    for ss, wp, robot in PANDA_PATHS[:20]:

        def solve(n, sdd):
            r = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), n)
            r.joint_velocity_limits(robot.velocity_limit[:7])
            r.joint_acceleration_limits(np.array([15, 7.5, 10, 12.5, 15, 20, 20.0]))
            return r.solve(sdd=sdd).duration

        reference = solve(8000, "linear")
        ours.append(solve(1000, "linear") / reference - 1)
        theirs.append(solve(1000, "constant") / reference - 1)
    assert max(map(abs, ours)) < 2e-4, ours
    assert min(theirs) > 0 and np.median(np.abs(ours)) < np.median(theirs) / 4, (ours, theirs)


#: Overshoot between grid points on uneven grids of 1000 segments (the README's figures): steps
#: growing smoothly 2000-fold (s = u²), and random steps varying 10-fold from one to the next.
UNEVEN_OVERSHOOT = {"smooth": 7e-4, "random": 2.5e-3}


def test_linear_sdd_on_uneven_grids():
    """On uneven grids linear s̈ keeps its properties: never longer than constant s̈, both
    solvers agree, within 3e-4 of the converged duration (uniform N = 8000; 2.7e-4 worst on
    the random grids, 1.5e-4 on the smooth ones); between grid points the limits are exceeded
    by more than on uniform grids (UNEVEN_OVERSHOOT)."""
    rng = np.random.default_rng(21)
    for ss, wp, robot in PANDA_PATHS[:5]:
        limits = robot.velocity_limit[:7], np.array([15, 7.5, 10, 12.5, 15, 20, 20.0])

        def retimer(grid):
            r = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), grid)
            r.joint_velocity_limits(limits[0])
            r.joint_acceleration_limits(limits[1])
            return r

        reference = retimer(8000).solve(sdd="linear").duration
        steps = rng.uniform(0.1, 1.0, 1000)
        grids = {
            "smooth": np.linspace(0, 1, 1001) ** 2,
            "random": np.r_[0, np.cumsum(steps) / steps.sum()],
        }
        for kind, grid in grids.items():
            grid[-1] = 1.0
            r = retimer(grid)
            constant = r.solve()
            mvc, ra = r.solve(method="mvc", sdd="linear"), r.solve(method="ra", sdd="linear")
            assert mvc.duration == pytest.approx(ra.duration, rel=1e-9)
            assert mvc.duration <= constant.duration * (1 + 1e-6)
            assert abs(mvc.duration / reference - 1) < 3e-4, (kind, mvc.duration, reference)
            for result in (constant, mvc):
                report = result.verify(0.001)
                assert max(report.values()) <= 1 + UNEVEN_OVERSHOOT[kind], (kind, report)


def test_linear_sdd_timing_is_exact():
    """With linear s̈, s(t) integrates s̈ = s̈_start + slope (s − s_i) exactly: ṡ and s̈ from
    state_at are the derivatives of s and ṡ, and time_at inverts it."""
    ss, wp, robot = PANDA_PATHS[0]
    r = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), 200)
    r.joint_velocity_limits(robot.velocity_limit[:7])
    r.joint_acceleration_limits(np.array([15, 7.5, 10, 12.5, 15, 20, 20.0]))
    res = r.solve(sdd="linear")
    slopes = (res.sdd_end - res.sdd_start) / np.diff(res.grid)
    assert np.abs(slopes).max() > 1.0  # the slopes are in use
    np.testing.assert_allclose(0.5 * (res.sdd_start + res.sdd_end), res.sdd, rtol=1e-12, atol=1e-12)
    t = np.linspace(0.01, res.duration - 0.01, 2000)
    h = 1e-6
    s, sd, sdd = res.state_at(t)
    (s_plus, sd_plus, _), (s_minus, sd_minus, _) = res.state_at(t + h), res.state_at(t - h)
    np.testing.assert_allclose((s_plus - s_minus) / (2 * h), sd, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose((sd_plus - sd_minus) / (2 * h), sdd, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(res.time_at(s), t, rtol=1e-12, atol=1e-12)
    # And at the grid points, the stored ṡ and the segments' starting s̈.
    np.testing.assert_allclose(res.state_at(res.t)[1], res.sd, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(res.state_at(res.t[:-1])[2], res.sdd_start, rtol=1e-12, atol=1e-12)


def panda9_paths(count, seed=0):
    """Panda with its two finger joints held at 2 cm: 9 coordinates, as the URDF has."""
    for ss, wp, robot in panda_paths(count, seed):
        yield ss, np.c_[wp, np.full((5, 2), 0.02)], robot


PANDA9_PATHS = list(panda9_paths(100, seed=3))


@pytest.mark.parametrize("case", range(100))
def test_torque_limits_match_toppra_with_our_dynamics(case):
    ta = require("toppra")
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    ss, wp, robot = PANDA9_PATHS[case]
    vmax = robot.velocity_limit
    tau_max = robot.effort_limit * (0.5 if case % 3 == 0 else 1.0)
    n = 1000
    ours = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), n)
    ours.joint_velocity_limits(vmax)
    ours.torque_limits(robot, tau_max)
    path = ta.SplineInterpolator(ss, wp, bc_type="not-a-knot")
    cons = [
        constraint.JointVelocityConstraint(np.c_[-vmax, vmax]),
        constraint.JointTorqueConstraint(
            lambda q, v, a: robot.rnea(q, v, a),
            np.c_[-tau_max, tau_max],
            np.zeros(9),
            **toppra_interpolation(ta),
        ),
    ]
    instance = algo.TOPPRA(
        cons, path, gridpoints=np.linspace(0, 1, n + 1), parametrizer="ParametrizeConstAccel"
    )
    trajectory = instance.compute_trajectory(0, 0)
    try:
        mvc, ra = ours.solve(method="mvc"), ours.solve(method="ra")
    except kinoretime.InfeasibleError as e:
        # Halved limits can be statically infeasible: then toppra fails too, and we say where.
        assert trajectory is None, f"toppra solved what we call infeasible: {e}"
        assert e.constraint.startswith("torque[") and 0 <= e.s <= 1
        return
    assert trajectory is not None
    theirs = trajectory.duration
    assert mvc.duration == pytest.approx(ra.duration, rel=1e-9)
    assert 1 - 1e-9 <= mvc.duration / theirs <= 1 + TOPPRA_LONGER, (mvc.duration, theirs)
    report = mvc.verify(0.001)
    assert report["torque"] <= 1 + OVERSHOOT and report["velocity"] <= 1 + OVERSHOOT
    check_linear_sdd(ours, mvc, ["torque", "velocity"])


def test_torque_limits_errors():
    robot = kinoretime.Robot.from_urdf(str(urdf_path("panda")))
    r = kinoretime.Retimer(line(1.0), 10)
    with pytest.raises(ValueError, match="coordinates"):
        r.torque_limits(robot, robot.effort_limit)
    talos = kinoretime.Robot.from_urdf(str(urdf_path("talos")), floating_base=True)
    path = kinoretime.Path.cubic_spline(np.array([0.0, 1.0]), np.tile(talos.neutral(), (2, 1)))
    with pytest.raises(ValueError, match="floating-base"):
        kinoretime.Retimer(path, 10).torque_limits(talos, 100.0)


def test_torque_rows_do_not_depend_on_the_thread_count():
    """The rows are made when the family is added, split over threads: the same bits."""
    ss, wp, robot = PANDA9_PATHS[0]
    out = []
    for threads in (1, 2, 3, 0):
        r = kinoretime.Retimer(kinoretime.Path.cubic_spline(ss, wp), 1000)
        r.torque_limits(robot, robot.effort_limit, threads=threads)
        table = r.row_table()
        out.append((r.solve().duration, table.a.tobytes() + table.b.tobytes() + table.c.tobytes()))
    assert all(o == out[0] for o in out[1:])


def test_unbounded_problem_is_an_error():
    r = kinoretime.Retimer(line(1.0), 10)
    r.joint_velocity_limits(np.inf)
    with pytest.raises(kinoretime.UnboundedError, match="unbounded at s = .*no constraint limits"):
        r.solve()
    try:
        r.solve()
    except kinoretime.UnboundedError as e:
        assert 0 <= e.s <= 1 and r.grid[e.index] == e.s


def test_families_are_named_once_and_verified_as_solved():
    r = kinoretime.Retimer(line(1.0), 10)
    r.joint_acceleration_limits(2.0)
    with pytest.raises(ValueError, match="'acceleration' is already added"):
        r.joint_acceleration_limits(3.0)
    result = r.solve()
    assert set(result.verify(0.01)) == {"acceleration"}
    r.joint_velocity_limits(0.5)
    with pytest.raises(ValueError, match="added to the retimer after this solve"):
        result.verify(0.01)
    assert set(r.solve().verify(0.01)) == {"acceleration", "velocity"}


def test_explicit_grid_and_its_errors():
    path = line(1.0)
    grid = np.r_[np.linspace(0, 0.5, 301), np.linspace(0.5, 1, 701)[1:]]
    r = kinoretime.Retimer(path, grid)
    r.joint_acceleration_limits(2.0)
    np.testing.assert_array_equal(r.grid, grid)
    assert r.solve().duration == pytest.approx(2 * np.sqrt(1 / 2.0), rel=1e-9)
    with pytest.raises(ValueError, match="increase strictly"):
        kinoretime.Retimer(path, np.array([0.0, 0.5, 0.5, 1.0]))
    with pytest.raises(ValueError, match="spans"):
        kinoretime.Retimer(path, np.linspace(0, 0.9, 10))
