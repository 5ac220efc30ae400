//! Spatial algebra: rigid transforms, motion and force vectors, rigid-body inertias.
//!
//! Conventions follow Pinocchio: spatial vectors are `[linear; angular]`, a transform `aMb`
//! maps coordinates in frame `b` to frame `a` (`p_a = R p_b + t`), a motion vector holds the
//! velocity of the point at the frame origin, a force vector holds the moment about the frame
//! origin. Everything is fixed-size so that it stays on the stack.

use nalgebra::{Matrix3, Matrix4, Vector3, Vector6};

/// Skew-symmetric matrix `[v]` with `[v] w = v × w`.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation of `angle` radians about the unit vector `axis` (Rodrigues' formula).
#[inline]
pub fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    axis_sin_cos(axis, s, c)
}

/// [`axis_angle`] with the angle's sine `s` and cosine `c` given.
#[inline]
pub(crate) fn axis_sin_cos(axis: &Vector3<f64>, s: f64, c: f64) -> Matrix3<f64> {
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    Matrix3::new(
        t * x * x + c,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        t * y * y + c,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        t * z * z + c,
    )
}

/// Rotation matrix of a quaternion given as `(x, y, z, w)`, normalised first.
#[inline]
pub fn quaternion_matrix(x: f64, y: f64, z: f64, w: f64) -> Matrix3<f64> {
    let n = (x * x + y * y + z * z + w * w).sqrt();
    let (x, y, z, w) = (x / n, y / n, z / n, w / n);
    Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - z * w),
        2.0 * (x * z + y * w),
        2.0 * (x * y + z * w),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - x * w),
        2.0 * (x * z - y * w),
        2.0 * (y * z + x * w),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// Rotation from URDF roll-pitch-yaw angles: `Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn rpy_matrix(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// The product `a b` of two 3 x 3 matrices, written out on scalars (kept in registers; the
/// generic product goes through memory).
#[inline(always)]
pub fn mul3(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix3<f64> {
    let e =
        |i: usize, j: usize| a[(i, 0)] * b[(0, j)] + a[(i, 1)] * b[(1, j)] + a[(i, 2)] * b[(2, j)];
    Matrix3::new(
        e(0, 0),
        e(0, 1),
        e(0, 2),
        e(1, 0),
        e(1, 1),
        e(1, 2),
        e(2, 0),
        e(2, 1),
        e(2, 2),
    )
}

/// `R S Rᵀ` for a symmetric `S` in 36 multiplications instead of 45: with `σ = S₂₂`,
/// `S − σI = L + Lᵀ` for `L` lower triangular with zero last column, so that
/// `R S Rᵀ = B Rᵀ + R Bᵀ + σI` with `B = R L` of two non-zero columns.
#[inline]
pub fn rotate_symmetric(r: &Matrix3<f64>, s: &Matrix3<f64>) -> Matrix3<f64> {
    let sigma = s.m33;
    let (l00, l10, l20) = (0.5 * (s.m11 - sigma), s.m21, s.m31);
    let (l11, l21) = (0.5 * (s.m22 - sigma), s.m32);
    // Rows of B = R L (its third column is zero) and the first two columns of R.
    let b = |i: usize| {
        let (r0, r1, r2) = (r[(i, 0)], r[(i, 1)], r[(i, 2)]);
        (r0 * l00 + r1 * l10 + r2 * l20, r1 * l11 + r2 * l21, r0, r1)
    };
    let ((b00, b01, r00, r01), (b10, b11, r10, r11), (b20, b21, r20, r21)) = (b(0), b(1), b(2));
    let xx = 2.0 * (b00 * r00 + b01 * r01) + sigma;
    let yy = 2.0 * (b10 * r10 + b11 * r11) + sigma;
    let zz = 2.0 * (b20 * r20 + b21 * r21) + sigma;
    let xy = b00 * r10 + b01 * r11 + r00 * b10 + r01 * b11;
    let xz = b00 * r20 + b01 * r21 + r00 * b20 + r01 * b21;
    let yz = b10 * r20 + b11 * r21 + r10 * b20 + r11 * b21;
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// A rigid transform `aMb`: `rotation` is `aRb`, `translation` the origin of `b` in `a`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SE3 {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

impl Default for SE3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl SE3 {
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// Composition `self * other` (`aMb * bMc = aMc`).
    #[inline]
    pub fn compose(&self, other: &SE3) -> SE3 {
        SE3 {
            rotation: mul3(&self.rotation, &other.rotation),
            translation: self.rotation * other.translation + self.translation,
        }
    }

    /// The inverse transform `bMa`.
    #[inline]
    pub fn inverse(&self) -> SE3 {
        let rt = self.rotation.transpose();
        SE3 {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// Maps a point given in `b` to `a`.
    #[inline]
    pub fn act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    /// Maps a motion vector expressed in `b` to `a`.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let angular = self.rotation * m.angular;
        Motion {
            linear: self.rotation * m.linear + self.translation.cross(&angular),
            angular,
        }
    }

    /// Maps a motion vector expressed in `a` to `b`.
    #[inline]
    pub fn act_inv_motion(&self, m: &Motion) -> Motion {
        let rt = self.rotation.transpose();
        Motion {
            linear: rt * (m.linear - self.translation.cross(&m.angular)),
            angular: rt * m.angular,
        }
    }

    /// Maps a force vector expressed in `b` to `a`.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let linear = self.rotation * f.linear;
        Force {
            linear,
            angular: self.rotation * f.angular + self.translation.cross(&linear),
        }
    }

    /// Maps a force vector expressed in `a` to `b`.
    #[inline]
    pub fn act_inv_force(&self, f: &Force) -> Force {
        let rt = self.rotation.transpose();
        Force {
            linear: rt * f.linear,
            angular: rt * (f.angular - self.translation.cross(&f.linear)),
        }
    }

    /// The 4 x 4 homogeneous matrix.
    pub fn to_homogeneous(&self) -> Matrix4<f64> {
        let mut h = Matrix4::identity();
        h.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        h.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.translation);
        h
    }
}

/// A spatial motion vector (twist or spatial acceleration): `linear` is the velocity of the
/// point at the frame origin, `angular` the angular velocity.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    pub linear: Vector3<f64>,
    pub angular: Vector3<f64>,
}

