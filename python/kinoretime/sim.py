"""MuJoCo playback of retimed motions: a scene built from the URDF and the contacts, checked
against kinoretime's own dynamics, and the controllers that play a
:class:`kinoretime.FeedForward` on a hard floor — joint PD plus balance feedback, plus the
planned feed-forward, or alone (``pip install "./python[sim]"``).

Conventions. kinoretime (and Pinocchio) put a free-flyer base in ``q = [x, y, z, qx, qy, qz,
qw, joints...]`` with ``v = [linear; angular]`` of the base in the base frame; MuJoCo's free
joint has ``qpos = [x, y, z, qw, qx, qy, qz]`` and ``qvel = [linear velocity in the world
frame; angular velocity in the base frame]``, and its generalised forces are a world-frame
force and a base-frame torque. :meth:`Scene.to_mujoco` and :meth:`Scene.check_dynamics` convert;
joints are matched by name.
"""

from __future__ import annotations

import dataclasses
import math
import os
import pathlib
import re
import tempfile
import time

import numpy as np

import kinoretime as kr

#: Mass and inertia given to the URDF's massless links, which MuJoCo refuses on moving bodies
#: (kg, kg m²): on kino4 they move its dynamics by 6e-13 relative, far below the 1e-9 of the
#: dynamics check.
MASSLESS = (1e-12, 1e-14)


#: The ratio of MuJoCo's frictional to normal constraint impedance (see `Scene`).
IMPRATIO = 30.0


def _mujoco():
    # Offscreen rendering on a machine without a display takes EGL (Mesa's or the GPU's).
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
        os.environ["MUJOCO_GL"] = "egl"
    try:
        import mujoco
    except ImportError as err:  # pragma: no cover - the extra is part of [test]
        raise ImportError(
            'kinoretime.sim needs MuJoCo: pip install "kinoretime[sim]" (or mujoco)'
        ) from err
    return mujoco


def _quat_matrix(x, y, z, w):
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


@dataclasses.dataclass(frozen=True)
class Gains:
    """Joint PD gains of the playback controller, per joint proportional to its effort limit:
    ``kp = kp_per_effort × effort`` (N·m/rad) and ``kd = kd_per_effort × effort`` (N·m·s/rad),
    so that a joint is as stiff as it is strong."""

    kp_per_effort: float = 10.0
    kd_per_effort: float = 0.4


@dataclasses.dataclass(frozen=True)
class Balance:
    """Balance feedback of the playback controller: at every control step the base's pose error
    (base frame) sets a desired base acceleration ``a_ref + kp e + kd ė`` (1/s², 1/s), and the
    torques are the inverse dynamics of that acceleration with the contact forces of the
    largest margin (:class:`kinoretime.ContactForces`), in place of the planned feed-forward.
    The joint PD stays, softened by ``ankle_scale`` on the joints whose name contains "ankle"
    (any case): a stance foot is held by the ground and the torques of the inverse dynamics
    already balance it, while a stiff ankle servo pushes against the contact and, when the
    foot unloads before lift-off, rolls it onto an edge and slides it (on the stairs scene
    29 → 8 mm, on G1's P2 6 → 3 mm; docs/experiment.md)."""

    kp: float = 400.0
    kd: float = 40.0
    ankle_scale: float = 0.1


def _log_rotation(r):
    """The rotation vector of ``r``."""
    angle = math.acos(min(1.0, max(-1.0, 0.5 * (r[0, 0] + r[1, 1] + r[2, 2] - 1.0))))
    axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return 0.5 * axis if angle < 1e-9 else angle / (2 * np.sin(angle)) * axis


def _hull(points):
    """The convex hull of 2-D ``points`` (``(2, n)``), counter-clockwise (monotone chain)."""
    pts = sorted(map(tuple, np.asarray(points).T))

    def half(seq):
        out = []
        for p in seq:
            while (
                len(out) >= 2
                and (
                    (out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                    - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])
                )
                <= 0
            ):
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


def _edges(hull):
    """The edges of the convex polygon ``hull`` (counter-clockwise vertices) as half-planes
    ``n · p ≤ d``: outward unit normals ``(m, 2)`` and offsets ``(m,)``; ``None`` for fewer
    than three vertices (no area to be inside)."""
    if len(hull) < 3:
        return None
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.c_[edges[:, 1], -edges[:, 0]] / np.linalg.norm(edges, axis=1)[:, None]
    return normals, np.sum(normals * hull, axis=1)


