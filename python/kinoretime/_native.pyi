"""Type stubs of kinoretime's Rust extension module."""

from os import PathLike
from typing import Any, Literal, Optional, Sequence, Tuple, Union, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

class KinoretimeError(Exception):
    """Base class of kinoretime's errors."""

class UrdfError(KinoretimeError):
    """A URDF could not be loaded; the message names the element."""

class Robot:
    """A robot model built from a URDF, immutable.

    Conventions (Pinocchio's): a free-flyer root has ``q = [x, y, z, qx, qy, qz, qw, joints...]``
    and ``v = [linear, angular]`` of the base in the base frame; joints are depth-first, children
    in byte order of joint names; a continuous joint is one angle. Spatial vectors are
    ``[linear; angular]``; world-frame quantities use gravity ``(0, 0, -9.81)``.

    Every query takes one state (``q`` of shape ``(nq,)``) or a batch with a leading axis
    (``(N, nq)``) and returns the result with the same leading axis, computed in Rust with the
    GIL released. Wrong shapes and non-finite values raise ``ValueError``; unknown frame names
    ``KeyError``.
    """

    @staticmethod
    def from_urdf(
        path: Union[str, PathLike[str]],
        floating_base: bool = False,
        mimic: Literal["independent", "error"] = "independent",
        allow_nonphysical_inertia: bool = False,
    ) -> Robot:
        """Loads a URDF file; ``floating_base`` attaches the root link through a free-flyer
        named ``root_joint``. Raises ``UrdfError`` naming the offending element."""
    @staticmethod
    def from_urdf_string(
        xml: str,
        floating_base: bool = False,
        mimic: Literal["independent", "error"] = "independent",
        allow_nonphysical_inertia: bool = False,
    ) -> Robot: ...
    @property
    def name(self) -> str: ...
    @property
    def nq(self) -> int: ...
    @property
    def nv(self) -> int: ...
    @property
    def is_floating(self) -> bool: ...
    @property
    def joint_names(self) -> list[str]:
        """Joints with degrees of freedom in ``v`` order (``root_joint`` first if floating)."""
    @property
    def joint_indices(self) -> list[Tuple[str, int, int]]:
        """``(name, first index in q, first index in v)`` for each joint."""
    @property
    def frame_names(self) -> list[str]:
        """One frame per URDF link."""
    @property
    def total_mass(self) -> float:
        """Mass of the moving bodies (kg); links fixed to the universe do not count."""
    @property
    def gravity_vector(self) -> FloatArray:
        """World gravity acceleration, ``(0, 0, -9.81)`` m/s²."""
    @property
    def lower_position_limit(self) -> FloatArray:
        """(nq,); ``-inf`` where unbounded."""
    @property
    def upper_position_limit(self) -> FloatArray: ...
    @property
    def velocity_limit(self) -> FloatArray:
        """(nv,) rad/s or m/s; ``inf`` where the URDF gives none (or 0)."""
    @property
    def effort_limit(self) -> FloatArray:
        """(nv,) N·m or N; ``inf`` where the URDF gives none (or 0) and on the free-flyer."""
    def neutral(self) -> FloatArray: ...
    def random_configuration(self, seed: int) -> FloatArray: ...
    def rnea(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> FloatArray:
        """Inverse dynamics ``M(q) a + C(q, v) v + g(q)``, shape (nv,) or (N, nv)."""
    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """Joint-space mass matrix, (nv, nv) or (N, nv, nv)."""
    def gravity(self, q: ArrayLike) -> FloatArray:
        """Generalised gravity ``g(q)``."""
    def nonlinear_effects(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        """``C(q, v) v + g(q)``."""
    @overload
    def com(self, q: ArrayLike) -> FloatArray: ...
    @overload
    def com(
        self, q: ArrayLike, v: Optional[ArrayLike] = None, a: Optional[ArrayLike] = None
    ) -> Union[FloatArray, Tuple[FloatArray, FloatArray, FloatArray]]:
        """Centre of mass (world, (3,)); with ``v`` or ``a``, ``(com, vcom, acom)``."""
    def com_jacobian(self, q: ArrayLike) -> FloatArray:
        """Centre-of-mass Jacobian (3, nv), world frame."""
    def frame_placement(self, q: ArrayLike, frame: str) -> FloatArray:
        """4 x 4 homogeneous placement of ``frame`` in the world."""
    def frame_jacobian(
        self, q: ArrayLike, frame: str, point: Optional[Sequence[float]] = None, local: bool = False
    ) -> FloatArray:
        """World-aligned (6, nv) Jacobian ``[linear; angular]`` at the frame origin; with
        ``point`` (in frame coordinates) the (3, nv) Jacobian of that point; ``local=True``
        for the frame's own axes."""
    def frame_velocity(self, q: ArrayLike, v: ArrayLike, frame: str) -> FloatArray:
        """(6,) world-aligned twist of the frame origin."""
    def frame_acceleration(
        self, q: ArrayLike, v: ArrayLike, a: ArrayLike, frame: str
    ) -> FloatArray:
        """(6,) world-aligned classical acceleration of the frame origin."""
    def base_wrench(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> FloatArray:
        """(6,) base rows of RNEA as a world ``[force; moment]`` at the world origin: the
        total contact wrench the motion needs. Floating-base robots only."""

class Path:
    """A path ``q(s)`` through waypoints with exact derivatives: a cubic spline in joint
    space, or for a floating-base robot the base rotation interpolated on SO(3) with ``q_s``,
    ``q_ss`` in the robot's velocity convention (base twist in the base frame)."""

    @staticmethod
    def cubic_spline(
        ss: ArrayLike,
        waypoints: ArrayLike,
        bc_type: Union[
            None, Literal["not-a-knot", "natural", "clamped"], Tuple[ArrayLike, ArrayLike]
        ] = None,
        robot: Optional[Robot] = None,
    ) -> Path:
        """The spline through ``(ss[i], waypoints[i])`` (``waypoints`` of shape ``(n, nq)``),
        equal to ``scipy.interpolate.CubicSpline`` with the same ``bc_type`` (default
        not-a-knot; a pair gives the end first derivatives) in joint space. Raises
        ``ValueError``."""
    @staticmethod
    def from_samples(t: ArrayLike, q: ArrayLike, robot: Optional[Robot] = None) -> Path:
        """The path of a time-sampled trajectory: ``s`` is the original time."""
    @property
    def nq(self) -> int: ...
    @property
    def dof(self) -> int:
        """Size of ``q_s`` (``nv``)."""
    @property
    def s_range(self) -> Tuple[float, float]: ...
    def eval(self, s: Union[float, ArrayLike], order: Literal[0, 1, 2, 3] = 0) -> FloatArray:
        """``q`` (order 0, ``nq`` values), ``q_s`` (1), ``q_ss`` (2) or ``q_sss`` (3, ``dof``
        values; at a knot the limit from above), for a float ``s`` or, with a leading axis, an
        array. A floating base's are the derivatives of its twist in the base frame."""

class InfeasibleError(KinoretimeError):
    """No timing satisfies the constraints."""

    s: float
    """Path parameter where it fails."""
    index: int
    """Grid index where it fails."""
    constraint: str
    """The row that cannot be satisfied, e.g. ``"velocity[q3]"``."""

class UnboundedError(KinoretimeError):
    """No constraint limits the speed somewhere on the path (add velocity or acceleration
    limits)."""

    s: float
    """Path parameter where ``ṡ`` reaches its cap."""
    index: int
    """Grid index there."""

class SolverError(KinoretimeError):
    """A solver stopped short of a solution (a numerical limit, not a property of the input:
    a finer or coarser grid, or other settings, may pass)."""

    s: float | None
    """Path parameter where it stopped, or None where it is not known."""

class StabilityStats:
    """What building contact-stability rows took."""

    seconds: float
    threads: int
    """The threads that computed the rows: at most the number asked for, one per 64 points at
    the most."""
    lps: int
    """Exact mode: LPs solved (one per polygon, plus the walk's re-solves)."""
    max_edges: int
    """Exact mode: the most polygon edges at one point."""
    lp_fallbacks: int
    """Exact mode: polygons the walk left to the refinement on numerical trouble (and the
    refinement's LPs solved again)."""
    qps: int
    """Paper mode: QPs solved."""
    qps_skipped: int
    """Paper mode: sample points whose least-norm force needed no QP."""
    sampled_points: int
    """Paper mode: points whose force model fell back to random samples."""
    qp_fallbacks: int
    """Paper mode: QPs the active-set solve left to Clarabel (its iteration cap)."""
    def as_dict(self) -> dict[str, float]:
        """The fields as a dict (for JSON)."""

class RowTable:
    """Every row on the grid as the solver sees them: ``a s̈ + b ṡ² + c ≤ 0``."""

    a: FloatArray
    """``(N + 1, m)``."""
    b: FloatArray
    """``(N + 1, m)``."""
    c: FloatArray
    """``(N + 1, m)``."""
    labels: list[str]
    """The ``m`` rows' names: the families that bound ``ṡ²`` alone (velocity limits) first,
    then the others in the order they were added."""

class ContactSeries:
    """Per sample time (grid points excluded), arrays of the same length."""

    t: FloatArray
    s: FloatArray
    margin: FloatArray
    torque_ratio: FloatArray
    zmp_x: FloatArray
    """Exact ZMP, world ``x`` (m)."""
    zmp_y: FloatArray
    zmp_margin: FloatArray
    """Distance (m) of the ZMP to the edge of its polygon, positive inside."""

class ContactReport:
    """The exact contact-force check of a retimed humanoid motion: each worst value over the
    samples and grid points, with the ``s`` where it occurs."""

    margin: float
    """Worst contact-force margin, ≥ 0 feasible: friction rows slack by ``margin`` times the
    weight and ``|τ| ≤ (1 − margin) τ_max``."""
    margin_s: float
    grid_margin: float
    """The same at the grid points only."""
    grid_margin_s: float
    torque_ratio: float
    """Worst least ``max_j |τ_j| / τ_max,j`` over the feasible forces."""
    torque_ratio_s: float
    zmp_margin: float
    """Worst distance (m) of the exact ZMP to the edge of its polygon, positive inside."""
    zmp_margin_s: float
    grid_zmp_margin: float
    samples: int
    """States checked."""
    series: ContactSeries
    def as_dict(self) -> dict[str, float]:
        """The scalar fields as a dict (for JSON; ``series`` left out)."""

class Retimer:
    """A time-optimal retiming problem on ``path`` with ``gridpoints`` uniform segments (an int)
    or an explicit increasing grid spanning the path."""

    def __init__(self, path: Path, gridpoints: Union[int, ArrayLike]) -> None: ...
    @property
    def grid(self) -> FloatArray: ...
    def joint_velocity_limits(self, vmax: ArrayLike) -> None:
        """``|q̇_j| ≤ vmax_j`` (one float for all joints or one per joint; ``inf`` for none)."""
    def joint_acceleration_limits(self, amax: ArrayLike) -> None:
        """``|q̈_j| ≤ amax_j``."""
    def joint_jerk_limits(self, jmax: ArrayLike) -> None:
        """``|q⃛_j| ≤ jmax_j`` (a float or one per joint; ``inf`` leaves a joint free, such as a
        floating base's six, which come first): ``solve`` becomes third order, ``s̈ = 0`` at
        both ends and continuous in between."""
    def path_jerk_limit(self, j: float) -> None:
        """``|s⃛| ≤ j`` (units of ``s`` per s³), for any constraint set: ``solve`` becomes
        third order."""
    def rows(self, a: ArrayLike, b: ArrayLike, c: ArrayLike, name: str) -> None:
        """User rows ``a s̈ + b ṡ² + c ≤ 0``, each of shape ``(N + 1, m)``."""
    def torque_limits(self, robot: Robot, tau_max: ArrayLike, threads: int = 0) -> None:
        """``|τ_j| ≤ tau_max_j`` for a fixed-base ``robot``; rows computed now, one recursion
        per grid point, in parallel (``threads=0``: one per core)."""
    def contact_stability(
        self,
        robot: Robot,
        schedule: ContactSchedule,
        tau_max: ArrayLike,
        mode: Literal["exact", "paper"] = "exact",
        samples: Literal["paper", "extended"] = "paper",
        threads: int = 0,
        midpoints: Optional[bool] = None,
    ) -> StabilityStats:
        """Underactuated torques with frictional contact forces along the schedule, for a
        floating-base ``robot``; ``tau_max`` of size nv (base entries ignored) or nv − 6.
        ``"exact"``: the admissible polygon per grid point; ``"paper"``: the paper's force model
        from minimum-norm QPs at ``samples``. Rows are computed now (parallel over grid points);
        returns timings and counts. Raises ``InfeasibleError`` naming ``s`` and the contacts."""
    def zmp(
        self,
        robot: Robot,
        polygons: Sequence[Tuple[float, float, ArrayLike]],
        mode: Literal["exact", "paper"] = "exact",
        floor_height: float = 0.0,
    ) -> None:
        """The ZMP in contiguous ``(s_start, s_end, vertices)`` polygons (world ``xy``)."""
    def zmp_disc(
        self,
        robot: Robot,
        radius: float,
        edges: int = 16,
        mode: Literal["exact", "paper"] = "exact",
        floor_height: float = 0.0,
    ) -> None:
        """The ZMP in the disc of ``radius`` around the reference centre of mass's ground
        projection (an inscribed regular polygon of ``edges`` sides)."""
    def zmp_support(
        self,
        robot: Robot,
        schedule: ContactSchedule,
        mode: Literal["exact", "paper"] = "exact",
        floor_height: float = 0.0,
    ) -> None:
        """The ZMP in the support polygon of the active contacts (both phases' at a switch)."""
    def copy(self) -> Retimer:
        """A copy of this problem (path, grid, every family with its rows, the windows), changed
        and solved on its own: one set of costly rows serves several variants."""
    def row_table(self) -> RowTable:
        """All rows as the solver sees them."""
    def fix_velocity(self, s_start: float, s_end: float, sd: float) -> None:
        """Forces ``ṡ = sd`` on ``[s_start, s_end]``."""
    def solve(
        self,
        sd_start: float = 0.0,
        sd_end: float = 0.0,
        method: Literal["mvc", "ra"] = "mvc",
        sdd: Literal["constant", "linear"] = "constant",
        hold_between: bool = False,
        optimal: bool = False,
    ) -> Retimed:
        """The time-optimal timing; raises ``InfeasibleError``. ``sdd``: constant ``s̈`` per
        segment (first order) or linear in ``s`` (second order in the duration; where its
        greedy pass stops inside the path after a steep top, the pass again under the constant
        scheme's optimum on each stop's approach); with a jerk limit set, ``s̈`` is continuous
        and linear in ``s`` per segment whatever ``sdd``.
        Both hold the joint limits, and exact mode's ZMP rows, at a path's knots inside
        segments. ``hold_between=True`` (constant ``s̈``) also holds the joint velocity,
        acceleration and torque limits and exact mode's contact stability and ZMP between grid
        points: checked at eighths of every segment and next to its ends and solved again with
        rows there (and the contact polygons at the knots) where one exceeds its limit by more
        than 8e-4 (the ZMP by 1e-5 m, the contact-force margin by 8e-4 of the weight), such a
        segment checked at twice as many points the next time; always so with a jerk limit.
        ``optimal=True`` (constant ``s̈``): where the greedy forward pass meets a steep top
        (``Retimed.steep``), the exact optimum of the discretisation instead, by a convex
        program on the grid's ``ṡ²`` (shorter, at the cost of the program: see
        ``docs/method.md`` §7; ``SolverError`` where the program fails). Without it, the
        program is solved only where the greedy profile stops inside the path (and the greedy
        profile stands where the program fails)."""

class Retimed:
    """A retimed motion."""

    @property
    def duration(self) -> float: ...
    @property
    def grid(self) -> FloatArray: ...
    @property
    def sd(self) -> FloatArray:
        """``ṡ`` at the grid points (N + 1)."""
    @property
    def sdd(self) -> FloatArray:
        """``s̈`` per segment (N): its mean, the value at the segment's middle."""
    @property
    def sdd_start(self) -> FloatArray:
        """``s̈`` at the start of each segment (N)."""
    @property
    def sdd_end(self) -> FloatArray:
        """``s̈`` at the end of each segment (N)."""
    @property
    def mvc(self) -> FloatArray:
        """The maximum velocity curve as ``ṡ`` at the grid points."""
    @property
    def t(self) -> FloatArray:
        """Time at each grid point."""
    @property
    def steep(self) -> bool:
        """Whether the greedy forward pass met a steep top, where the discretisation's
        optimum can be faster than it (found with ``solve(optimal=True)``, and by default
        where the greedy profile stops inside the path)."""
    @property
    def optimum(self) -> bool:
        """Whether the profile is that optimum, the cone program's, rather than the greedy
        pass's (second order, constant ``s̈``; ``False`` with a jerk limit)."""
    @property
    def switch_points(self) -> list[Tuple[float, float, str]]:
        """``(s, ṡ, kind)``, kind ``"tangent"``, ``"singular"`` or ``"discontinuous"``."""
    def state_at(self, t: Union[float, ArrayLike]) -> Tuple[FloatArray, FloatArray, FloatArray]:
        """``s(t)``: ``(s, ṡ, s̈)`` at the times ``t`` (clamped to ``[0, duration]``)."""
    def time_at(self, s: Union[float, ArrayLike]) -> FloatArray:
        """``t(s)``: when the retimed motion passes each ``s``."""
    @overload
    def sample(
        self, dt: float, qddd: Literal[False] = False
    ) -> Tuple[FloatArray, FloatArray, FloatArray, FloatArray]: ...
    @overload
    def sample(
        self, dt: float, qddd: Literal[True]
    ) -> Tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]: ...
    def sample(self, dt: float, qddd: bool = False) -> tuple:
        """``(t, q, qd, qdd)`` every ``dt`` and at the end, composed exactly with the path;
        with ``qddd=True`` also the joint jerks (a path with a third derivative)."""
    def verify(self, dt: float) -> dict[str, float]:
        """Worst ratio to its limit per constraint family (by name) over the sampled trajectory
        (for user rows: the worst row value, ≤ 0 when satisfied; with jerk limits also
        ``"jerk"``, the worst ``|q⃛_j| / jmax_j``, and ``"path jerk"``). Raises ``ValueError`` if
        families were added to the retimer after this solve."""
    def verify_contacts(
        self,
        robot: Robot,
        schedule: ContactSchedule,
        tau_max: ArrayLike,
        dt: float = 0.01,
        polygons: Optional[Sequence[Tuple[float, float, ArrayLike]]] = None,
        disc_radius: Optional[float] = None,
        disc_edges: int = 16,
        floor_height: float = 0.0,
        threads: int = 0,
    ) -> ContactReport:
        """The exact contact-force check at every sample and grid point, on ``threads``
        threads (0: one per core; the same report for any count)."""
    def feedforward(
        self,
        robot: Robot,
        schedule: Optional[ContactSchedule] = None,
        tau_max: Optional[ArrayLike] = None,
        dt: float = 0.001,
    ) -> FeedForward:
        """The samples every ``dt`` with the torques (and, floating base with ``schedule`` and
        ``tau_max``, the contact forces of the largest margin) that produce them."""

class ContactForces:
    """The feed-forward at single states, for controllers that recompute it every step."""

    def __init__(self, robot: Robot, schedule: ContactSchedule, tau_max: ArrayLike) -> None: ...
    def solve(
        self, q: ArrayLike, v: ArrayLike, a: ArrayLike, s: float
    ) -> Tuple[FloatArray, FloatArray, float]:
        """``(tau, forces, margin)`` at ``(q, v, a)`` on the path at ``s``: the contact forces
        of the largest margin (world, N, ``(k, 3)``) and the actuated torques they leave."""

class FeedForward:
    """The feed-forward of a retimed motion, one row per sample (``Retimed.feedforward``)."""

    t: FloatArray
    """Sample times (s), ``(n,)``."""
    s: FloatArray
    """Path parameter at each sample, ``(n,)``."""
    q: FloatArray
    """Configurations, ``(n, nq)``."""
    qd: FloatArray
    """Velocities, ``(n, nv)``."""
    qdd: FloatArray
    """Accelerations, ``(n, nv)``."""
    tau: FloatArray
    """Actuated joint torques (N·m or N): ``(n, nv - 6)`` floating base, ``(n, nv)`` fixed."""
    forces: Optional[FloatArray]
    """Floating base: the force on the robot at each contact point (world, N), ``(n, k, 3)``,
    zero at inactive points."""
    points: Optional[list[str]]
    """The ``k`` contact points' labels, ``frame[index]``."""
    residual: Optional[FloatArray]
    """Norm of the base equations' residual (N and N·m), ``(n,)``."""
    margin: Optional[FloatArray]
    """Contact-force margin of the forces, ``(n,)``: ≥ 0 feasible, negative where no force
    meets every row (the least violating forces are given)."""
    def as_dict(self) -> dict[str, Any]: ...

class Contact:
    """Contact points fixed on a robot frame (frame coordinates, m) with friction coefficient
    ``mu`` and minimum normal force ``f_min`` (N) per point, on a surface of world normal
    ``normal`` (toward the robot, normalised; ``None``: the floor's z)."""

    def __init__(
        self,
        frame: str,
        points: ArrayLike,
        mu: float = 0.8,
        f_min: float = 0.0,
        normal: Optional[Sequence[float]] = None,
    ) -> None: ...
    @property
    def normal(self) -> FloatArray:
        """The surface's world unit normal, ``(3,)``."""
    @property
    def axes(self) -> FloatArray:
        """``(3, 3)``, columns ``t1, t2, n`` (world) of the friction pyramid
        ``(±t1 ± t2 − μ n) · f ≤ 0``: the identity on the floor."""
    @property
    def frame(self) -> str: ...
    @property
    def points(self) -> FloatArray:
        """``(k, 3)``, frame coordinates (m)."""
    @property
    def mu(self) -> float: ...
    @property
    def f_min(self) -> float: ...

class ContactSchedule:
    """Contiguous phases ``(s_start, s_end, [Contact, ...])``, at most one contact per frame in
    a phase; support switches where the set changes."""

    def __init__(self, phases: Sequence[Tuple[float, float, Sequence[Contact]]]) -> None: ...
    @property
    def phases(self) -> list[Tuple[float, float, list[str]]]: ...
    @property
    def switches(self) -> list[float]: ...

def force_model(
    robot: Robot,
    contacts: Sequence[Contact],
    q: ArrayLike,
    qs: ArrayLike,
    qss: ArrayLike,
    samples: Literal["paper", "extended"] = "paper",
) -> Optional[Tuple[FloatArray, FloatArray, FloatArray]]:
    """The paper mode's force model ``(F1, F0, Fm)`` at one path point, each ``(k, 3)``; ``None``
    if no force meets friction and ``f_min``."""

def admissible_polygon(
    robot: Robot,
    contacts: Sequence[Contact],
    tau_max: ArrayLike,
    q: ArrayLike,
    qs: ArrayLike,
    qss: ArrayLike,
) -> FloatArray:
    """The exact admissible polygon in ``(s̈, ṡ²)`` at one path point: counter-clockwise
    vertices, ``(V, 2)``."""

def stepping_motion(
    robot: Robot,
    left_foot: str,
    right_foot: str,
    sole_center: Sequence[float],
    stance_width: float,
    com_inset: float,
    com_height: float,
    step_length: float = 0.15,
    step_height: float = 0.04,
    chunk: float = 5.9,
    dt: float = 0.1,
    moves: int = 9,
    q0: Optional[ArrayLike] = None,
    sole_height: float = 0.0,
    swing_exponent: Optional[int] = 4,
) -> SteppingMotion:
    """The paper's stepping sequence by whole-body IK."""

def walking_motion(
    robot: Robot,
    left_foot: str,
    right_foot: str,
    sole_center: Sequence[float],
    start: Tuple[Any, Any],
    footholds: Sequence[Tuple[str, Any]],
    com_inset: float,
    com_height: float,
    step_height: float = 0.04,
    chunk: float = 5.9,
    dt: float = 0.1,
    moves: Optional[int] = None,
    q0: Optional[ArrayLike] = None,
    sole_height: float = 0.0,
    swing_exponent: Optional[int] = 4,
    hands: Sequence[dict[str, Any]] = (),
    hand_clearance: float = 0.05,
    max_posture_step: float = 0.02,
) -> SteppingMotion:
    """A quasi-static walk over footholds (surfaces: ``[x, y, z]`` or ``(position, 3x3
    rotation)``), hands leaning on surfaces (``{"frame", "point", "target", "normal",
    "steps"}``), by whole-body IK."""

class SteppingMotion:
    """A whole-body motion from :func:`stepping_motion` or :func:`walking_motion`."""

    t: FloatArray
    """Sample times (s), ``(n,)``."""
    q: FloatArray
    """Configurations, ``(n, nq)``."""
    phases: list[tuple[float, float, list[str]]]
    """Support phases ``(t_start, t_end, contacts)``: ``"left"``, ``"right"`` and the frames
    of held hands."""
    com: FloatArray
    """Centre-of-mass targets (world, m), ``(n, 3)``."""
    foot_error: float
    """Worst sole IK residual (m / rad)."""
    com_error: float
    """Worst centre-of-mass IK residual (m)."""
    def as_dict(self) -> dict[str, Any]: ...