impl Motion {
    pub fn zero() -> Self {
        Self {
            linear: Vector3::zeros(),
            angular: Vector3::zeros(),
        }
    }

    pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
        Self { linear, angular }
    }

    /// `[linear; angular]` as one 6-vector.
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.linear.x,
            self.linear.y,
            self.linear.z,
            self.angular.x,
            self.angular.y,
            self.angular.z,
        )
    }

    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self {
            linear: Vector3::new(v[0], v[1], v[2]),
            angular: Vector3::new(v[3], v[4], v[5]),
        }
    }

    /// Motion cross product `self × m` (the derivative of `m` in a frame moving with `self`).
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            linear: self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
            angular: self.angular.cross(&m.angular),
        }
    }

    /// Dual cross product `self ×* f`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            linear: self.angular.cross(&f.linear),
            angular: self.angular.cross(&f.angular) + self.linear.cross(&f.linear),
        }
    }

    #[inline]
    pub fn scaled(&self, k: f64) -> Motion {
        Motion {
            linear: self.linear * k,
            angular: self.angular * k,
        }
    }

    #[inline]
    pub fn add(&self, m: &Motion) -> Motion {
        Motion {
            linear: self.linear + m.linear,
            angular: self.angular + m.angular,
        }
    }

    /// Power pairing `self · f` (`linear · f.linear + angular · f.angular`).
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.linear.dot(&f.linear) + self.angular.dot(&f.angular)
    }
}

/// A spatial force (wrench): `linear` is the force, `angular` the moment about the frame origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    pub linear: Vector3<f64>,
    pub angular: Vector3<f64>,
}

impl Force {
    pub fn zero() -> Self {
        Self {
            linear: Vector3::zeros(),
            angular: Vector3::zeros(),
        }
    }

    #[inline]
    pub fn add(&self, f: &Force) -> Force {
        Force {
            linear: self.linear + f.linear,
            angular: self.angular + f.angular,
        }
    }

    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.linear.x,
            self.linear.y,
            self.linear.z,
            self.angular.x,
            self.angular.y,
            self.angular.z,
        )
    }
}

