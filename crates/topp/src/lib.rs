//! Time-optimal path parameterization (TOPP) on canonical rows.
//!
//! A reference motion is a path `q(s)`; retiming chooses `s(t)`. With `x = ṡ²` and `u = s̈`,
//! every constraint becomes rows `a(s) u + b(s) x + c(s) ≤ 0` (`docs/method.md` §1, §7, §8). This
//! crate knows nothing of robots: [`ConstraintFamily`] objects produce rows (joint velocity
//! and acceleration limits and user arrays here; torques and contacts in crates that know the
//! dynamics), [`Retimer`] solves for the fastest profile, [`Timing`] turns it into time.
//!
//! Grids: `N` segments, `N + 1` points; rows are stored per grid point, contiguous.
//!
//! ```
//! use std::sync::Arc;
//! use topp::{BoundaryCondition, JointAcceleration, JointVelocity, Method, Retimer, SplinePath};
//!
//! // A 2-DoF path through three waypoints at s = 0, 0.5, 1.
//! let waypoints = [0.0, 0.0, 0.4, -0.2, 1.0, 0.3];
//! let path =
//!     SplinePath::new(&[0.0, 0.5, 1.0], &waypoints, 2, &BoundaryCondition::NotAKnot).unwrap();
//! let names = vec!["shoulder".to_string(), "elbow".to_string()];
//! let mut retimer = Retimer::uniform(Arc::new(path), 1000).unwrap();
//! let velocity = JointVelocity::new(vec![1.0, 1.5], names.clone()).unwrap();
//! let acceleration = JointAcceleration::new(vec![4.0, 4.0], names).unwrap();
//! retimer.add(Box::new(velocity)).unwrap();
//! retimer.add(Box::new(acceleration)).unwrap();
//! let timing = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
//! let times = timing.sample_times(0.001).unwrap();
//! let (q, qd, qdd) = timing.sample(retimer.path().as_ref(), &times);
//! assert_eq!(q.len(), 2 * times.len());
//! for report in retimer.verify(&timing, 0.001).unwrap() {
//!     // Worst |q̇| / v_max and |q̈| / a_max over the sampled motion.
//!     assert!(matches!(report.check, topp::Check::Ratio(r) if r <= 1.001));
//! }
//! # let _ = (qd, qdd);
//! ```

mod constraints;
mod error;
pub mod feasible;
mod path;
mod retimer;
mod rows;
mod singularity;
mod solve;
mod spare;
mod spline;
mod stages;
mod third;
mod trajectory;

pub use constraints::{
    Check, ConstraintFamily, FixedVelocity, GridRows, JointAcceleration, JointVelocity,
};
pub use error::{PathError, RetimeError};
pub use feasible::Row;
pub use path::{Path, PathPoint, Reads, SampledPath, SplinePath};
pub use retimer::{FamilyReport, Retimer};
pub use rows::RowTable;
pub use solve::{Method, Profile, Scheme, SwitchKind, SwitchPoint};
pub use spline::{BoundaryCondition, CubicSpline};
pub use third::JerkLimits;
pub use trajectory::{PathState, Timing};
