//! Whole-body inverse kinematics of a floating-base robot by prioritized Gauss–Newton steps:
//!
//! 1. foot poses (6-D each, world frame), contact points (3-D each, e.g. a hand on a wall) and
//!    the centre of mass are equality constraints, met exactly;
//! 2. in their nullspace, a damped least-squares compromise between the base orientation (kept
//!    upright) and, weakly, the posture of the joints;
//! 3. joint limits: a joint at a limit that a step would push further is locked for that
//!    step, and every step is clamped to the limits.
//!
//! Velocities follow `rbd`: base `[linear; angular]` in the base frame, then joint rates; the
//! configuration is updated by `p ← p + R v_lin`, `R ← R exp(ω)`.

use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, UnitQuaternion, Vector3};
use rbd::{Data, Model, Reference, SE3};
use std::sync::Arc;
use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum IkError {
    #[error("bad input: {0}")]
    Input(String),
    #[error("inverse kinematics did not converge: {0}")]
    NotConverged(String),
}

/// A foot (or any frame) held at a world pose.
#[derive(Clone, Debug)]
pub struct FootTask {
    pub frame: usize,
    pub target: SE3,
}

/// A point of a frame (a hand's contact point) held at a world position, moved by the
/// velocity coordinates `dofs` (size nv) besides [`Ik::task_dofs`]; the frame's orientation is
/// free.
#[derive(Clone, Debug)]
pub struct PointTask {
    pub frame: usize,
    /// The point in the frame (m).
    pub point: Vector3<f64>,
    /// Its world target (m).
    pub target: Vector3<f64>,
    pub dofs: Vec<bool>,
}

/// What one IK solve must reach.
#[derive(Clone, Debug)]
pub struct IkTargets {
    pub feet: Vec<FootTask>,
    pub points: Vec<PointTask>,
    /// Centre-of-mass target (world).
    pub com: Vector3<f64>,
    /// Base orientation target (world).
    pub base_rotation: Matrix3<f64>,
}

/// Weights and tolerances.
#[derive(Clone, Debug)]
pub struct IkSettings {
    pub base_weight: f64,
    pub posture_weight: f64,
    pub damping: f64,
    /// Convergence: foot error (m and rad) and centre-of-mass error (m).
    pub foot_tolerance: f64,
    pub com_tolerance: f64,
    /// Errors accepted when the iterations run out (m and rad).
    pub foot_acceptance: f64,
    pub com_acceptance: f64,
    pub max_iterations: usize,
    /// The largest level-2 (base orientation and posture) step per iteration, per coordinate
    /// (rad or m; infinite: the full Gauss–Newton step). A full step toward a posture far
    /// from the solution can leave level 1's linearisation, and the two levels then cycle
    /// without converging (seen on stairs, where the legs are far from the start posture).
    pub max_posture_step: f64,
}

impl Default for IkSettings {
    fn default() -> Self {
        IkSettings {
            base_weight: 1.0,
            posture_weight: 1e-2,
            damping: 1e-6,
            foot_tolerance: 1e-11,
            com_tolerance: 1e-9,
            foot_acceptance: 1e-10,
            com_acceptance: 1e-7,
            max_iterations: 200,
            max_posture_step: f64::INFINITY,
        }
    }
}

/// The IK solver of one model (its own `Data`).
pub struct Ik {
    model: Arc<Model>,
    data: Data,
    pub settings: IkSettings,
    /// The posture the joints are pulled toward (size nq).
    pub posture: Vec<f64>,
    /// Velocity coordinates the feet and centre-of-mass tasks may use (`None`: all); the
    /// others follow the posture only (e.g. keep the arms and waist out of the balance task).
    /// A point task uses these and its own `dofs`.
    pub task_dofs: Option<Vec<bool>>,
}

/// How a solve ended.
#[derive(Clone, Debug, PartialEq)]
pub struct IkReport {
    pub iterations: usize,
    /// The worst foot (m and rad) or point (m) error.
    pub foot_error: f64,
    pub com_error: f64,
}

