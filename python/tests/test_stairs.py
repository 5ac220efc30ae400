"""Multi-contact motions (issue 19): `walking_motion` over footholds with a hand on a wall, and
the stairs scene retimed in exact mode, its retimed states checked by an independent LP
(HiGHS, from Pinocchio's dynamics)."""

import json
import subprocess
import sys

import kinoretime as kr
import numpy as np
import pytest
from conftest import humanoid_config, require, retime_by_command
from kinoretime import experiment
from test_contact import PinDynamics, force_feasible, grid_state

require("pinocchio")


@pytest.fixture(scope="module")
def stairs():
    return experiment.stairs_reference()


@pytest.fixture(scope="module")
def retimed(stairs):
    """The P1 and P2 retimings, with windows and through the switches."""
    return {
        (name, windows): experiment.retime(stairs, name, "exact", windows)
        for name in ("P1", "P2")
        for windows in (True, False)
    }


def test_the_stairs_reference_holds_its_contacts_where_the_scene_puts_them(stairs):
    st, r = experiment.Stairs(), stairs.robot
    phases = [c for _, _, c in stairs.motion.phases]
    # The hand bears on the wall while the right foot takes the first step, then leaves.
    assert ["left", "right", st.hand] in phases and ["left", st.hand] in phases
    assert sum(st.hand in c for c in phases) == 2
    assert stairs.motion.foot_error <= 1e-10 and stairs.motion.com_error <= 1e-7
    w = 0.5 * stairs.humanoid.stance_width
    surfaces = {
        "left": [[0.0, w, 0.0]] + [f[1] for f in st.footholds(2 * w) if f[0] == "left"],
        "right": [[0.0, -w, 0.0]] + [f[1] for f in st.footholds(2 * w) if f[0] == "right"],
    }
    frames = {"left": stairs.humanoid.left, "right": stairs.humanoid.right}
    hand = st.hand_support()
    t = stairs.motion.t
    for a, b, contacts in stairs.motion.phases:
        # Exact at the IK samples; the path's cubic spline between them strays by µm.
        for qs, tol in (
            (stairs.motion.q[(t > a) & (t < b)], 1e-9),
            (stairs.path.eval(np.linspace(a, b, 23)[1:-1]), 1e-5),
        ):
            for q in qs:
                for side in ("left", "right"):
                    if side in contacts:
                        at = r.frame_placement(q, frames[side])
                        gap = min(np.linalg.norm(at[:3, 3] - s) for s in surfaces[side])
                        assert gap <= tol and np.allclose(at[:3, :3], np.eye(3), atol=tol)
                if st.hand in contacts:
                    at = r.frame_placement(q, st.hand)
                    point = at[:3, :3] @ hand["point"] + at[:3, 3]
                    assert np.linalg.norm(point - hand["target"]) <= tol
    # The steps under the feet: each foothold's sole inside its tread.
    corners = np.asarray(stairs.humanoid.corners)
    for k, (_, place) in enumerate(st.footholds(2 * w)):
        step = k // 2
        front = st.start + step * st.depth
        assert front < place[0] + corners[:, 0].min() and place[0] + corners[:, 0].max() < (
            front + st.depth
        )


def test_stairs_retimings_verify_and_name_what_binds(stairs, retimed):
    for name in ("P1", "P2"):
        check = experiment.check_reference(stairs, experiment.PARAMETER_SETS[name])
        assert check["static"] and check["at_own_timing"], check
        with_windows, through = retimed[name, True][0], retimed[name, False][0]
        for record in (with_windows, through):
            assert record["verified"] and record["grid_margin"] >= -1e-6, record
            assert record["grid_zmp_margin"] is None and record["scene"] == "stairs"
            assert record["speedup"] > 4.0
            named = {b["constraint"] for b in record["binding"]}
            assert "contact stability" in named, named
            json.dumps(record)
        assert through["duration"] <= with_windows["duration"] * (1 + 1e-9)