def _outside(point, edges) -> float:
    """How far ``point`` lies outside the polygon of ``edges`` (:func:`_edges`; m, 0 inside):
    the largest distance past one of its edges."""
    normals, offsets = edges
    return max(0.0, float(np.max(normals @ point - offsets)))


def _angle(r) -> float:
    """The angle of the rotation ``r`` (degrees)."""
    return math.degrees(math.acos(min(1.0, max(-1.0, 0.5 * (r[0, 0] + r[1, 1] + r[2, 2] - 1.0)))))


@dataclasses.dataclass(frozen=True)
class Playback:
    """What one simulated run did. A fall is a base more than 0.15 m below its plan or tilted
    more than 20° from it; ``fell_at`` is its time from the start of the motion (s, negative
    while settling), and the run stops half a second later. Errors are against the planned
    motion (m, degrees for the tilt, rad for the joints); the stance feet are the contacts
    active at each time, their slip the horizontal distance the frame slid since its stance
    began, their lift its height above the plan and their tilt the angle of the frame from
    its planned orientation (degrees); on a surface other than the floor, the slip is along the
    surface and the lift along its normal. ``liftoff_force_max`` and ``touchdown_force_max`` are
    the largest floor force on a foot that the plan has in the air, over the first and over
    the second half of its swing (N: a late lift-off, an early touch-down).
    ``torque_ratio_max`` is the worst commanded ``|τ| / effort`` before the clamp,
    ``cop_error_max`` the worst distance of the floor's centre of pressure from that of the
    planned forces and ``cop_outside_max`` how far it left the planned support polygon (the
    convex hull of the stance contact points where the plan has them; m; not measured while
    the stance has fewer than three points off one line; NaN off a single floor plane).

    ``series`` has, per control step: ``t`` (s, from the start of the motion, negative while
    settling), ``base``, ``tilt``, ``slip``, ``lift``, ``foot_tilt``, ``swing_force`` (the
    floor's force on feet the plan has in the air), ``cop`` (the floor's centre of pressure
    over the control step from ``t``) and ``cop_ref`` (that of the planned forces at ``t``),
    both ``(n, 2)``, world x, y, NaN where there is none, and ``support`` (``(n, 4)``: the
    least and largest x, then y, of the planned stance contact points) and ``frame_force``
    (``(n, len(Scene.frames))``: the normal force of the floor and terrain on each contact
    frame's spheres, N) and ``frame_force_ref`` (the same of the planned forces, NaN outside
    the motion or without them)."""

    fell: bool
    fell_at: float | None
    base_error_max: float
    base_error_final: float
    base_tilt_max: float
    foot_slip_max: float
    foot_lift_max: float
    foot_tilt_max: float
    liftoff_force_max: float
    touchdown_force_max: float
    joint_error_max: float
    torque_ratio_max: float
    cop_error_max: float
    cop_outside_max: float
    duration: float
    wall_seconds: float
    series: dict

    def as_dict(self) -> dict:
        out = dataclasses.asdict(self)
        out.pop("series")
        return out


