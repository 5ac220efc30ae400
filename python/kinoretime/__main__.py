"""`python -m kinoretime demo` (the paper's experiment) and `python -m kinoretime retime`
(a user's motion file with a config)."""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

import numpy as np


def demo(args) -> int:
    from . import experiment

    started = time.perf_counter()
    robots = [r.strip() for r in args.robots.split(",") if r.strip()]
    unknown = [r for r in robots if r not in experiment.HUMANOIDS]
    if unknown:
        raise ValueError(
            f"unknown robot {', '.join(unknown)}: choose from {', '.join(experiment.HUMANOIDS)}"
        )
    if args.scene == "stairs" and robots != ["kino4"]:
        raise ValueError("the stairs scene is laid out for kino4 alone")
    if args.hold_between and args.sdd != "constant":
        raise ValueError("--hold-between holds the limits with a constant s̈ per segment only")
    if args.optimal and args.sdd != "constant":
        raise ValueError("--optimal solves for the optimum with a constant s̈ per segment only")
    records, details = experiment.run(
        robots=robots,
        segments=args.gridpoints,
        moves=args.moves,
        chunk=args.chunk,
        sdd=args.sdd,
        simulate_runs=args.simulate,
        scene=args.scene,
        path_jerk=args.path_jerk,
        hold_between=args.hold_between,
        optimal=args.optimal,
    )
    print(f"total {time.perf_counter() - started:.1f} s")
    if args.out:
        out = pathlib.Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "results.json").write_text(json.dumps(records, indent=1))
        print(f"wrote {out / 'results.json'}")
        if args.simulate and not args.no_figures:
            _showcase(out, details)
        if not args.no_figures:
            try:
                from . import figures
            except ImportError:
                print("figures skipped: pip install matplotlib (or kinoretime[plot])")
                return 0
            try:
                _figures(out, details, figures)
            except ImportError:
                print("figures skipped: pip install matplotlib (or kinoretime[plot])")
    return 0


def _showcase(out, details):
    """The fastest exact retiming of each robot, simulated with the balance controller: its
    timelapse and its centre of pressure against the plan."""
    from . import experiment, figures, sim

    for name, d in details.items():
        found = d["results"].get(("P2", "exact", False))
        if found is None:
            continue
        ref = d["reference"]
        scene, run = experiment.showcase(ref, "P2", found[1][0])
        tag = name if ref.scene == "flat" else f"{ref.scene}_{name}"
        path = out / f"timelapse_{tag}_P2_exact.png"
        why = sim.timelapse(scene, run.series["qpos"], path)
        print(f"timelapse skipped: {why}" if why else f"wrote {path}")
        what = "centre of pressure" if ref.zmp else "contact forces"
        title = (
            f"{name} P2 exact through the switches, {found[0]['duration']:.2f} s, simulated with"
            f" the balance controller: {what}"
        )
        try:
            if ref.zmp:
                path = out / f"cop_{tag}_P2_exact.png"
                figures.centre_of_pressure(path, run.series, title)
            else:
                path = out / f"simulated_forces_{tag}_P2_exact.png"
                figures.simulated_forces(path, run.series, scene.frames, title)
            print(f"wrote {path}")
        except ImportError:
            print(f"{what} figure skipped: pip install matplotlib")


def _figures(out, details, figures):
    from . import experiment

    for name, d in details.items():
        ref = d["reference"]
        for (set_name, mode, windows), (record, (result, report), _) in d["results"].items():
            tag = f"{name}_{set_name}_{mode}_{'windows' if windows else 'through'}"
            window = experiment.PARAMETER_SETS[set_name]["window"] if windows else None
            how = "disabled windows" if windows else "through the switches"
            title = (
                f"{name} {set_name} {mode}, {how}: "
                f"{record['reference_duration']:.1f} s -> {record['duration']:.2f} s"
            )
            if ref.scene != "flat":
                tag = f"{ref.scene}_{tag}"
            figures.phase_plane(
                out / f"phase_{tag}.png", result, ref.duration, ref.switches, window, title
            )
            if mode == "exact" and ref.zmp:
                figures.zmp_path(out / f"zmp_{tag}.png", report.series, ref, title)
            if mode == "exact":
                figures.torque_ratio(out / f"torque_{tag}.png", report.series, title)
            if not ref.zmp:
                params = experiment.PARAMETER_SETS[set_name]
                contacts = ref.contacts(params["mu"], params["f_min"])
                tau = ref.robot.effort_limit * params["torque"]
                ff = result.feedforward(ref.robot, ref.schedule(params["mu"], params["f_min"]), tau)
                figures.contact_forces(out / f"forces_{tag}.png", ff, contacts, title)
        if "smooth" in d:
            record, (result, _), (bang, (bang_result, _), _) = d["smooth"]
            title = (
                f"{name} P2 exact through the switches: bang-bang {bang['duration']:.2f} s,"
                f" |s⃛| ≤ {record['path_jerk']:g}: {record['duration']:.2f} s"
            )
            figures.smoothness(out / f"smooth_{name}_P2.png", bang_result, result, ref, title)
    print(f"wrote figures to {out}")


