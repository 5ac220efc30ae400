"""Shared fixtures: example-robot-data models loaded both by kinoretime and by Pinocchio.

The peers the tests compare with (Pinocchio, example-robot-data, toppra, scipy's HiGHS,
HiGHS's QP solver through highspy, matplotlib) are test dependencies
(`pip install "./python[test]"`): a missing one fails the tests that need it, it does not skip
them. `KINORETIME_ALLOW_MISSING_PEERS=1` skips instead,
for a quick run on a machine without them.
"""

import importlib
import os
import pathlib

import numpy as np
import pytest


def missing(what: str):
    """A missing test dependency: a failure, or a skip where the run allows it."""
    message = f'{what} is not installed: pip install "./python[test]"'
    if os.environ.get("KINORETIME_ALLOW_MISSING_PEERS") == "1":
        pytest.skip(message, allow_module_level=True)
    pytest.fail(message, pytrace=False)


def require(module: str):
    """The test dependency `module`, imported; see `missing`."""
    try:
        return importlib.import_module(module)
    except ImportError:
        missing(module)


def _robots_dir() -> pathlib.Path:
    import sys

    for p in map(pathlib.Path, sys.path):
        d = p / "cmeel.prefix/share/example-robot-data/robots"
        if d.is_dir():
            return d
    missing("example-robot-data")


# name -> (relative URDF path, floating base, URDF has non-physical inertias)
ROBOTS = {
    "talos": ("talos_data/robots/talos_reduced.urdf", True, False),
    "g1": ("g1_description/urdf/g1_29dof_rev_1_0.urdf", True, False),
    "romeo": ("romeo_description/urdf/romeo.urdf", True, False),
    "icub": ("icub_description/robots/icub.urdf", True, False),
    "panda": ("panda_description/urdf/panda.urdf", False, False),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", False, False),
    "pr2": ("pr2_description/urdf/pr2.urdf", False, True),
    "tiago": ("tiago_description/robots/tiago.urdf", False, True),
    "kino4": ("(bundled with kinoretime)", True, False),
}


def urdf_path(name: str) -> pathlib.Path:
    if name == "kino4":
        from kinoretime import experiment

        return pathlib.Path(experiment.bundled_urdf())
    return _robots_dir() / ROBOTS[name][0]


class Pair:
    """The same URDF loaded by kinoretime and by Pinocchio, with state conversion."""

    def __init__(self, name: str):
        import kinoretime
        import pinocchio as pin

        _, floating, nonphysical = ROBOTS[name]
        full = str(urdf_path(name))
        self.name = name
        self.floating = floating
        self.robot = kinoretime.Robot.from_urdf(
            full, floating_base=floating, allow_nonphysical_inertia=nonphysical
        )
        self.model = (
            pin.buildModelFromUrdf(full, pin.JointModelFreeFlyer())
            if floating
            else pin.buildModelFromUrdf(full)
        )
        self.data = self.model.createData()
        names = list(self.model.names)[1:]
        assert names == self.robot.joint_names, "joint order differs from Pinocchio's"
        assert self.model.nv == self.robot.nv

    def rng_state(self, rng: np.random.Generator):
        """A random (q, v, a) in kinoretime's convention: joints uniform in their limits (or in
        [-pi, pi]), base position in [-1, 1]^3 and a uniform quaternion."""
        r = self.robot
        lo, hi = r.lower_position_limit.copy(), r.upper_position_limit.copy()
        bad = ~(np.isfinite(lo) & np.isfinite(hi))
        lo[bad], hi[bad] = -np.pi, np.pi
        q = rng.uniform(lo, hi)
        if self.floating:
            q[:3] = rng.uniform(-1, 1, 3)
            quat = rng.normal(size=4)
            q[3:7] = quat / np.linalg.norm(quat)
        v = rng.normal(size=r.nv)
        a = rng.normal(size=r.nv)
        return q, v, a

    def to_pin_q(self, q: np.ndarray) -> np.ndarray:
        """Our q (continuous joints as one angle) to Pinocchio's ((cos, sin) pairs)."""
        out = np.zeros(self.model.nq)
        for jid, idx_q in enumerate(self.model.idx_qs):
            if jid == 0:
                continue
            nq, nv = self.model.nqs[jid], self.model.nvs[jid]
            ours = self._our_idx_q(jid)
            if nq == 2 and nv == 1:
                out[idx_q : idx_q + 2] = np.cos(q[ours]), np.sin(q[ours])
            else:
                out[idx_q : idx_q + nq] = q[ours : ours + nq]
        return out

    def _our_idx_q(self, jid: int) -> int:
        if not hasattr(self, "_idx_q"):
            self._idx_q = {name: iq for name, iq, _ in self.robot.joint_indices}
        return self._idx_q[self.model.names[jid]]


