"""MuJoCo playback (issue 18, item 2): the scene's dynamics against kinoretime's, and the
bundled kino4's retimed stepping played on a hard floor with joint PD and the feed-forward."""

import os

import kinoretime as kr
import numpy as np
import pytest
from conftest import require
from kinoretime import experiment, figures

# Offscreen rendering (the timelapse) on this headless machine: EGL, chosen before MuJoCo loads.
os.environ.setdefault("MUJOCO_GL", "egl")
require("mujoco")
from kinoretime import sim  # noqa: E402


@pytest.fixture(scope="module")
def kino4():
    h = experiment.kino4()
    robot = kr.Robot.from_urdf(h.urdf, floating_base=True)
    p = experiment.PARAMETER_SETS["P2"]
    contacts = [kr.Contact(f, h.corners, mu=p["mu"], f_min=p["f_min"]) for f in (h.left, h.right)]
    return h, robot, contacts, sim.Scene(h.urdf, robot, contacts)


def exact_retiming(h, set_name, windows):
    """The demo's exact-mode retiming of `h`'s stepping under `set_name`: its feed-forward
    (1 kHz), stance phases in time and contact schedule."""
    ref = experiment.reference(h)
    _, (result, _), _ = experiment.retime(ref, set_name, "exact", windows=windows)
    p = experiment.PARAMETER_SETS[set_name]
    schedule = ref.schedule(p["mu"], p["f_min"])
    ff = result.feedforward(ref.robot, schedule, ref.robot.effort_limit * p["torque"], dt=0.001)
    return ff, sim.stance_times(result, schedule), schedule


def test_scene_has_kinoretimes_dynamics(kino4):
    h, robot, contacts, scene = kino4
    assert scene.check_dynamics(states=10) <= 1e-9
    rng = np.random.default_rng(1)
    q = robot.random_configuration(3)
    v = rng.normal(size=robot.nv)
    back = scene.from_mujoco(*scene.to_mujoco(q, v))
    assert np.abs(back[0] - q).max() <= 1e-15 and np.abs(back[1] - v).max() <= 1e-14
    assert scene.model.nu == robot.nv - 6 and len(scene.sphere_names) == 8


def test_standing_still_holds(kino4):
    h, robot, contacts, scene = kino4
    ref = experiment.reference(h, moves=1, chunk=1.0, dt=0.1)
    q0 = ref.motion.q[0]
    schedule = kr.ContactSchedule([(0.0, 2.0, contacts)])
    path = kr.Path.from_samples(np.array([0.0, 1.0, 2.0]), np.array([q0, q0, q0]), robot=robot)
    retimer = kr.Retimer(path, 20)
    retimer.contact_stability(robot, schedule, robot.effort_limit, mode="exact")
    retimer.joint_velocity_limits(robot.velocity_limit)
    ff = retimer.solve().feedforward(robot, schedule, robot.effort_limit, dt=0.01)
    run = scene.play(ff, settle=1.0, hold=0.0)
    # The soft floor (solref 2 ms) lets the soles sink by about 1.4 mm under the weight.
    assert not run.fell and run.base_error_max <= 2e-3 and run.foot_slip_max <= 5e-4, run


def test_feedforward_holds_the_fast_stepping_and_pd_alone_falls(kino4):
    """P2 in exact mode through the switches: 53.1 s of stepping retimed to 3.53 s. The swing
    soles rise and land without touching the floor early."""
    h, robot, contacts, scene = kino4
    ff, stance, _ = exact_retiming(h, "P2", windows=False)
    gains = sim.Gains(*h.sim_gains)
    run = scene.play(ff, stance, gains=gains)
    # Measured: base 4 mm at worst, stance-foot slip 3 mm, 12 N on a landing sole before its
    # touch-down (with the paper's cosine swing, `swing_exponent=None`: 5 mm, 6 mm, 13 N).
    assert not run.fell and run.base_error_max <= 6e-3 and run.foot_slip_max <= 5e-3, run
    assert run.torque_ratio_max <= 1.0 and run.touchdown_force_max <= 15.0, run
    # The floor's centre of pressure stays in the planned support polygon (measured: 0).
    assert run.cop_outside_max <= 1e-3, run
    pd = scene.play(ff, stance, controller="pd", gains=gains)
    assert pd.fell and pd.fell_at < 2.0, pd


