"""Humanoid constraints (issue 4): ZMP rows, the paper's force model, the exact admissible
polygon and the verification, against Pinocchio's dynamics and an independent LP and QP
(HiGHS)."""

import kinoretime as kr
import numpy as np
import pytest
from conftest import require

pin = require("pinocchio")
linprog = require("scipy.optimize").linprog

#: sole frames and corners (frame coordinates) of the two humanoids
FEET = {
    "g1": (
        ("left_ankle_roll_link", "right_ankle_roll_link"),
        [[-0.05, 0.025, -0.03], [-0.05, -0.025, -0.03], [0.12, 0.03, -0.03], [0.12, -0.03, -0.03]],
    ),
    "talos": (
        ("left_sole_link", "right_sole_link"),
        [[-0.1, 0.065, 0.0], [-0.1, -0.065, 0.0], [0.1, 0.065, 0.0], [0.1, -0.065, 0.0]],
    ),
}
HUMANOIDS = list(FEET)


def feet(name, mu=0.8, f_min=10.0):
    frames, corners = FEET[name]
    return [kr.Contact(f, corners, mu=mu, f_min=f_min) for f in frames]


def standing(pair):
    """Neutral joints with the left sole on the floor (z = 0)."""
    r = pair.robot
    q = r.neutral()
    frame, corners = FEET[pair.name][0][0], FEET[pair.name][1]
    q[2] -= (r.frame_placement(q, frame) @ np.r_[corners[0], 1.0])[2]
    return q


def sway_path(pair, seed, knots=4, amplitude=0.03, duration=3.0):
    """A short path through small random joint offsets around the standing pose."""
    rng = np.random.default_rng(seed)
    q0 = standing(pair)
    qs = [q0.copy() for _ in range(knots)]
    for q in qs[1:-1]:
        q[7:] += amplitude * rng.standard_normal(pair.robot.nq - 7)
    return kr.Path.from_samples(np.linspace(0, duration, knots), np.array(qs), robot=pair.robot)


class PinDynamics:
    """Pinocchio's view of one path point: inverse dynamics and contact-point Jacobians."""

    def __init__(self, pair, q, contacts):
        self.pair, self.q = pair, q
        self.qp = pair.to_pin_q(q)
        m, d = pair.model, pair.data
        pin.computeJointJacobians(m, d, self.qp)
        pin.updateFramePlacements(m, d)
        rows, points = [], []
        for c in contacts:
            fid = m.getFrameId(c.frame)
            placement = d.oMf[fid]
            jac = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
            for p in c.points:
                r = placement.rotation @ np.asarray(p)
                rows.append(jac[:3] - pin.skew(r) @ jac[3:])
                points.append(placement.translation + r)
        self.jc = np.vstack(rows) if rows else np.zeros((0, m.nv))  # (3k, nv)
        self.points = np.array(points)

    def rnea(self, v, a):
        return pin.rnea(self.pair.model, self.pair.data, self.qp, v, a).copy()

    def world_wrench(self, tau_base):
        """The base rows (base frame, at the base origin) as a world wrench at the origin."""
        rot = pin.Quaternion(self.q[6], self.q[3], self.q[4], self.q[5]).toRotationMatrix()
        f = rot @ tau_base[:3]
        n = rot @ tau_base[3:6] + np.cross(self.q[:3], f)
        return f, n


def zmp(f, n, z0=0.0):
    return np.array([-(n[1] - z0 * f[0]) / f[2], (n[0] + z0 * f[1]) / f[2]])


def grid_state(path, s):
    q, qs, qss = (
        path.eval(np.array([s]), order=0)[0],
        path.eval(np.array([s]), order=1)[0],
        path.eval(np.array([s]), order=2)[0],
    )
    return q, qs, qss


SQUARE = [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]
EDGES = [((1, 0), 0.2), ((0, 1), 0.2), ((-1, 0), 0.2), ((0, -1), 0.2)]


def point_mass_wrench(pair, q, v, a):
    """Σ m_i (r̈_i − g), Σ m_i r_i × (r̈_i − g) over link centres of mass, from Pinocchio's
    forward kinematics (the paper's ZMP model)."""
    m, d = pair.model, pair.data
    qp = pair.to_pin_q(q)
    pin.forwardKinematics(m, d, qp, v, a)
    g = m.gravity.linear
    f, n = np.zeros(3), np.zeros(3)
    for i in range(1, m.njoints):
        inertia = m.inertias[i]
        if inertia.mass == 0:
            continue
        c = inertia.lever
        vi, ai, om = d.v[i], d.a[i], d.oMi[i]
        vc = vi.linear + np.cross(vi.angular, c)
        ac = ai.linear + np.cross(ai.angular, c) + np.cross(vi.angular, vc)
        r = om.act(c)
        alpha = inertia.mass * (om.rotation @ ac - g)
        f += alpha
        n += np.cross(r, alpha)
    return f, n


