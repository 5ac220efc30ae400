"""The Python surface of kinoretime.Robot: shapes, batches, errors, finite differences."""

import pathlib

import kinoretime
import numpy as np
import pytest
from conftest import urdf_path

CORPUS = pathlib.Path(__file__).resolve().parents[2] / "tests" / "urdf"


@pytest.fixture(scope="module")
def talos():
    return kinoretime.Robot.from_urdf(str(urdf_path("talos")), floating_base=True)


@pytest.fixture(scope="module")
def panda():
    return kinoretime.Robot.from_urdf(str(urdf_path("panda")))


def random_state(robot, seed):
    rng = np.random.default_rng(seed)
    q = robot.random_configuration(seed)
    return q, rng.normal(size=robot.nv), rng.normal(size=robot.nv)


# --- URDF corpus: each broken file raises UrdfError naming the element ---------------------

BROKEN = {
    "malformed_xml.urdf": "XML error at byte 175: .*expected `</link>`",
    "not_xml.urdf": "malformed URDF",
    "no_links.urdf": "URDF has no links",
    "dangling_child.urdf": "joint 'j1' refers to unknown child link 'forearm'",
    "duplicate_link.urdf": "duplicate link name 'base'",
    "duplicate_joint.urdf": "duplicate joint name 'j'",
    "cycle.urdf": "cycle",
    "two_parents.urdf": "link 'a' is the child of both",
    "several_roots.urdf": "several root links",
    "nan_origin.urdf": "joint 'elbow': origin xyz is not a finite number",
    "infinite_mass.urdf": "link 'arm': mass is not a finite number",
    "negative_mass.urdf": "link 'arm': negative mass",
    "inertia_triangle.urdf": "link 'arm': inertia is not physical",
    "inertia_negative.urdf": "link 'arm': inertia is not physical",
    "zero_axis.urdf": "joint 'wrist': axis has zero length",
    "inverted_limits.urdf": "joint 'knee': lower position limit",
    "planar_joint.urdf": "joint 'slide': joint type 'planar' is not supported",
    "mimic_unknown_master.urdf": "joint 'j2' mimics unknown joint 'ghost'",
}


@pytest.mark.parametrize("name", sorted(BROKEN))
def test_broken_urdf_raises_urdf_error(name):
    with pytest.raises(kinoretime.UrdfError, match=BROKEN[name]):
        kinoretime.Robot.from_urdf(str(CORPUS / name))
    # The same from a string.
    with pytest.raises(kinoretime.UrdfError):
        kinoretime.Robot.from_urdf_string((CORPUS / name).read_text())


def test_corpus_is_complete():
    assert len(list(CORPUS.glob("*.urdf"))) >= 12
    assert issubclass(kinoretime.UrdfError, kinoretime.KinoretimeError)


def test_mimic_policy():
    robot = kinoretime.Robot.from_urdf(str(CORPUS / "mimic.urdf"))
    assert robot.nv == 2
    with pytest.raises(kinoretime.UrdfError, match="mimics joint 'j1'"):
        kinoretime.Robot.from_urdf(str(CORPUS / "mimic.urdf"), mimic="error")
    with pytest.raises(ValueError, match="mimic must be"):
        kinoretime.Robot.from_urdf(str(CORPUS / "mimic.urdf"), mimic="maybe")


def test_loose_urdf_documented_defaults():
    robot = kinoretime.Robot.from_urdf(str(CORPUS / "loose_but_valid.urdf"))
    assert robot.frame_names == ["base", "arm", "wheel", "tool"]
    assert robot.total_mass == pytest.approx(2.5)
    assert np.all(np.isinf(robot.velocity_limit[:1])) and robot.velocity_limit[1] == 4.0
    with pytest.raises(kinoretime.UrdfError, match="cannot read URDF file"):
        kinoretime.Robot.from_urdf("/nonexistent/robot.urdf")


def test_nonphysical_inertia_opt_in():
    robot = kinoretime.Robot.from_urdf(
        str(CORPUS / "inertia_triangle.urdf"), allow_nonphysical_inertia=True
    )
    assert robot.total_mass == 1.0


# --- shapes and batches ----------------------------------------------------------------------


def test_properties(talos, panda):
    assert (talos.nq, talos.nv) == (talos.nv + 1, 38)
    assert talos.is_floating and not panda.is_floating
    assert talos.joint_names[0] == "root_joint"
    assert len(talos.lower_position_limit) == talos.nq and len(talos.effort_limit) == talos.nv
    q = talos.neutral()
    assert q[6] == 1.0 and np.all(q[7:] == 0)
    np.testing.assert_array_equal(talos.random_configuration(3), talos.random_configuration(3))
    assert "nq=" in repr(talos)