class Scene:
    """A MuJoCo model of ``robot`` (loaded from ``urdf``) on a floor plane at height 0, with
    one small sphere per contact point (touching its surface at the point, friction ``mu``)
    and one servo per actuated joint clamped to the robot's effort limits. The robot's own
    geometry does not collide; the spheres touch only the floor and the ``terrain``: boxes
    ``(centre, half sizes)`` (world, m, axis-aligned; e.g. steps and a wall). Give
    ``contacts`` in the order of the schedule the feed-forward was computed with (its forces
    are matched to them). A sphere sits on its contact frame's z axis above the point, as a
    sole flat on a horizontal surface; a contact of another normal (a hand on a wall) needs
    ``contact_rotations[frame]``, the frame's world rotation while it is in contact, and sits
    along the normal. ``impratio``: MuJoCo's ratio of frictional to normal constraint
    impedance (default :data:`IMPRATIO`)."""

    def __init__(
        self,
        urdf,
        robot: kr.Robot,
        contacts,
        timestep: float = 0.0005,
        sphere_radius: float = 0.004,
        impratio: float = None,
        terrain=None,
        contact_rotations=None,
    ):
        mujoco = _mujoco()
        if not robot.is_floating:
            raise ValueError("a contact scene needs a floating-base robot")
        self.robot, self.contacts = robot, list(contacts)
        text = pathlib.Path(urdf).read_text()
        compiler = (
            '<mujoco><compiler fusestatic="false" discardvisual="true" '
            'balanceinertia="false" strippath="false"/></mujoco>'
        )
        text = re.sub(r"(<robot[^>]*>)", r"\1" + compiler, text, count=1)
        # The robot's shapes neither collide nor weigh here: dropped, with the meshes they load.
        text = re.sub(r"<(visual|collision)\b.*?</\1>", "", text, flags=re.S)
        with tempfile.TemporaryDirectory() as tmp:
            copy = pathlib.Path(tmp) / "robot.urdf"
            copy.write_text(text)
            spec = mujoco.MjSpec.from_file(str(copy))
        for body in spec.bodies:
            if body.name != "world" and body.mass < MASSLESS[0]:
                body.mass, body.inertia, body.explicitinertial = (
                    MASSLESS[0],
                    [MASSLESS[1]] * 3,
                    True,
                )
        for geom in spec.geoms:
            geom.contype, geom.conaffinity = 0, 0
        spec.worldbody.first_body().add_freejoint()
        spec.option.timestep = timestep
        spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
        # Frictional constraints 30 times stiffer than the normal ones (the default): with
        # MuJoCo's own default (1) kino4's loaded soles creep, 30 mm over its P2
        # retiming; 30 leaves 3 mm, and 100 is worse again (19 mm). G1's narrow soles rock with
        # 30 and take 1 (see `experiment.g1`).
        spec.option.impratio = IMPRATIO if impratio is None else impratio
        floor = spec.worldbody.add_geom()
        floor.name, floor.type, floor.size = "floor", mujoco.mjtGeom.mjGEOM_PLANE, [0, 0, 0.05]
        floor.contype, floor.conaffinity = 1, 2
        self.terrain = [(np.asarray(c, float), np.asarray(h, float)) for c, h in terrain or []]
        for k, (centre, half) in enumerate(self.terrain):
            if centre.shape != (3,) or half.shape != (3,) or not np.all(half > 0):
                raise ValueError(f"terrain[{k}]: a box is (centre (3,), half sizes (3,) > 0)")
            box = spec.worldbody.add_geom()
            box.name, box.type = f"terrain[{k}]", mujoco.mjtGeom.mjGEOM_BOX
            box.pos, box.size = centre, half
            box.contype, box.conaffinity = 1, 2
            box.rgba = [0.6, 0.6, 0.55, 1.0]
        bodies = {b.name: b for b in spec.bodies}
        frames = set(robot.frame_names)
        rotations = contact_rotations or {}
        self.sphere_names = []
        for c in self.contacts:
            on_floor = np.array_equal(c.normal, [0.0, 0.0, 1.0])
            if not on_floor and c.frame not in rotations:
                normal = np.asarray(c.normal).tolist()
                raise ValueError(
                    f"contact '{c.frame}' is on a surface of normal {normal}: give its frame's "
                    "rotation in contact_rotations (and the surface in terrain)"
                )
            if c.frame not in bodies:
                known = c.frame in frames
                raise KeyError(
                    f"contact frame '{c.frame}' is "
                    + ("not a body of the MuJoCo model" if known else "not in the model")
                )
            for k, p in enumerate(np.asarray(c.points, float)):
                g = bodies[c.frame].add_geom()
                g.name = f"{c.frame}[{k}]"
                g.type, g.size = mujoco.mjtGeom.mjGEOM_SPHERE, [sphere_radius, 0, 0]
                # The frame's z is the floor normal when the sole is flat on it; elsewhere,
                # the normal in the frame while in contact.
                axis = (
                    np.array([0.0, 0.0, 1.0])
                    if on_floor
                    else np.asarray(rotations[c.frame], float).T @ np.asarray(c.normal)
                )
                g.pos = p + sphere_radius * axis
                g.contype, g.conaffinity, g.condim = 2, 1, 3
                g.friction = [c.mu, 0.0, 0.0]
                # A stiff contact: time constant 4 steps (MuJoCo needs at least 2), critically
                # damped, impedance 0.95–0.99 over the first millimetre.
                g.solref, g.solimp = [4 * timestep, 1.0], [0.95, 0.99, 0.001, 0.5, 2]
                self.sphere_names.append(g.name)
        names = robot.joint_names
        effort = robot.effort_limit[6:]
        unlimited = [n for n, e in zip(names[1:], effort) if not np.isfinite(e)]
        if unlimited:
            raise ValueError(
                f"joints {unlimited} have no effort limit: the servos and their gains need one"
            )
        # One servo per actuated joint, force = kp (ctrl − q) − kd q̇ (gains set by `play`),
        # clamped to the effort limit. MuJoCo integrates the −kd q̇ term implicitly
        # (implicitfast), which keeps stiff gains stable on light links; the feed-forward and
        # kd q̇_ref ride in ctrl (see `play`).
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        for name, limit in zip(names[1:], effort):
            servo = spec.add_actuator()
            servo.name, servo.target = name, name
            servo.trntype = mujoco.mjtTrn.mjTRN_JOINT
            servo.gaintype, servo.biastype = (
                mujoco.mjtGain.mjGAIN_FIXED,
                mujoco.mjtBias.mjBIAS_AFFINE,
            )
            servo.gainprm[0], servo.biasprm[1] = 1.0, -1.0
            servo.forcelimited, servo.forcerange = True, [-limit, limit]
        # To be seen: a massless capsule from each body to each child (no collision), placed
        # from the compiled model's body offsets, and a light.
        first = spec.compile()
        bodies = {b.name: b for b in spec.bodies}
        for i in range(1, first.nbody):
            parent, offset = first.body_parentid[i], first.body_pos[i]
            if parent > 0 and np.linalg.norm(offset) > 0.01:
                bone = bodies[first.body(parent).name].add_geom()
                bone.type, bone.size = mujoco.mjtGeom.mjGEOM_CAPSULE, [0.015, 0, 0]
                bone.fromto = np.r_[np.zeros(3), offset]
                bone.contype, bone.conaffinity, bone.density = 0, 0, 0.0
                bone.rgba = [0.35, 0.55, 0.8, 1.0]
        spec.compiler.discardvisual = False  # keep the capsules (the URDF's shapes are gone)
        light = spec.worldbody.add_light()
        light.pos, light.dir = [0.0, -2.0, 3.0], [0.0, 0.6, -0.8]
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.qpos_of = np.array([m.jnt_qposadr[m.joint(n).id] for n in names[1:]])
        self.dof_of = np.array([m.jnt_dofadr[m.joint(n).id] for n in names[1:]])
        self.effort = effort
        self.floor_id = m.geom("floor").id
        #: The geoms the spheres stand on; the centre of pressure is measured on the floor
        #: plane alone (no terrain, every contact normal z).
        self.ground = {self.floor_id} | {
            m.geom(f"terrain[{k}]").id for k in range(len(self.terrain))
        }
        self.flat = not self.terrain and all(
            np.array_equal(c.normal, [0.0, 0.0, 1.0]) for c in self.contacts
        )
        self.normals = {c.frame: np.asarray(c.normal, float) for c in self.contacts}
        #: The contact frames, in the order of ``Playback.series["frame_force"]``'s columns.
        self.frames = list(dict.fromkeys(c.frame for c in self.contacts))
        #: The contact frame of each sphere geom (by geom id).
        self.sphere_frame = {
            m.geom(g).id: c.frame
            for c in self.contacts
            for g in (f"{c.frame}[{k}]" for k in range(len(c.points)))
        }
        #: The ``frame_force`` column of each sphere geom.
        self.sphere_column = {g: self.frames.index(f) for g, f in self.sphere_frame.items()}

    # -- conversions -------------------------------------------------------------------------

    def to_mujoco(self, q, v=None):
        """kinoretime's ``(q, v)`` as MuJoCo's ``(qpos, qvel)``."""
        q = np.asarray(q, float)
        qpos = np.zeros(self.model.nq)
        qpos[:3], qpos[3], qpos[4:7] = q[:3], q[6], q[3:6]
        qpos[self.qpos_of] = q[7:]
        if v is None:
            return qpos
        v = np.asarray(v, float)
        rot = _quat_matrix(*q[3:7])
        qvel = np.zeros(self.model.nv)
        qvel[:3], qvel[3:6] = rot @ v[:3], v[3:6]
        qvel[self.dof_of] = v[6:]
        return qpos, qvel

    def from_mujoco(self, qpos, qvel):
        """MuJoCo's ``(qpos, qvel)`` as kinoretime's ``(q, v)``."""
        q = np.zeros(self.robot.nq)
        q[:3], q[3:6], q[6] = qpos[:3], qpos[4:7], qpos[3]
        q[7:] = qpos[self.qpos_of]
        rot = _quat_matrix(*q[3:7])
        v = np.zeros(self.robot.nv)
        v[:3], v[3:6] = rot.T @ qvel[:3], qvel[3:6]
        v[6:] = qvel[self.dof_of]
        return q, v

    def check_dynamics(self, states: int = 5, seed: int = 0) -> float:
        """The worst relative difference between MuJoCo's inverse dynamics (contacts off) and
        kinoretime's RNEA at seeded random states, and of the total mass; raises
        ``ValueError`` above 1e-9."""
        mujoco = _mujoco()
        m, d, r = self.model, self.data, self.robot
        worst = abs(float(np.sum(m.body_mass)) - r.total_mass) / r.total_mass
        rng = np.random.default_rng(seed)
        lo, hi = r.lower_position_limit, r.upper_position_limit
        saved = m.opt.disableflags
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        try:
            for _ in range(states):
                q = r.neutral()
                q[7:] = rng.uniform(np.maximum(lo[7:], -2.0), np.minimum(hi[7:], 2.0))
                quat = rng.normal(size=4)
                q[:3], q[3:7] = rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat)
                v, a = rng.normal(size=r.nv), rng.normal(size=r.nv)
                tau = r.rnea(q, v, a)
                d.qpos[:], d.qvel[:] = self.to_mujoco(q, v)
                rot = _quat_matrix(*q[3:7])
                d.qacc[:3] = rot @ (a[:3] + np.cross(v[3:6], v[:3]))
                d.qacc[3:6] = a[3:6]
                d.qacc[self.dof_of] = a[6:]
                mujoco.mj_inverse(m, d)
                theirs = np.zeros(r.nv)
                theirs[:3], theirs[3:6] = rot.T @ d.qfrc_inverse[:3], d.qfrc_inverse[3:6]
                theirs[6:] = d.qfrc_inverse[self.dof_of]
                worst = max(worst, float(np.abs(theirs - tau).max() / np.abs(tau).max()))
        finally:
            m.opt.disableflags = saved
        if worst > 1e-9:
            raise ValueError(f"MuJoCo's dynamics differ from kinoretime's by {worst:.1e}")
        return worst

    # -- playback ----------------------------------------------------------------------------

    def play(
        self,
        ff,
        stance=None,
        controller: str = "feedforward",
        gains: Gains = Gains(),
        balance: Balance = Balance(),
        forces=None,
        settle: float = 0.5,
        hold: float = 0.5,
        snapshots: float | None = None,
    ) -> Playback:
        """Plays ``ff`` (a :class:`kinoretime.FeedForward`, or anything with ``t, q, qd, tau``
        and optionally ``forces``; ``s`` and ``qdd`` too for the balance controller):
        ``settle`` s holding the first sample, the motion, ``hold`` s holding the last. The
        controller runs at 1 kHz; every one applies the joint PD ``kp (q_ref − q) + kd (q̇_ref
        − q̇)`` (``gains``) to the actuated joints, clamped to their effort limits, plus

        - ``"pd"``: nothing more;
        - ``"feedforward"``: the planned torques ``ff.tau`` at that time;
        - ``"balance"``: the torques of the inverse dynamics of the planned acceleration with
          the base's pose error fed back (``balance`` gains), with the contact forces of the
          largest margin at the measured state (``forces``: a
          :class:`kinoretime.ContactForces` of the motion's schedule).

        ``stance`` (``(t_start, t_end, [frames])`` in time, e.g. from :func:`stance_times`)
        names the stance frames for the slip figures; without it every contact counts as
        stance. ``snapshots``: keep MuJoCo's ``qpos`` every that many seconds of the motion
        in ``series["qpos"]`` (for :func:`timelapse`)."""
        if controller not in ("pd", "feedforward", "balance"):
            raise ValueError(f"controller '{controller}': choose pd, feedforward or balance")
        if controller == "balance" and forces is None:
            raise ValueError("the balance controller needs forces=kinoretime.ContactForces(...)")
        mujoco = _mujoco()
        m, d, r = self.model, self.data, self.robot
        t_ref, q_ref, qd_ref = np.asarray(ff.t), np.asarray(ff.q), np.asarray(ff.qd)
        tau_ref = np.asarray(ff.tau)
        n_act = r.nv - 6
        if q_ref.shape[1] != r.nq or qd_ref.shape[1] != r.nv or tau_ref.shape[1] != n_act:
            raise ValueError(
                f"the motion has q {q_ref.shape}, qd {qd_ref.shape}, tau {tau_ref.shape}; the "
                f"robot needs nq = {r.nq}, nv = {r.nv}, {n_act} actuated joints"
            )
        if not (len(t_ref) == len(q_ref) == len(qd_ref) == len(tau_ref)):
            raise ValueError("t, q, qd and tau must have one row per sample")
        kp = gains.kp_per_effort * self.effort
        kd = gains.kd_per_effort * self.effort
        if controller == "balance":
            ankles = np.array(["ankle" in name.lower() for name in r.joint_names[1:]])
            kp, kd = (np.where(ankles, balance.ankle_scale * k, k) for k in (kp, kd))
        m.actuator_gainprm[:, 0], m.actuator_biasprm[:, 1] = kp, -kp
        m.actuator_biasprm[:, 2] = -kd
        mujoco.mj_resetData(m, d)
        d.qpos[:], d.qvel[:] = self.to_mujoco(q_ref[0], qd_ref[0] * 0.0)
        mujoco.mj_forward(m, d)
        duration = float(t_ref[-1] - t_ref[0])
        dt = m.opt.timestep
        steps = int(round((settle + duration + hold) / dt))
        frames = sorted({c.frame for c in self.contacts})
        stance_at = _stance(stance, frames)
        names = ("t", "base", "tilt", "slip", "lift", "foot_tilt", "swing_force", "cop")
        log = {k: [] for k in (*names, "cop_ref", "support", "frame_force", "frame_force_ref")}
        # Which frame each planned force belongs to (the contacts' points in order).
        owner = np.array(
            [self.frames.index(c.frame) for c in self.contacts for _ in range(len(c.points))]
        )
        normal_of = np.array([self.normals[c.frame] for c in self.contacts for _ in c.points])
        keys = ("joint", "torque", *names[3:6], "liftoff", "touchdown", "cop_outside")
        worst = dict.fromkeys(keys, 0.0)
        support_feet, edges, previous_edges = None, None, None
        fell_at = None
        planned = getattr(ff, "forces", None)
        # Each contact's points, homogeneous (4, k), in its frame.
        local = [
            (c.frame, np.c_[np.asarray(c.points, float), np.ones(len(c.points))].T)
            for c in self.contacts
        ]
        started = time.perf_counter()
        contact_force = np.zeros(6)
        landed = {}
        shots = []
        # The controller runs at 1 kHz (MuJoCo's servos apply the PD part at every step).
        every = max(1, int(round(0.001 / dt)))
        for step in range(0, steps, every):
            t = min(max(step * dt - settle, 0.0), duration) + t_ref[0]
            k = min(int(np.searchsorted(t_ref, t, side="right")) - 1, len(t_ref) - 2)
            w = (t - t_ref[k]) / (t_ref[k + 1] - t_ref[k])
            q_t = (1 - w) * q_ref[k] + w * q_ref[k + 1]
            moving = settle <= step * dt <= settle + duration
            qd_t = (1 - w) * qd_ref[k] + w * qd_ref[k + 1] if moving else qd_ref[k] * 0.0
            tau_t = (1 - w) * tau_ref[k] + w * tau_ref[k + 1]
            q, v = self.from_mujoco(d.qpos, d.qvel)
            command = kp * (q_t[7:] - q[7:]) + kd * (qd_t[6:] - v[6:])
            if controller == "balance":
                qdd_t = (1 - w) * ff.qdd[k] + w * ff.qdd[k + 1] if moving else 0.0 * ff.qdd[k]
                s_t = (1 - w) * ff.s[k] + w * ff.s[k + 1]
                rot = _quat_matrix(*q[3:7])
                error = np.concatenate(
                    [rot.T @ (q_t[:3] - q[:3]), _log_rotation(rot.T @ _quat_matrix(*q_t[3:7]))]
                )
                wanted = qdd_t.copy()
                wanted[:6] += balance.kp * error + balance.kd * (qd_t[:6] - v[:6])
                tau_b, _, _ = forces.solve(q, v, wanted, s_t)
                command = command + tau_b
            elif controller == "feedforward":
                command = command + tau_t
            worst["torque"] = max(worst["torque"], float(np.max(np.abs(command) / self.effort)))
            # kp (ctrl − q) − kd q̇ = command: ctrl = q_ref + (kd q̇_ref + tau_ff) / kp.
            d.ctrl[:] = q_t[7:] + (command - kp * (q_t[7:] - q[7:]) + kd * v[6:]) / kp
            worst["joint"] = max(worst["joint"], float(np.max(np.abs(q_t[7:] - q[7:]))))
            # Base and stance feet against the plan.
            tilt = _angle(_quat_matrix(*q_t[3:7]).T @ _quat_matrix(*q[3:7]))
            base_error = float(np.linalg.norm(q[:3] - q_t[:3]))
            if fell_at is None and (q_t[2] - q[2] > 0.15 or tilt > 20.0):
                fell_at = step * dt - settle
            slip = lift = foot_tilt = 0.0
            feet, early = stance_at(t)
            for f in list(landed):
                if f not in feet:
                    del landed[f]
            # The contact frames' planned placements, for the lift and the planned COP.
            plan = {f: r.frame_placement(q_t, f) for f in {*frames, *feet}}
            for f in feet:
                here = r.frame_placement(q, f)
                # Slip: how far the frame slid along its surface since its stance began; lift:
                # how far it stands off the plan along the surface normal.
                n = self.normals[f]
                start = landed.setdefault(f, here[:3, 3])
                moved = here[:3, 3] - start
                slip = max(slip, float(np.linalg.norm(moved - (moved @ n) * n)))
                lift = max(lift, float((here[:3, 3] - plan[f][:3, 3]) @ n))
                foot_tilt = max(foot_tilt, _angle(plan[f][:3, :3].T @ here[:3, :3]))
            # Every contact point where the plan has it (world x, y), the stance ones' extent.
            at = [(plan[f] @ ps)[:2] for f, ps in local]
            held = np.hstack([xy for xy, (f, _) in zip(at, local) if f in feet])
            support = np.array([held[0].min(), held[0].max(), held[1].min(), held[1].max()])
            # The planned stance points stay put through a stance: one polygon per stance.
            if feet != support_feet:
                support_feet, edges = list(feet), _edges(_hull(held))
            # Centre of pressure of the floor's forces, and of the planned ones; the floor's
            # force on feet the plan has in the air.
            cop, total, swing_force = np.zeros(2), 0.0, 0.0
            frame_force = np.zeros(len(self.frames))
            for c in range(d.ncon):
                con = d.contact[c]
                if con.geom1 not in self.ground and con.geom2 not in self.ground:
                    continue
                mujoco.mj_contactForce(m, d, c, contact_force)
                normal = contact_force[0]
                if self.flat:
                    cop, total = cop + normal * con.pos[:2], total + normal
                sphere = con.geom2 if con.geom1 in self.ground else con.geom1
                frame_force[self.sphere_column[sphere]] += normal
                if moving and self.sphere_frame[sphere] not in feet:
                    swing_force += float(normal)
            if swing_force > 0.0:
                half = "liftoff" if early else "touchdown"
                worst[half] = max(worst[half], swing_force)
            cop = cop / total if total > 0 else np.full(2, np.nan)
            # The floor's forces answer the command of the step before: its support polygon.
            if moving and total > 0 and previous_edges is not None:  # (None: no area)
                worst["cop_outside"] = max(worst["cop_outside"], _outside(cop, previous_edges))
            previous_edges = edges
            frame_force_ref = np.full(len(self.frames), np.nan)
            if planned is not None and moving:
                f = (1 - w) * planned[k] + w * planned[k + 1]
                frame_force_ref = np.bincount(
                    owner, np.sum(f * normal_of, axis=1), minlength=len(self.frames)
                )
            cop_ref = np.full(2, np.nan)
            if planned is not None and moving and self.flat:
                fz = (1 - w) * planned[k][:, 2] + w * planned[k + 1][:, 2]
                if fz.sum() > 0:
                    cop_ref = np.hstack(at) @ fz / fz.sum()
            for key, value in (("slip", slip), ("lift", lift), ("foot_tilt", foot_tilt)):
                worst[key] = max(worst[key], value)
            if snapshots and moving and step * dt - settle >= len(shots) * snapshots - 1e-9:
                shots.append(d.qpos.copy())
            for key, value in (
                ("t", step * dt - settle),
                ("base", base_error),
                ("tilt", tilt),
                ("slip", slip),
                ("lift", lift),
                ("foot_tilt", foot_tilt),
                ("swing_force", swing_force),
                ("cop", cop),
                ("cop_ref", cop_ref),
                ("support", support),
                ("frame_force", frame_force),
                ("frame_force_ref", frame_force_ref),
            ):
                log[key].append(value)
            mujoco.mj_step(m, d, every)
            # A fallen robot's figures mean nothing (and it may leave MuJoCo's stable range):
            # the run ends half a second after the fall.
            if fell_at is not None and step * dt - settle > fell_at + 0.5:
                break
        wall = time.perf_counter() - started
        series = {k: np.asarray(v) for k, v in log.items() if v}
        # The contacts read at a step answer the command of the step before.
        series["cop"] = np.r_[series["cop"][1:], np.full((1, 2), np.nan)]
        cop_error = np.linalg.norm(series["cop"] - series["cop_ref"], axis=1)
        cop_error = float(np.nanmax(cop_error)) if np.isfinite(cop_error).any() else 0.0
        if not self.flat:
            cop_error = worst["cop_outside"] = math.nan
        if shots:
            series["qpos"] = np.asarray(shots)
        return Playback(
            fell=fell_at is not None,
            fell_at=fell_at,
            base_error_max=float(series["base"].max()),
            base_error_final=float(series["base"][-1]),
            base_tilt_max=float(series["tilt"].max()),
            foot_slip_max=worst["slip"],
            foot_lift_max=worst["lift"],
            foot_tilt_max=worst["foot_tilt"],
            liftoff_force_max=worst["liftoff"],
            touchdown_force_max=worst["touchdown"],
            joint_error_max=worst["joint"],
            torque_ratio_max=worst["torque"],
            cop_error_max=cop_error,
            cop_outside_max=worst["cop_outside"],
            duration=duration,
            wall_seconds=wall,
            series=series,
        )


