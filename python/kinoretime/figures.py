"""Figures of a retimed humanoid motion (needs matplotlib: `pip install kinoretime[plot]`)."""

from __future__ import annotations

import pathlib

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(plt, fig, path: pathlib.Path):
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def phase_plane(
    path: pathlib.Path,
    result,
    reference_duration: float,
    switches,
    window: float | None,
    title: str,
):
    """The paper's Fig. 1: maximum velocity curve, the reference ṡ = 1, the retimed profile,
    disabled windows shaded, switch points and MVC discontinuities (support switches) marked."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(10, 4))
    s, sd, mvc = result.grid, result.sd, result.mvc
    top = 1.5 * max(sd.max(), 1.0)
    ax.plot(s, np.minimum(mvc, 10 * top), color="tab:red", lw=1, label="MVC")
    ax.axhline(1.0, color="gray", ls="--", lw=1, label="reference ṡ = 1")
    ax.plot(s, sd, color="tab:blue", lw=1.5, label="retimed ṡ")
    for k, sw in enumerate(switches):
        ax.axvline(sw, color="k", lw=0.6, ls=":", label="support switch" if k == 0 else None)
        if window:
            ax.axvspan(
                sw - window / 2,
                sw + window / 2,
                color="orange",
                alpha=0.25,
                label="disabled window" if k == 0 else None,
            )
    points = result.switch_points
    if points:
        ax.scatter(
            [p[0] for p in points],
            [p[1] for p in points],
            s=12,
            color="k",
            zorder=5,
            label="switch points",
        )
    ax.set_ylim(0, top)
    ax.set_xlim(0, reference_duration)
    ax.set_xlabel("s (reference time, s)")
    ax.set_ylabel("ṡ")
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=7, ncol=3)
    _save(plt, fig, path)


def zmp_path(path: pathlib.Path, series: dict, reference, title: str):
    """The exact ZMP of the retimed motion and the soles (support polygons) over the motion."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 5))
    h = reference.humanoid
    robot = reference.robot
    corners = np.array(h.corners)[[0, 2, 3, 1, 0]]
    for a, b, contacts in reference.motion.phases:
        q = reference.path.eval(np.array([0.5 * (a + b)]))[0]
        for c in contacts:
            frame = h.left if c == "left" else h.right
            m = robot.frame_placement(q, frame)
            pts = (m[:3, :3] @ corners.T).T + m[:3, 3]
            ax.plot(pts[:, 0], pts[:, 1], color="gray", lw=0.8)
    com = reference.motion.com
    ax.plot(com[:, 0], com[:, 1], color="tab:green", lw=1, label="reference COM")
    ax.plot(series.zmp_x, series.zmp_y, color="tab:blue", lw=0.8, label="retimed ZMP (exact)")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    ax.legend(fontsize=7)
    _save(plt, fig, path)


def torque_ratio(path: pathlib.Path, series: dict, title: str):
    """The least worst torque ratio max_j |τ_j| / τ_max,j over feasible contact forces, and the
    contact-force margin, along the retimed motion."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(10, 3.5))
    ax.plot(series.t, series.torque_ratio, color="tab:purple", lw=1, label="worst |τ| / τ_max")
    ax.plot(series.t, series.margin, color="tab:green", lw=1, label="contact-force margin")
    ax.axhline(1.0, color="tab:red", lw=0.8, ls="--", label="limit")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("t (s)")
    ax.set_title(title)
    ax.legend(fontsize=7)
    _save(plt, fig, path)


def centre_of_pressure(path: pathlib.Path, series: dict, title: str):
    """A simulated playback's centre of pressure (:class:`kinoretime.sim.Playback` series)
    against the planned one (the ZMP of the plan, on a flat floor) in x and in y over time,
    with the extent of the planned stance contact points shaded."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(10, 5), sharex=True)
    t, support = series["t"], series["support"]
    for k, (ax, axis) in enumerate(zip(axes, "xy")):
        ax.fill_between(
            t,
            support[:, 2 * k],
            support[:, 2 * k + 1],
            color="gray",
            alpha=0.2,
            lw=0,
            label="stance contact points' extent",
        )
        ax.plot(t, series["cop_ref"][:, k], color="tab:blue", lw=1.2, label="planned (ZMP)")
        ax.plot(t, series["cop"][:, k], color="tab:orange", lw=0.8, label="simulated COP")
        ax.set_ylabel(f"{axis} (m)")
    axes[0].set_title(title)
    axes[0].legend(fontsize=7, loc="upper left", ncol=3)
    axes[1].set_xlabel("t (s)")
    _save(plt, fig, path)