def test_the_stairs_optimum_does_not_stop_and_takes_a_jerk_limit(stairs, retimed):
    """P2 through the switches: the greedy pass stops at grid points inside the path after
    steep tops (six, at 7.047 s; `docs/method.md` §7), so the solve finds the discretisation's
    optimum by itself, as with `optimal=True`: 4.3 % shorter, moving throughout, verified.
    With `|s⃛| ≤ 1000` the third-order solve starts from that optimum: 8.80 s, verified, the
    jerk within 1e-3 at 1 kHz (from the greedy profile it crawled through the stops in 793
    s)."""
    default_record, (default, _), _ = retimed["P2", False]
    record, (optimal, _), _ = experiment.retime(stairs, "P2", "exact", False, optimal=True)
    assert default_record["steep"] and default_record["optimum"] and not default_record["optimal"]
    assert record["steep"] and record["optimum"] and record["optimal"]
    assert record["verified"] and record["grid_margin"] >= -1e-6, record
    assert default_record["duration"] == pytest.approx(record["duration"], rel=1e-12)
    assert np.min(np.asarray(default.sd)[1:-1] / np.max(default.sd)) > 1e-2
    smooth_record, (smooth, _), _ = experiment.retime(
        stairs, "P2", "exact", False, path_jerk=1000.0
    )
    assert smooth_record["verified"] and smooth_record["grid_margin"] >= -1e-6, smooth_record
    assert record["duration"] < smooth_record["duration"] < 1.5 * record["duration"]
    jerk = [v for k, v in smooth.verify(1e-3).items() if "jerk" in k]
    assert jerk and max(jerk) <= 1 + 1e-3, smooth.verify(1e-3)


def test_a_linear_sdd_through_the_switches_moves_throughout(pairs, stairs, retimed):
    """With a linear `s̈` the greedy pass stopped at three support switches after steep tops
    (P2: 6.764 s); with its approach to each stop held under the constant scheme's optimum it
    moves throughout (`docs/method.md` §7), verified, and shorter than that optimum, as a
    second-order scheme is (P1 6.724 s against 6.779, P2 6.693 against 6.747). At the last
    three grid points before each switch, where the approaches were held, P2's states have a
    force by HiGHS from Pinocchio's dynamics."""
    for name in ("P1", "P2"):
        record, (result, _), _ = experiment.retime(stairs, name, "exact", False, sdd="linear")
        assert record["verified"] and record["grid_margin"] >= -1e-6, record
        sd = np.asarray(result.sd)
        assert np.min(sd[1:-1]) > 1e-2 * np.max(sd)
        assert record["duration"] < retimed[name, False][0]["duration"]
    pair, params = pairs("kino4"), experiment.PARAMETER_SETS["P2"]
    tau_max = stairs.robot.effort_limit * params["torque"]
    u = np.append(result.sdd_start, result.sdd_end[-1])
    contacts = stairs.contacts(params["mu"], params["f_min"])
    by_name = dict(zip(["left", "right", *stairs.hands], contacts))
    for a, b, names in stairs.motion.phases:
        active = [by_name[n] for n in names]
        inside = np.nonzero((result.grid > a + 1e-9) & (result.grid < b - 1e-9))[0]
        for i in inside[-3:]:
            q, qs, qss = grid_state(stairs.path, result.grid[i])
            dyn = PinDynamics(pair, q, active)
            x = result.sd[i] ** 2
            tau = dyn.rnea(np.sqrt(x) * qs, u[i] * qs + x * qss)
            assert force_feasible(dyn, tau, active, tau_max), (result.grid[i], names)


def test_joint_jerk_limits_on_the_stairs_solve_and_tend_to_the_second_order_optimum(stairs):
    """P2 with `|q⃛| ≤ J` on the actuated joints, through the switches (J from 20 to 2000
    rad/s³) and with the windows (20, 300, 2000): each verified, the jerk within 1e-3 at 1 kHz,
    shorter as J grows, through the switches towards the second-order optimum (6.747 s) and no
    longer than with the windows. Before the checked, pivoted Newton solves, the first fine
    LP's floor and the cold start's scaled slacks (`docs/method.md` §10), 20, 500 and 2000
    through the switches and 300 and 2000 with the windows raised a `SolverError`, and 1000
    took 337 s."""
    durations = {}
    for windows, limits in (
        (False, (20.0, 100.0, 500.0, 1000.0, 2000.0)),
        (True, (20.0, 300.0, 2000.0)),
    ):
        for limit in limits:
            record, (smooth, _), _ = experiment.retime(
                stairs, "P2", "exact", windows, joint_jerk=limit
            )
            assert record["verified"] and record["grid_margin"] >= -1e-6, (limit, record)
            jerk = [v for k, v in smooth.verify(1e-3).items() if "jerk" in k]
            assert jerk and max(jerk) <= 1 + 1e-3, (limit, smooth.verify(1e-3))
            durations[windows, limit] = record["duration"]
    for windows in (False, True):
        ordered = [d for (w, _), d in sorted(durations.items()) if w == windows]
        assert all(a > b for a, b in zip(ordered, ordered[1:])), durations
    for limit in (20.0, 2000.0):
        assert durations[False, limit] <= durations[True, limit], durations
    assert 6.747 < durations[False, 2000.0] < 1.15 * 6.747 and durations[False, 20.0] < 25.0


