//! Joint models: the transform a joint adds for a configuration and its motion subspace.
//!
//! Every supported joint has a constant motion subspace `S` in its own (child) frame, so the
//! joint twist is `S v` and the generalised force on it is `Sᵀ f`.

use crate::spatial::{axis_angle, quaternion_matrix, Force, Motion, SE3};
use nalgebra::Vector3;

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
            JointKind::FreeFlyer => {
                Motion::new(Vector3::new(v[0], v[1], v[2]), Vector3::new(v[3], v[4], v[5]))
            }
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
    pub fn new(name: String, kind: JointKind, parent: usize, placement: SE3, idx_q: usize, idx_v: usize) -> Joint {
        let aligned = match kind {
            JointKind::Revolute { axis } => (0..3).find_map(|i| {
                let others_zero = (0..3).all(|k| k == i || axis[k] == 0.0);
                (others_zero && axis[i].abs() == 1.0).then_some((i, axis[i]))
            }),
            _ => None,
        };
        Joint { name, kind, parent, placement, idx_q, idx_v, continuous: false, mimic: None, aligned }
    }

    /// Placement `parentMi(q) = placement * M_j(q)` of this joint's frame in its parent's
    /// frame; `q` starts at this joint's first coordinate.
    #[inline]
    pub fn local_placement(&self, q: &[f64]) -> SE3 {
        let p = &self.placement;
        match (self.kind, self.aligned) {
            (JointKind::Revolute { .. }, Some((i, sign))) => {
                let (s, c) = (sign * q[0]).sin_cos();
                let (a, b) = ((i + 1) % 3, (i + 2) % 3);
                let mut r = p.rotation;
                let (ca, cb) = (p.rotation.column(a).into_owned(), p.rotation.column(b).into_owned());
                r.set_column(a, &(ca * c + cb * s));
                r.set_column(b, &(cb * c - ca * s));
                SE3::new(r, p.translation)
            }
            (JointKind::Prismatic { axis }, _) => {
                SE3::new(p.rotation, p.translation + p.rotation * (axis * q[0]))
            }
            _ => p.compose(&self.kind.transform(q)),
        }
    }

    pub fn nq(&self) -> usize {
        self.kind.nq()
    }
    pub fn nv(&self) -> usize {
        self.kind.nv()
    }
}
