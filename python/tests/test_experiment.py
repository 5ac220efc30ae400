"""Motion generation (whole-body IK), the experiment's schedule, and the demo command."""

import json
import subprocess
import sys

import kinoretime as kr
import numpy as np
import pytest
from conftest import humanoid_config, missing, require, retime_by_command
from kinoretime import experiment


@pytest.fixture(scope="module")
def short_reference():
    # Three moves (COM over the left foot, right foot lifted, moved) of 2 s each.
    return experiment.reference(experiment.kino4(), moves=3, chunk=2.0, dt=0.1)


def test_ik_keeps_the_feet_in_place_and_reaches_the_com(short_reference):
    ref = short_reference
    robot, h, m = ref.robot, ref.humanoid, ref.motion
    fields = {"t", "q", "phases", "com", "foot_error", "com_error"}
    assert isinstance(m, kr.SteppingMotion) and set(m.as_dict()) == fields
    assert m.q.shape == (len(m.t), robot.nq) and m.com.shape == (len(m.t), 3)
    assert m.foot_error <= 1e-9 and m.com_error <= 1e-7
    left0 = robot.frame_placement(m.q[0], h.left)
    for k in range(len(m.t)):
        q = m.q[k]
        # The left foot is the stance foot throughout: it stays put to 1e-9 m.
        assert np.max(np.abs(robot.frame_placement(q, h.left) - left0)) <= 1e-9
        assert np.max(np.abs(robot.com(q) - m.com[k])) <= 1e-7
        lo, hi = robot.lower_position_limit, robot.upper_position_limit
        assert np.all(q[7:] >= lo[7:] - 1e-12) and np.all(q[7:] <= hi[7:] + 1e-12)
        # The base stays upright (quaternion close to identity).
        assert abs(abs(q[6]) - 1) < 1e-3
    # The right foot is lifted by 4 cm by the end of move 2 and moved forward in move 3.
    right = np.array([robot.frame_placement(q, h.right)[:3, 3] for q in m.q])
    lifted = int(np.argmin(np.abs(m.t - 4.0)))
    assert (
        abs(right[lifted, 2] - 0.04) < 1e-9
        and abs(right[-1, 0] - 0.15) < 1e-9
        and abs(right[-1, 2] - 0.04) < 1e-9
    )


def test_schedule_and_grid_follow_the_moves(short_reference):
    ref = short_reference
    assert ref.motion.phases == [(0.0, 2.0, ["left", "right"]), (2.0, 6.0, ["left"])]
    assert ref.switches == [2.0]
    grid = ref.grid(7)
    assert 2.0 in grid and grid[0] == 0 and grid[-1] == ref.duration
    schedule = ref.schedule(0.8, 10.0)
    assert schedule.switches == [2.0]


def test_swing_sole_clears_the_floor_on_its_profile():
    """The full kino4 stepping: each swing sole rises as h (1 − (1 − τ)⁴ (1 + 4τ)) over its
    5.9 s lift move (h = 4 cm), so it is within 1 mm of the floor until φ(τ) = 1/40, at each
    end; the paper's cosine keeps it there until (1 − cos πτ) / 2 = 1/40."""
    h = experiment.kino4()
    for exponent, phi in (
        (4, lambda x: 1 - (1 - x) ** 4 * (1 + 4 * x)),
        (None, lambda x: (1 - np.cos(np.pi * x)) / 2),
    ):
        clear = experiment.reference(h, swing_exponent=exponent).swing_clearance(dt=0.01)
        tau = np.linspace(0, 1, 100_001)
        expected = 5.9 * tau[np.argmax(phi(tau) >= 1e-3 / 0.04)]
        # Sampled every 10 ms, on the spline through the IK's 0.1 s samples.
        assert abs(clear["below_1mm"] - expected) <= 0.015, (exponent, clear, expected)
        # The joint spline leaves the sole within 2 µm of its IK path between samples.
        assert abs(clear["height"] - 0.04) <= 5e-6 and clear["swing"] == pytest.approx(17.7)
    with pytest.raises(ValueError, match="swing_exponent = 1"):
        experiment.reference(h, moves=2, chunk=1.0, swing_exponent=1)


def test_unreachable_targets_are_reported():
    h = experiment.kino4()
    h.com_height = 2.0
    with pytest.raises(ValueError, match="did not converge"):
        experiment.reference(h, moves=1, chunk=1.0)


