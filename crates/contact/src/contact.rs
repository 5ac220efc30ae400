//! Contacts: points fixed on a robot frame, pressing on a floor of world normal `z`, with a
//! linearized friction cone and a minimum normal force.

use crate::error::ContactError;
use nalgebra::Vector3;
use rbd::Model;

/// Friction rows per contact point (four pyramid faces and the minimum normal force).
pub const ROWS_PER_POINT: usize = 5;

/// A set of contact points fixed on one frame (typically a sole's four corners), each
/// carrying a world-frame force `f_i` (the floor acting on the robot) with
/// `|f_x| + |f_y| ≤ μ f_z` (linearized) and `f_z ≥ f_min`.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// The frame's name (a URDF link).
    pub frame_name: String,
    /// The frame's index in the model.
    pub frame: usize,
    /// The points, in the frame's coordinates (m).
    pub points: Vec<Vector3<f64>>,
    /// Friction coefficient.
    pub mu: f64,
    /// Minimum normal force per point (N).
    pub f_min: f64,
}

impl Contact {
    /// A contact of `points` (frame coordinates) on frame `frame` of `model`.
    pub fn new(
        model: &Model,
        frame: &str,
        points: Vec<Vector3<f64>>,
        mu: f64,
        f_min: f64,
    ) -> Result<Contact, ContactError> {
        let id = model
            .frame_id(frame)
            .ok_or_else(|| ContactError::UnknownFrame(frame.to_string()))?;
        if points.is_empty() {
            return Err(ContactError::Input(format!(
                "contact on '{frame}' has no points"
            )));
        }
        if points.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(ContactError::Input(format!(
                "contact on '{frame}' has a non-finite point"
            )));
        }
        if !(mu.is_finite() && mu > 0.0) {
            return Err(ContactError::Input(format!(
                "contact on '{frame}': friction coefficient μ = {mu} must be positive"
            )));
        }
        if !(f_min.is_finite() && f_min >= 0.0) {
            return Err(ContactError::Input(format!(
                "contact on '{frame}': f_min = {f_min} must be finite and ≥ 0"
            )));
        }
        Ok(Contact {
            frame_name: frame.to_string(),
            frame: id,
            points,
            mu,
            f_min,
        })
    }

    /// The friction rows `T f_i ≤ t` of one point: `(T, t)` with `T` row-major 5 x 3.
    pub fn friction_rows(&self) -> ([[f64; 3]; ROWS_PER_POINT], [f64; ROWS_PER_POINT]) {
        let mu = self.mu;
        (
            [
                [1.0, 1.0, -mu],
                [1.0, -1.0, -mu],
                [-1.0, 1.0, -mu],
                [-1.0, -1.0, -mu],
                [0.0, 0.0, -1.0],
            ],
            [0.0, 0.0, 0.0, 0.0, -self.f_min],
        )
    }

    /// The name of friction row `k` of point `p`.
    pub fn row_name(&self, p: usize, k: usize) -> String {
        let what = [
            "friction (+x+y)",
            "friction (+x−y)",
            "friction (−x+y)",
            "friction (−x−y)",
            "f_min",
        ][k];
        format!("{what}[{} point {p}]", self.frame_name)
    }
}