@pytest.mark.parametrize("name", HUMANOIDS)
@pytest.mark.parametrize("mode", ["exact", "paper"])
def test_zmp_rows_equal_the_zmp_of_the_dynamics(pairs, name, mode):
    pair = pairs(name)
    path = sway_path(pair, seed=1)
    retimer = kr.Retimer(path, 10)
    retimer.zmp(pair.robot, [(0.0, 3.0, SQUARE)], mode=mode)
    table = retimer.row_table()
    edges = [
        k
        for k, label in enumerate(table.labels)
        if "polygon edge" in label and "after" not in label
    ][:4]
    rng = np.random.default_rng(2)
    for i, s in enumerate(retimer.grid):
        q, qs, qss = grid_state(path, s)
        for _ in range(5):
            u, x = rng.uniform(-2, 2), rng.uniform(0, 4)
            v, a = np.sqrt(x) * qs, u * qs + x * qss
            if mode == "exact":
                f, n = PinDynamics(pair, q, []).world_wrench(
                    pin.rnea(pair.model, pair.data, pair.to_pin_q(q), v, a)
                )
            else:
                f, n = point_mass_wrench(pair, q, v, a)
            p = zmp(f, n)
            rows = table.a[i, edges] * u + table.b[i, edges] * x + table.c[i, edges]
            expected = sorted(f[2] * (np.dot(nrm, p) - d) for nrm, d in EDGES)
            scale = abs(f[2]) * 0.2
            assert np.max(np.abs(np.sort(rows) - expected)) <= 1e-9 * scale, (rows, expected)


