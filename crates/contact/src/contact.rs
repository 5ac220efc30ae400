//! Contacts: points fixed on a robot frame, pressing on a surface of world normal `n` (the
//! floor's `z` unless said otherwise), with a linearized friction cone and a minimum normal
//! force.

use crate::error::ContactError;
use nalgebra::{Matrix3, Vector3};
use rbd::Model;

/// Friction rows per contact point (four pyramid faces and the minimum normal force).
pub const ROWS_PER_POINT: usize = 5;

/// A set of contact points fixed on one frame (typically a sole's four corners), each
/// carrying a world-frame force `f_i` (the surface acting on the robot) with
/// `|t1 · f_i| + |t2 · f_i| ≤ μ n · f_i` (linearized) and `n · f_i ≥ f_min`, where `t1, t2, n`
/// are the columns of [`Contact::axes`] (on the floor: `|f_x| + |f_y| ≤ μ f_z`, `f_z ≥ f_min`).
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
    /// World unit normal of the surface the points touch, pointing out of it (toward the
    /// robot); the floor's `z` by default.
    pub normal: Vector3<f64>,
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
            normal: Vector3::z(),
        })
    }

    /// The same contact on a surface of world normal `normal` (finite and nonzero; it is
    /// normalized), pointing out of the surface toward the robot.
    pub fn with_normal(mut self, normal: Vector3<f64>) -> Result<Contact, ContactError> {
        let scale = normal.amax();
        if !(normal.iter().all(|v| v.is_finite()) && scale > 0.0) {
            return Err(ContactError::Input(format!(
                "contact on '{}': the surface normal {:?} must be finite and nonzero",
                self.frame_name,
                normal.as_slice()
            )));
        }
        // Components far from 1 are scaled first: their squares would overflow or lose digits.
        let normal = if (1e-100..=1e100).contains(&scale) {
            normal
        } else {
            normal / scale
        };
        self.normal = normal / normal.norm();
        Ok(self)
    }

    /// Whether the points touch the floor (normal world `z`).
    pub fn on_floor(&self) -> bool {
        self.normal == Vector3::z()
    }

    /// The friction cone's axes, columns `t1, t2, n` (world, right-handed, orthonormal):
    /// the identity on the floor; otherwise `t1 = ŷ × n / |ŷ × n|` (`n × x̂` normalized when
    /// `n` is within 26° of `±ŷ`) and `t2 = n × t1`. The pyramid's faces are
    /// `(±t1 ± t2 − μ n) · f ≤ 0`.
    pub fn axes(&self) -> Matrix3<f64> {
        let n = self.normal;
        if self.on_floor() {
            return Matrix3::identity();
        }
        let t1 = if n.y.abs() < 0.9 {
            Vector3::y().cross(&n)
        } else {
            n.cross(&Vector3::x())
        }
        .normalize();
        Matrix3::from_columns(&[t1, n.cross(&t1), n])
    }

    /// The name of friction row `k` of point `p`.
    pub fn row_name(&self, p: usize, k: usize) -> String {
        let faces = if self.on_floor() {
            ["(+x+y)", "(+x−y)", "(−x+y)", "(−x−y)"]
        } else {
            ["(+t1+t2)", "(+t1−t2)", "(−t1+t2)", "(−t1−t2)"]
        };
        let what = if k < 4 {
            format!("friction {}", faces[k])
        } else {
            "f_min".to_string()
        };
        format!("{what}[{} point {p}]", self.frame_name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contact() -> Contact {
        Contact {
            frame_name: "hand".into(),
            frame: 0,
            points: vec![Vector3::zeros()],
            mu: 0.5,
            f_min: 1.0,
            normal: Vector3::z(),
        }
    }

    #[test]
    fn a_surface_has_its_own_friction_axes_and_row_names() {
        let floor = contact();
        assert_eq!(floor.axes(), Matrix3::identity());
        assert_eq!(floor.row_name(0, 0), "friction (+x+y)[hand point 0]");
        let wall = contact().with_normal(Vector3::new(0.0, -2.0, 0.0)).unwrap();
        assert_eq!(wall.normal, Vector3::new(0.0, -1.0, 0.0));
        let axes = wall.axes();
        assert!((axes.transpose() * axes - Matrix3::identity()).norm() <= 1e-15);
        assert!((axes.determinant() - 1.0).abs() <= 1e-15 && axes.column(2) == wall.normal);
        assert_eq!(wall.row_name(0, 3), "friction (−t1−t2)[hand point 0]");
        assert_eq!(wall.row_name(0, 4), "f_min[hand point 0]");
        for bad in [Vector3::zeros(), Vector3::new(f64::NAN, 0.0, 1.0)] {
            assert!(matches!(
                contact().with_normal(bad),
                Err(ContactError::Input(_))
            ));
        }
    }
}
