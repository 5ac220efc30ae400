//! kinoretime: time-optimal retiming of robot motions.
//!
//! This facade re-exports the workspace crates so that Rust users depend on one package:
//! [`rbd`] (articulated-body dynamics from URDF, Pinocchio conventions), [`topp`] (paths,
//! canonical rows, the solvers), [`contact`] (humanoid constraints: contact stability, ZMP,
//! verification) and [`motion`] (whole-body IK and the paper's stepping sequence), and holds
//! what needs both `rbd` and `topp`: [`TorqueLimits`], and [`FloatingPath`], the path of a
//! robot with Pinocchio's free-flyer base.
pub use contact;
pub use motion;
pub use rbd;
pub use topp;

pub mod floating;
pub mod torque;

pub use floating::FloatingPath;
pub use torque::TorqueLimits;
