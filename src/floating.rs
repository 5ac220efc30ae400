//! Floating-base paths: `q = [x y z qx qy qz qw, joints…]` (Pinocchio's free-flyer), with the
//! rotation interpolated on SO(3) and derivatives in the velocity convention of the dynamics
//! (`v = [linear; angular]` of the base in the base frame, then joint rates).
//!
//! The base position and the joints follow cubic splines; the rotation is
//! `R(s) = R_0 exp([φ(s)])` with `φ` a cubic spline through the rotation vectors
//! `φ_i = log(R_0ᵀ R_i)`. Then `ω = J_r(φ) φ'` (the right Jacobian of SO(3)),
//! `v = Rᵀ p'`, and their `s`-derivatives are exact.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use topp::{BoundaryCondition, CubicSpline, Path, PathError};

/// A floating-base path through configurations `[p, quaternion (x, y, z, w), joints]`.
#[derive(Clone, Debug)]
pub struct FloatingPath {
    /// Base position (3), rotation vector (3), then the joints: one spline.
    spline: CubicSpline,
    r0: UnitQuaternion<f64>,
    joints: usize,
}

impl FloatingPath {
    /// The path through `waypoints` (row-major, `nq = 7 + joints` values per row) at `ss`.
    /// Quaternions are normalised; every waypoint's rotation must be less than π − 1e-6 away
    /// from the first one.
    pub fn new(
        ss: &[f64],
        waypoints: &[f64],
        nq: usize,
        bc: &BoundaryCondition,
    ) -> Result<FloatingPath, PathError> {
        if nq < 7 || waypoints.len() != ss.len() * nq {
            return Err(PathError::Shape(format!(
                "floating-base waypoints need rows of nq ≥ 7 values, got {} values for {} points",
                waypoints.len(),
                ss.len()
            )));
        }
        let joints = nq - 7;
        let rotation = |i: usize| -> Result<UnitQuaternion<f64>, PathError> {
            let w = &waypoints[i * nq..(i + 1) * nq];
            let norm = (w[3] * w[3] + w[4] * w[4] + w[5] * w[5] + w[6] * w[6]).sqrt();
            if !(norm > 1e-9 && norm.is_finite()) {
                return Err(PathError::Quaternion {
                    index: i,
                    reason: format!("norm {norm}"),
                });
            }
            Ok(UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                w[6], w[3], w[4], w[5],
            )))
        };
        // Rotations as quaternions: their logarithm stays accurate for small angles (the
        // matrix one, through acos of the trace, loses half the digits there).
        let r0 = rotation(0)?;
        let dim = 6 + joints;
        let mut values = Vec::with_capacity(ss.len() * dim);
        for i in 0..ss.len() {
            let w = &waypoints[i * nq..(i + 1) * nq];
            let phi = (r0.inverse() * rotation(i)?).scaled_axis();
            if phi.norm() > std::f64::consts::PI - 1e-6 {
                return Err(PathError::Quaternion {
                    index: i,
                    reason: format!(
                        "rotation {:.3} rad away from the first waypoint's (at most π)",
                        phi.norm()
                    ),
                });
            }
            values.extend_from_slice(&w[..3]);
            values.extend_from_slice(phi.as_slice());
            values.extend_from_slice(&w[7..]);
        }
        let bc = match bc {
            BoundaryCondition::Clamped { .. } => {
                return Err(PathError::Shape(
                    "clamped end derivatives are not available for floating-base paths".into(),
                ))
            }
            other => other.clone(),
        };
        Ok(FloatingPath {
            spline: CubicSpline::new(ss, &values, dim, &bc)?,
            r0,
            joints,
        })
    }

    /// From a time-sampled floating-base trajectory: `s` is the original time.
    pub fn from_samples(t: &[f64], q: &[f64], nq: usize) -> Result<FloatingPath, PathError> {
        FloatingPath::new(t, q, nq, &BoundaryCondition::NotAKnot)
    }

    pub fn knots(&self) -> &[f64] {
        self.spline.knots()
    }
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// `A = (1 − cos θ)/θ²`, `B = (θ − sin θ)/θ³` and `(dA/dθ)/θ`, `(dB/dθ)/θ`, stable near 0.
fn coefficients(theta: f64) -> (f64, f64, f64, f64) {
    let t2 = theta * theta;
    if theta < 1e-3 {
        (
            0.5 - t2 / 24.0,
            1.0 / 6.0 - t2 / 120.0,
            -1.0 / 12.0 + t2 / 180.0,
            -1.0 / 60.0 + t2 / 1260.0,
        )
    } else {
        let (s, c) = theta.sin_cos();
        let a = (1.0 - c) / t2;
        let b = (theta - s) / (t2 * theta);
        let da = (theta * s - 2.0 * (1.0 - c)) / (t2 * t2);
        let db = (3.0 * s - theta * c - 2.0 * theta) / (t2 * t2 * theta);
        (a, b, da, db)
    }
}

