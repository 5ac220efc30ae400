//! Errors of the humanoid constraints.

use thiserror::Error;

/// Why contact constraints could not be built.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ContactError {
    #[error("bad input: {0}")]
    Input(String),
    /// A contact names a frame the robot does not have.
    #[error("unknown frame '{0}'")]
    UnknownFrame(String),
    /// No contact forces exist at path parameter `s` (grid index `index`).
    #[error(
        "infeasible at s = {s:.6} (grid index {index}): {constraint} cannot be satisfied{detail}"
    )]
    Infeasible {
        s: f64,
        index: usize,
        constraint: String,
        detail: String,
    },
    /// Clarabel failed to solve a problem it should solve (a numerical failure).
    #[error("solver failure at s = {s:.6}: {detail}")]
    Solver { s: f64, detail: String },
}
