"""Feed-forward out of a retiming (issue 18, item 1): torques and contact forces that produce
the retimed motion, checked against Pinocchio's RNEA and contact Jacobians, and the largest
margin against an independent LP (HiGHS)."""

import kinoretime as kr
import numpy as np
import pytest
from conftest import require
from kinoretime import experiment
from test_contact import PinDynamics, feet, sway_path

pin = require("pinocchio")
linprog = require("scipy.optimize").linprog


def highs_margin(dyn, g, contacts, active, tau_max, weight):
    """The largest m for which forces f of the active points meet the base equations, every
    friction and f_min row with slack m × weight, and |τ| ≤ (1 − m) τ_max (HiGHS)."""
    rows = [k for k, owner in enumerate(points_of(contacts)) if owner[0] in active]
    cols = [3 * k + d for k in rows for d in range(3)]
    jc = dyn.jc[cols]  # (3a, nv)
    n = len(cols) + 1
    a_eq = np.c_[jc[:, :6].T, np.zeros(6)]
    a_ub, b_ub = [], []
    owners = points_of(contacts)
    for i, k in enumerate(rows):
        c = contacts[owners[k][0]]
        for face in ([1, 1, -c.mu], [1, -1, -c.mu], [-1, 1, -c.mu], [-1, -1, -c.mu]):
            row = np.zeros(n)
            row[3 * i : 3 * i + 3], row[-1] = face, weight
            a_ub.append(row)
            b_ub.append(0.0)
        row = np.zeros(n)
        row[3 * i + 2], row[-1] = -1.0, weight
        a_ub.append(row)
        b_ub.append(-c.f_min)
    for j in range(6, len(g)):
        t = tau_max[j - 6]
        for sign in (1.0, -1.0):
            # ±(g_j − (J_cᵀ f)_j) ≤ (1 − m) t
            row = np.zeros(n)
            row[:-1], row[-1] = -sign * jc[:, j], t
            a_ub.append(row)
            b_ub.append(t - sign * g[j])
    cost = np.zeros(n)
    cost[-1] = -1.0
    bounds = [(None, None)] * (n - 1) + [(-1.0, None)]
    res = linprog(cost, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=g[:6], bounds=bounds)
    assert res.status == 0, res.message
    return res.x[-1]


def points_of(contacts):
    return [(c, p) for c, contact in enumerate(contacts) for p in range(len(contact.points))]


def check_sample(pair, contacts, active, q, v, a, tau, forces, tau_max, margin):
    """Pinocchio's RNEA equals Sᵀτ + Σ J_cᵀ f to 1e-9 of the weight; the active points' forces
    meet their cones and f_min with a slack of the sample's margin × weight, the torques
    |τ| ≤ (1 − margin) τ_max (to 1e-9); the inactive points' forces are zero."""
    dyn = PinDynamics(pair, q, contacts)
    g = dyn.rnea(v, a)
    weight = pair.robot.total_mass * 9.81
    applied = dyn.jc.T @ forces.reshape(-1)
    assert np.abs(g - np.r_[np.zeros(6), tau] - applied).max() <= 1e-9 * weight
    for k, (c, _) in enumerate(points_of(contacts)):
        f = forces[k]
        if c not in active:
            assert np.all(f == 0.0)
            continue
        mu, f_min = contacts[c].mu, contacts[c].f_min
        slack = (margin - 1e-9) * weight
        assert f[2] >= f_min + slack
        assert abs(f[0]) + abs(f[1]) <= mu * f[2] - slack
    assert np.all(np.abs(tau) <= (1 - margin + 1e-9) * tau_max)
    return dyn, g, weight


def test_feedforward_reproduces_pinocchios_dynamics_with_the_largest_margin(pairs):
    pair = pairs("g1")
    contacts = feet("g1")
    schedule = kr.ContactSchedule([(0.0, 3.0, contacts)])
    tau_max = pair.robot.effort_limit[6:] * 0.5
    retimer = kr.Retimer(sway_path(pair, seed=7), 100)
    retimer.contact_stability(pair.robot, schedule, tau_max, mode="exact")
    retimer.joint_velocity_limits(pair.robot.velocity_limit)
    result = retimer.solve()
    ff = result.feedforward(pair.robot, schedule, tau_max, dt=0.002)
    n = len(ff.t)
    assert ff.t[-1] == pytest.approx(result.duration, abs=1e-12) and n > 50
    assert ff.q.shape == (n, pair.robot.nq) and ff.qd.shape == (n, pair.robot.nv)
    assert ff.tau.shape == (n, pair.robot.nv - 6) and ff.forces.shape == (n, 8, 3)
    assert ff.points[:4] == [f"left_ankle_roll_link[{k}]" for k in range(4)]
    t, q, qd, qdd = result.sample(0.002)
    assert np.array_equal(t, ff.t) and np.array_equal(q, ff.q) and np.array_equal(qdd, ff.qdd)
    # The verification's margin at the same samples: every state is supported.
    report = result.verify_contacts(pair.robot, schedule, tau_max, dt=0.002)
    assert np.all(ff.margin >= -1e-6) and report.margin >= -1e-6
    assert np.all(ff.residual <= 1e-9 * pair.robot.total_mass * 9.81)
    for k in range(0, n, 7):
        dyn, g, weight = check_sample(
            pair,
            contacts,
            {0, 1},
            *(ff.q[k], ff.qd[k], ff.qdd[k], ff.tau[k], ff.forces[k]),
            tau_max,
            ff.margin[k],
        )
        # The largest margin, as HiGHS finds it on Pinocchio's dynamics.
        best = highs_margin(dyn, g, contacts, {0, 1}, tau_max, weight)
        assert ff.margin[k] == pytest.approx(best, abs=1e-7), k


