//! kinoretime: time-optimal retiming of robot motions.
//!
//! This facade re-exports the workspace crates so that Rust users depend on one package:
//! [`rbd`] (articulated-body dynamics from URDF, Pinocchio conventions).
pub use rbd;
