//! Joint models: the transform a joint adds for a configuration and its motion subspace.
//!
//! Every supported joint has a constant motion subspace `S` in its own (child) frame, so the
//! joint twist is `S v` and the generalised force on it is `Sᵀ f`.

use crate::spatial::{axis_angle, axis_sin_cos, quaternion_matrix, Force, Motion, SE3};
use nalgebra::{Matrix3, Vector3};

/// The kind of a joint, with its axis in the joint frame (unit length).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    /// The universe (joint 0): no degree of freedom.
    Universe,
    /// Rotation about `axis`; `q` is the angle in radians. URDF `revolute` and `continuous`
    /// (a continuous joint is one angle here, not Pinocchio's `(cos, sin)` pair).
    Revolute { axis: Vector3<f64> },
    /// Translation along `axis`; `q` in metres.
    Prismatic { axis: Vector3<f64> },
    /// Pinocchio's free-flyer: `q = [x y z qx qy qz qw]` (position of the base origin in the
    /// parent frame, unit quaternion), `v = [linear; angular]` in the base frame.
    FreeFlyer,
}

impl JointKind {
    pub fn nq(&self) -> usize {
        match self {
            JointKind::Universe => 0,
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => 1,
            JointKind::FreeFlyer => 7,
        }
    }

    pub fn nv(&self) -> usize {
        match self {
            JointKind::Universe => 0,
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => 1,
            JointKind::FreeFlyer => 6,
        }
    }

    /// The joint transform `M_j(q)` (child frame in the joint's rest frame); `q` is this
    /// joint's slice of the configuration.
    #[inline]
    pub fn transform(&self, q: &[f64]) -> SE3 {
        match self {
            JointKind::Universe => SE3::identity(),
            JointKind::Revolute { axis } => SE3::new(axis_angle(axis, q[0]), Vector3::zeros()),
            JointKind::Prismatic { axis } => SE3::new(nalgebra::Matrix3::identity(), axis * q[0]),
            JointKind::FreeFlyer => SE3::new(
                quaternion_matrix(q[3], q[4], q[5], q[6]),
                Vector3::new(q[0], q[1], q[2]),
            ),
        }
    }

    /// Column `k` of the motion subspace `S` (joint frame).
    #[inline]
    pub fn subspace_column(&self, k: usize) -> Motion {
        match self {
            JointKind::Universe => Motion::zero(),
            JointKind::Revolute { axis } => Motion::new(Vector3::zeros(), *axis),
            JointKind::Prismatic { axis } => Motion::new(*axis, Vector3::zeros()),
            JointKind::FreeFlyer => {
                let mut m = Motion::zero();
                if k < 3 {
                    m.linear[k] = 1.0;
                } else {
                    m.angular[k - 3] = 1.0;
                }
                m
            }
        }
    }

    /// The joint twist `S v`; `v` is this joint's slice of the velocity.
    #[inline]
    pub fn motion(&self, v: &[f64]) -> Motion {
        match self {
            JointKind::Universe => Motion::zero(),
            JointKind::Revolute { axis } => Motion::new(Vector3::zeros(), axis * v[0]),
            JointKind::Prismatic { axis } => Motion::new(axis * v[0], Vector3::zeros()),
            JointKind::FreeFlyer => Motion::new(
                Vector3::new(v[0], v[1], v[2]),
                Vector3::new(v[3], v[4], v[5]),
            ),
        }
    }

    /// Writes `Sᵀ f` into `out` (this joint's slice of a generalised-force vector).
    #[inline]
    pub fn project_force(&self, f: &Force, out: &mut [f64]) {
        match self {
            JointKind::Universe => {}
            JointKind::Revolute { axis } => out[0] = axis.dot(&f.angular),
            JointKind::Prismatic { axis } => out[0] = axis.dot(&f.linear),
            JointKind::FreeFlyer => {
                out[..3].copy_from_slice(f.linear.as_slice());
                out[3..6].copy_from_slice(f.angular.as_slice());
            }
        }
    }
}

/// `m Rot_i(θ)`: `m` times the rotation by `θ` about coordinate axis `i`, given `c = cos θ`
/// and `s = sin θ`: two of its columns turned, built straight from scalars (no column writes
/// in memory).
#[inline(always)]
fn turn_about_axis(m: &Matrix3<f64>, i: usize, c: f64, s: f64) -> Matrix3<f64> {
    let col = |k: usize| Vector3::new(m[(0, k)], m[(1, k)], m[(2, k)]);
    let (x, y, z) = (col(0), col(1), col(2));
    let (x, y, z) = match i {
        0 => (x, y * c + z * s, z * c - y * s),
        1 => (x * c - z * s, y, z * c + x * s),
        _ => (x * c + y * s, y * c - x * s, z),
    };
    Matrix3::new(x.x, y.x, z.x, x.y, y.y, z.y, x.z, y.z, z.z)
}