def test_retimed_stairs_states_have_forces_by_an_independent_lp(pairs, stairs, retimed):
    """At the retimed `(s̈, ṡ²)` of grid points in every phase (hand, feet on two levels), a
    force exists by HiGHS from Pinocchio's dynamics; and with the hand's friction cut to a
    tenth, the hand phases' states lose theirs somewhere (the hand carries load)."""
    pair = pairs("kino4")
    params = experiment.PARAMETER_SETS["P2"]
    tau_max = stairs.robot.effort_limit * params["torque"]
    result = retimed["P2", False][1][0]
    u = np.append(result.sdd_start, result.sdd_end[-1])
    hand_lost = 0
    for a, b, names in stairs.motion.phases:
        contacts = stairs.contacts(params["mu"], params["f_min"])
        by_name = dict(zip(["left", "right", *stairs.hands], contacts))
        active = [by_name[n] for n in names]
        inside = np.nonzero((result.grid > a + 1e-9) & (result.grid < b - 1e-9))[0]
        for i in inside[:: max(1, len(inside) // 4)]:
            q, qs, qss = grid_state(stairs.path, result.grid[i])
            dyn = PinDynamics(pair, q, active)
            x = result.sd[i] ** 2
            tau = dyn.rnea(np.sqrt(x) * qs, u[i] * qs + x * qss)
            assert force_feasible(dyn, tau, active, tau_max), (result.grid[i], names)
            if experiment.Stairs().hand in names:
                slippery = [
                    kr.Contact(c.frame, c.points, mu=0.08, f_min=c.f_min, normal=c.normal)
                    if c.frame == experiment.Stairs().hand
                    else c
                    for c in active
                ]
                hand_lost += not force_feasible(dyn, tau, slippery, tau_max)
    assert hand_lost > 0


def test_bad_walks_raise_clear_errors():
    h = experiment.kino4()
    robot = h.load()
    start = ([0.0, 0.09, 0.0], [0.0, -0.09, 0.0])

    def walk(footholds, **kw):
        return kr.walking_motion(
            robot, h.left, h.right, [0.0, 0.0, 0.0], start, footholds, 0.02, 0.72, **kw
        )

    with pytest.raises(ValueError, match="foothold 0: foot 'middle'"):
        walk([("middle", [0.2, 0.0, 0.0])])
    with pytest.raises(ValueError, match="foothold 0: expected a position"):
        walk([("right", "up")])
    with pytest.raises(ValueError, match="foothold 0: the pose must be finite with a rotation"):
        walk([("right", ([0.2, -0.09, 0.0], 2 * np.eye(3)))])
    hand = dict(frame="L_hand_link", point=[0, 0, 0], target=[0.2, 0.4, 1.0], steps=(0, 1))
    with pytest.raises(ValueError, match="hand support 0: missing 'normal'"):
        walk([("right", [0.2, -0.09, 0.0])], hands=[hand])
    with pytest.raises(KeyError, match="unknown frame 'L_paw'"):
        walk(
            [("right", [0.2, -0.09, 0.0])], hands=[{**hand, "frame": "L_paw", "normal": [0, 1, 0]}]
        )
    with pytest.raises(ValueError, match="steps = \\(0, 2\\) must satisfy"):
        walk(
            [("right", [0.2, -0.09, 0.0])], hands=[{**hand, "normal": [0, -1, 0], "steps": (0, 2)}]
        )
    with pytest.raises(ValueError, match="hand support 0: unknown key 'normals'"):
        walk([("right", [0.2, -0.09, 0.0])], hands=[{**hand, "normals": [0, -1, 0]}])
    step = [("right", [0.2, -0.09, 0.0])]
    with pytest.raises(ValueError, match="step_height = -0.01 must be ≥ 0"):
        walk(step, step_height=-0.01)
    with pytest.raises(ValueError, match="com_height = NaN must be finite"):
        kr.walking_motion(robot, h.left, h.right, [0.0] * 3, start, step, 0.02, np.nan)
    with pytest.raises(ValueError, match="com_height = 0 must be > 0"):
        kr.walking_motion(robot, h.left, h.right, [0.0] * 3, start, step, 0.02, 0.0)
    with pytest.raises(ValueError, match="sole_center = \\[NaN, 0.0, 0.0\\] must be finite"):
        kr.walking_motion(robot, h.left, h.right, [np.nan, 0, 0], start, step, 0.02, 0.72)
    with pytest.raises(ValueError, match="dt = 0.1 and chunk = 0 must be finite and > 0"):
        walk(step, chunk=0.0)
    with pytest.raises(ValueError, match="expected a count \\(an integer ≥ 0\\), got -1"):
        walk(step, moves=-1)
    with pytest.raises(ValueError, match="inverse kinematics did not converge: at t = "):
        walk([("right", [0.9, -0.09, 0.0])])


def test_a_walk_onto_a_slope_lands_the_sole_on_it_and_retimes():
    """The right foot steps onto a 10° slope (descending forward): the sole lies on it at every
    IK sample of its stance, and the motion retimes in exact mode with that contact's normal."""
    h = experiment.kino4()
    robot = h.load()
    angle = np.radians(10.0)
    # The surface frame: rotated 10° about y, its z axis (the normal) leaning forward.
    rotation = np.array(
        [[np.cos(angle), 0.0, np.sin(angle)], [0.0, 1.0, 0.0], [-np.sin(angle), 0.0, np.cos(angle)]]
    )
    slope = ([0.15, -0.09, 0.02], rotation)
    motion = kr.walking_motion(
        robot,
        h.left,
        h.right,
        [0.0, 0.0, 0.0],
        ([0.0, 0.09, 0.0], [0.0, -0.09, 0.0]),
        [("right", slope)],
        h.com_inset,
        0.74,
        chunk=2.0,
        q0=h.start(robot),
    )
    landed = [a for a, _, c in motion.phases][-1]
    for t, q in zip(motion.t, motion.q):
        if t > landed + 1e-9:
            at = robot.frame_placement(q, h.right)
            assert np.allclose(at[:3, :3], rotation, atol=1e-9)
            assert np.allclose(at[:3, 3], slope[0], atol=1e-9)
    normal = rotation[:, 2]
    feet = {
        "left": kr.Contact(h.left, h.corners, mu=0.8, f_min=10.0),
        "right": kr.Contact(h.right, h.corners, mu=0.8, f_min=10.0),
    }
    on_slope = kr.Contact(h.right, h.corners, mu=0.8, f_min=10.0, normal=normal)
    phases = []
    for a, b, names in motion.phases:
        contacts = [feet[n] for n in names]
        if a >= landed - 1e-9:
            contacts = [on_slope if c is feet["right"] else c for c in contacts]
        phases.append((a, b, contacts))
    schedule = kr.ContactSchedule(phases)
    path = kr.Path.from_samples(motion.t, motion.q, robot=robot)
    grid = np.unique(np.r_[np.linspace(0.0, motion.t[-1], 201), schedule.switches])
    retimer = kr.Retimer(path, grid)
    retimer.contact_stability(robot, schedule, robot.effort_limit, mode="exact")
    retimer.joint_velocity_limits(robot.velocity_limit)
    result = retimer.solve()
    report = result.verify_contacts(robot, schedule, robot.effort_limit, dt=0.02)
    assert report.grid_margin >= -1e-6 and result.duration < motion.t[-1] / 3


def test_retime_command_takes_contacts_on_surfaces(tmp_path, stairs):
    """`python -m kinoretime retime` on the stairs' reference, its hand on the wall given by
    its normal in the config: retimed and verified, with the wall's force on the hand along
    that normal and at least f_min while the hand is held (where the feed-forward's forces
    meet every row), zero otherwise; `simulate` plays it with the steps and the wall from the
    config's terrain, and kino4 stands."""
    config = {**humanoid_config(stairs), "terrain": stairs.terrain}
    hand = experiment.Stairs().hand
    assert config["contacts"][hand]["normal"] == [0.0, -1.0, 0.0]
    _, report, retimed = retime_by_command(tmp_path, stairs, config)
    k = list(retimed["points"]).index(f"{hand}[0]")
    push = retimed["forces"][:, k] @ np.array([0.0, -1.0, 0.0])
    spans = [(a, b) for a, b, names in stairs.motion.phases if hand in names]
    a, b = spans[0][0], spans[-1][1]
    s = retimed["s"]
    held = (s > a + 1e-6) & (s < b - 1e-6)
    # Where the forces meet every row (between grid points a few fall short, by their margin).
    met = held & (retimed["margin"] >= 0.0)
    assert 2 * met.sum() > held.sum() and push[met].min() >= 10.0 - 1e-6
    free = (s < a - 1e-6) | (s > b + 1e-6)
    assert np.abs(retimed["forces"][free, k]).max() == 0.0
    require("mujoco")
    play = [sys.executable, "-m", "kinoretime", "simulate", str(tmp_path / "out" / "retimed.npz")]
    play += ["--config", str(tmp_path / "config.json"), "--out", str(tmp_path / "sim")]
    done = subprocess.run(play, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "no centre of pressure (contacts off one floor plane)" in done.stdout
    run = json.loads((tmp_path / "sim" / "simulation.json").read_text())
    assert not run["fell"] and run["duration"] == pytest.approx(report["duration"], abs=1e-3)