#: The keys of a `retime` config (a typo is an error, not a silent default).
CONFIG_KEYS = {
    "urdf",
    "floating_base",
    "gridpoints",
    "velocity_scale",
    "torque_scale",
    "contacts",
    "schedule",
    "zmp_disc",
    "mode",
    "windows",
    "sdd",
    "hold_between",
    "optimal",
    "jerk_limit",
    "path_jerk_limit",
    "terrain",
}


def retime(args) -> int:
    """Retimes a time-sampled motion (CSV: t, q...; or NPZ with arrays t, q) under a JSON config:
    {"urdf": ..., "floating_base": true, "gridpoints": 1000, "velocity_scale": 1.0,
     "torque_scale": 1.0, "contacts": {"left": {"frame": ..., "points": [[x, y, z], ...],
     "mu": 0.8, "f_min": 10, "normal": [0, 0, 1] (the surface's world normal, optional: the
     floor's z)}, ...}, "schedule": [[t_start, t_end, ["left", "right"]], ...],
     "zmp_disc": 0.05 (optional), "mode": "exact", "windows": [[s_start, s_end], ...],
     "sdd": "constant" or "linear" (s̈ per segment, see Retimer.solve), "hold_between": true
     (the joint limits, and exact mode's contact stability and ZMP, held between grid points
     too, see Retimer.solve), "optimal": true (the discretisation's exact optimum where the
     greedy pass may miss it, see Retimer.solve), "jerk_limit": a float or one per joint
     (rad/s³; on a floating base for the nv − 6 actuated joints, the base's six left free, or nv
     values),
     "path_jerk_limit": a float (|s⃛| in 1/s², s being the motion's time): either makes the
     retiming third order (Retimer.joint_jerk_limits, Retimer.path_jerk_limit), "terrain":
     [[centre, half sizes], ...] (world boxes besides the floor: steps, a wall; used by the
     simulate command)}."""
    import kinoretime as kr

    config = json.loads(pathlib.Path(args.config).read_text())
    unknown = sorted(set(config) - CONFIG_KEYS)
    if unknown:
        raise ValueError(
            f"{args.config}: unknown config keys {unknown}; known: {sorted(CONFIG_KEYS)}"
        )
    contact_keys = {"frame", "points", "mu", "f_min", "normal"}
    for name, c in config.get("contacts", {}).items():
        if set(c) - contact_keys:
            raise ValueError(
                f"{args.config}: contact '{name}' has unknown keys {sorted(set(c) - contact_keys)}"
                f"; known: {sorted(contact_keys)}"
            )
    base = pathlib.Path(args.config).parent
    motion = pathlib.Path(args.motion)
    if motion.suffix == ".npz":
        data = np.load(motion)
        t, q = np.asarray(data["t"], float), np.asarray(data["q"], float)
    else:
        table = np.loadtxt(motion, delimiter=",", ndmin=2, comments="#")
        t, q = table[:, 0], table[:, 1:]
    floating = bool(config.get("floating_base", True))
    robot = kr.Robot.from_urdf(str(base / config["urdf"]), floating_base=floating)
    path = kr.Path.from_samples(t, q, robot=robot)
    tau = robot.effort_limit * float(config.get("torque_scale", 1.0))
    mode = config.get("mode", "exact")
    schedule = None
    if "schedule" in config:
        _, schedule = _contacts(config)
    # Uniform segments, and the support switches as grid points.
    grid = np.linspace(t[0], t[-1], int(config.get("gridpoints", 1000)) + 1)
    if schedule is not None:
        grid = np.unique(np.r_[grid, schedule.switches])
    retimer = kr.Retimer(path, grid)
    retimer.joint_velocity_limits(robot.velocity_limit * float(config.get("velocity_scale", 1.0)))
    if schedule is not None:
        retimer.contact_stability(robot, schedule, tau, mode=mode)
    elif not floating:
        retimer.torque_limits(robot, tau)
    if "zmp_disc" in config:
        retimer.zmp_disc(robot, float(config["zmp_disc"]), mode=mode)
    for a, b in config.get("windows", []):
        retimer.fix_velocity(a, b, 1.0)
    if "jerk_limit" in config:
        jerk = np.asarray(config["jerk_limit"], float)
        if floating and jerk.shape in ((), (robot.nv - 6,)):
            # The actuated joints' limits; the base's twist is free.
            jerk = np.r_[np.full(6, np.inf), np.broadcast_to(jerk, (robot.nv - 6,))]
        retimer.joint_jerk_limits(jerk)
    if "path_jerk_limit" in config:
        retimer.path_jerk_limit(float(config["path_jerk_limit"]))
    result = retimer.solve(
        sdd=config.get("sdd", "constant"),
        hold_between=bool(config.get("hold_between", False)),
        optimal=bool(config.get("optimal", False)),
    )
    dt = float(args.dt)
    # The samples with their feed-forward: torques (and contact forces with a schedule).
    if schedule is not None:
        arrays = result.feedforward(robot, schedule, tau, dt=dt).as_dict()
    elif not floating:
        arrays = result.feedforward(robot, dt=dt).as_dict()
    else:
        ts, qs, qd, qdd = result.sample(dt)
        arrays = {"t": ts, "q": qs, "qd": qd, "qdd": qdd}
    arrays.setdefault("s", result.state_at(arrays["t"])[0])
    if "jerk_limit" in config or "path_jerk_limit" in config:
        # A smooth retiming's joint jerks, at the same samples.
        arrays["qddd"] = result.sample(dt, qddd=True)[4]
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    np.savez(out / "retimed.npz", **arrays)
    report = {
        "reference_duration": float(t[-1] - t[0]),
        "duration": result.duration,
        "steep": result.steep,
        "optimum": result.optimum,
        "verify": {k: float(v) for k, v in result.verify(dt).items()},
    }
    if schedule is not None:
        contact = result.verify_contacts(
            robot, schedule, tau, dt=dt, disc_radius=config.get("zmp_disc")
        )
        report["contacts"] = contact.as_dict()
    (out / "report.json").write_text(json.dumps(report, indent=1))
    print(
        f"{report['reference_duration']:.3f} s -> {result.duration:.3f} s;"
        f" wrote {out / 'retimed.npz'} and {out / 'report.json'}"
    )
    return 0


