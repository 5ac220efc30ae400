//! Reference motions for retiming: a whole-body inverse kinematics ([`ik`]) and the paper's
//! quasi-static stepping sequence ([`sequence`]), sampled densely so that the stance feet stay
//! exactly in place.

pub mod ik;
pub mod sequence;

pub use ik::{FootTask, Ik, IkError, IkSettings, IkTargets, PointTask};
pub use sequence::{
    paper_walk, stepping_sequence, walk, Foot, Foothold, HandSupport, SequenceSettings,
    SteppingMotion, Walk,
};