#: worst error seen per (robot, quantity), printed at the end of the run
REPORT: dict = {}


def retime_command(tmp_path, motion: dict, config: dict) -> list:
    """`python -m kinoretime retime` on `motion` (NPZ arrays) under `config` (JSON), written
    to `tmp_path`, its outputs to `tmp_path / "out"`: the command line."""
    import json
    import sys

    np.savez(tmp_path / "motion.npz", **motion)
    (tmp_path / "config.json").write_text(json.dumps(config))
    cmd = [sys.executable, "-m", "kinoretime", "retime", str(tmp_path / "motion.npz")]
    return cmd + ["--config", str(tmp_path / "config.json"), "--out", str(tmp_path / "out")]


def retime_by_command(tmp_path, ref, config: dict):
    """`python -m kinoretime retime` on the reference `ref`'s motion under `config`: checks that
    it ran, shortened the motion and verified its contacts at the grid points (margin ≥ −1e-6);
    returns its command line, `report.json` and `retimed.npz`."""
    import json
    import subprocess

    cmd = retime_command(tmp_path, {"t": ref.motion.t, "q": ref.motion.q}, config)
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report["duration"] < report["reference_duration"]
    assert report["contacts"]["grid_margin"] >= -1e-6
    return cmd, report, np.load(tmp_path / "out" / "retimed.npz")


def humanoid_config(ref) -> dict:
    """A `retime` config for an experiment reference: the bundled kino4, both soles' corners
    and any hand's points on their surfaces (μ = 0.8, f_min = 10 N), the reference's schedule,
    200 segments."""
    from kinoretime import experiment

    h = ref.humanoid
    contacts = {
        side: {"frame": frame, "points": h.corners, "mu": 0.8, "f_min": 10.0}
        for side, frame in (("left", h.left), ("right", h.right))
    }
    for frame, (points, normal) in ref.hands.items():
        contacts[frame] = {
            "frame": frame,
            "points": points,
            "mu": 0.8,
            "f_min": 10.0,
            "normal": normal,
        }
    return {
        "urdf": experiment.bundled_urdf(),
        "gridpoints": 200,
        "contacts": contacts,
        "schedule": ref.motion.phases,
    }


def record(robot: str, quantity: str, err: float) -> float:
    key = (robot, quantity)
    REPORT[key] = max(REPORT.get(key, 0.0), err)
    return err


def pytest_terminal_summary(terminalreporter):
    if not REPORT:
        return
    terminalreporter.section("worst relative error against Pinocchio (max-norm, per state)")
    for (robot, quantity), err in sorted(REPORT.items()):
        terminalreporter.write_line(f"{robot:8s} {quantity:28s} {err:.2e}")


def rel_err(ours, ref) -> float:
    """max |ours - ref| / max(max |ref|, 1e-6): the max-norm error relative to the reference's
    max-norm, over the whole array."""
    ours, ref = np.asarray(ours), np.asarray(ref)
    assert ours.shape == ref.shape, (ours.shape, ref.shape)
    return float(np.max(np.abs(ours - ref)) / max(np.max(np.abs(ref)), 1e-6))


@pytest.fixture(scope="session")
def pairs():
    require("pinocchio")
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = Pair(name)
        return cache[name]

    return get
