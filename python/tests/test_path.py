"""kinoretime.Path against scipy.interpolate.CubicSpline, and its errors."""

import kinoretime
import numpy as np
import pytest
from scipy.interpolate import CubicSpline


def random_waypoints(seed, n, dof):
    rng = np.random.default_rng(seed)
    ss = np.cumsum(rng.uniform(0.1, 1.0, n))
    ss -= ss[0]
    return ss, rng.uniform(-2, 2, (n, dof))


@pytest.mark.parametrize("n", [2, 3, 4, 5, 9, 30])
@pytest.mark.parametrize("bc", ["not-a-knot", "natural", "clamped", "given"])
def test_equals_scipy(n, bc):
    for seed in range(5):
        ss, wp = random_waypoints(seed, n, 7)
        if bc == "given":
            rng = np.random.default_rng(seed + 100)
            bc_type = ((1, rng.normal(size=7)), (1, rng.normal(size=7)))
            ours = kinoretime.Path.cubic_spline(ss, wp, bc_type=(bc_type[0][1], bc_type[1][1]))
        else:
            bc_type = bc
            ours = kinoretime.Path.cubic_spline(ss, wp, bc_type=bc)
        ref = CubicSpline(ss, wp, bc_type=bc_type)
        s = np.linspace(ss[0], ss[-1], 101)
        scale = np.abs(wp).max()
        for order in (0, 1, 2):
            np.testing.assert_allclose(
                ours.eval(s, order), ref(s, order), rtol=0, atol=1e-11 * scale * (1 + order) * 10
            )
        assert ours.eval(float(s[7])).shape == (7,)
        assert ours.s_range == (ss[0], ss[-1])


def test_derivatives_match_finite_differences():
    ss, wp = random_waypoints(1, 6, 3)
    p = kinoretime.Path.cubic_spline(ss, wp)
    s = np.linspace(ss[0] + 0.01, ss[-1] - 0.01, 50)
    h = 1e-6
    np.testing.assert_allclose(p.eval(s, 1), (p.eval(s + h) - p.eval(s - h)) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(
        p.eval(s, 2), (p.eval(s + h, 1) - p.eval(s - h, 1)) / (2 * h), atol=1e-6
    )


@pytest.mark.parametrize(
    "ss, wp, bc, message",
    [
        ([0.0], [[1.0]], None, "at least 2 waypoints"),
        ([0.0, 1.0, 1.0], [[0.0], [1.0], [2.0]], None, "increase strictly"),
        ([0.0, 1.0], [[0.0], [np.nan]], None, "not finite"),
        ([0.0, 1.0], [[0.0, 1.0]], None, "expected"),
        ([0.0, 1.0], [[0.0], [1.0]], "cubic", "unknown bc_type"),
        ([0.0, 1.0], [[0.0], [1.0]], ([0.0, 1.0], [0.0]), "clamped derivatives"),
    ],
)
def test_bad_waypoints(ss, wp, bc, message):
    with pytest.raises(ValueError, match=message):
        kinoretime.Path.cubic_spline(np.array(ss), np.array(wp), bc_type=bc)


def test_eval_errors():
    p = kinoretime.Path.from_samples(np.array([0.0, 1.0, 2.0]), np.array([[0.0], [1.0], [0.0]]))
    with pytest.raises(ValueError, match="order"):
        p.eval(0.5, 4)
    with pytest.raises(ValueError, match="not finite"):
        p.eval(np.nan)
    assert "Path(nq=1, dof=1" in repr(p)


def test_floating_base_path_follows_the_dynamics_velocity_convention():
    """On TALOS: the COM velocity from (q, q_s) equals d/ds com(q(s)) by finite differences,
    and q_ss is the derivative of q_s; quaternions stay unit."""
    from conftest import urdf_path

    robot = kinoretime.Robot.from_urdf(str(urdf_path("talos")), floating_base=True)
    wp = np.array([robot.random_configuration(k) for k in range(4)])
    wp[:, 7:] = wp[0, 7:] + 0.3 * (wp[:, 7:] - wp[0, 7:])
    rot = [0.0, 0.3, -0.5, 0.9]
    for k, angle in enumerate(rot):
        axis = np.array([0.2, -0.4, 1.0]) / np.linalg.norm([0.2, -0.4, 1.0])
        wp[k, 3:7] = np.r_[np.sin(angle / 2) * axis, np.cos(angle / 2)]
    ss = np.array([0.0, 0.7, 1.5, 2.0])
    path = kinoretime.Path.from_samples(ss, wp, robot=robot)
    assert (path.nq, path.dof) == (robot.nq, robot.nv)
    np.testing.assert_allclose(path.eval(0.7), wp[1], atol=1e-12)
    s = np.linspace(0.05, 1.95, 9)
    q, qs, qss = path.eval(s), path.eval(s, 1), path.eval(s, 2)
    np.testing.assert_allclose(np.linalg.norm(q[:, 3:7], axis=1), 1.0, atol=1e-14)
    h = 1e-6
    _, vcom, _ = robot.com(q, qs)
    np.testing.assert_allclose(
        vcom, (robot.com(path.eval(s + h)) - robot.com(path.eval(s - h))) / (2 * h), atol=1e-7
    )
    np.testing.assert_allclose(
        qss, (path.eval(s + h, 1) - path.eval(s - h, 1)) / (2 * h), atol=1e-6
    )
    with pytest.raises(ValueError, match="nq"):
        kinoretime.Path.from_samples(ss, wp[:, :-1], robot=robot)
    bad = wp.copy()
    bad[2, 3:7] = 0.0
    with pytest.raises(ValueError, match="quaternion"):
        kinoretime.Path.from_samples(ss, bad, robot=robot)