/// A rigid-body inertia about a frame origin: `mass`, first moment `lever = mass * com` and the
/// rotational inertia `rotational` about the origin (not the centre of mass). This form makes
/// the sum of two inertias a plain sum, with no division by a mass that may be zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    pub mass: f64,
    pub lever: Vector3<f64>,
    pub rotational: Matrix3<f64>,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            lever: Vector3::zeros(),
            rotational: Matrix3::zeros(),
        }
    }

    /// From a mass, a centre of mass and the rotational inertia about the centre of mass, all
    /// in the same frame.
    pub fn from_com(mass: f64, com: Vector3<f64>, inertia_at_com: Matrix3<f64>) -> Self {
        let sc = skew(&com);
        Self {
            mass,
            lever: com * mass,
            rotational: inertia_at_com - sc * sc * mass,
        }
    }

    /// The centre of mass (zero for a massless body).
    pub fn com(&self) -> Vector3<f64> {
        if self.mass > 0.0 {
            self.lever / self.mass
        } else {
            Vector3::zeros()
        }
    }

    /// Rotational inertia about the centre of mass.
    pub fn inertia_at_com(&self) -> Matrix3<f64> {
        if self.mass > 0.0 {
            let c = self.com();
            let sc = skew(&c);
            self.rotational + sc * sc * self.mass
        } else {
            self.rotational
        }
    }

    #[inline]
    pub fn add(&self, o: &Inertia) -> Inertia {
        Inertia {
            mass: self.mass + o.mass,
            lever: self.lever + o.lever,
            rotational: self.rotational + o.rotational,
        }
    }

    /// Momentum `I m` of a body moving with twist `m` (both in this inertia's frame).
    #[inline]
    pub fn apply(&self, m: &Motion) -> Force {
        Force {
            linear: m.linear * self.mass + m.angular.cross(&self.lever),
            angular: self.rotational * m.angular + self.lever.cross(&m.linear),
        }
    }

    /// This inertia, given in frame `b`, expressed in frame `a` through `aMb`:
    /// `I_a = R I_b Rᵀ − ([Rh][t] + [t][Rh]) − m [t]²`, written out on the six distinct entries.
    #[inline]
    pub fn transformed(&self, a_m_b: &SE3) -> Inertia {
        let r = &a_m_b.rotation;
        let (tx, ty, tz) = (
            a_m_b.translation.x,
            a_m_b.translation.y,
            a_m_b.translation.z,
        );
        let m = self.mass;
        let rh = r * self.lever;
        let (hx, hy, hz) = (rh.x, rh.y, rh.z);
        let rot = rotate_symmetric(r, &self.rotational);
        let diag = 2.0 * (hx * tx + hy * ty + hz * tz) + m * (tx * tx + ty * ty + tz * tz);
        let xx = rot.m11 - 2.0 * hx * tx - m * tx * tx + diag;
        let yy = rot.m22 - 2.0 * hy * ty - m * ty * ty + diag;
        let zz = rot.m33 - 2.0 * hz * tz - m * tz * tz + diag;
        let xy = rot.m12 - (hx * ty + tx * hy) - m * tx * ty;
        let xz = rot.m13 - (hx * tz + tx * hz) - m * tx * tz;
        let yz = rot.m23 - (hy * tz + ty * hz) - m * ty * tz;
        Inertia {
            mass: m,
            lever: Vector3::new(hx + m * tx, hy + m * ty, hz + m * tz),
            rotational: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
        }
    }
}

/// A rigid-body inertia in centre-of-mass form: `mass`, centre of mass `com` and rotational
/// inertia `at_com` about it, in one frame. Moving it to another frame ([`Self::transformed`])
/// costs about a third less than moving an [`Inertia`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CentroidalInertia {
    pub mass: f64,
    pub com: Vector3<f64>,
    pub at_com: Matrix3<f64>,
}

impl From<&Inertia> for CentroidalInertia {
    fn from(inertia: &Inertia) -> Self {
        Self {
            mass: inertia.mass,
            com: inertia.com(),
            at_com: inertia.inertia_at_com(),
        }
    }
}

