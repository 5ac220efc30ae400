//! Joint torque limits of a fixed-base robot as canonical rows (`docs/method.md` §2):
//! `τ = A s̈ + B ṡ² + G` from [`rbd::path_inverse_dynamics`] (three RNEA passes per path
//! point, no mass matrix), two rows `±(A, B, G) − (0, 0, τ_max)` per limited joint.

use rbd::{Data, Model};
use std::sync::Arc;
use topp::{Check, ConstraintFamily, PathPoint, RetimeError, Row};

/// `|τ_j| ≤ τ_max,j` along the path, two rows per joint.
pub struct TorqueLimits {
    model: Arc<Model>,
    data: Data,
    tau_max: Vec<f64>,
    /// Scratch: A, B and G of the current point.
    a: Vec<f64>,
    b: Vec<f64>,
    g: Vec<f64>,
}

impl TorqueLimits {
    /// Torque limits `tau_max` (N·m or N, one per velocity coordinate, `inf` for none) of a
    /// fixed-base `model`.
    pub fn new(model: Arc<Model>, tau_max: Vec<f64>) -> Result<TorqueLimits, RetimeError> {
        if model.is_floating() {
            return Err(RetimeError::Input(
                "torque limits of a floating-base robot need contact forces: use the \
                contact-stability rows"
                    .into(),
            ));
        }
        if tau_max.len() != model.nv() {
            return Err(RetimeError::Input(format!(
                "tau_max has {} values for {} joints",
                tau_max.len(),
                model.nv()
            )));
        }
        if let Some(j) = tau_max.iter().position(|t| t.is_nan() || *t <= 0.0) {
            return Err(RetimeError::Input(format!(
                "tau_max[{j}] = {} must be positive (inf for none)",
                tau_max[j]
            )));
        }
        let nv = model.nv();
        Ok(TorqueLimits {
            data: Data::new(&model),
            model,
            tau_max,
            a: vec![0.0; nv],
            b: vec![0.0; nv],
            g: vec![0.0; nv],
        })
    }
}

impl ConstraintFamily for TorqueLimits {
    fn name(&self) -> &str {
        "torque"
    }
    fn rows_per_point(&self) -> usize {
        2 * self.tau_max.len()
    }
    fn row_label(&self, k: usize) -> String {
        let name = self.model.joint_names()[self.model.joint_of_velocity_index()[k / 2] - 1];
        format!(
            "torque[{name}]{}",
            if k.is_multiple_of(2) {
                " (upper)"
            } else {
                " (lower)"
            }
        )
    }
    fn rows(&mut self, p: &PathPoint, out: &mut [Row]) {
        let (m, d) = (&*self.model, &mut self.data);
        // The path was checked against the model when the family was added, so these succeed;
        // a failure would leave non-finite rows that the solver reports by name.
        let coefficients = [&mut self.a[..], &mut self.b[..], &mut self.g[..]];
        if rbd::path_inverse_dynamics(m, d, p.q, p.qs, p.qss, coefficients).is_err() {
            self.g.fill(f64::NAN);
        }
        for (j, &limit) in self.tau_max.iter().enumerate() {
            let (a, b, c) = (self.a[j], self.b[j], self.g[j]);
            if limit.is_finite() {
                out[2 * j] = Row::new(a, b, c - limit);
                out[2 * j + 1] = Row::new(-a, -b, -c - limit);
            } else {
                out[2 * j] = Row::new(0.0, 0.0, -1.0);
                out[2 * j + 1] = Row::new(0.0, 0.0, -1.0);
            }
        }
    }
    fn check(&mut self, p: &PathPoint, sd: f64, sdd: f64) -> Check {
        let nv = self.tau_max.len();
        for j in 0..nv {
            self.a[j] = sd * p.qs[j];
            self.b[j] = sdd * p.qs[j] + sd * sd * p.qss[j];
        }
        match rbd::rnea(&self.model, &mut self.data, p.q, &self.a, &self.b) {
            Ok(tau) => Check::Ratio(
                tau.iter()
                    .zip(&self.tau_max)
                    .map(|(t, l)| t.abs() / l)
                    .fold(0.0, f64::max),
            ),
            Err(_) => Check::Ratio(f64::NAN),
        }
    }
}