def test_batch_equals_loop(talos):
    states = [random_state(talos, s) for s in range(200)]
    Q, V, A = (np.array([s[k] for s in states]) for k in range(3))
    batch = talos.rnea(Q, V, A)
    assert batch.shape == (200, talos.nv)
    for i in (0, 77, 199):
        np.testing.assert_array_equal(batch[i], talos.rnea(Q[i], V[i], A[i]))
    assert talos.mass_matrix(Q).shape == (200, talos.nv, talos.nv)
    assert talos.frame_placement(Q, "left_sole_link").shape == (200, 4, 4)
    assert talos.frame_jacobian(Q, "left_sole_link").shape == (200, 6, talos.nv)
    assert talos.frame_jacobian(Q, "left_sole_link", point=[0.1, 0.05, 0]).shape == (
        200,
        3,
        talos.nv,
    )
    c, vc, ac = talos.com(Q, V, A)
    assert c.shape == vc.shape == ac.shape == (200, 3)
    assert talos.base_wrench(Q, V, A).shape == (200, 6)
    assert talos.com_jacobian(Q).shape == (200, 3, talos.nv)


def test_array_likes_and_types(panda):
    q = [0.0] * panda.nq
    assert panda.gravity(q).shape == (panda.nv,)
    assert panda.gravity(np.zeros(panda.nq, dtype=np.float32)).dtype == np.float64
    # A non-contiguous view is copied, not read with the wrong stride.
    Q = np.asfortranarray(np.tile(panda.random_configuration(1), (5, 1)))
    np.testing.assert_allclose(
        panda.gravity(Q)[3], panda.gravity(panda.random_configuration(1)), rtol=0, atol=0
    )
    Q2 = np.zeros((panda.nq, 10)).T
    assert panda.gravity(Q2).shape == (10, panda.nv)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda r: r.rnea(np.zeros(3), np.zeros(r.nv), np.zeros(r.nv)), r"q has shape \[3\]"),
        (lambda r: r.rnea(r.neutral(), np.zeros(r.nv + 1), np.zeros(r.nv)), "v has shape"),
        (
            lambda r: r.rnea(r.neutral(), np.full(r.nv, np.nan), np.zeros(r.nv)),
            r"v\[0\] is not finite",
        ),
        (lambda r: r.mass_matrix(np.zeros((2, 3, r.nq))), "expected"),
        (
            lambda r: r.rnea(
                np.tile(r.neutral(), (3, 1)), np.zeros((2, r.nv)), np.zeros((3, r.nv))
            ),
            "batch shape",
        ),
        (lambda r: r.mass_matrix(np.r_[np.zeros(6), 2.0, np.zeros(r.nq - 7)]), "quaternion"),
        (
            lambda r: r.frame_jacobian(r.neutral(), "left_sole_link", point=[0, np.inf, 0]),
            "point is not finite",
        ),
        (
            lambda r: r.frame_jacobian(r.neutral(), "left_sole_link", point=[0, 0, 0], local=True),
            "world-aligned",
        ),
    ],
)
def test_bad_input_raises_value_error(talos, call, message):
    with pytest.raises(ValueError, match=message):
        call(talos)


def test_bad_row_of_a_batch_is_named(talos):
    Q = np.tile(talos.neutral(), (4, 1))
    Q[2, 3:7] = [0, 0, 0, 3.0]
    with pytest.raises(ValueError, match="state 2: free-flyer quaternion"):
        talos.gravity(Q)
    Q[2, 3:7] = [0, 0, 0, 1.0]
    Q[1, 9] = np.nan
    with pytest.raises(ValueError, match=r"q\[1, 9\] is not finite"):
        talos.gravity(Q)


def test_unknown_frame_raises_key_error(panda):
    with pytest.raises(KeyError, match="unknown frame 'nope'"):
        panda.frame_placement(panda.neutral(), "nope")


def test_base_wrench_needs_floating_base(panda):
    with pytest.raises(ValueError, match="floating-base"):
        panda.base_wrench(panda.neutral(), np.zeros(panda.nv), np.zeros(panda.nv))


# --- finite differences ----------------------------------------------------------------------