def timelapse(
    scene: Scene, qpos, path, width: int = 240, height: int = 360, azimuth: float = 90.0
) -> str | None:
    """Renders the configurations ``qpos`` (MuJoCo's, e.g. ``Playback.series["qpos"]``) side
    by side, seen from the robot's right (``azimuth`` 90°, the camera on the −y side; −90°
    from its left), into the PNG ``path``. Offscreen rendering needs an
    OpenGL backend (``MUJOCO_GL=egl`` on a headless machine): where there is none, nothing is
    written and the reason is returned instead of raised; ``None`` when written."""
    mujoco = _mujoco()
    try:
        renderer = mujoco.Renderer(scene.model, height, width)
    except Exception as err:  # noqa: BLE001 - any backend failure means no picture
        return f"no offscreen rendering here ({err})"
    d = mujoco.MjData(scene.model)
    camera = mujoco.MjvCamera()
    frames = []
    with renderer:
        for shot in qpos:
            d.qpos[:] = shot
            mujoco.mj_forward(scene.model, d)
            camera.lookat[:] = [shot[0], shot[1], 0.7]
            camera.distance, camera.azimuth, camera.elevation = 2.4, azimuth, -10.0
            renderer.update_scene(d, camera)
            frames.append(renderer.render())
    import matplotlib.image

    matplotlib.image.imsave(path, np.concatenate(frames, axis=1))
    return None


