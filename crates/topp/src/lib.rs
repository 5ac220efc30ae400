//! Time-optimal path parameterization (TOPP) on canonical rows.
//!
//! A reference motion is a path `q(s)`; retiming chooses `s(t)`. With `x = ṡ²` and `u = s̈`,
//! every constraint becomes rows `a(s) u + b(s) x + c(s) ≤ 0` (`../METHOD.md` §1–§4). This
//! crate knows nothing of robots: [`ConstraintFamily`] objects produce rows (joint velocity
//! and acceleration limits and user arrays here; torques and contacts in crates that know the
//! dynamics), [`Retimer`] solves for the fastest profile, [`Timing`] turns it into time.
//!
//! Grids: `N` segments, `N + 1` points; rows are stored per grid point, contiguous.

pub mod constraints;
pub mod error;
pub mod feasible;
pub mod floating;
pub mod path;
pub mod retimer;
pub mod rows;
pub mod singularity;
pub mod solve;
pub mod spline;
pub mod trajectory;

pub use constraints::{Check, ConstraintFamily, FixedVelocity, GridRows, JointAcceleration, JointVelocity};
pub use error::{PathError, RetimeError};
pub use feasible::Row;
pub use floating::FloatingPath;
pub use path::{Path, PathPoint, SampledPath, SplinePath};
pub use retimer::{FamilyReport, Retimer};
pub use solve::{Method, Profile, SwitchKind, SwitchPoint};
pub use spline::{BoundaryCondition, CubicSpline};
pub use trajectory::{PathState, Timing};
