"""kinoretime: time-optimal retiming of robot motions.

Dynamics follow Pinocchio's conventions: a free-flyer base has ``q = [x, y, z, qx, qy, qz, qw,
joints...]`` and ``v = [linear, angular]`` in the base frame; spatial vectors are ``[linear;
angular]``; a continuous joint is one angle (Pinocchio stores ``(cos, sin)``).
"""

from ._native import (
    Contact,
    ContactForces,
    ContactReport,
    ContactSchedule,
    ContactSeries,
    FeedForward,
    InfeasibleError,
    KinoretimeError,
    Path,
    Retimed,
    Retimer,
    Robot,
    RowTable,
    SolverError,
    StabilityStats,
    SteppingMotion,
    UnboundedError,
    UrdfError,
    admissible_polygon,
    force_model,
    stepping_motion,
    walking_motion,
)

__all__ = [
    "Contact",
    "ContactForces",
    "ContactReport",
    "ContactSchedule",
    "ContactSeries",
    "FeedForward",
    "InfeasibleError",
    "KinoretimeError",
    "Path",
    "Retimed",
    "Retimer",
    "Robot",
    "RowTable",
    "SolverError",
    "StabilityStats",
    "SteppingMotion",
    "UnboundedError",
    "UrdfError",
    "admissible_polygon",
    "force_model",
    "stepping_motion",
    "walking_motion",
]
__version__ = "0.1.0"