/// `(cos θ, sin θ)` of a rotation `Rot_i(θ)` about coordinate axis `i`, read by name.
#[inline(always)]
fn axis_cos_sin(r: &Matrix3<f64>, i: usize) -> (f64, f64) {
    match i {
        0 => (r.m22, r.m32),
        1 => (r.m33, r.m13),
        _ => (r.m11, r.m21),
    }
}

/// A joint of the kinematic tree.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// The URDF joint name (`"universe"` for joint 0, `"root_joint"` for a free-flyer).
    pub name: String,
    pub kind: JointKind,
    /// Index of the parent joint (0 for joints attached to the universe; 0 for joint 0).
    pub parent: usize,
    /// Placement `parentMi` of this joint's rest frame in the parent joint frame.
    pub placement: SE3,
    /// First index of this joint in `q`.
    pub idx_q: usize,
    /// First index of this joint in `v`.
    pub idx_v: usize,
    /// URDF `continuous`: a revolute joint with no position limits.
    pub continuous: bool,
    /// For a revolute joint whose axis is a coordinate axis: its index and sign (the fast path
    /// of [`Joint::local_placement`]).
    pub(crate) aligned: Option<(usize, f64)>,
    /// The placement is a pure translation (the common URDF joint origin with `rpy = 0`): the
    /// fast path of [`Joint::placement_after`].
    pub(crate) translation_only: bool,
    /// The URDF `<mimic>` relation, kept for information when mimic joints are loaded as
    /// independent joints (`q = multiplier * q_master + offset` is then not enforced).
    pub mimic: Option<Mimic>,
}

/// A URDF `<mimic>` relation.
#[derive(Clone, Debug, PartialEq)]
pub struct Mimic {
    pub master: String,
    pub multiplier: f64,
    pub offset: f64,
}

impl Joint {
    /// A joint of `kind` at `placement` in its parent `parent`, with its indices in `q` and `v`.
    pub fn new(
        name: String,
        kind: JointKind,
        parent: usize,
        placement: SE3,
        idx_q: usize,
        idx_v: usize,
    ) -> Joint {
        let aligned = match kind {
            JointKind::Revolute { axis } => (0..3).find_map(|i| {
                let others_zero = (0..3).all(|k| k == i || axis[k] == 0.0);
                (others_zero && axis[i].abs() == 1.0).then_some((i, axis[i]))
            }),
            _ => None,
        };
        let translation_only = placement.rotation == Matrix3::identity();
        Joint {
            name,
            kind,
            parent,
            placement,
            idx_q,
            idx_v,
            continuous: false,
            mimic: None,
            aligned,
            translation_only,
        }
    }

    /// Placement `parentMi(q) = placement * M_j(q)` of this joint's frame in its parent's
    /// frame; `q` starts at this joint's first coordinate.
    #[inline(always)]
    pub fn local_placement(&self, q: &[f64]) -> SE3 {
        let p = &self.placement;
        match (self.kind, self.aligned) {
            (JointKind::Revolute { .. }, Some((i, sign))) => {
                let (s, c) = (sign * q[0]).sin_cos();
                SE3::new(turn_about_axis(&p.rotation, i, c, s), p.translation)
            }
            (JointKind::Prismatic { axis }, _) => {
                SE3::new(p.rotation, p.translation + p.rotation * (axis * q[0]))
            }
            _ => p.compose(&self.kind.transform(q)),
        }
    }

    /// [`Joint::local_placement`] of a revolute joint with `(sin q₀, cos q₀)` given as
    /// `(s, c)`; of a prismatic joint from `q` (`(s, c)` unused).
    #[inline(always)]
    pub(crate) fn local_placement_turned(&self, q: &[f64], (s, c): (f64, f64)) -> SE3 {
        let p = &self.placement;
        match (self.kind, self.aligned) {
            (JointKind::Revolute { .. }, Some((i, sign))) => {
                SE3::new(turn_about_axis(&p.rotation, i, c, sign * s), p.translation)
            }
            (JointKind::Revolute { axis }, None) => {
                p.compose(&SE3::new(axis_sin_cos(&axis, s, c), Vector3::zeros()))
            }
            _ => self.local_placement(q),
        }
    }