def test_support_polygon_distance():
    """The playback's support polygon (convex hull) and the distance of a point outside it."""
    square = np.array([[0.0, 1.0, 1.0, 0.0, 0.5], [0.0, 0.0, 1.0, 1.0, 0.5]])
    hull = sim._hull(square)
    assert len(hull) == 4 and {tuple(v) for v in hull} == {(0, 0), (1, 0), (1, 1), (0, 1)}
    edges = sim._edges(hull)
    assert sim._outside(np.array([0.5, 0.5]), edges) == 0.0
    assert sim._outside(np.array([1.25, 0.5]), edges) == pytest.approx(0.25, abs=1e-15)
    assert sim._outside(np.array([0.5, -0.1]), edges) == pytest.approx(0.1, abs=1e-15)
    assert sim._edges(sim._hull(np.array([[0.0, 1.0, 2.0], [0.0, 1.0, 2.0]]))) is None


def test_bad_scene_and_motion_input_is_reported(kino4):
    h, robot, contacts, scene = kino4
    fixed = kr.Robot.from_urdf(h.urdf, floating_base=False)
    with pytest.raises(ValueError, match="floating-base"):
        sim.Scene(h.urdf, fixed, contacts)
    with pytest.raises(KeyError, match="nope"):
        sim.Scene(h.urdf, robot, [kr.Contact("nope", h.corners)])
    wall = kr.Contact(h.left, h.corners, normal=[1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"normal \[1.0, 0.0, 0.0\]: give its frame's rotation"):
        sim.Scene(h.urdf, robot, [wall])
    with pytest.raises(ValueError, match=r"terrain\[0\]: a box is"):
        sim.Scene(h.urdf, robot, contacts, terrain=[([0, 0, 0], [1, 1, 0])])

    class Motion:
        t = np.array([0.0, 1.0])
        q = np.zeros((2, robot.nq - 1))
        qd = np.zeros((2, robot.nv))
        tau = np.zeros((2, robot.nv - 6))

    with pytest.raises(ValueError, match="nq"):
        scene.play(Motion())


def test_demo_records_carry_the_simulation_and_the_uniform_control_falls():
    """The main job's P2 exact retiming through the switches with `simulate_runs`."""
    records, _ = experiment.run(
        sets=("P2",), modes=("exact",), windows=(False,), simulate_runs=True, log=lambda *_: None
    )
    retimed, control = records
    simulated = retimed["simulation"]
    assert not simulated["balance"]["fell"] and not simulated["feedforward"]["fell"]
    assert simulated["pd"]["fell"] and simulated["balance"]["wall_seconds"] > 0
    assert control["mode"] == "uniform" and control["duration"] == retimed["duration"]
    # Sped up uniformly to the retiming's duration, the reference is infeasible from its first
    # point (it leaves rest with s̈ = 0 and a large q̈), and it falls.
    assert control["infeasible"] and control["constraint"], control
    assert control["simulation"]["balance"]["fell"], control


def test_balance_feedback_holds_the_slow_retiming_to_a_millimetre(kino4):
    """P1 in exact mode with the windows (13.1 s), its long single-support phases included."""
    h, robot, contacts, scene = kino4
    ff, stance, schedule = exact_retiming(h, "P1", windows=True)
    forces = kr.ContactForces(robot, schedule, robot.effort_limit)
    gains = sim.Gains(*h.sim_gains)
    balanced = scene.play(ff, stance, controller="balance", gains=gains, forces=forces)
    # Measured: base 1 mm at worst, stance-foot slip 2 mm.
    assert not balanced.fell and balanced.base_error_max <= 2e-3, balanced
    assert balanced.foot_slip_max <= 3e-3, balanced
    with pytest.raises(ValueError, match="forces="):
        scene.play(ff, stance, controller="balance")


def test_g1_stands_through_its_fastest_retiming_with_the_balance_controller():
    """G1 (example-robot-data; its meshes dropped, the robot's shapes do not collide): the
    scene has kinoretime's dynamics, and P2 exact through the switches stands."""
    h = experiment.HUMANOIDS["g1"]()
    ref = experiment.reference(h)
    p = experiment.PARAMETER_SETS["P2"]
    scene = sim.Scene(h.urdf, ref.robot, ref.contacts(p["mu"], p["f_min"]), impratio=1.0)
    assert scene.check_dynamics() <= 1e-9
    _, (result, _), _ = experiment.retime(ref, "P2", "exact", windows=False)
    out = experiment.simulate(ref, "P2", result, controllers=("balance", "pd"))
    # Measured (G1's setting: kp 40, kd 1.5 per unit of effort, the ankles at a tenth,
    # impratio 1): base 2 mm at worst, slip 3 mm (6 mm with stiff ankles); PD alone falls at
    # 2.4 s.
    assert not out["balance"]["fell"] and out["balance"]["base_error_max"] <= 5e-3, out
    assert out["balance"]["foot_slip_max"] <= 5e-3 and out["pd"]["fell"], out
    stiff = experiment._playback(ref, "P2", result)
    scene, ff, stance, forces, gains = stiff
    run = scene.play(
        ff,
        stance,
        controller="balance",
        gains=gains,
        forces=forces,
        balance=sim.Balance(ankle_scale=1.0),
    )
    assert run.foot_slip_max > out["balance"]["foot_slip_max"] + 2e-3, run.as_dict()


def test_timelapse_and_centre_of_pressure_of_the_simulated_motion(kino4, tmp_path):
    """The timelapse renders offscreen (EGL here); where a machine has no rendering the reason
    is returned, never raised, and no file is written. The simulated centre of pressure
    follows the plan's."""
    h, robot, contacts, scene = kino4
    ref = experiment.reference(h, moves=3, chunk=2.0, dt=0.1)
    _, (result, _), _ = experiment.retime(ref, "P2", "exact", windows=False, segments=200)
    scene, run = experiment.showcase(ref, "P2", result, every=0.25)
    path = tmp_path / "timelapse.png"
    why = sim.timelapse(scene, run.series["qpos"], path)
    if why is None:
        image = __import__("matplotlib.image").image.imread(path)
        # One frame per 0.25 s of the 1.06 s motion, side by side, and not blank.
        assert image.shape[1] == 5 * 240 and image[..., :3].std() > 0.02, image.shape
    else:
        assert "rendering" in why and not path.exists()
    series = run.series
    moving = np.isfinite(series["cop_ref"][:, 0]) & np.isfinite(series["cop"][:, 0])
    error = np.linalg.norm(series["cop"][moving] - series["cop_ref"][moving], axis=1)
    inside = (series["support"][moving][:, [0, 2]] <= series["cop"][moving] + 1e-9).all()
    # Measured: 1.3 mm at the median; the worst is where the plan's s̈ jumps (bang-bang).
    assert moving.sum() > 1000 and np.median(error) <= 3e-3 and inside, np.median(error)
    figure = tmp_path / "cop.png"
    figures.centre_of_pressure(figure, series, "kino4 P2")
    assert figure.stat().st_size > 10_000


def test_the_stairs_retiming_stands_on_the_steps_with_the_hand_on_the_wall():
    """The stairs scene (issue 19): steps and wall as boxes, the palm's sphere along the wall's
    normal; P2 through the switches with the balance controller stands, and the wall carries
    the palm while the plan has it there."""
    ref = experiment.stairs_reference()
    _, (result, _), _ = experiment.retime(ref, "P2", "exact", windows=False)
    scene, ff, stance, forces, gains = experiment._playback(ref, "P2", result)
    assert scene.check_dynamics(states=5) <= 1e-9
    assert len(scene.terrain) == 3 and not scene.flat
    run = scene.play(ff, stance, controller="balance", gains=gains, forces=forces)
    assert not run.fell and run.base_error_max <= 0.01, run.as_dict()
    # Measured: slip 8 mm (27–29 mm with stiff ankles; docs/experiment.md).
    assert run.foot_slip_max <= 0.012
    assert np.isnan(run.cop_error_max) and np.isnan(run.cop_outside_max)
    t, force = run.series["t"], run.series["frame_force"]
    planned = run.series["frame_force_ref"]
    assert force.shape == planned.shape == (len(t), 3)
    hand = scene.frames.index("L_hand_link")
    spans = [(a, b) for a, b, fs in stance if "L_hand_link" in fs]
    a, b = spans[0][0], spans[-1][1]
    # The plan presses with f_min (10 N) at least wherever its forces are feasible (margin ≥ 0;
    # between grid points it dips, docs/experiment.md), and leans on the wall.
    in_plan = (ff.t > a) & (ff.t < b) & (ff.margin >= 0.0)
    palm = [k for k, label in enumerate(ff.points) if label.startswith("L_hand_link[")]
    pressed = ff.forces[in_plan][:, palm, :].sum(axis=1) @ scene.normals["L_hand_link"]
    assert in_plan.sum() > 100 and np.all(pressed >= 10.0 - 1e-6) and pressed.max() >= 50.0
    # The wall pushes back on most control steps.
    held = (t > a + 0.002) & (t < b - 0.002)
    assert np.all(np.isfinite(planned[held, hand]))
    assert np.mean(force[held, hand] > 0.0) >= 0.5
    assert np.all(force[t > b + 0.05, hand] == 0.0)