def _contacts(config: dict):
    """The config's contacts, in their order of first appearance in its schedule (the order of
    the schedule's contact forces), and the schedule."""
    import kinoretime as kr

    names = list(dict.fromkeys(c for _, _, cs in config["schedule"] for c in cs))
    feet = {
        n: kr.Contact(
            c["frame"],
            c["points"],
            mu=c.get("mu", 0.8),
            f_min=c.get("f_min", 0.0),
            normal=c.get("normal"),
        )
        for n, c in ((n, config["contacts"][n]) for n in names)
    }
    phases = [(a, b, [feet[c] for c in cs]) for a, b, cs in config["schedule"]]
    return list(feet.values()), kr.ContactSchedule(phases)


def simulate(args) -> int:
    """Plays a `retime` output (retimed.npz with t, s, q, qd, tau and forces) in MuJoCo under
    the same JSON config (its `terrain` boxes in the scene), with `kinoretime.sim`'s
    controller; writes simulation.json."""
    import types

    import kinoretime as kr

    from . import sim

    config = json.loads(pathlib.Path(args.config).read_text())
    if "schedule" not in config:
        raise ValueError(f"{args.config}: simulating needs the contacts and their schedule")
    base = pathlib.Path(args.config).parent
    urdf = base / config["urdf"]
    robot = kr.Robot.from_urdf(str(urdf), floating_base=True)
    data = np.load(args.motion)
    missing = sorted({"t", "s", "q", "qd", "qdd", "tau"} - set(data.files))
    if missing:
        raise ValueError(f"{args.motion} has no {missing}: write it with the retime command")
    contacts, schedule = _contacts(config)
    t, s, q = data["t"], data["s"], data["q"]
    # The schedule's phases by frame, in s and in the motion's time.
    phases = [
        (a, b, [config["contacts"][c]["frame"] for c in cs]) for a, b, cs in config["schedule"]
    ]
    stance = [(float(np.interp(a, s, t)), float(np.interp(b, s, t)), f) for a, b, f in phases]
    motion = types.SimpleNamespace(
        t=t,
        s=s,
        q=q,
        qd=data["qd"],
        qdd=data["qdd"],
        tau=data["tau"],
        forces=data.get("forces"),
    )
    # Contacts off the floor (a hand on a wall) at their frames' rotations, from the samples.
    off_floor = {c.frame for c in contacts if not np.array_equal(c.normal, [0.0, 0.0, 1.0])}
    rotations = sim.contact_rotations(
        robot, phases, off_floor, lambda a: q[min(int(np.searchsorted(s, a)), len(s) - 1)]
    )
    terrain = config.get("terrain", [])
    scene = sim.Scene(urdf, robot, contacts, terrain=terrain, contact_rotations=rotations)
    scene.check_dynamics()
    forces = kr.ContactForces(robot, schedule, robot.effort_limit)
    run = scene.play(motion, stance, controller=args.controller, forces=forces)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "simulation.json").write_text(json.dumps(run.as_dict(), indent=1))
    outcome = f"falls at {run.fell_at:.2f} s" if run.fell else "stands"
    cop = (
        f"centre of pressure {run.cop_outside_max * 1e3:.1f} mm outside the planned support"
        if np.isfinite(run.cop_outside_max)
        else "no centre of pressure (contacts off one floor plane)"
    )
    print(
        f"{outcome}: base error {run.base_error_max * 1e3:.1f} mm (final"
        f" {run.base_error_final * 1e3:.1f}), stance-foot slip {run.foot_slip_max * 1e3:.1f} mm,"
        f" {cop},"
        f" {run.touchdown_force_max:.0f} N on landing soles before touch-down,"
        f" {run.wall_seconds:.1f} s wall; wrote {out / 'simulation.json'}"
    )
    return 0