def integrate(robot, q, dv):
    """q ⊕ dv in Pinocchio's convention: base twist in the base frame, exponential map."""
    q = q.copy()
    if robot.is_floating:
        from scipy.spatial.transform import Rotation

        R = Rotation.from_quat(q[3:7])
        # SE(3) exponential of the body-frame twist (v, w).
        v, w = dv[:3], dv[3:6]
        theta = np.linalg.norm(w)
        W = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        if theta < 1e-12:
            V = np.eye(3) + W / 2
        else:
            V = (
                np.eye(3)
                + (1 - np.cos(theta)) / theta**2 * W
                + (theta - np.sin(theta)) / theta**3 * W @ W
            )
        q[:3] = q[:3] + R.apply(V @ v)
        q[3:7] = (R * Rotation.from_rotvec(w)).as_quat()
        q[7:] += dv[6:]
    else:
        q += dv
    return q


@pytest.mark.parametrize("robot_name", ["talos", "panda"])
def test_jacobians_match_finite_differences(robot_name, talos, panda):
    robot = talos if robot_name == "talos" else panda
    frame = "left_sole_link" if robot_name == "talos" else "panda_hand"
    point = np.array([0.05, -0.02, 0.01])
    eps = 1e-6
    for seed in range(5):
        q, v, _ = random_state(robot, seed)
        J = robot.frame_jacobian(q, frame)
        Jp = robot.frame_jacobian(q, frame, point=point)
        Jc = robot.com_jacobian(q)
        p0 = robot.frame_placement(q, frame)
        dp, dpp, dc = np.zeros((3, robot.nv)), np.zeros((3, robot.nv)), np.zeros((3, robot.nv))
        dw = np.zeros((3, robot.nv))
        for k in range(robot.nv):
            e = np.zeros(robot.nv)
            e[k] = eps
            qp, qm = integrate(robot, q, e), integrate(robot, q, -e)
            Pp, Pm = robot.frame_placement(qp, frame), robot.frame_placement(qm, frame)
            dp[:, k] = (Pp[:3, 3] - Pm[:3, 3]) / (2 * eps)
            dpp[:, k] = (Pp[:3, :3] @ point + Pp[:3, 3] - Pm[:3, :3] @ point - Pm[:3, 3]) / (
                2 * eps
            )
            dc[:, k] = (robot.com(qp) - robot.com(qm)) / (2 * eps)
            dR = (Pp[:3, :3] - Pm[:3, :3]) / (2 * eps) @ p0[:3, :3].T
            dw[:, k] = [dR[2, 1], dR[0, 2], dR[1, 0]]
        np.testing.assert_allclose(J[:3], dp, atol=1e-7)
        np.testing.assert_allclose(J[3:], dw, atol=1e-7)
        np.testing.assert_allclose(Jp, dpp, atol=1e-7)
        np.testing.assert_allclose(Jc, dc, atol=1e-7)
        # Frame velocity is J v.
        np.testing.assert_allclose(robot.frame_velocity(q, v, frame), J @ v, atol=1e-12)


@pytest.mark.parametrize("robot_name", ["talos", "panda"])
def test_com_acceleration_matches_finite_differences(robot_name, talos, panda):
    """Along q(t) = q ⊕ (t v + t² a / 2): c̈ at t = 0 from second differences of c(t)."""
    robot = talos if robot_name == "talos" else panda
    h = 1e-4
    for seed in range(5):
        q, v, a = random_state(robot, seed)
        # For the free-flyer the curve q ⊕ (t v + t²/2 a) has velocity v and acceleration a at
        # t = 0 in the body-frame convention (the exponential's second-order term vanishes
        # for dv parallel to v, and the a-term is first order).
        c = [robot.com(integrate(robot, q, t * v + 0.5 * t * t * a)) for t in (-h, 0.0, h)]
        acom_fd = (c[2] - 2 * c[1] + c[0]) / h**2
        vcom_fd = (c[2] - c[0]) / (2 * h)
        _, vcom, acom = robot.com(q, v, a)
        np.testing.assert_allclose(vcom, vcom_fd, atol=1e-7)
        np.testing.assert_allclose(acom, acom_fd, atol=2e-5)


def test_rnea_mass_matrix_consistency(talos):
    for seed in range(3):
        q, v, a = random_state(talos, seed)
        M = talos.mass_matrix(q)
        np.testing.assert_allclose(M, M.T, atol=0)
        assert np.all(np.linalg.eigvalsh(M) > 0)
        np.testing.assert_allclose(
            talos.rnea(q, v, a) - talos.nonlinear_effects(q, v), M @ a, atol=1e-10
        )
