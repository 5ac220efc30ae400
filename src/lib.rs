//! kinoretime: time-optimal retiming of robot motions.
//!
//! This facade re-exports the workspace crates so that Rust users depend on one package:
//! [`rbd`] (articulated-body dynamics from URDF, Pinocchio conventions) and [`topp`] (paths,
//! canonical rows, the solvers), and holds the constraint families that need both, such as
//! [`TorqueLimits`].
pub use rbd;
pub use topp;

pub mod torque;

pub use torque::TorqueLimits;