def test_reference_is_feasible_and_retimings_verify(short_reference):
    ref = short_reference
    for name in ["P1", "P2"]:
        check = experiment.check_reference(ref, experiment.PARAMETER_SETS[name], segments=200)
        assert check["static"] and check["at_own_timing"], check
    durations = {}
    for windows in (True, False):
        for mode in ("paper", "exact"):
            record, _, _ = experiment.retime(ref, "P2", mode, windows, segments=200, verify_dt=0.05)
            durations[mode, windows] = record["duration"]
            if mode == "exact":
                assert record["verified"], record
            assert record["grid_margin"] >= -1e-6
    assert durations["exact", True] <= durations["paper", True] * (1 + 1e-9)
    assert durations["exact", False] <= durations["exact", True] * (1 + 1e-9)
    # With linear s̈ per segment: verified too, close, and moving all along. The two schemes
    # discretise the same problem and neither contains the other: on the demo's motion linear
    # is 0.2–3 % shorter, on this short one at 200 segments 1.8 % and 1.7 % (1.2068 s against
    # 1.2285 s with the windows, 1.0422 s against 1.0599 s through the switches). A dynamic
    # singularity's window used to stop the linear profile at s = 4.05 (1.0595 s).
    for windows in (True, False):
        record, (result, _), _ = experiment.retime(
            ref, "P2", "exact", windows, segments=200, verify_dt=0.05, sdd="linear"
        )
        assert record["verified"] and record["sdd"] == "linear", record
        ratio = record["duration"] / durations["exact", windows]
        assert abs(ratio - 1) <= 0.03, ratio
        assert np.min(np.asarray(result.sd)[1:-1]) > 0.0


def test_limits_between_grid_points_on_the_demo_motion():
    """kino4's 53.1 s motion at N = 1000 in exact mode, sampled at 1 kHz. The ZMP rows held at
    the path's knots inside segments keep P1's ZMP (with the windows) within 1 mm of its disc
    (2.3 mm outside without them). Through the switches P2 leaves it by 2.8 mm between grid
    points, and the contact forces by −4.9e-3 of the weight; held between grid points, by at
    most 0.2 mm and −8e-4 (`CONTACT_SLACK`), for at most 0.1 % more duration."""
    ref = experiment.reference(experiment.kino4())
    cache = {}
    p1, _, _ = experiment.retime(ref, "P1", "exact", True, cache=cache)
    assert p1["verified"] and p1["verify_dt"] == 0.001 and p1["zmp_margin"] >= -1e-3, p1
    free, _, _ = experiment.retime(ref, "P2", "exact", False, cache=cache)
    held, _, _ = experiment.retime(ref, "P2", "exact", False, cache=cache, hold_between=True)
    assert free["verified"] and free["zmp_margin"] < -2e-3 and free["margin"] < -1e-3, free
    assert held["verified"] and held["hold_between"], held
    assert held["zmp_margin"] >= -2e-4 and held["margin"] >= -8e-4, held
    assert free["duration"] <= held["duration"] <= free["duration"] * 1.001
    # The discretisation's optimum: the same verification, 0.06 % shorter (docs/experiment.md).
    optimal, _, _ = experiment.retime(ref, "P2", "exact", False, cache=cache, optimal=True)
    assert optimal["verified"] and optimal["optimal"] and free["steep"], optimal
    assert free["duration"] * 0.998 <= optimal["duration"] < free["duration"] * (1 - 1e-4)


def test_demo_command_end_to_end(tmp_path):
    out = tmp_path / "demo"
    cmd = [
        sys.executable,
        "-m",
        "kinoretime",
        "demo",
        "--moves",
        "2",
        "--chunk",
        "2.0",
        "--gridpoints",
        "100",
        "--out",
        str(out),
    ]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    records = json.loads((out / "results.json").read_text())
    assert len(records) == 8
    keys = {
        "robot",
        "set",
        "mode",
        "windows",
        "reference_duration",
        "duration",
        "speedup",
        "solve_seconds",
        "verified",
    }
    by = {}
    for r in records:
        assert keys <= set(r)
        assert r["speedup"] == pytest.approx(r["reference_duration"] / r["duration"], rel=1e-12)
        # Every result's contact forces verify at the grid points (margin ≥ −1e-6); exact mode's
        # ZMP too (paper mode's point-mass ZMP leaves the disc: the README's table says by how
        # much).
        assert r["verified_forces"] and r["grid_margin"] >= -1e-6, r
        if r["mode"] == "exact":
            assert r["verified"] and r["grid_zmp_margin"] >= -1e-9, r
        by[r["set"], r["mode"], r["windows"]] = r["duration"]
    for parameters in ("P1", "P2"):
        for mode in ("paper", "exact"):
            # Through the switches is never slower than with the windows.
            assert by[parameters, mode, False] <= by[parameters, mode, True] * (1 + 1e-9)
        assert by[parameters, "exact", False] < by[parameters, "exact", True]
    require("matplotlib")
    assert (out / "phase_kino4_P1_exact_windows.png").stat().st_size > 1000


