//! The contact system of one phase at one path point: the base equations
//! `J_Cuᵀ f = A_u s̈ + B_u ṡ² + G_u`, the actuated torques `τ = A_a s̈ + B_a ṡ² + G_a − J_Caᵀ f`
//! with their limits, and the friction rows `T f ≤ t` of every active point.

use crate::contact::ROWS_PER_POINT;
use crate::dynamics::Evaluator;
use crate::error::ContactError;
use crate::schedule::ContactSchedule;
use nalgebra::{Matrix3, Vector3};
use rbd::Model;

/// The actuated joints with finite torque limits.
#[derive(Clone, Debug)]
pub struct Actuation {
    /// Velocity indices (≥ 6) of the limited joints.
    pub limited: Vec<usize>,
    /// Their limits (N·m or N).
    pub tau_max: Vec<f64>,
    /// Their joint names.
    pub names: Vec<String>,
}

impl Actuation {
    /// From limits of size `nv` (the six base entries are ignored) or `nv − 6`.
    pub fn new(model: &Model, tau_max: &[f64]) -> Result<Actuation, ContactError> {
        if !model.is_floating() {
            return Err(ContactError::Input(
                "contact stability needs a floating-base robot (load it with floating_base=True)"
                    .into(),
            ));
        }
        let nv = model.nv();
        let offset = match tau_max.len() {
            n if n == nv => 0,
            n if n + 6 == nv => 6,
            n => {
                return Err(ContactError::Input(format!(
                    "tau_max has {n} values; expected nv = {nv} or nv − 6 = {}",
                    nv - 6
                )))
            }
        };
        let joint_of = model.joint_of_velocity_index();
        let names = model.joint_names();
        let mut act = Actuation {
            limited: Vec::new(),
            tau_max: Vec::new(),
            names: Vec::new(),
        };
        for v in 6..nv {
            let t = tau_max[v - offset];
            if t.is_nan() || t <= 0.0 {
                return Err(ContactError::Input(format!(
                    "tau_max for joint '{}' is {t}; limits must be positive (inf for none)",
                    names[joint_of[v] - 1]
                )));
            }
            if t.is_finite() {
                act.limited.push(v);
                act.tau_max.push(t);
                act.names.push(names[joint_of[v] - 1].to_string());
            }
        }
        Ok(act)
    }
}

/// The matrices of one phase at one path point, filled by [`PhaseSystem::load`].
#[derive(Clone, Default)]
pub struct PhaseSystem {
    /// Number of active contact points.
    pub k: usize,
    /// `J_Cuᵀ`, row-major `6 x 3k`.
    pub jut: Vec<f64>,
    /// `J_Caᵀ` of the limited joints, row-major `nlim x 3k`.
    pub jat: Vec<f64>,
    /// Friction coefficient, minimum normal force and friction axes (columns `t1, t2, n`,
    /// [`crate::Contact::axes`]) of each point.
    pub mu: Vec<f64>,
    pub f_min: Vec<f64>,
    pub axes: Vec<Matrix3<f64>>,
    /// The contact index and the point index within it, of each active point.
    pub owner: Vec<(usize, usize)>,
}

impl PhaseSystem {
    /// The system of `phase` at configuration `q`; `eval` must hold the point's coefficients.
    pub fn load(
        &mut self,
        eval: &mut Evaluator,
        q: &[f64],
        schedule: &ContactSchedule,
        phase: usize,
        act: &Actuation,
    ) -> Result<(), ContactError> {
        let contacts = &schedule.phases()[phase].contacts;
        let k = eval
            .contact_jacobian(q, schedule, contacts)
            .map_err(|e| ContactError::Input(e.to_string()))?;
        let nv = eval.model().nv();
        let cols = 3 * k;
        self.k = k;
        self.jut.clear();
        for r in 0..6 {
            self.jut.extend((0..cols).map(|c| eval.jc[c * nv + r]));
        }
        self.jat.clear();
        for &v in &act.limited {
            self.jat.extend((0..cols).map(|c| eval.jc[c * nv + v]));
        }
        self.mu.clear();
        self.f_min.clear();
        self.axes.clear();
        self.owner.clear();
        for &c in contacts {
            let contact = &schedule.contacts()[c];
            let axes = contact.axes();
            for p in 0..contact.points.len() {
                self.mu.push(contact.mu);
                self.f_min.push(contact.f_min);
                self.axes.push(axes);
                self.owner.push((c, p));
            }
        }
        Ok(())
    }

