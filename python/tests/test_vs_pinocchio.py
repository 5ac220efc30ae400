"""kinoretime's dynamics against Pinocchio 4 on example-robot-data models.

Error measure (rel_err): max-norm of the difference over the whole array, divided by the
max-norm of Pinocchio's value, per quantity and per state; the bound is 1e-10.
"""

import numpy as np
import pytest
from conftest import ROBOTS, record, rel_err

STATES = 50
TOL = 1e-10


def states(pair):
    """STATES seeded random states of `pair` as arrays (Q, V, A)."""
    rng = np.random.default_rng(12345)
    drawn = [pair.rng_state(rng) for _ in range(STATES)]
    return tuple(np.array([d[k] for d in drawn]) for k in range(3))


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def case(request, pairs):
    pair = pairs(request.param)
    return (pair, *states(pair))


@pytest.fixture(
    scope="module", params=sorted(r for r, (_, floating, _) in ROBOTS.items() if floating)
)
def floating_case(request, pairs):
    pair = pairs(request.param)
    return (pair, *states(pair))


def worst(values, pair=None, quantity=None):
    w = max(values) if values else 0.0
    if pair is not None:
        record(pair.name, quantity, w)
    return w


def test_joint_order_and_limits(case):
    pair, *_ = case
    m, r = pair.model, pair.robot
    assert r.total_mass == pytest.approx(sum(inertia.mass for inertia in m.inertias[1:]), rel=1e-12)
    # Velocity indices line up joint by joint.
    for name, _, idx_v in r.joint_indices:
        assert m.idx_vs[m.getJointId(name)] == idx_v


def test_rnea(case):
    import pinocchio as pin

    pair, Q, V, A = case
    ours = pair.robot.rnea(Q, V, A)
    errs = [
        rel_err(ours[i], pin.rnea(pair.model, pair.data, pair.to_pin_q(Q[i]), V[i], A[i]))
        for i in range(STATES)
    ]
    assert worst(errs, pair, "rnea") <= TOL


def test_mass_matrix(case):
    import pinocchio as pin

    pair, Q, _, _ = case
    ours = pair.robot.mass_matrix(Q)
    errs = []
    for i in range(STATES):
        ref = pin.crba(pair.model, pair.data, pair.to_pin_q(Q[i]))
        ref = np.triu(ref) + np.triu(ref, 1).T
        errs.append(rel_err(ours[i], ref))
    assert worst(errs, pair, "mass matrix") <= TOL


def test_gravity_and_nonlinear_effects(case):
    import pinocchio as pin

    pair, Q, V, _ = case
    g = pair.robot.gravity(Q)
    nle = pair.robot.nonlinear_effects(Q, V)
    eg, en = [], []
    for i in range(STATES):
        qp = pair.to_pin_q(Q[i])
        eg.append(rel_err(g[i], pin.computeGeneralizedGravity(pair.model, pair.data, qp)))
        en.append(rel_err(nle[i], pin.nonLinearEffects(pair.model, pair.data, qp, V[i])))
    assert worst(eg, pair, "gravity") <= TOL and worst(en, pair, "nonlinear effects") <= TOL


def test_center_of_mass(case):
    import pinocchio as pin

    pair, Q, V, A = case
    com, vcom, acom = pair.robot.com(Q, V, A)
    com_only = pair.robot.com(Q)
    jc = pair.robot.com_jacobian(Q)
    errs = []
    for i in range(STATES):
        qp = pair.to_pin_q(Q[i])
        pin.centerOfMass(pair.model, pair.data, qp, V[i], A[i])
        errs += [
            rel_err(com[i], pair.data.com[0]),
            rel_err(com_only[i], pair.data.com[0]),
            rel_err(vcom[i], pair.data.vcom[0]),
            rel_err(acom[i], pair.data.acom[0]),
            rel_err(jc[i], pin.jacobianCenterOfMass(pair.model, pair.data, qp)),
        ]
    assert worst(errs, pair, "com, vcom, acom, Jcom") <= TOL


def test_every_frame_placement_and_jacobian(case):
    import pinocchio as pin

    pair, Q, V, A = case
    Q, V, A = Q[:STATES], V[:STATES], A[:STATES]
    r, m, d = pair.robot, pair.model, pair.data
    ours = {}
    for f in r.frame_names:
        ours[f] = (
            r.frame_placement(Q, f),
            r.frame_jacobian(Q, f),
            r.frame_jacobian(Q, f, local=True),
            r.frame_jacobian(Q, f, point=[0.1, -0.2, 0.05]),
            r.frame_velocity(Q, V, f),
            r.frame_acceleration(Q, V, A, f),
        )
    errs = {}
    for i in range(STATES):
        qp = pair.to_pin_q(Q[i])
        pin.forwardKinematics(m, d, qp, V[i], A[i])
        pin.computeJointJacobians(m, d, qp)
        pin.updateFramePlacements(m, d)
        for f in r.frame_names:
            fid = m.getFrameId(f, pin.BODY)
            oMf = d.oMf[fid]
            place, jw, jl, jp, vel, acc = (x[i] for x in ours[f])
            J = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
            point = oMf.act(np.array([0.1, -0.2, 0.05]))
            Jp = J[:3] - pin.skew(point - oMf.translation) @ J[3:]
            e = [
                rel_err(place, oMf.homogeneous),
                rel_err(jw, J),
                rel_err(jl, pin.getFrameJacobian(m, d, fid, pin.LOCAL)),
                rel_err(jp, Jp),
                rel_err(vel, pin.getFrameVelocity(m, d, fid, pin.LOCAL_WORLD_ALIGNED).vector),
                rel_err(
                    acc,
                    pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL_WORLD_ALIGNED).vector,
                ),
            ]
            errs[f] = max(errs.get(f, 0.0), *e)
    worst(list(errs.values()), pair, "frames: oMf, J, v, a")
    bad = {f: e for f, e in errs.items() if e > TOL}
    assert not bad


def test_base_wrench_identity(floating_case):
    """Base rows of RNEA in the world frame equal (M (c̈ - g), L̇_c + c × M (c̈ - g))."""
    import pinocchio as pin

    pair, Q, V, A = floating_case
    w = pair.robot.base_wrench(Q, V, A)
    mass = pair.robot.total_mass
    g = np.array([0, 0, -9.81])
    errs = []
    for i in range(STATES):
        qp = pair.to_pin_q(Q[i])
        dhg = pin.computeCentroidalMomentumTimeVariation(pair.model, pair.data, qp, V[i], A[i])
        c = pair.data.com[0]
        force = dhg.linear - mass * g
        ref = np.concatenate([force, dhg.angular + np.cross(c, force)])
        errs.append(rel_err(w[i], ref))
    assert worst(errs, pair, "base wrench identity") <= TOL
