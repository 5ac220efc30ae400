//! Humanoid constraints for retiming (`docs/method.md` §2): contacts and contact schedules,
//! contact stability (underactuated torques with frictional contact forces) in the paper's
//! mode and exactly, ZMP rows in convex polygons, and the exact verification of retimed
//! states. Families implement [`topp::ConstraintFamily`]; dynamics come from [`rbd`].
//!
//! Conventions: world `z` is the floor normal; contact forces are world-frame forces the
//! floor exerts on the robot, stacked point by point; point Jacobians are world-aligned;
//! rows are in `(s̈, ṡ²)`: `a s̈ + b ṡ² + c ≤ 0`.

mod base;
mod contact;
mod dynamics;
mod error;
pub mod exact;
mod lp;
mod minnorm;
mod paper;
mod polygon;
mod schedule;
mod simplex;
mod stability;
mod system;
mod verify;
mod zmp;

pub use contact::Contact;
pub use dynamics::Evaluator;
pub use error::ContactError;
pub use paper::ForceModel;
pub use paper::Samples;
pub use polygon::{Halfplane, Polygon};
pub use schedule::{ContactSchedule, Phase};
pub use stability::{
    force_model_at, polygon_at, ContactStability, StabilityOptions, StabilityStats,
};
pub use verify::{
    feedforward, point_labels, verify_contacts, ContactReport, FeedForward, FeedForwardSeries,
    StateCheck, Verifier,
};
pub use zmp::{Mode, ZmpRegion, ZmpRows};