def test_feedforward_through_a_support_switch_on_kino4():
    """kino4's stepping motion, double then single support, retimed in exact mode: the forces
    of the lifted foot are zero after the switch and the identity holds at every sample."""
    ref = experiment.reference(experiment.kino4(), moves=3, chunk=2.0, dt=0.1)
    record, (result, _), _ = experiment.retime(ref, "P2", "exact", windows=False, segments=200)
    params = experiment.PARAMETER_SETS["P2"]
    schedule = ref.schedule(params["mu"], params["f_min"])
    tau_max = ref.robot.effort_limit * params["torque"]
    ff = result.feedforward(ref.robot, schedule, tau_max, dt=0.01)
    pair = Kino4Pair(ref.robot, ref.humanoid.urdf)
    contacts = ref.contacts(params["mu"], params["f_min"])
    assert ff.points == [f"{c.frame}[{k}]" for c in contacts for k in range(4)]
    switch = ref.switches[0]
    s = result.state_at(ff.t)[0]
    # Between grid points (200 segments, constant s̈) the margin dips below zero by up to
    # 1.2e-4; the forces are then the least violating ones. The verification sees the same.
    series = result.verify_contacts(ref.robot, schedule, tau_max, dt=0.01).series
    assert np.array_equal(series.t, ff.t)
    assert np.abs(ff.margin - series.margin).max() <= 1e-9 and ff.margin.min() >= -2e-4
    for k in range(len(ff.t)):
        active = {0, 1} if s[k] < switch - 1e-9 else {0} if s[k] > switch + 1e-9 else {0, 1}
        check_sample(
            pair,
            contacts,
            active,
            ff.q[k],
            ff.qd[k],
            ff.qdd[k],
            ff.tau[k],
            ff.forces[k],
            tau_max[6:],
            ff.margin[k],
        )
    assert record["verified"]


class Kino4Pair:
    """The bundled kino4 loaded by Pinocchio, as `conftest.Pair` holds a robot."""

    def __init__(self, robot, urdf):
        self.robot = robot
        self.model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
        self.data = self.model.createData()
        assert list(self.model.names)[1:] == robot.joint_names

    def to_pin_q(self, q):
        return np.asarray(q, float)


def test_fixed_base_feedforward_is_the_inverse_dynamics(pairs):
    pair = pairs("ur5")
    rng = np.random.default_rng(3)
    waypoints = rng.uniform(-1, 1, (4, pair.robot.nq))
    path = kr.Path.from_samples(np.linspace(0, 1, 4), waypoints, robot=pair.robot)
    retimer = kr.Retimer(path, 100)
    retimer.joint_velocity_limits(pair.robot.velocity_limit)
    retimer.torque_limits(pair.robot, pair.robot.effort_limit)
    ff = retimer.solve().feedforward(pair.robot, dt=0.01)
    assert ff.forces is None and set(ff.as_dict()) == {"t", "s", "q", "qd", "qdd", "tau"}
    for k in range(len(ff.t)):
        want = pin.rnea(pair.model, pair.data, pair.to_pin_q(ff.q[k]), ff.qd[k], ff.qdd[k])
        assert np.abs(ff.tau[k] - want).max() <= 1e-9 * np.abs(want).max()
    assert np.all(np.abs(ff.tau) <= pair.robot.effort_limit * (1 + 1e-3))


def test_bad_feedforward_input_is_reported(pairs):
    pair = pairs("g1")
    contacts = feet("g1")
    schedule = kr.ContactSchedule([(0.0, 3.0, contacts)])
    retimer = kr.Retimer(sway_path(pair, seed=7), 50)
    retimer.joint_velocity_limits(pair.robot.velocity_limit)
    result = retimer.solve()
    tau_max = pair.robot.effort_limit[6:]
    with pytest.raises(ValueError, match="contact schedule and tau_max"):
        result.feedforward(pair.robot)
    with pytest.raises(ValueError, match="tau_max has 3 values"):
        result.feedforward(pair.robot, schedule, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="nq"):
        result.feedforward(pairs("ur5").robot)
    with pytest.raises(ValueError, match="dt"):
        result.feedforward(pair.robot, schedule, tau_max, dt=0.0)
