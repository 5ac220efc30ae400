//! Error types of the retiming crate.

use thiserror::Error;

/// A path that cannot be built or evaluated.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PathError {
    #[error("a path needs at least 2 waypoints, got {0}")]
    TooFewPoints(usize),
    #[error("shape mismatch: {0}")]
    Shape(String),
    #[error("{0} is not finite")]
    NonFinite(String),
    #[error("path parameter must increase strictly: s[{index}] = {value} after {previous}")]
    NotIncreasing {
        index: usize,
        previous: f64,
        value: f64,
    },
    #[error("bad quaternion in waypoint {index}: {reason}")]
    Quaternion { index: usize, reason: String },
}

/// Why a retiming problem has no solution, or could not be set up.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RetimeError {
    /// No feasible `ṡ` at path parameter `s` (grid index `index`), because of `constraint`.
    #[error(
        "infeasible at s = {s:.6} (grid index {index}): {constraint} cannot be satisfied{detail}"
    )]
    Infeasible {
        s: f64,
        index: usize,
        constraint: String,
        detail: String,
    },
    /// Nothing bounds `ṡ` near `s`: the profile reached the cap `ṡ = 1e6`.
    #[error(
        "unbounded at s = {s:.6} (grid index {index}): no constraint limits ṡ there (add \
        velocity or acceleration limits)"
    )]
    Unbounded { s: f64, index: usize },
    #[error("bad input: {0}")]
    Input(String),
    /// The solver stopped short of a solution the input may well have (a numerical limit):
    /// at path parameter `s` where it knows one.
    #[error("solver failure{}: {detail}", s.map_or(String::new(), |s| format!(" at s = {s:.6}")))]
    Solver { s: Option<f64>, detail: String },
}