def contact_forces(path: pathlib.Path, feedforward, contacts, title: str):
    """The feed-forward's contact forces (`Retimed.feedforward`) over time, per contact: the
    total force along the contact's surface normal and the norm of the tangential total (N),
    one colour per contact (by frame)."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(10, 5), sharex=True)
    t, forces, labels = feedforward.t, feedforward.forces, feedforward.points
    for k, contact in enumerate(contacts):
        mine = [i for i, label in enumerate(labels) if label.split("[")[0] == contact.frame]
        total = forces[:, mine, :].sum(axis=1)
        normal = np.asarray(contact.normal, float)
        along = total @ normal
        tangent = np.linalg.norm(total - along[:, None] * normal, axis=1)
        colour = f"C{k}"
        axes[0].plot(t, along, color=colour, lw=1, label=contact.frame)
        axes[1].plot(t, tangent, color=colour, lw=1, label=contact.frame)
    axes[0].set_ylabel("normal force (N)")
    axes[1].set_ylabel("tangential force (N)")
    axes[1].set_xlabel("t (s)")
    axes[0].set_title(title)
    axes[0].legend(fontsize=7, ncol=len(contacts))
    _save(plt, fig, path)


def simulated_forces(path: pathlib.Path, series: dict, frames, title: str):
    """A simulated playback's normal contact forces per contact frame
    (:class:`kinoretime.sim.Playback` series ``frame_force``) against the planned ones
    (``frame_force_ref``), over time; ``frames`` names the columns (``Scene.frames``)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(10, 4))
    t = series["t"]
    for k, frame in enumerate(frames):
        colour = f"C{k}"
        ax.plot(t, series["frame_force_ref"][:, k], color=colour, lw=1.2, label=f"{frame} plan")
        ax.plot(t, series["frame_force"][:, k], color=colour, lw=0.6, alpha=0.6, ls="--")
    ax.plot([], [], color="k", lw=0.6, ls="--", label="simulated (dashed)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("normal force (N)")
    ax.set_title(title)
    ax.legend(fontsize=7, ncol=len(frames) + 1)
    _save(plt, fig, path)


def smoothness(path: pathlib.Path, bang, smooth, ref, title: str, dt: float = 0.001):
    """`s̈(t)` of a bang-bang retiming and of a jerk-limited one, and the jerk of the joint that
    moves most, by finite differences of `q̈` sampled every `dt` (the bang-bang one's spikes
    clipped to three times the smooth one's largest, both panels)."""
    plt = _pyplot()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(10, 6), sharex=False)
    samples = {}
    _, _, smooth_sdd = smooth.state_at(np.arange(0.0, smooth.duration, dt))
    cap = 3.0 * np.abs(smooth_sdd).max()
    for label, result, color in (("bang-bang", bang, "tab:red"), ("smooth", smooth, "tab:blue")):
        t, _, _, qdd = result.sample(dt)
        _, _, sdd = result.state_at(t)
        label = f"{label} ({result.duration:.2f} s)"
        top.plot(t, np.clip(sdd, -cap, cap), color=color, lw=1, label=label)
        samples[label.split(" ")[0]] = (t, qdd)
    t, qdd = samples["smooth"]
    actuated = slice(6, None)
    joint = 6 + int(np.argmax(np.ptp(qdd[:, actuated], axis=0)))
    name = ref.robot.joint_names[joint - 5]  # root_joint first, 6 velocities
    jerk = np.diff(qdd[:, joint]) / dt
    limit = 3.0 * np.abs(jerk).max()
    for label, color in (("bang-bang", "tab:red"), ("smooth", "tab:blue")):
        t, qdd = samples[label]
        jerk = np.clip(np.diff(qdd[:, joint]) / dt, -limit, limit)
        bottom.plot(t[1:], jerk, color=color, lw=0.8, label=label)
    top.set_ylabel("s̈ (1/s)")
    top.set_title(title)
    top.legend(loc="upper right", fontsize=8)
    bottom.set_xlabel("t (s)")
    bottom.set_ylabel(f"jerk of {name} (rad/s³)")
    bottom.legend(loc="upper right", fontsize=8)
    _save(plt, fig, path)