def positive_int(text: str) -> int:
    """An argument that must be an integer ≥ 1."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer ≥ 1, got {text}")
    return value


def positive_float(text: str) -> float:
    """An argument that must be a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        value = np.nan
    if not (np.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m kinoretime")
    sub = parser.add_subparsers(dest="command", required=True)
    d = sub.add_parser(
        "demo", help="the paper's experiment on the bundled humanoid (and G1, TALOS)"
    )
    d.add_argument("--out", help="write results.json and the figures here")
    d.add_argument(
        "--robots",
        default="kino4",
        help="comma-separated: kino4 (bundled), g1, talos (need example-robot-data)",
    )
    d.add_argument(
        "--scene",
        choices=("flat", "stairs"),
        default="flat",
        help="flat: the paper's stepping (default); stairs: kino4 climbs two steps, a hand on"
        " the wall for the first (exact mode, no ZMP rows)",
    )
    d.add_argument("--gridpoints", type=positive_int, default=1000, help="grid segments")
    d.add_argument(
        "--moves",
        type=positive_int,
        default=None,
        help="moves of the sequence (default all: 9, 53.1 s, on the flat floor; 19 on stairs)",
    )
    d.add_argument("--chunk", type=positive_float, default=5.9, help="seconds per move")
    d.add_argument("--no-figures", action="store_true")
    d.add_argument(
        "--simulate",
        action="store_true",
        help="play every retiming in MuJoCo (pip install mujoco) and add a uniform control",
    )
    d.add_argument(
        "--path-jerk",
        type=positive_float,
        default=None,
        metavar="J",
        help="also retime P2 (exact, through the switches) smooth, with |s⃛| ≤ J (1/s², s being"
        " the reference's time; 1000 is a mild limit for kino4)",
    )
    d.add_argument(
        "--sdd",
        choices=("constant", "linear"),
        default="constant",
        help="s̈ per segment: constant (first order) or linear (second order)",
    )
    d.add_argument(
        "--hold-between",
        action="store_true",
        help="hold the limits between grid points too (exact mode's contact stability and ZMP,"
        " the joint velocities; checked at each segment's eighths): Retimer.solve(hold_between)",
    )
    d.add_argument(
        "--optimal",
        action="store_true",
        help="the discretisation's exact optimum where the greedy forward pass may miss it"
        " (a convex program; slower): Retimer.solve(optimal)",
    )
    r = sub.add_parser("retime", help="retime a motion file (CSV or NPZ) with a JSON config")
    r.add_argument("motion")
    r.add_argument("--config", required=True)
    r.add_argument("--out", required=True)
    r.add_argument("--dt", type=positive_float, default=0.01)
    m = sub.add_parser("simulate", help="play a retime output in MuJoCo (pip install mujoco)")
    m.add_argument("motion", help="retimed.npz written by the retime command")
    m.add_argument("--config", required=True, help="the retime command's JSON config")
    m.add_argument("--out", required=True)
    m.add_argument(
        "--controller",
        choices=("balance", "feedforward", "pd"),
        default="balance",
        help="joint PD plus: balance feedback (default), the planned feed-forward, or nothing",
    )
    args = parser.parse_args(argv)
    commands = {"demo": demo, "retime": retime, "simulate": simulate}
    try:
        return commands[args.command](args)
    except Exception as err:  # a clean message, not a traceback, for the command line
        from ._native import KinoretimeError

        if isinstance(
            err, (KinoretimeError, ValueError, KeyError, RuntimeError, FileNotFoundError)
        ):
            print(f"error: {err}", file=sys.stderr)
            return 1
        raise


if __name__ == "__main__":
    sys.exit(main())
