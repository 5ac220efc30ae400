"""kinoretime.Path against scipy.interpolate.CubicSpline, and its errors."""

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

import kinoretime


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
            np.testing.assert_allclose(ours.eval(s, order), ref(s, order), rtol=0, atol=1e-11 * scale * (1 + order) * 10)
        assert ours.eval(float(s[7])).shape == (7,)
        assert ours.s_range == (ss[0], ss[-1])


def test_derivatives_match_finite_differences():
    ss, wp = random_waypoints(1, 6, 3)
    p = kinoretime.Path.cubic_spline(ss, wp)
    s = np.linspace(ss[0] + 0.01, ss[-1] - 0.01, 50)
    h = 1e-6
    np.testing.assert_allclose(p.eval(s, 1), (p.eval(s + h) - p.eval(s - h)) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(p.eval(s, 2), (p.eval(s + h, 1) - p.eval(s - h, 1)) / (2 * h), atol=1e-6)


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
        p.eval(0.5, 3)
    with pytest.raises(ValueError, match="not finite"):
        p.eval(np.nan)
    assert "Path(dof=1" in repr(p)