/// `(da/dθ)/θ` and `(db/dθ)/θ` for [`coefficients`]' `a = (dA/dθ)/θ` and `b = (dB/dθ)/θ`:
/// along the path `a' = (da/dθ)/θ · φ·φ'` (and `b'`). Their closed forms cancel to `θ⁶` of
/// their terms near 0, so below `θ = 1` they come from the series
/// `Σ_{k≥2} (−1)^k 2k (2k − 2) θ^{2k−4} / (2k + 2)!` (and `(2k + 3)!` for `B`).
fn second_coefficients(theta: f64) -> (f64, f64) {
    let t2 = theta * theta;
    if theta < 1.0 {
        // Ten terms: the next is below 1e-21 at θ = 1. `factorial` is (2k + 2)!.
        let (mut a, mut b, mut power, mut factorial, mut sign) = (0.0, 0.0, 1.0, 720.0, 1.0);
        for k in (2..12).map(|k| k as f64) {
            let weight = sign * 2.0 * k * (2.0 * k - 2.0) * power;
            a += weight / factorial;
            b += weight / (factorial * (2.0 * k + 3.0));
            factorial *= (2.0 * k + 3.0) * (2.0 * k + 4.0);
            power *= t2;
            sign = -sign;
        }
        (a, b)
    } else {
        let (s, c) = theta.sin_cos();
        let a = (t2 * c - 5.0 * theta * s + 8.0 - 8.0 * c) / (t2 * t2 * t2);
        let b = (t2 * s + 7.0 * theta * c + 8.0 * theta - 15.0 * s) / (t2 * t2 * t2 * theta);
        (a, b)
    }
}