    /// Column `k` of the motion subspace expressed through `a_m_i` (the joint frame's placement
    /// in a frame `a`): `a_m_i.act_motion(S_k)`, without the products by zero; for a coordinate
    /// axis the rotated axis is a column of the rotation.
    #[inline(always)]
    pub fn subspace_column_in(&self, a_m_i: &SE3, k: usize) -> Motion {
        let r = &a_m_i.rotation;
        let angular = match (self.kind, self.aligned) {
            // Column `i` by name, not by a run-time index (that would force `r` to memory).
            (JointKind::Revolute { .. }, Some((i, sign))) => {
                let column = match i {
                    0 => Vector3::new(r.m11, r.m21, r.m31),
                    1 => Vector3::new(r.m12, r.m22, r.m32),
                    _ => Vector3::new(r.m13, r.m23, r.m33),
                };
                column * sign
            }
            (JointKind::Revolute { axis }, None) => r * axis,
            (JointKind::Prismatic { axis }, _) => return Motion::new(r * axis, Vector3::zeros()),
            _ => return a_m_i.act_motion(&self.kind.subspace_column(k)),
        };
        Motion {
            linear: a_m_i.translation.cross(&angular),
            angular,
        }
    }

    /// Placement `aMi = aMparent * parentMi(q)` of this joint's frame in a frame `a`, given
    /// the parent's `a_m_parent`; `q` starts at this joint's first coordinate.
    #[inline(always)]
    pub fn placement_after(&self, a_m_parent: &SE3, q: &[f64]) -> SE3 {
        match (self.kind, self.aligned) {
            (JointKind::Revolute { .. }, Some((i, sign))) if self.translation_only => {
                let (s, c) = (sign * q[0]).sin_cos();
                self.turned_after(a_m_parent, i, c, s)
            }
            _ => a_m_parent.compose(&self.local_placement(q)),
        }
    }

    /// `a_m_parent.compose(li)` for `li = parentMi(q)` of this joint, cheaper when the joint's
    /// placement is a pure translation and its axis a coordinate axis (only two columns of
    /// the rotation then turn).
    #[inline(always)]
    pub fn compose_after(&self, a_m_parent: &SE3, li: &SE3) -> SE3 {
        match (self.kind, self.aligned) {
            (JointKind::Revolute { .. }, Some((i, _))) if self.translation_only => {
                let (c, s) = axis_cos_sin(&li.rotation, i);
                self.turned_after(a_m_parent, i, c, s)
            }
            _ => a_m_parent.compose(li),
        }
    }

    /// The fast path of both: a translation-only origin and a turn `(c, s)` about axis `i`.
    #[inline(always)]
    fn turned_after(&self, a_m_parent: &SE3, i: usize, c: f64, s: f64) -> SE3 {
        SE3::new(
            turn_about_axis(&a_m_parent.rotation, i, c, s),
            a_m_parent.act_point(&self.placement.translation),
        )
    }

    pub fn nq(&self) -> usize {
        self.kind.nq()
    }
    pub fn nv(&self) -> usize {
        self.kind.nv()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::axis_angle;

    fn parent() -> SE3 {
        SE3::new(
            axis_angle(&Vector3::new(0.3, -1.0, 0.4).normalize(), 1.1),
            Vector3::new(0.2, -0.5, 0.9),
        )
    }

    /// The fast paths (an axis joint at an origin with or without rotation) against the
    /// generic composition, for each axis and sign.
    #[test]
    fn fast_placements_equal_the_generic_composition() {
        let origins = [
            SE3::new(nalgebra::Matrix3::identity(), Vector3::new(0.1, 0.0, -0.3)),
            SE3::new(
                axis_angle(&Vector3::new(1.0, 2.0, 0.5).normalize(), -0.8),
                Vector3::new(0.0, 0.25, 0.1),
            ),
        ];
        for origin in origins {
            for axis in [
                Vector3::x(),
                -Vector3::y(),
                Vector3::z(),
                Vector3::new(0.6, 0.0, 0.8),
            ] {
                let joint = Joint::new("j".into(), JointKind::Revolute { axis }, 1, origin, 0, 0);
                let q = [0.7];
                let local = joint.local_placement(&q);
                let generic = origin.compose(&SE3::new(axis_angle(&axis, q[0]), Vector3::zeros()));
                assert!(
                    (local.rotation - generic.rotation).norm() < 1e-15
                        && (local.translation - generic.translation).norm() < 1e-15
                );
                let expected = parent().compose(&generic);
                for placement in [
                    joint.placement_after(&parent(), &q),
                    joint.compose_after(&parent(), &local),
                ] {
                    assert!(
                        (placement.rotation - expected.rotation).norm() < 1e-15,
                        "{axis:?}"
                    );
                    assert!(
                        (placement.translation - expected.translation).norm() < 1e-15,
                        "{axis:?}"
                    );
                }
                let column = joint.subspace_column_in(&expected, 0);
                let direct = expected.act_motion(&joint.kind.subspace_column(0));
                assert!((column.to_vector() - direct.to_vector()).norm() < 1e-15);
            }
        }
    }
}