impl CentroidalInertia {
    /// This inertia, given in frame `b`, as an [`Inertia`] about the origin of frame `a`
    /// through `aMb`: with `c = R com + t`, `I_a = R I_c Rᵀ + m (|c|² 1 − c cᵀ)`.
    #[inline]
    pub fn transformed(&self, a_m_b: &SE3) -> Inertia {
        let m = self.mass;
        let c = a_m_b.act_point(&self.com);
        let h = c * m;
        let rot = rotate_symmetric(&a_m_b.rotation, &self.at_com);
        let (hx, hy, hz) = (h.x * c.x, h.y * c.y, h.z * c.z);
        let xy = rot.m12 - h.x * c.y;
        let xz = rot.m13 - h.x * c.z;
        let yz = rot.m23 - h.y * c.z;
        Inertia {
            mass: m,
            lever: h,
            rotational: Matrix3::new(
                rot.m11 + hy + hz,
                xy,
                xz,
                xy,
                rot.m22 + hx + hz,
                yz,
                xz,
                yz,
                rot.m33 + hx + hy,
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_se3() -> SE3 {
        SE3::new(
            axis_angle(&Vector3::new(1.0, 2.0, -0.5).normalize(), 0.7),
            Vector3::new(0.3, -0.2, 1.1),
        )
    }

    #[test]
    fn motion_and_force_transforms_round_trip() {
        let x = sample_se3();
        let m = Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.5, 0.4, 0.2));
        let back = x.act_inv_motion(&x.act_motion(&m));
        assert!((back.to_vector() - m.to_vector()).norm() < 1e-14);
        let f = Force {
            linear: Vector3::new(0.1, 0.2, 0.3),
            angular: Vector3::new(1.0, -1.0, 2.0),
        };
        let fb = x.act_inv_force(&x.act_force(&f));
        assert!((fb.to_vector() - f.to_vector()).norm() < 1e-14);
        // Power is frame-independent.
        assert!((x.act_motion(&m).dot(&x.act_force(&f)) - m.dot(&f)).abs() < 1e-13);
    }

    #[test]
    fn transformed_inertia_matches_direct_construction() {
        let x = sample_se3();
        let ic = Matrix3::new(0.3, 0.01, 0.02, 0.01, 0.2, -0.03, 0.02, -0.03, 0.25);
        let c = Vector3::new(0.05, -0.1, 0.2);
        let inertia = Inertia::from_com(2.5, c, ic);
        let direct = Inertia::from_com(
            2.5,
            x.act_point(&c),
            x.rotation * ic * x.rotation.transpose(),
        );
        let moved = inertia.transformed(&x);
        assert!((moved.lever - direct.lever).norm() < 1e-13);
        assert!((moved.rotational - direct.rotational).norm() < 1e-13);
        // Momentum transforms as a force: I_a (X m) = X* (I_b m).
        let m = Motion::new(Vector3::new(0.3, -0.7, 0.1), Vector3::new(1.0, 0.5, -2.0));
        let lhs = moved.apply(&x.act_motion(&m));
        let rhs = x.act_force(&inertia.apply(&m));
        assert!((lhs.to_vector() - rhs.to_vector()).norm() < 1e-13);
        assert!((moved.inertia_at_com() - x.rotation * ic * x.rotation.transpose()).norm() < 1e-13);
        // The centre-of-mass form moves to the same inertia.
        let centroidal = CentroidalInertia::from(&inertia).transformed(&x);
        assert!((centroidal.lever - moved.lever).norm() < 1e-13);
        assert!((centroidal.rotational - moved.rotational).norm() < 1e-13);
        assert!(centroidal.rotational == centroidal.rotational.transpose());
    }

    #[test]
    fn rotate_symmetric_is_r_s_rt() {
        let r = sample_se3().rotation;
        let s = Matrix3::new(0.3, 0.01, 0.02, 0.01, 0.2, -0.03, 0.02, -0.03, 0.25);
        let rotated = rotate_symmetric(&r, &s);
        assert!((rotated - r * s * r.transpose()).norm() < 1e-15);
        assert!(rotated == rotated.transpose());
    }

    #[test]
    fn rpy_and_quaternion_agree_with_axis_angle() {
        let r = rpy_matrix(0.3, 0.0, 0.0);
        assert!((r - axis_angle(&Vector3::x(), 0.3)).norm() < 1e-15);
        let r = rpy_matrix(0.0, 0.0, -1.2);
        assert!((r - axis_angle(&Vector3::z(), -1.2)).norm() < 1e-15);
        let (s, c) = (0.35f64).sin_cos();
        let q = quaternion_matrix(0.0, s, 0.0, c);
        assert!((q - axis_angle(&Vector3::y(), 0.7)).norm() < 1e-15);
    }
}