@pytest.mark.parametrize("name", HUMANOIDS)
@pytest.mark.parametrize("samples", ["paper", "extended"])
def test_paper_force_model_carries_the_motion_and_gives_the_rows(pairs, name, samples):
    pair = pairs(name)
    contacts = feet(name)
    path = sway_path(pair, seed=3)
    retimer = kr.Retimer(path, 8)
    tau_max = pair.robot.effort_limit
    stats = retimer.contact_stability(
        pair.robot,
        kr.ContactSchedule([(0.0, 3.0, contacts)]),
        tau_max,
        mode="paper",
        samples=samples,
    )
    assert stats.sampled_points == 0
    table = retimer.row_table()
    labels = table.labels
    rng = np.random.default_rng(4)
    weight = pair.robot.total_mass * 9.81
    limited = [j for j in range(6, pair.robot.nv) if np.isfinite(tau_max[j])]
    for i, s in enumerate(retimer.grid):
        q, qs, qss = grid_state(path, s)
        model = kr.force_model(pair.robot, contacts, q, qs, qss, samples=samples)
        assert model is not None
        f1, f0, fm = (np.asarray(f).ravel() for f in model)
        dyn = PinDynamics(pair, q, contacts)
        for _ in range(5):
            u, x = rng.uniform(-3, 3), rng.uniform(0, 5)
            f = x * f1 + (1 - x) * f0 + u * fm
            tau = dyn.rnea(np.sqrt(x) * qs, u * qs + x * qss)
            # Base equations: J_Cuᵀ f = ID_u for every (s̈, ṡ²).
            assert np.max(np.abs(dyn.jc[:, :6].T @ f - tau[:6])) <= 1e-9 * weight
            # Friction rows are T f − t of this force model, row by row.
            for p in range(8):
                fx, fy, fz = f[3 * p : 3 * p + 3]
                expected = [
                    fx + fy - 0.8 * fz,
                    fx - fy - 0.8 * fz,
                    -fx + fy - 0.8 * fz,
                    -fx - fy - 0.8 * fz,
                    -fz + 10.0,
                ]
                contact, corner = contacts[p // 4], p % 4
                for k, value in enumerate(expected):
                    what = [
                        "friction (+x+y)",
                        "friction (+x−y)",
                        "friction (−x+y)",
                        "friction (−x−y)",
                        "f_min",
                    ][k]
                    col = labels.index(f"{what}[{contact.frame} point {corner}]")
                    row = table.a[i, col] * u + table.b[i, col] * x + table.c[i, col]
                    assert abs(row - value) <= 1e-9 * weight
            # Torque rows: ±(ID_a − J_Caᵀ f) − τ_max.
            actuated = tau - dyn.jc.T @ f
            names = pair.robot.joint_names
            for j in limited[:6]:
                col = labels.index(f"torque[{names[j - 5]}] (upper)")
                row = table.a[i, col] * u + table.b[i, col] * x + table.c[i, col]
                assert abs(row - (actuated[j] - tau_max[j])) <= 1e-9 * max(1.0, abs(tau_max[j]))


def friction_rows(contacts, k):
    """The rows `T f ≤ t` of friction and f_min at every point: (±t1 ± t2 − μ n) · f ≤ 0 and
    −n · f ≤ −f_min."""
    rows, rhs, p = [], [], 0
    for c in contacts:
        t1, t2, n = tangents(c.normal).T
        for _ in range(len(c.points)):
            for face in (t1 + t2, t1 - t2, -t1 + t2, -t1 - t2, None):
                row = np.zeros(3 * k)
                row[3 * p : 3 * p + 3] = -n if face is None else face - c.mu * n
                rows.append(row)
                rhs.append(-c.f_min if face is None else 0.0)
            p += 1
    return np.array(rows), np.array(rhs)


def highs_least_norm(dyn, w, contacts, pairs):
    """HiGHS's QP solver: the least-norm force f with J_Cuᵀ f = w and T (c + σ f) ≤ t − δ for
    each (c, σ) of `pairs`, δ = 1e-9 times the largest component of the least-norm solution
    f_p of J_Cuᵀ f = w (the margin of `crates/contact/src/paper.rs`). The equations are
    eliminated here (f = f_p + N z, N an orthonormal nullspace basis by scipy's SVD), so
    HiGHS minimizes ‖z‖² under the inequalities alone."""
    highspy = require("highspy")
    null_space = require("scipy.linalg").null_space
    k = dyn.jc.shape[0] // 3
    t_rows, t = friction_rows(contacts, k)
    aeq = dyn.jc[:, :6].T
    fp = np.linalg.lstsq(aeq, w, rcond=None)[0]
    basis = null_space(aeq)
    delta = 1e-9 * np.abs(fp).max()
    a = np.vstack([sigma * t_rows @ basis for _, sigma in pairs])
    upper = np.concatenate([t - delta - t_rows @ (c + sigma * fp) for c, sigma in pairs])
    rows, n = a.shape
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = n, rows
    lp.col_cost_, lp.col_lower_ = np.zeros(n), np.full(n, -np.inf)
    lp.col_upper_ = np.full(n, np.inf)
    lp.row_lower_, lp.row_upper_ = np.full(rows, -np.inf), upper
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = np.arange(0, n * rows + 1, rows, dtype=np.int32)
    lp.a_matrix_.index_ = np.tile(np.arange(rows, dtype=np.int32), n)
    lp.a_matrix_.value_ = a.T.ravel()
    h.passModel(lp)
    hessian = highspy.HighsHessian()
    hessian.dim_, hessian.format_ = n, highspy.HessianFormat.kTriangular
    hessian.start_ = np.arange(n + 1, dtype=np.int32)
    hessian.index_ = np.arange(n, dtype=np.int32)
    hessian.value_ = np.ones(n)
    h.passHessian(hessian)
    h.run()
    assert h.getModelStatus() == highspy.HighsModelStatus.kOptimal
    return fp + basis @ np.array(h.getSolution().col_value)


@pytest.mark.parametrize("samples", ["paper", "extended"])
def test_paper_force_model_is_the_least_norm_force_by_highs(pairs, samples):
    """The demo's kino4 stepping reference under P2's contacts: at 80 points, each force of the
    model is HiGHS's least-norm QP solution for its sample points (Pinocchio's dynamics), to
    1e-12 of the robot's weight (2e-15 seen; Clarabel's interior point, used before, was
    3e-10 off). At least 20 of the 240 bind friction or f_min, so the QP is exercised."""
    from kinoretime import experiment

    pair = pairs("kino4")
    ref = experiment.reference(experiment.kino4())
    params = experiment.PARAMETER_SETS["P2"]
    by_frame = {c.frame: c for c in ref.contacts(params["mu"], params["f_min"])}
    phases = ref.schedule(params["mu"], params["f_min"]).phases
    weight = pair.robot.total_mass * 9.81
    worst, binding = 0.0, 0
    for s in np.linspace(0.0, ref.duration, 81)[:-1] + 0.3:
        frames = next(names for s0, s1, names in phases if s0 <= s < s1)
        contacts = [by_frame[f] for f in frames]
        q, qs, qss = grid_state(ref.path, s)
        model = kr.force_model(pair.robot, contacts, q, qs, qss, samples=samples)
        f1, f0, fm = (np.asarray(f).ravel() for f in model)
        dyn = PinDynamics(pair, q, contacts)

        def wrench(u, x):
            return dyn.rnea(np.sqrt(x) * qs, u * qs + x * qss)[:6]

        zero = np.zeros_like(f1)
        if samples == "paper":
            solves = [
                (f1, wrench(0, 1), [(zero, 1.0)]),
                (2 * f1 - f0, wrench(0, 2), [(zero, 1.0)]),
                (f1 + fm, wrench(1, 1), [(zero, 1.0)]),
            ]
        else:
            a_wrench = wrench(1, 0) - wrench(0, 0)
            solves = [
                (f1, wrench(0, 1), [(zero, 1.0)]),
                (f0, wrench(0, 0), [(zero, 1.0), (2 * f1, -1.0)]),
                (fm, a_wrench, [(f1, 1.0), (f1, -1.0)]),
            ]
        for ours, w, constraints in solves:
            theirs = highs_least_norm(dyn, w, contacts, constraints)
            alone = np.linalg.lstsq(dyn.jc[:, :6].T, w, rcond=None)[0]
            binding += np.abs(theirs - alone).max() > 1e-6 * weight
            worst = max(worst, np.abs(ours - theirs).max())
    assert worst <= 1e-12 * weight, worst
    assert binding >= 20, binding


def tangents(normal):
    """The friction axes of a contact of world normal `normal`, by the documented rule
    (`Contact.axes`), computed here on their own: identity for z, else t1 = ŷ × n normalized
    (n × x̂ within 26° of ±ŷ), t2 = n × t1."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    if np.array_equal(n, [0.0, 0.0, 1.0]):
        return np.eye(3)
    t1 = np.cross([0.0, 1.0, 0.0], n) if abs(n[1]) < 0.9 else np.cross(n, [1.0, 0.0, 0.0])
    t1 /= np.linalg.norm(t1)
    return np.c_[t1, np.cross(n, t1), n]


def force_feasible(dyn, tau, contacts, tau_max):
    """HiGHS: a force with J_Cuᵀ f = ID_u, each point in its own surface's pyramid
    (±t1 ± t2 − μ n) · f ≤ 0, n · f ≥ f_min, and |ID_a − J_Caᵀ f| ≤ τ_max."""
    k = dyn.jc.shape[0] // 3
    rows, rhs = friction_rows(contacts, k)
    limited = np.isfinite(tau_max)
    limited[:6] = False
    jca = dyn.jc.T[limited]
    res = linprog(
        np.zeros(3 * k),
        A_ub=np.vstack([rows, -jca, jca]),
        b_ub=np.concatenate(
            [rhs, tau_max[limited] - tau[limited], tau_max[limited] + tau[limited]]
        ),
        A_eq=dyn.jc[:, :6].T,
        b_eq=tau[:6],
        bounds=(None, None),
        method="highs",
    )
    return res.status == 0


def check_polygon(pair, contacts, path, tau_max, points, rng, beyond):
    """At each path parameter of `points`: every vertex and ten random interior points of the
    exact polygon have a force by HiGHS (`force_feasible`, Pinocchio's dynamics); the middle of
    every edge moved `beyond` of the extent outwards has none (where `ṡ² ≥ 0`)."""
    for s in points:
        q, qs, qss = grid_state(path, s)
        vertices = np.array(kr.admissible_polygon(pair.robot, contacts, tau_max, q, qs, qss))
        assert len(vertices) >= 3
        dyn = PinDynamics(pair, q, contacts)

        def feasible(u, x):
            v, a = np.sqrt(max(x, 0.0)) * qs, u * qs + x * qss
            return force_feasible(dyn, dyn.rnea(v, a), contacts, tau_max)

        extent = np.max(np.abs(vertices))
        for v in vertices:
            # Vertices are feasible up to HiGHS' tolerance (the simplex tightens by ~1e-12).
            assert feasible(*v), (s, v)
        for _ in range(10):
            assert feasible(*(rng.dirichlet(np.ones(len(vertices))) @ vertices))
        for k in range(len(vertices)):
            p, r = vertices[k], vertices[(k + 1) % len(vertices)]
            edge = r - p
            normal = np.array([edge[1], -edge[0]]) / np.linalg.norm(edge)
            outside = 0.5 * (p + r) + beyond * extent * normal
            if outside[1] >= 0:  # below ṡ² = 0: not a state
                assert not feasible(*outside), (s, k, outside)


@pytest.mark.parametrize("name", HUMANOIDS)
def test_exact_polygon_is_feasible_inside_and_infeasible_outside(pairs, name):
    pair = pairs(name)
    contacts = feet(name)
    path = sway_path(pair, seed=5)
    tau_max = pair.robot.effort_limit * 0.5
    rng = np.random.default_rng(6)
    check_polygon(pair, contacts, path, tau_max, [0.4, 1.5, 2.6], rng, beyond=1e-4)


@pytest.mark.parametrize("name", HUMANOIDS)
def test_retimed_motion_verifies_and_exact_is_not_slower(pairs, name):
    """Feasible by construction: the retimed motion passes the exact force check at every grid
    point. The exact contact rows are never slower than the paper's (same ZMP model): the
    exact ZMP, with angular momentum, may bind where the point-mass ZMP does not."""
    pair = pairs(name)
    contacts = feet(name)
    schedule = kr.ContactSchedule([(0.0, 3.0, contacts)])
    path = sway_path(pair, seed=7)
    tau_max = pair.robot.effort_limit * 0.5
    durations = {}
    for contact_mode, zmp_mode in [
        ("paper", None),
        ("exact", None),
        ("paper", "paper"),
        ("exact", "paper"),
        ("exact", "exact"),
    ]:
        retimer = kr.Retimer(path, 200)
        retimer.contact_stability(pair.robot, schedule, tau_max, mode=contact_mode)
        if zmp_mode:
            retimer.zmp_disc(pair.robot, 0.03, mode=zmp_mode)
        retimer.joint_velocity_limits(pair.robot.velocity_limit)
        result = retimer.solve()
        durations[contact_mode, zmp_mode] = result.duration
        report = result.verify_contacts(pair.robot, schedule, tau_max, dt=0.01, disc_radius=0.03)
        assert report.grid_margin >= -1e-6, (contact_mode, report)
        assert report.torque_ratio <= 1 + 1e-6, report
        if zmp_mode == "exact":
            assert report.grid_zmp_margin >= -1e-9, report
    assert durations["exact", None] <= durations["paper", None] * (1 + 1e-9), durations
    assert durations["exact", "paper"] <= durations["paper", "paper"] * (1 + 1e-9), durations


def highs_least_ratio(dyn, tau, contacts, tau_max, slack):
    """HiGHS: the least `r` with a force f such that J_Cuᵀ f = ID_u, friction and f_min hold up
    to `slack` (N) and |ID_a − J_Caᵀ f| ≤ r τ_max (the torque ratio of `verify_contacts`)."""
    k = dyn.jc.shape[0] // 3
    rows, rhs = friction_rows(contacts, k)
    limited = np.isfinite(tau_max)
    limited[:6] = False
    jca, limit = dyn.jc.T[limited], tau_max[limited][:, None]
    res = linprog(
        np.r_[np.zeros(3 * k), 1.0],
        A_ub=np.block([[rows, np.zeros((len(rows), 1))], [-jca, -limit], [jca, -limit]]),
        b_ub=np.concatenate([rhs + slack, -tau[limited], tau[limited]]),
        A_eq=np.c_[dyn.jc[:, :6].T, np.zeros(6)],
        b_eq=tau[:6],
        bounds=[(None, None)] * (3 * k) + [(0, None)],
        method="highs",
    )
    assert res.status == 0, res.message
    return res.fun


def test_verified_torque_ratio_is_the_worst_over_every_state_by_highs(pairs):
    """The report's torque ratio is the worst over the samples and every grid point (with the
    s̈ of both adjacent segments), each state's by HiGHS on Pinocchio's dynamics: grid points
    whose ratio cannot reach the samples' worst skip their LP, and none of them is missed."""
    pair = pairs("g1")
    contacts = feet("g1")
    schedule = kr.ContactSchedule([(0.0, 3.0, contacts)])
    path = sway_path(pair, seed=5)
    tau_max = pair.robot.effort_limit * 0.7
    retimer = kr.Retimer(path, 60)
    retimer.contact_stability(pair.robot, schedule, tau_max)
    result = retimer.solve()
    report = result.verify_contacts(pair.robot, schedule, tau_max, dt=0.02)
    assert report.grid_margin >= -1e-9, report
    weight = sum(i.mass for i in pair.model.inertias) * np.linalg.norm(pair.model.gravity.linear)
    grid, sd = result.grid, result.sd
    states = []
    for i, s in enumerate(grid):
        q, qs, qss = grid_state(path, s)
        for sdd in ([result.sdd_end[i - 1]] if i > 0 else []) + (
            [result.sdd_start[i]] if i < len(grid) - 1 else []
        ):
            states.append((s, q, sd[i] * qs, sdd * qs + sd[i] ** 2 * qss, 1e-9 * weight))
    _, qt, vt, at = result.sample(0.02)
    series = report.series
    for j in range(len(qt)):
        # Friction relaxed by the margin's violation, and 1e-9 of the weight more (as ours).
        slack = (max(0.0, -series.margin[j]) + 1e-9) * weight
        states.append((series.s[j], qt[j], vt[j], at[j], slack))
    ratios = []
    for _, q, v, a, slack in states:
        dyn = PinDynamics(pair, q, contacts)
        ratios.append(highs_least_ratio(dyn, dyn.rnea(v, a), contacts, tau_max, slack))
    ratios = np.array(ratios)
    grid_ratios, timed = ratios[: -len(qt)], ratios[-len(qt) :]
    np.testing.assert_allclose(series.torque_ratio, timed, rtol=1e-8)
    assert report.torque_ratio == pytest.approx(ratios.max(), rel=1e-8), report
    at = [r for (s, *_), r in zip(states, ratios) if s == report.torque_ratio_s]
    assert max(at) == pytest.approx(ratios.max(), rel=1e-8), (report, at)
    # The grid points' worst lies above the samples' (else no grid LP would be needed).
    assert grid_ratios.max() > timed.max(), (grid_ratios.max(), timed.max())


def test_support_switch_rows_hold_on_both_sides(pairs):
    pair = pairs("g1")
    soft = feet("g1", mu=0.8, f_min=10.0)
    strict = feet("g1", mu=0.5, f_min=20.0)
    schedule = kr.ContactSchedule([(0.0, 1.5, soft), (1.5, 3.0, strict)])
    assert schedule.switches == [1.5]
    path = sway_path(pair, seed=8)
    retimer = kr.Retimer(path, 20)
    retimer.contact_stability(pair.robot, schedule, pair.robot.effort_limit, mode="paper")
    table = retimer.row_table()
    after = np.array(["after the switch" in label for label in table.labels])
    trivial = (table.a == 0) & (table.b == 0) & (table.c == -1)
    at_switch = int(np.argmin(np.abs(retimer.grid - 1.5)))
    for i in range(len(retimer.grid)):
        assert trivial[i, after].all() == (i != at_switch), i
    result = retimer.solve()
    # The motion passes the switch at the switch: its state there, with the s̈ of the segment
    # before and of the one after, satisfies both phases' rows.
    i = at_switch
    for u in (result.sdd_end[i - 1], result.sdd_start[i]):
        values = table.a[i] * u + table.b[i] * result.sd[i] ** 2 + table.c[i]
        for block in (after, ~after):
            assert values[block].max() <= 1e-9 * np.abs(table.c[i][block]).max(), values


def test_bad_contact_input_is_reported(pairs):
    pair = pairs("g1")
    path = sway_path(pair, seed=9)
    retimer = kr.Retimer(path, 20)
    with pytest.raises(KeyError, match="unknown frame 'nope'"):
        retimer.contact_stability(
            pair.robot,
            kr.ContactSchedule([(0, 3, [kr.Contact("nope", [[0, 0, 0]])])]),
            pair.robot.effort_limit,
        )
    with pytest.raises(ValueError, match="covers"):
        retimer.contact_stability(
            pair.robot, kr.ContactSchedule([(0, 2, feet("g1"))]), pair.robot.effort_limit
        )
    with pytest.raises(ValueError, match="contiguous"):
        kr.ContactSchedule([(0, 1, feet("g1")), (1.5, 3, feet("g1"))])
    with pytest.raises(
        ValueError, match="phase 0 has two contacts on frame 'left_ankle_roll_link'"
    ):
        kr.ContactSchedule([(0, 3, feet("g1") + feet("g1")[:1])])
    with pytest.raises(ValueError, match="mu > 0"):
        kr.Contact("left_ankle_roll_link", [[0, 0, 0]], mu=-1)
    with pytest.raises(ValueError, match="tau_max"):
        retimer.contact_stability(pair.robot, kr.ContactSchedule([(0, 3, feet("g1"))]), np.ones(3))
    whole = kr.ContactSchedule([(0, 3, feet("g1"))])
    with pytest.raises(ValueError, match="expected a count \\(an integer ≥ 0\\), got -1"):
        retimer.contact_stability(pair.robot, whole, pair.robot.effort_limit, threads=-1)
    with pytest.raises(ValueError, match="expected a count"):
        retimer.zmp_disc(pair.robot, radius=0.05, edges=-3)
    heavy = kr.ContactSchedule([(0, 3, feet("g1", f_min=1e4))])
    for mode in ["exact", "paper"]:
        with pytest.raises(kr.InfeasibleError) as err:
            kr.Retimer(path, 20).contact_stability(
                pair.robot, heavy, pair.robot.effort_limit, mode=mode
            )
        assert err.value.s == 0.0 and err.value.index == 0
        assert "left_ankle_roll_link" in err.value.constraint
    # Points that cannot carry the base's moments (two of a sole's corners) from s = 1.5 on:
    # infeasible there in both modes, and at one state; the verification finds no force.
    left = feet("g1")[0]
    edge = kr.Contact(left.frame, left.points[:2], mu=left.mu, f_min=left.f_min)
    heel = kr.ContactSchedule([(0, 1.5, feet("g1")), (1.5, 3, [edge])])
    for mode in ["exact", "paper"]:
        with pytest.raises(kr.InfeasibleError, match="2 contact points cannot carry") as err:
            kr.Retimer(path, 20).contact_stability(
                pair.robot, heel, pair.robot.effort_limit, mode=mode
            )
        assert err.value.s == 1.5 and err.value.index == 10
        assert err.value.constraint == "contact stability on left_ankle_roll_link"
    q, qs, qss = (path.eval(2.0, order) for order in range(3))
    with pytest.raises(kr.InfeasibleError, match="cannot carry the base's moments"):
        kr.admissible_polygon(pair.robot, [edge], pair.robot.effort_limit, q, qs, qss)
    retimed = kr.Retimer(path, 20)
    retimed.contact_stability(pair.robot, whole, pair.robot.effort_limit)
    report = retimed.solve().verify_contacts(pair.robot, heel, pair.robot.effort_limit)
    assert report.margin == -np.inf and report.zmp_margin == -np.inf
    # A support switch that is not a grid point (1.5 on a grid of 0.4 steps).
    switching = kr.ContactSchedule([(0, 1.5, feet("g1")), (1.5, 3, feet("g1", mu=0.5))])
    off = kr.Retimer(path, np.linspace(0, 3, 8))
    off.contact_stability(pair.robot, switching, pair.robot.effort_limit, mode="paper")
    with pytest.raises(ValueError, match="switches at s = 1.5, which is not a grid point"):
        off.solve()


def test_contact_results_are_arrays(pairs):
    pair = pairs("g1")
    contacts = feet("g1")
    assert contacts[0].points.shape == (4, 3) and contacts[0].points.dtype == np.float64
    q, qs, qss = grid_state(sway_path(pair, seed=13), 1.0)
    vertices = kr.admissible_polygon(pair.robot, contacts, pair.robot.effort_limit, q, qs, qss)
    assert vertices.ndim == 2 and vertices.shape[1] == 2
    f1, f0, fm = kr.force_model(pair.robot, contacts, q, qs, qss)
    assert f1.shape == f0.shape == fm.shape == (8, 3)


@pytest.mark.parametrize("name", HUMANOIDS)
def test_zmp_in_the_support_polygon(pairs, name):
    """ZMP rows against the support polygon of the active contacts: the retimed motion's exact
    ZMP stays inside the soles' hull at every grid point (verify_contacts' default polygon)."""
    pair = pairs(name)
    contacts = feet(name, f_min=0.0)
    schedule = kr.ContactSchedule([(0.0, 3.0, contacts)])
    path = sway_path(pair, seed=11)
    retimer = kr.Retimer(path, 100)
    retimer.zmp_support(pair.robot, schedule)
    retimer.joint_velocity_limits(pair.robot.velocity_limit)
    labels = retimer.row_table().labels
    assert sum("polygon edge" in label and "after" not in label for label in labels) == 8
    result = retimer.solve()
    report = result.verify_contacts(pair.robot, schedule, np.full(pair.robot.nv, np.inf))
    assert report.grid_zmp_margin >= -1e-9, report


@pytest.mark.parametrize("mode", ["exact", "paper"])
def test_rows_and_retiming_do_not_depend_on_the_thread_count(pairs, mode):
    """Rows are built in parallel over grid points, and the verification's states in blocks:
    1, 2 and 4 threads give the same rows, the same retiming and the same verification
    report, bit for bit (the report's states span several blocks)."""
    pair = pairs("g1")
    schedule = kr.ContactSchedule([(0.0, 1.5, feet("g1")), (1.5, 3.0, feet("g1", mu=0.6))])
    path = sway_path(pair, seed=12)
    tables, durations, reports = [], [], []
    for threads in (1, 2, 4):
        retimer = kr.Retimer(path, np.unique(np.r_[np.linspace(0, 3, 61), 1.5]))
        stats = retimer.contact_stability(
            pair.robot, schedule, pair.robot.effort_limit, mode=mode, threads=threads
        )
        # 62 grid points (and in exact mode 61 middles): blocks of 64, a thread each at most.
        assert stats.threads == min(threads, 2 if mode == "exact" else 1)
        retimer.zmp_disc(pair.robot, radius=0.05)
        table = retimer.row_table()
        tables.append(np.stack([table.a, table.b, table.c]))
        result = retimer.solve()
        durations.append((result.duration, result.sd.copy()))
        report = result.verify_contacts(
            pair.robot, schedule, pair.robot.effort_limit, dt=0.002, threads=threads
        )
        assert report.samples > 3 * 64
        reports.append(report)
    for table, (duration, sd) in zip(tables[1:], durations[1:]):
        np.testing.assert_array_equal(table, tables[0])
        assert duration == durations[0][0]
        np.testing.assert_array_equal(sd, durations[0][1])
    for report in reports[1:]:
        assert report.as_dict() == reports[0].as_dict()
        for name in ("margin", "torque_ratio", "zmp_margin"):
            np.testing.assert_array_equal(
                getattr(report.series, name), getattr(reports[0].series, name)
            )


def g1_on_surfaces(slope_deg=10.0, mu=0.8, hand_f_min=20.0):
    """G1's soles, the right one on a slope of `slope_deg` (normal tilted about y), and its left
    hand on a wall on its left (normal −y, toward the robot) pressing with `hand_f_min`."""
    frames, corners = FEET["g1"]
    a = np.radians(slope_deg)
    return [
        kr.Contact(frames[0], corners, mu=mu, f_min=10.0),
        kr.Contact(frames[1], corners, mu=mu, f_min=10.0, normal=[np.sin(a), 0.0, np.cos(a)]),
        kr.Contact(
            "left_rubber_hand", [[0.0, 0.0, 0.0]], mu=mu, f_min=hand_f_min, normal=[0.0, -1.0, 0.0]
        ),
    ]


def test_contact_axes_follow_the_documented_rule():
    for normal in ([0, 0, 1], [1, 0, 0], [0, -1, 0], [0.2, 0.95, 0.1], [0.3, -0.2, 0.9]):
        c = kr.Contact("f", [[0, 0, 0]], normal=normal)
        axes = c.axes
        assert np.allclose(axes, tangents(normal), atol=1e-15), normal
        assert np.abs(axes.T @ axes - np.eye(3)).max() <= 1e-15
        assert abs(np.linalg.det(axes) - 1) <= 1e-15
        assert np.allclose(c.normal, np.asarray(normal) / np.linalg.norm(normal), atol=1e-16)
    assert np.array_equal(kr.Contact("f", [[0, 0, 0]]).axes, np.eye(3))
    for bad in ([0, 0, 0], [np.nan, 0, 1], [np.inf, 0, 0]):
        with pytest.raises(ValueError, match="normal"):
            kr.Contact("f", [[0, 0, 0]], normal=bad)
    # Any finite nonzero length is normalised, even where its square overflows or underflows.
    for normal, unit in (([1e308, 1e308, 0], [0.5**0.5, 0.5**0.5, 0]), ([0, 0, 1e-300], [0, 0, 1])):
        c = kr.Contact("f", [[0, 0, 0]], normal=normal)
        assert np.abs(c.normal - unit).max() <= 1e-15, normal
    assert np.array_equal(kr.Contact("f", [[0, 0, 0]], normal=[0, 0, 1e-300]).axes, np.eye(3))


def test_exact_polygon_on_non_coplanar_contacts_agrees_with_highs(pairs):
    """Feet on the floor and on a 10° slope, a hand on a wall: every vertex and interior point
    of the exact polygon has a force by HiGHS (Pinocchio's dynamics, the pyramids built here),
    and points 1e-4 of the extent outside every edge have none."""
    pair = pairs("g1")
    contacts = g1_on_surfaces()
    path = sway_path(pair, seed=8)
    tau_max = pair.robot.effort_limit.copy()
    rng = np.random.default_rng(9)
    check_polygon(pair, contacts, path, tau_max, [0.5, 1.7, 2.4], rng, beyond=1e-4)


def test_a_hand_on_a_wall_carries_load_and_a_slope_needs_friction(pairs):
    pair = pairs("g1")
    r = pair.robot
    q = standing(pair)
    path = kr.Path.from_samples(np.array([0.0, 1.0]), np.array([q, q]), robot=r)
    qs, qss = np.zeros(r.nv), np.zeros(r.nv)
    contacts = g1_on_surfaces(hand_f_min=20.0)
    schedule = kr.ContactSchedule([(0.0, 1.0, contacts)])
    forces = kr.ContactForces(r, schedule, r.effort_limit)
    tau, f, margin = forces.solve(q, qs, qss, 0.5)
    # The hand pushes on the wall along its (horizontal) normal with at least f_min.
    hand = f[-1]
    assert margin >= 0 and -hand[1] >= 20.0 - 1e-9, (hand, margin)
    # At rest on a 10° slope the sole needs μ ≥ tan 10° ≈ 0.176: with both soles on it.
    frames, corners = FEET["g1"]
    a = np.radians(10.0)
    slope = [np.sin(a), 0.0, np.cos(a)]
    for mu, holds in ((0.15, False), (0.2, True)):
        both = [kr.Contact(fr, corners, mu=mu, f_min=0.0, normal=slope) for fr in frames]
        retimer = kr.Retimer(path, 10)
        if holds:
            retimer.contact_stability(r, kr.ContactSchedule([(0.0, 1.0, both)]), r.effort_limit)
            assert retimer.row_table().c.max() <= 1e-9
        else:
            with pytest.raises(kr.InfeasibleError, match="contact stability") as err:
                retimer.contact_stability(r, kr.ContactSchedule([(0.0, 1.0, both)]), r.effort_limit)
            assert err.value.s == 0.0


def test_zmp_needs_every_contact_on_the_floor(pairs):
    pair = pairs("g1")
    r = pair.robot
    q = standing(pair)
    path = kr.Path.from_samples(np.array([0.0, 1.0]), np.array([q, q]), robot=r)
    schedule = kr.ContactSchedule([(0.0, 1.0, g1_on_surfaces())])
    retimer = kr.Retimer(path, 10)
    with pytest.raises(ValueError, match="on the floor.*left_rubber_hand|right_ankle"):
        retimer.zmp_support(r, schedule)
    retimer.contact_stability(r, schedule, r.effort_limit)
    result = retimer.solve(sd_start=0.0, sd_end=0.0)
    report = result.verify_contacts(r, schedule, r.effort_limit, dt=0.1)
    assert report.grid_margin >= -1e-6 and np.isnan(report.zmp_margin)
    with pytest.raises(ValueError, match="on the floor"):
        result.verify_contacts(r, schedule, r.effort_limit, dt=0.1, disc_radius=0.05)


def test_a_copied_retimer_keeps_its_rows_and_changes_alone(pairs):
    """`Retimer.copy` carries the contact and ZMP rows: the copy with a window solves as the
    problem built afresh with it, and the original keeps its own solution."""
    pair = pairs("g1")
    schedule = kr.ContactSchedule([(0.0, 3.0, feet("g1"))])
    path = sway_path(pair, seed=13)

    def built():
        retimer = kr.Retimer(path, 120)
        retimer.contact_stability(pair.robot, schedule, pair.robot.effort_limit, mode="exact")
        retimer.zmp_disc(pair.robot, radius=0.05)
        retimer.joint_velocity_limits(pair.robot.velocity_limit)
        return retimer

    original = built()
    plain = original.solve()
    copy = original.copy()
    np.testing.assert_array_equal(copy.row_table().c, original.row_table().c)
    copy.fix_velocity(1.0, 2.0, 0.5)
    fresh = built()
    fresh.fix_velocity(1.0, 2.0, 0.5)
    np.testing.assert_array_equal(copy.solve().sd, fresh.solve().sd)
    np.testing.assert_array_equal(original.solve().sd, plain.sd)
    assert copy.solve().duration > plain.duration