impl Ik {
    pub fn new(model: Arc<Model>, posture: Vec<f64>) -> Result<Ik, IkError> {
        if !model.is_floating() {
            return Err(IkError::Input(
                "whole-body IK needs a floating-base robot".into(),
            ));
        }
        rbd::check_configuration(&model, &posture).map_err(|e| IkError::Input(e.to_string()))?;
        Ok(Ik {
            data: Data::new(&model),
            model,
            settings: IkSettings::default(),
            posture,
            task_dofs: None,
        })
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    /// World placement of `frame` at `q`.
    pub fn frame_placement(&mut self, q: &[f64], frame: usize) -> Result<SE3, IkError> {
        rbd::forward_kinematics(&self.model, &mut self.data, q)
            .map_err(|e| IkError::Input(e.to_string()))?;
        Ok(rbd::frame_placement(&self.model, &self.data, frame))
    }

    /// Centre of mass at `q`.
    pub fn com(&mut self, q: &[f64]) -> Result<Vector3<f64>, IkError> {
        rbd::center_of_mass(&self.model, &mut self.data, q, None, None)
            .map_err(|e| IkError::Input(e.to_string()))
    }

    /// Moves `q` (size nq) to meet `targets`; errors if the feet or the centre of mass are not
    /// reached within the tolerances.
    pub fn solve(&mut self, q: &mut [f64], targets: &IkTargets) -> Result<IkReport, IkError> {
        let (m, nv) = (self.model.clone(), self.model.nv());
        let s = self.settings.clone();
        let n1 = 6 * targets.feet.len() + 3 * targets.points.len();
        if let Some(task) = targets.points.iter().find(|t| t.dofs.len() != nv) {
            return Err(IkError::Input(format!(
                "the point task of frame {} has {} dofs, not nv = {nv}",
                task.frame,
                task.dofs.len()
            )));
        }
        let mut report = IkReport {
            iterations: 0,
            foot_error: f64::INFINITY,
            com_error: f64::INFINITY,
        };
        for it in 0..s.max_iterations {
            let bad = |e: rbd::InputError| IkError::Input(e.to_string());
            rbd::compute_joint_jacobians(&m, &mut self.data, q).map_err(bad)?;
            // Level 1: feet and centre of mass, met exactly.
            let mut j1 = DMatrix::zeros(n1 + 3, nv);
            let mut e1 = DVector::zeros(n1 + 3);
            for (k, foot) in targets.feet.iter().enumerate() {
                let current = rbd::frame_placement(&m, &self.data, foot.frame);
                let jac =
                    rbd::frame_jacobian(&m, &mut self.data, foot.frame, Reference::WorldAligned);
                j1.view_mut((6 * k, 0), (6, nv)).copy_from(jac);
                let dp = foot.target.translation - current.translation;
                let dr = rotation_log(&(foot.target.rotation * current.rotation.transpose()));
                e1.fixed_rows_mut::<3>(6 * k).copy_from(&dp);
                e1.fixed_rows_mut::<3>(6 * k + 3).copy_from(&dr);
            }
            let jcom = rbd::com_jacobian(&m, &mut self.data, q).map_err(bad)?;
            j1.view_mut((n1, 0), (3, nv)).copy_from(jcom);
            let com = self.data.com;
            e1.fixed_rows_mut::<3>(n1).copy_from(&(targets.com - com));
            if let Some(mask) = &self.task_dofs {
                for (k, &allowed) in mask.iter().enumerate() {
                    if !allowed {
                        j1.column_mut(k).fill(0.0);
                    }
                }
            }
            // Point tasks after the mask: their own dofs join. The feet and centre-of-mass rows
            // keep ignoring those dofs (exact in the limit: the residuals are exact).
            let p0 = 6 * targets.feet.len();
            for (k, task) in targets.points.iter().enumerate() {
                let placement = rbd::frame_placement(&m, &self.data, task.frame);
                let arm = placement.rotation * task.point;
                let jac =
                    rbd::frame_jacobian(&m, &mut self.data, task.frame, Reference::WorldAligned);
                // v_point = v_origin − (R p) × ω.
                let rows = jac.fixed_rows::<3>(0) - skew(&arm) * jac.fixed_rows::<3>(3);
                let mut block = j1.view_mut((p0 + 3 * k, 0), (3, nv));
                block.copy_from(&rows);
                for c in 0..nv {
                    let shared = self.task_dofs.as_ref().is_none_or(|mask| mask[c]);
                    if !(shared || task.dofs[c]) {
                        block.column_mut(c).fill(0.0);
                    }
                }
                let current = placement.translation + arm;
                e1.fixed_rows_mut::<3>(p0 + 3 * k)
                    .copy_from(&(task.target - current));
            }
            // Level 2: base orientation and posture.
            let base = self.data.o_mi[1];
            let n2 = 3 + (nv - 6);
            let mut j2 = DMatrix::zeros(n2, nv);
            let mut e2 = DVector::zeros(n2);
            // Base angular velocity is v[3..6] in the base frame: world ω = R v[3..6].
            let r = base.rotation;
            for a in 0..3 {
                for b in 0..3 {
                    j2[(a, 3 + b)] = r[(a, b)] * s.base_weight;
                }
            }
            let dr = rotation_log(&(targets.base_rotation * r.transpose()));
            e2.fixed_rows_mut::<3>(0).copy_from(&(dr * s.base_weight));
            for j in 0..nv - 6 {
                j2[(3 + j, 6 + j)] = s.posture_weight;
                e2[3 + j] = s.posture_weight * (self.posture[7 + j] - q[7 + j]);
            }
            let foot_error = e1.rows(0, n1).amax();
            let com_error = (targets.com - com).amax();
            report = IkReport {
                iterations: it,
                foot_error,
                com_error,
            };
            if foot_error <= s.foot_tolerance && com_error <= s.com_tolerance && it > 0 {
                return Ok(report);
            }
            // Joints at a limit that the step would push further are locked (their columns
            // removed) and the step solved again.
            let (lo, hi) = (m.lower_position_limit(), m.upper_position_limit());
            // Every other step is level 1 alone (a Newton correction back onto the feet and
            // centre-of-mass targets), so the level-2 pull cannot keep level 1 from converging.
            if it % 2 == 1 {
                j2.fill(0.0);
                e2.fill(0.0);
            }
            let mut dq = prioritized_step(&j1, &e1, &j2, &e2, s.damping, s.max_posture_step);
            for _ in 0..4 {
                let outward: Vec<usize> = (6..nv)
                    .filter(|&k| {
                        (q[k + 1] <= lo[k + 1] + 1e-12 && dq[k] < 0.0)
                            || (q[k + 1] >= hi[k + 1] - 1e-12 && dq[k] > 0.0)
                    })
                    .filter(|&k| j1.column(k).amax() > 0.0 || j2.column(k).amax() > 0.0)
                    .collect();
                if outward.is_empty() {
                    break;
                }
                for &k in &outward {
                    j1.column_mut(k).fill(0.0);
                    j2.column_mut(k).fill(0.0);
                }
                dq = prioritized_step(&j1, &e1, &j2, &e2, s.damping, s.max_posture_step);
            }
            integrate(&m, q, &dq);
        }
        // Slow convergence against a joint limit still meets the looser acceptance bound.
        if report.foot_error <= s.foot_acceptance && report.com_error <= s.com_acceptance {
            return Ok(report);
        }
        let (lo, hi) = (m.lower_position_limit(), m.upper_position_limit());
        let names = m.joint_names();
        let joint_of = m.joint_of_velocity_index();
        let at_limits: Vec<&str> = (7..q.len())
            .filter(|&k| q[k] <= lo[k] + 1e-9 || q[k] >= hi[k] - 1e-9)
            .map(|k| names[joint_of[k - 1] - 1])
            .collect();
        Err(IkError::NotConverged(format!(
            "after {} iterations the feet are {:.3e} and the centre of mass {:.3e} from their \
                targets (out of reach?); joints at a limit: {}",
            s.max_iterations,
            report.foot_error,
            report.com_error,
            if at_limits.is_empty() {
                "none".to_string()
            } else {
                at_limits.join(", ")
            }
        )))
    }
}

/// `dq = J1⁺ e1 + N1 y`, `y` the damped least-squares solution of `J2 N1 y = e2 − J2 J1⁺ e1`,
/// `N1 y` scaled down to at most `max_step` per coordinate.
fn prioritized_step(
    j1: &DMatrix<f64>,
    e1: &DVector<f64>,
    j2: &DMatrix<f64>,
    e2: &DVector<f64>,
    damping: f64,
    max_step: f64,
) -> DVector<f64> {
    let nv = j1.ncols();
    let svd = j1.clone().svd(true, true);
    let dq1 = svd.solve(e1, 1e-12).unwrap_or_else(|_| DVector::zeros(nv));
    // Nullspace basis of J1: the right singular vectors beyond its rank, from the full V.
    let rank = svd
        .singular_values
        .iter()
        .filter(|&&x| x > 1e-10 * svd.singular_values.max().max(1e-300))
        .count();
    let full = j1
        .transpose()
        .clone()
        .insert_columns(j1.nrows(), nv, 0.0)
        .qr()
        .q();
    // Columns of `full` beyond the rank span the complement of J1's row space.
    let n1 = full.columns(rank, nv - rank).into_owned();
    let a = j2 * &n1;
    let rhs = e2 - j2 * &dq1;
    let normal = a.transpose() * &a + DMatrix::identity(nv - rank, nv - rank) * (damping * damping);
    let y = normal
        .cholesky()
        .map(|c| c.solve(&(a.transpose() * rhs)))
        .unwrap_or_else(|| DVector::zeros(nv - rank));
    let mut dq2 = n1 * y;
    let size = dq2.amax();
    if size > max_step {
        dq2 *= max_step / size;
    }
    dq1 + dq2
}

/// `q ← q ⊕ dq` (free-flyer root), then clamped to the joint limits.
fn integrate(model: &Model, q: &mut [f64], dq: &DVector<f64>) {
    let rot = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]));
    let dp = rot * Vector3::new(dq[0], dq[1], dq[2]);
    for k in 0..3 {
        q[k] += dp[k];
    }
    let new = rot * UnitQuaternion::from_scaled_axis(Vector3::new(dq[3], dq[4], dq[5]));
    let c = new.coords;
    q[3..7].copy_from_slice(&[c[0], c[1], c[2], c[3]]);
    let (lo, hi) = (model.lower_position_limit(), model.upper_position_limit());
    for j in 7..q.len() {
        q[j] = (q[j] + dq[j - 1]).clamp(lo[j], hi[j]);
    }
}

/// The matrix of `v ×`.
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The rotation vector of `r` (world axes).
fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r)).scaled_axis()
}
