//! kinoretime: time-optimal retiming of robot motions.
//!
//! This facade re-exports the workspace crates so that Rust users depend on one package:
//! [`rbd`] (articulated-body dynamics from URDF, Pinocchio conventions), [`topp`] (paths,
//! canonical rows, the solvers), [`contact`] (humanoid constraints: contact stability, ZMP,
//! verification) and [`motion`] (whole-body IK and the paper's stepping sequence), and holds
//! the constraint families that need both `rbd` and `topp`, such as [`TorqueLimits`].
pub use contact;
pub use motion;
pub use rbd;
pub use topp;

pub mod torque;

pub use torque::TorqueLimits;
