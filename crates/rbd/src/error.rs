//! Error types of the dynamics crate.

use thiserror::Error;

/// Why a URDF could not be turned into a [`Model`](crate::Model). Each message names the
/// offending element.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    #[error("cannot read URDF file '{path}': {reason}")]
    Io { path: String, reason: String },
    #[error("malformed URDF: {0}")]
    Parse(String),
    #[error("URDF has no links")]
    Empty,
    #[error("duplicate {kind} name '{name}'")]
    Duplicate { kind: &'static str, name: String },
    #[error("joint '{joint}' refers to unknown {role} link '{link}'")]
    DanglingLink {
        joint: String,
        role: &'static str,
        link: String,
    },
    #[error("link '{link}' is the child of both joint '{first}' and joint '{second}'")]
    SeveralParents {
        link: String,
        first: String,
        second: String,
    },
    #[error("URDF has several root links (links that are no joint's child): {0}")]
    SeveralRoots(String),
    #[error("URDF kinematic graph has a cycle through link '{0}'")]
    Cycle(String),
    #[error("{element}: {field} is not a finite number ({value})")]
    NonFinite {
        element: String,
        field: &'static str,
        value: f64,
    },
    #[error("link '{link}': negative mass {mass}")]
    NegativeMass { link: String, mass: f64 },
    #[error(
        "link '{link}': inertia is not physical ({reason}); allow_nonphysical_inertia loads \
        it as given, as Pinocchio does"
    )]
    NonPhysicalInertia { link: String, reason: String },
    #[error("joint '{joint}': axis has zero length")]
    ZeroAxis { joint: String },
    #[error("joint '{joint}': lower position limit {lower} is above upper limit {upper}")]
    InvertedLimits {
        joint: String,
        lower: f64,
        upper: f64,
    },
    #[error(
        "joint '{joint}': joint type '{kind}' is not supported (revolute, continuous, \
        prismatic and fixed are)"
    )]
    UnsupportedJoint { joint: String, kind: String },
    #[error(
        "joint '{joint}' mimics joint '{master}': mimic joints are refused by \
        MimicPolicy::Error (use MimicPolicy::Independent to load it as an independent joint, as \
        Pinocchio does by default)"
    )]
    Mimic { joint: String, master: String },
    #[error("joint '{joint}' mimics unknown joint '{master}'")]
    UnknownMimicMaster { joint: String, master: String },
}

/// Inputs of a dynamics query that do not fit the model.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum InputError {
    #[error("{what} has length {got}, expected {expected}")]
    Length {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        what: &'static str,
        index: usize,
        value: f64,
    },
    #[error("free-flyer quaternion in q[{start}..{end}] has norm {norm}, expected 1")]
    Quaternion { start: usize, end: usize, norm: f64 },
    #[error("unknown frame '{0}'")]
    UnknownFrame(String),
    #[error("this model has no free-flyer base")]
    NotFloating,
}
