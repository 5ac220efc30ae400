//! The floating-base dynamics of a path point, affine in `(s̈, ṡ²)`: inverse-dynamics
//! coefficients, the contact wrench the motion needs, and the contact-point Jacobians.

use crate::schedule::ContactSchedule;
use nalgebra::Vector3;
use rbd::{Data, Force, InputError, Model};
use std::sync::Arc;

/// A per-thread workspace evaluating one path point at a time (`docs/method.md` §2):
/// `ID(q, ṡ q_s, s̈ q_s + ṡ² q_ss) = a s̈ + b ṡ² + g`, from [`rbd::path_inverse_dynamics`].
#[derive(Clone)]
pub struct Evaluator {
    model: Arc<Model>,
    data: Data,
    /// Inverse-dynamics coefficients (size nv; the six base rows first, in the base frame).
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub g: Vec<f64>,
    /// The contact wrench the motion needs, `wrench[0] s̈ + wrench[1] ṡ² + wrench[2]`: the base
    /// rows mapped to the world frame at the world origin, `[force; moment]` (robot side: what
    /// the floor must exert on the robot).
    pub wrench: [[f64; 6]; 3],
    /// Stacked world-aligned contact-point Jacobians, row-major, `3 k x nv` (point by point).
    pub jc: Vec<f64>,
    /// World positions of the contact points of the last [`Evaluator::contact_jacobian`].
    pub points: Vec<Vector3<f64>>,
    /// The configuration whose local joint placements are in `data` (left by the last
    /// dynamics or kinematics): [`Evaluator::contact_jacobian`] at the same bits composes
    /// them instead of evaluating the joints again.
    placed: Vec<f64>,
}

impl Evaluator {
    pub fn new(model: Arc<Model>, max_points: usize) -> Evaluator {
        let nv = model.nv();
        Evaluator {
            data: Data::new(&model),
            a: vec![0.0; nv],
            b: vec![0.0; nv],
            g: vec![0.0; nv],
            wrench: [[0.0; 6]; 3],
            jc: vec![0.0; 3 * max_points * nv],
            points: Vec::with_capacity(max_points),
            placed: Vec::new(),
            model,
        }
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The inverse-dynamics and wrench coefficients at `(q, q_s, q_ss)`.
    pub fn evaluate(&mut self, q: &[f64], qs: &[f64], qss: &[f64]) -> Result<(), InputError> {
        let (m, d) = (&*self.model, &mut self.data);
        let coefficients = [&mut self.a[..], &mut self.b[..], &mut self.g[..]];
        self.placed.clear();
        rbd::path_inverse_dynamics(m, d, q, qs, qss, coefficients)?;
        self.placed.extend_from_slice(q);
        if m.is_floating() {
            // The free-flyer hangs from the universe: its placement in its parent is its world
            // placement.
            let base = d.li_mi[1];
            for (k, v) in [&self.a, &self.b, &self.g].into_iter().enumerate() {
                let f = base.act_force(&Force {
                    linear: Vector3::new(v[0], v[1], v[2]),
                    angular: Vector3::new(v[3], v[4], v[5]),
                });
                self.wrench[k] = [
                    f.linear.x,
                    f.linear.y,
                    f.linear.z,
                    f.angular.x,
                    f.angular.y,
                    f.angular.z,
                ];
            }
        }
        Ok(())
    }

    /// Inverse dynamics at one state `(q, v, a)` into `self.g` (size nv), and its wrench into
    /// `self.wrench[2]`.
    pub fn inverse_dynamics(&mut self, q: &[f64], v: &[f64], a: &[f64]) -> Result<(), InputError> {
        let (m, d) = (&*self.model, &mut self.data);
        self.placed.clear();
        self.g.copy_from_slice(rbd::rnea(m, d, q, v, a)?.as_slice());
        self.placed.extend_from_slice(q);
        if m.is_floating() {
            let g = &self.g;
            let f = d.li_mi[1].act_force(&Force {
                linear: Vector3::new(g[0], g[1], g[2]),
                angular: Vector3::new(g[3], g[4], g[5]),
            });
            self.wrench[2] = [
                f.linear.x,
                f.linear.y,
                f.linear.z,
                f.angular.x,
                f.angular.y,
                f.angular.z,
            ];
        }
        Ok(())
    }

    /// The stacked point Jacobians of `contacts` (indices into the schedule) at `q` into
    /// `self.jc`, their world positions into `self.points`; returns the number of points.
    pub fn contact_jacobian(
        &mut self,
        q: &[f64],
        schedule: &ContactSchedule,
        contacts: &[usize],
    ) -> Result<usize, InputError> {
        let (m, d) = (&*self.model, &mut self.data);
        let nv = m.nv();
        if self.placed == q {
            rbd::joint_jacobians_from_local_placements(m, d);
        } else {
            self.placed.clear();
            rbd::compute_joint_jacobians(m, d, q)?;
            self.placed.extend_from_slice(q);
        }
        self.points.clear();
        let mut row = 0;
        for &c in contacts {
            let contact = &schedule.contacts()[c];
            let placement = rbd::frame_placement(m, d, contact.frame);
            for p in &contact.points {
                let world = placement.act_point(p);
                self.points.push(world);
                let rows = &mut self.jc[row * nv..(row + 3) * nv];
                rbd::point_jacobian_rows(m, d, contact.frame, &world, rows);
                row += 3;
            }
        }
        Ok(row / 3)
    }

    /// Centre of mass (world) at `q`, and per-body masses, centres of mass and their
    /// accelerations at `(q, v, a)` (world; through `rbd::center_of_mass`).
    pub fn link_coms(
        &mut self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        out: &mut Vec<(f64, Vector3<f64>, Vector3<f64>)>,
    ) -> Result<Vector3<f64>, InputError> {
        let (m, d) = (&*self.model, &mut self.data);
        self.placed.clear();
        let com = rbd::center_of_mass(m, d, q, Some(v), Some(a))?;
        out.clear();
        for i in 1..m.njoints() {
            out.push((m.inertias()[i].mass, d.link_com[i], d.link_acom[i]));
        }
        Ok(com)
    }
}

/// The joint velocity and acceleration of the retimed state `ṡ = sd`, `s̈ = sdd` at a path point:
/// `v = ṡ q_s`, `a = s̈ q_s + ṡ² q_ss`.
pub fn retimed_state(qs: &[f64], qss: &[f64], sd: f64, sdd: f64) -> (Vec<f64>, Vec<f64>) {
    let v = qs.iter().map(|x| sd * x).collect();
    let a = qs
        .iter()
        .zip(qss)
        .map(|(x, y)| sdd * x + sd * sd * y)
        .collect();
    (v, a)
}