def contact_rotations(robot: kr.Robot, phases, frames, q_at) -> dict:
    """Each of ``frames``' world rotation (3x3) at the start of its first phase of ``phases``
    (``(s_start, s_end, [frames])``), ``q_at(s)`` giving the configuration there: where a
    contact off the floor sits in a :class:`Scene` (the plan holds it while in contact)."""
    out = {}
    for a, _, active in phases:
        for frame in active:
            if frame in frames and frame not in out:
                out[frame] = robot.frame_placement(q_at(a), frame)[:3, :3]
    return out


def stance_times(result, schedule):
    """The phases of a :class:`kinoretime.ContactSchedule` (in ``s``) in the time of a retimed
    motion: ``(t_start, t_end, [frames])``."""
    phases = schedule.phases
    t = result.time_at(np.array([p[0] for p in phases] + [phases[-1][1]]))
    return [(float(t[k]), float(t[k + 1]), list(p[2])) for k, p in enumerate(phases)]


def _stance(stance, frames):
    """A function of time giving the stance frames and whether ``t`` is in the first half of
    its phase: from ``stance`` (``(t0, t1, [frames])`` phases), else all ``frames``."""
    if stance is None:
        return lambda t: (frames, True)
    phases = [(a, b, list(fs)) for a, b, fs in stance]

    def at(t):
        for a, b, fs in phases:
            if a - 1e-9 <= t <= b + 1e-9:
                return fs, t < 0.5 * (a + b)
        return phases[-1][2], False

    return at