    /// Friction rows `T f ≤ t`: appends `5k` rows of width `width` (row-major) with `T` placed
    /// at column `col`, scaled by `scale`; and their right sides (`t`) to `rhs`.
    pub fn friction_rows(
        &self,
        width: usize,
        col: usize,
        scale: f64,
        rows: &mut Vec<f64>,
        rhs: &mut Vec<f64>,
    ) {
        for i in 0..self.k {
            for (r, face) in self.faces(i).iter().enumerate() {
                let start = rows.len();
                rows.resize(start + width, 0.0);
                for d in 0..3 {
                    rows[start + col + 3 * i + d] = scale * face[d];
                }
                rhs.push(if r == ROWS_PER_POINT - 1 {
                    -self.f_min[i]
                } else {
                    0.0
                });
            }
        }
    }

    /// The rows of `T` at point `i` (world frame): `(±t1 ± t2 − μ n) · f ≤ 0` and
    /// `−n · f ≤ −f_min`.
    fn faces(&self, i: usize) -> [Vector3<f64>; ROWS_PER_POINT] {
        let (mu, axes) = (self.mu[i], &self.axes[i]);
        let (t1, t2, n) = (axes.column(0), axes.column(1), axes.column(2));
        [
            t1 + t2 - n * mu,
            t1 - t2 - n * mu,
            -t1 + t2 - n * mu,
            -t1 - t2 - n * mu,
            -n,
        ]
    }

    /// `T M` for `M` row-major `3k x cols`: row `r` of the product into
    /// `out[r * stride..r * stride + cols]` (`5k` rows).
    pub fn friction_times(&self, m: &[f64], cols: usize, out: &mut [f64], stride: usize) {
        for i in 0..self.k {
            let block = &m[3 * i * cols..3 * (i + 1) * cols];
            let (m0, rest) = block.split_at(cols);
            let (m1, m2) = rest.split_at(cols);
            for (r, face) in self.faces(i).iter().enumerate() {
                let at = (ROWS_PER_POINT * i + r) * stride;
                let row = &mut out[at..at + cols];
                for (j, o) in row.iter_mut().enumerate() {
                    *o = face[0] * m0[j] + face[1] * m1[j] + face[2] * m2[j];
                }
            }
        }
    }

    /// `T f − t` for a stacked force `f`, into `out` (`5k` values).
    pub fn friction_values(&self, f: &[f64], out: &mut Vec<f64>) {
        self.friction_product(f, out);
        for i in 0..self.k {
            out[5 * i + 4] += self.f_min[i];
        }
    }

    /// `T f` (no right side), into `out` (`5k` values).
    pub fn friction_product(&self, f: &[f64], out: &mut Vec<f64>) {
        out.clear();
        for i in 0..self.k {
            // The force's components along t1, t2, n (on the floor: f_x, f_y, f_z).
            let fi = Vector3::new(f[3 * i], f[3 * i + 1], f[3 * i + 2]);
            let (fx, fy, fz) = if self.axes[i] == Matrix3::identity() {
                (fi.x, fi.y, fi.z)
            } else {
                let local = self.axes[i].tr_mul(&fi);
                (local.x, local.y, local.z)
            };
            let mu = self.mu[i];
            out.extend([
                fx + fy - mu * fz,
                fx - fy - mu * fz,
                -fx + fy - mu * fz,
                -fx - fy - mu * fz,
                -fz,
            ]);
        }
    }

    /// `J_Caᵀ f` of limited joint `l`.
    pub fn torque_of(&self, l: usize, f: &[f64]) -> f64 {
        let cols = 3 * self.k;
        self.jat[l * cols..(l + 1) * cols]
            .iter()
            .zip(f)
            .map(|(j, f)| j * f)
            .sum()
    }
}