impl Path for FloatingPath {
    fn nq(&self) -> usize {
        7 + self.joints
    }
    fn nv(&self) -> usize {
        6 + self.joints
    }
    fn s_start(&self) -> f64 {
        self.spline.knots()[0]
    }
    fn s_end(&self) -> f64 {
        *self.spline.knots().last().expect("a spline has knots")
    }
    fn eval(&self, s: f64, q: &mut [f64], qs: &mut [f64], qss: &mut [f64]) {
        // The spline's values [p, φ, joints] land in the output buffers, then are recomposed
        // in place (q has one slot more than the spline: the joints move up by one).
        let dim = 6 + self.joints;
        self.spline.eval(s, &mut q[..dim], qs, qss);
        let p1 = Vector3::new(qs[0], qs[1], qs[2]);
        let p2 = Vector3::new(qss[0], qss[1], qss[2]);
        let phi = Vector3::new(q[3], q[4], q[5]);
        let phi1 = Vector3::new(qs[3], qs[4], qs[5]);
        let phi2 = Vector3::new(qss[3], qss[4], qss[5]);
        let rotation = self.r0 * UnitQuaternion::from_scaled_axis(phi);
        let theta = phi.norm();
        let (a, b, da, db) = coefficients(theta);
        let (sp, sp1) = (skew(&phi), skew(&phi1));
        let jr = Matrix3::identity() - sp * a + sp * sp * b;
        let omega = jr * phi1;
        // dJ_r/ds = −A' [φ] − A [φ'] + B' [φ]² + B ([φ'][φ] + [φ][φ']), with A' = (dA/dθ / θ) φ·φ'.
        let dot = phi.dot(&phi1);
        let djr = -sp * (da * dot) - sp1 * a + sp * sp * (db * dot) + (sp1 * sp + sp * sp1) * b;
        let omega1 = jr * phi2 + djr * phi1;
        let rt = rotation.inverse();
        let v = rt * p1;
        let v1 = rt * p2 - omega.cross(&v);
        q.copy_within(6..dim, 7);
        q[3..7].copy_from_slice(&[rotation.i, rotation.j, rotation.k, rotation.w]);
        qs[..3].copy_from_slice(v.as_slice());
        qs[3..6].copy_from_slice(omega.as_slice());
        qss[..3].copy_from_slice(v1.as_slice());
        qss[3..6].copy_from_slice(omega1.as_slice());
    }
    /// The joints' third derivatives are the spline's; the base's are `v''` and `ω''` of
    /// [`Path::eval`]'s `v = Rᵀ p'` and `ω = J_r(φ) φ'`:
    /// `v'' = Rᵀ p''' − ω × Rᵀ p'' − ω' × v − ω × v'` and `ω'' = J_r φ''' + 2 J_r' φ'' + J_r'' φ'`.
    fn third(&self, s: f64, toward: f64, qsss: &mut [f64]) -> bool {
        self.spline.third(s, toward, qsss);
        let mut jet = [[0.0; 4]; 6];
        self.spline.jets(s, toward, &mut jet);
        let p = |k: usize| Vector3::new(jet[0][k], jet[1][k], jet[2][k]);
        let f = |k: usize| Vector3::new(jet[3][k], jet[4][k], jet[5][k]);
        let (phi, phi1, phi2, phi3) = (f(0), f(1), f(2), f(3));
        let theta = phi.norm();
        let (a, b, da, db) = coefficients(theta);
        let (dda, ddb) = second_coefficients(theta);
        let (sp, sp1, sp2) = (skew(&phi), skew(&phi1), skew(&phi2));
        // A, B and their first and second s-derivatives.
        let (dot1, dot2) = (phi.dot(&phi1), phi1.dot(&phi1) + phi.dot(&phi2));
        let (a1, b1) = (da * dot1, db * dot1);
        let (a2, b2) = (dda * dot1 * dot1 + da * dot2, ddb * dot1 * dot1 + db * dot2);
        let mixed = sp1 * sp + sp * sp1;
        let jr = Matrix3::identity() - sp * a + sp * sp * b;
        let djr = -sp * a1 - sp1 * a + sp * sp * b1 + mixed * b;
        let ddjr = -sp * a2 - sp1 * (2.0 * a1) - sp2 * a
            + sp * sp * b2
            + mixed * (2.0 * b1)
            + (sp2 * sp + sp1 * sp1 * 2.0 + sp * sp2) * b;
        let omega = jr * phi1;
        let omega1 = jr * phi2 + djr * phi1;
        let omega2 = jr * phi3 + djr * phi2 * 2.0 + ddjr * phi1;
        let rt = (self.r0 * UnitQuaternion::from_scaled_axis(phi)).inverse();
        let (v, p2) = (rt * p(1), rt * p(2));
        let v1 = p2 - omega.cross(&v);
        let v2 = rt * p(3) - omega.cross(&p2) - omega1.cross(&v) - omega.cross(&v1);
        qsss[..3].copy_from_slice(v2.as_slice());
        qsss[3..6].copy_from_slice(omega2.as_slice());
        true
    }
    /// The splines' interior knots: their third derivatives jump there, and `q_ss` has a kink.
    fn third_jumps(&self, from: f64, to: f64, out: &mut Vec<f64>) {
        out.extend(self.spline.knots().iter().filter(|&&k| from < k && k < to));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path() -> FloatingPath {
        // Three waypoints with base rotations up to ~1.3 rad and two joints.
        let quat = |axis: Vector3<f64>, angle: f64| {
            UnitQuaternion::from_scaled_axis(axis.normalize() * angle)
        };
        let mut wp = Vec::new();
        for (i, (p, r)) in [
            ([0.0, 0.0, 0.8], quat(Vector3::new(0.0, 0.0, 1.0), 0.2)),
            ([0.3, -0.1, 0.75], quat(Vector3::new(1.0, 2.0, 0.5), 0.9)),
            ([0.5, 0.2, 0.9], quat(Vector3::new(-1.0, 0.3, 1.0), 1.3)),
            ([0.7, 0.1, 0.85], quat(Vector3::new(0.2, -1.0, 0.4), 0.4)),
        ]
        .iter()
        .enumerate()
        {
            wp.extend_from_slice(p);
            wp.extend_from_slice(&[r.i, r.j, r.k, r.w]);
            wp.extend_from_slice(&[0.1 * i as f64, -0.3 * i as f64 * i as f64]);
        }
        FloatingPath::new(&[0.0, 0.4, 1.1, 1.5], &wp, 9, &BoundaryCondition::NotAKnot).unwrap()
    }

    fn state(p: &FloatingPath, s: f64) -> ([f64; 9], [f64; 8], [f64; 8]) {
        let (mut q, mut qs, mut qss) = ([0.0; 9], [0.0; 8], [0.0; 8]);
        p.eval(s, &mut q, &mut qs, &mut qss);
        (q, qs, qss)
    }

    fn rot(q: &[f64]) -> UnitQuaternion<f64> {
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]))
    }

    #[test]
    fn passes_through_the_waypoints() {
        let p = path();
        let (q, _, _) = state(&p, 1.1);
        let expected =
            UnitQuaternion::from_scaled_axis(Vector3::new(-1.0, 0.3, 1.0).normalize() * 1.3);
        assert!((Vector3::new(q[0], q[1], q[2]) - Vector3::new(0.5, 0.2, 0.9)).norm() < 1e-12);
        assert!(rot(&q).angle_to(&expected) < 1e-12);
        assert!((q[8] + 1.2).abs() < 1e-12);
    }

    #[test]
    fn third_derivatives_match_finite_differences_of_the_second() {
        // Inside segments (the spline's third derivatives jump at its knots, 0.4 and 1.1),
        // and at a knot from either side; rotations from 0.2 to 1.3 rad, so both forms of
        // the coefficients are taken.
        let p = path();
        let h = 1e-5;
        let qss_at = |s: f64| state(&p, s).2;
        for (s, toward) in [
            (0.05, 1.5),
            (0.37, 1.5),
            (0.8, 0.0),
            (1.3, 1.5),
            (0.4, 1.5),
            (0.4, 0.0),
        ] {
            let mut qsss = [0.0; 8];
            assert!(p.third(s, toward, &mut qsss));
            // One-sided at a knot, central elsewhere: Richardson on steps h and 2h.
            let side = if (s - 0.4f64).abs() < 1e-12 {
                (toward - s).signum()
            } else {
                0.0
            };
            let fd = |h: f64| -> Vec<f64> {
                if side == 0.0 {
                    let (a, b) = (qss_at(s + h), qss_at(s - h));
                    (0..8).map(|k| (a[k] - b[k]) / (2.0 * h)).collect()
                } else {
                    let (a, b) = (qss_at(s + side * h), qss_at(s));
                    (0..8).map(|k| side * (a[k] - b[k]) / h).collect()
                }
            };
            let (f1, f2) = (fd(h), fd(2.0 * h));
            for k in 0..8 {
                let estimate = if side == 0.0 {
                    (4.0 * f1[k] - f2[k]) / 3.0
                } else {
                    2.0 * f1[k] - f2[k]
                };
                assert!(
                    (qsss[k] - estimate).abs() < 1e-6 * (1.0 + estimate.abs()),
                    "qsss {k} at {s} toward {toward}: {} vs {estimate}",
                    qsss[k]
                );
            }
        }
    }

    #[test]
    fn the_second_coefficients_are_continuous_where_their_form_changes() {
        // The series below θ = 1, the closed forms above: they agree there, and the series
        // is the closed form's limit at small θ.
        let (below, above) = (second_coefficients(1.0 - 1e-12), second_coefficients(1.0));
        assert!((below.0 - above.0).abs() < 1e-12 && (below.1 - above.1).abs() < 1e-12);
        let (a, b) = second_coefficients(0.0);
        assert!((a - 1.0 / 90.0).abs() < 1e-16 && (b - 1.0 / 630.0).abs() < 1e-16);
    }

    #[test]
    fn derivatives_match_finite_differences_in_the_velocity_convention() {
        let p = path();
        let h = 1e-6;
        for s in [0.05, 0.37, 0.8, 1.3] {
            let (qm, qsm, _) = state(&p, s - h);
            let (q0, qs0, qss0) = state(&p, s);
            let (qp, qsp, _) = state(&p, s + h);
            let r = rot(&q0);
            // Base linear velocity in the base frame; angular velocity in the base frame at s,
            // from the rotations to s ± h seen from s.
            let v = r.inverse()
                * (Vector3::new(qp[0] - qm[0], qp[1] - qm[1], qp[2] - qm[2]) / (2.0 * h));
            let w = ((r.inverse() * rot(&qp)).scaled_axis()
                - (r.inverse() * rot(&qm)).scaled_axis())
                / (2.0 * h);
            for k in 0..3 {
                assert!(
                    (qs0[k] - v[k]).abs() < 1e-7,
                    "v {k} at {s}: {} vs {}",
                    qs0[k],
                    v[k]
                );
                assert!(
                    (qs0[3 + k] - w[k]).abs() < 1e-7,
                    "w {k} at {s}: {} vs {}",
                    qs0[3 + k],
                    w[k]
                );
            }
            // q_ss is the s-derivative of the components of q_s.
            for k in 0..8 {
                let fd = (qsp[k] - qsm[k]) / (2.0 * h);
                assert!(
                    (qss0[k] - fd).abs() < 1e-6,
                    "qss {k} at {s}: {} vs {fd}",
                    qss0[k]
                );
            }
        }
    }

    #[test]
    fn sampled_for_q_s_alone_the_path_holds_the_same_q_s() {
        use topp::{Reads, SampledPath};
        let p = path();
        let grid = [0.0, 0.3, 0.9, 1.3];
        let (full, part) = (
            SampledPath::new(&p, &grid),
            SampledPath::reading(&p, &grid, Reads::QS),
        );
        assert_eq!(full.qs, part.qs);
        assert!(
            part.q.is_empty()
                && part.qss.is_empty()
                && part.point(2).q.is_empty()
                && part.point(2).qs == full.point(2).qs
        );
    }

    #[test]
    fn rejects_bad_quaternions() {
        let wp = [
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        ];
        assert!(matches!(
            FloatingPath::new(&[0.0, 1.0], &wp, 7, &BoundaryCondition::NotAKnot),
            Err(PathError::Quaternion { index: 0, .. })
        ));
    }
}