def test_demo_stairs_scene_command(tmp_path):
    out = tmp_path / "stairs"
    base = [sys.executable, "-m", "kinoretime", "demo", "--scene", "stairs"]
    cmd = base + ["--gridpoints", "200", "--out", str(out)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    records = json.loads((out / "results.json").read_text())
    assert {(r["set"], r["mode"], r["windows"]) for r in records} == {
        (p, "exact", w) for p in ("P1", "P2") for w in (True, False)
    }
    for r in records:
        assert r["scene"] == "stairs" and r["verified"] and r["grid_zmp_margin"] is None, r
    require("matplotlib")
    assert (out / "forces_stairs_kino4_P2_exact_through.png").stat().st_size > 1000
    assert (out / "phase_stairs_kino4_P1_exact_windows.png").stat().st_size > 1000
    done = subprocess.run(base + ["--robots", "g1"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1 and "laid out for kino4 alone" in done.stderr
    for flag in ("--hold-between", "--optimal"):
        linear = [sys.executable, "-m", "kinoretime", "demo", flag, "--sdd", "linear"]
        done = subprocess.run(linear, capture_output=True, text=True, timeout=60)
        assert done.returncode == 1 and "constant s̈ per segment only" in done.stderr
    # Bad numbers stop at the command line, before any work.
    demo = [sys.executable, "-m", "kinoretime", "demo"]
    for flag, value, why in (
        ("--gridpoints", "0", "must be an integer ≥ 1, got 0"),
        ("--moves", "-2", "must be an integer ≥ 1, got -2"),
        ("--chunk", "nan", "must be a finite number > 0, got nan"),
        ("--path-jerk", "-1", "must be a finite number > 0, got -1"),
    ):
        done = subprocess.run(demo + [flag, value], capture_output=True, text=True, timeout=60)
        assert done.returncode == 2 and f"argument {flag}: {why}" in done.stderr, done.stderr


def test_retime_command_on_a_user_motion(tmp_path, short_reference):
    ref = short_reference
    h = ref.humanoid
    config = {**humanoid_config(ref), "zmp_disc": 0.05}
    cmd, report, retimed = retime_by_command(tmp_path, ref, config)
    n, nv = len(retimed["t"]), ref.robot.nv
    assert retimed["q"].shape == (n, ref.robot.nq) and retimed["qdd"].shape == (n, nv)
    # The feed-forward: torques, the forces at the 8 sole corners, their residual and margin.
    assert retimed["tau"].shape == (n, nv - 6) and retimed["forces"].shape == (n, 8, 3)
    assert list(retimed["points"]) == [f"{h.left}[{k}]" for k in range(4)] + [
        f"{h.right}[{k}]" for k in range(4)
    ]
    weight = ref.robot.total_mass * 9.81
    assert retimed["residual"].max() <= 1e-9 * weight and retimed["margin"].min() >= -1e-3
    # Played in MuJoCo under the same config.
    play = [sys.executable, "-m", "kinoretime", "simulate", str(tmp_path / "out" / "retimed.npz")]
    play += ["--config", str(tmp_path / "config.json"), "--out", str(tmp_path / "sim")]
    done = subprocess.run(play, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    run = json.loads((tmp_path / "sim" / "simulation.json").read_text())
    assert not run["fell"] and run["duration"] == pytest.approx(report["duration"], abs=1e-3)
    assert "outside the planned support" in done.stdout and "cop_outside_max" in run
    # A bad config is a clean error, not a traceback.
    (tmp_path / "bad.json").write_text(json.dumps({**config, "urdf": "missing.urdf"}))
    bad_cmd = [*cmd[:6], str(tmp_path / "bad.json"), *cmd[7:]]
    bad = subprocess.run(bad_cmd, capture_output=True, text=True, timeout=600)
    assert bad.returncode == 1 and bad.stderr.startswith("error:"), bad.stderr
    # So is a misspelt key.
    (tmp_path / "typo.json").write_text(json.dumps({**config, "gridpoint": 100}))
    typo_cmd = [*cmd[:6], str(tmp_path / "typo.json"), *cmd[7:]]
    typo = subprocess.run(typo_cmd, capture_output=True, text=True, timeout=600)
    assert typo.returncode == 1 and "unknown config keys ['gridpoint']" in typo.stderr, typo.stderr


@pytest.mark.parametrize("name", ["kino4", "g1"])
def test_paper_experiment_speedups(name):
    """The issue's floor on the full 53.1 s motion at N = 1000: P1 at least 2.2x and P2 at least
    4.3x faster than the reference, verified; exact mode no slower than paper mode; through
    the switches no slower than with the disabled windows."""
    if name == "g1" and experiment.example_robot_data_dir() is None:
        missing("example-robot-data")
    ref = experiment.reference(experiment.HUMANOIDS[name]())
    assert ref.motion.foot_error <= 1e-9
    for set_name, floor in [("P1", 53.0 / 24.0), ("P2", 53.0 / 12.3)]:
        durations = {}
        for mode in ("paper", "exact"):
            for windows in (True, False):
                record, _, _ = experiment.retime(
                    ref, set_name, mode, windows, segments=1000, verify_dt=0.1
                )
                durations[mode, windows] = record["duration"]
                assert record["verified_forces"], record
                if mode == "exact":
                    assert record["verified"], record
                    assert record["speedup"] >= floor, record
        for windows in (True, False):
            assert durations["exact", windows] <= durations["paper", windows] * (1 + 1e-9), (
                durations
            )
        for mode in ("paper", "exact"):
            assert durations[mode, False] <= durations[mode, True] * (1 + 1e-9), durations


def test_paper_mode_durations_do_not_follow_round_off():
    """Paper mode's force model is the exact least-norm one: moving every joint angle of kino4's
    reference by ±1e-13 rad (five seeded draws) moves P1's and P2's paper-mode durations
    through the switches by at most 1e-8 relative (7e-10 seen; 0.2–0.4 % when the QPs were
    Clarabel's interior point, whose error made rows of round-off)."""
    import dataclasses

    ref = experiment.reference(experiment.kino4())
    rng = np.random.default_rng(0)
    durations = {"P1": [], "P2": []}
    for trial in range(6):
        q = ref.motion.q.copy()
        if trial:
            q[:, 7:] += 1e-13 * rng.choice([-1.0, 1.0], size=q[:, 7:].shape)
        moved = dataclasses.replace(
            ref, path=kr.Path.from_samples(ref.motion.t, q, robot=ref.robot)
        )
        for set_name in durations:
            record, _, _ = experiment.retime(moved, set_name, "paper", False, verify_dt=0.5)
            assert record["samples"] == "paper", record
            durations[set_name].append(record["duration"])
    for set_name, values in durations.items():
        spread = (max(values) - min(values)) / values[0]
        assert spread <= 1e-8, (set_name, values)


def no_deceleration_points(retimer):
    """Grid points where, at ṡ = 1, the rows allow no s̈ below −1e-6 (a row that binds holds
    by the force model's 1e-9 margin, so "none" reads as −1e-7 or so)."""
    table = retimer.row_table()
    a, b, c = table.a, table.b, table.c
    lower = np.where(a < -1e-12, (-b - c) / np.where(a < -1e-12, a, 1.0), -np.inf).max(axis=1)
    return int(np.sum(lower > -1e-6))


def test_extended_samples_keep_deceleration_possible():
    """The paper's three samples fix a force model whose f_min row can be tight at (1, 0) and
    grow with s̈: at such points nothing can decelerate from ṡ = 1. Adding (0, 0) and (1, −1)
    removes them. Both retimings solve; on this motion the extended model is the more
    conservative one (P2 through the switches: 5.30 s against 7.63 s)."""
    ref = experiment.reference(experiment.kino4())
    params = experiment.PARAMETER_SETS["P2"]
    schedule = ref.schedule(params["mu"], params["f_min"])
    found, durations = {}, {}
    for samples in ("paper", "extended"):
        retimer = kr.Retimer(ref.path, ref.grid(1000))
        retimer.contact_stability(
            ref.robot, schedule, ref.robot.effort_limit, mode="paper", samples=samples
        )
        found[samples] = no_deceleration_points(retimer)
        retimer.joint_velocity_limits(ref.robot.velocity_limit)
        durations[samples] = retimer.solve().duration
    assert found["paper"] > 0 and found["extended"] == 0, found
    assert durations["paper"] < durations["extended"], durations
