//! The immutable robot model: joint tree, body inertias, frames and limits.

use crate::joint::{Joint, JointKind};
use crate::spatial::{CentroidalInertia, Inertia, SE3};
use nalgebra::{DVector, Vector3};

/// A named frame rigidly attached to a joint: every URDF link is one.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// The URDF link name.
    pub name: String,
    /// The joint the frame moves with (0: fixed to the universe).
    pub joint: usize,
    /// Placement `jointMframe` of the frame in its joint's frame.
    pub placement: SE3,
}

/// An articulated rigid-body model, immutable after construction. Per-query buffers live in
/// [`Data`](crate::Data).
///
/// Joints are numbered depth-first from the root, children in byte order of their URDF joint
/// names (the order urdfdom gives, hence Pinocchio's); joint 0 is the universe. Links attached
/// by fixed joints are merged into the body of the moving joint that carries them (their
/// inertia added, their frame kept). Bodies fixed to the universe (a fixed-base robot's root
/// link) do not move and count neither in the dynamics nor in the mass, as in Pinocchio.
#[derive(Clone, Debug)]
pub struct Model {
    pub(crate) name: String,
    pub(crate) joints: Vec<Joint>,
    /// Body inertia of each joint, in that joint's frame (index 0: the universe's).
    pub(crate) inertias: Vec<Inertia>,
    /// The same inertias in centre-of-mass form, which moves to another frame for less.
    pub(crate) centroidal_inertias: Vec<CentroidalInertia>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) nq: usize,
    pub(crate) nv: usize,
    pub(crate) lower_position_limit: DVector<f64>,
    pub(crate) upper_position_limit: DVector<f64>,
    pub(crate) velocity_limit: DVector<f64>,
    pub(crate) effort_limit: DVector<f64>,
    pub(crate) gravity: Vector3<f64>,
    /// For each joint, the index one past the last joint of its subtree (depth-first order).
    pub(crate) subtree_end: Vec<usize>,
    /// For each joint, the velocity indices that move it (its own and its ancestors'),
    /// ascending.
    pub(crate) supports: Vec<Vec<usize>>,
}

impl Model {
    /// Assembles a model from joints in depth-first order (joint 0 the universe), computing
    /// the subtree ranges. `idx_q`/`idx_v` of the joints must already be consistent.
    pub(crate) fn assemble(
        name: String,
        joints: Vec<Joint>,
        inertias: Vec<Inertia>,
        frames: Vec<Frame>,
        limits: [DVector<f64>; 4],
    ) -> Model {
        let nq = joints.iter().map(Joint::nq).sum();
        let nv = joints.iter().map(Joint::nv).sum();
        let mut subtree_end: Vec<usize> = (1..=joints.len()).collect();
        for i in (1..joints.len()).rev() {
            let p = joints[i].parent;
            subtree_end[p] = subtree_end[p].max(subtree_end[i]);
        }
        let supports = (0..joints.len())
            .map(|i| {
                let mut dofs = Vec::new();
                let mut a = i;
                while a > 0 {
                    let j = &joints[a];
                    dofs.extend(j.idx_v..j.idx_v + j.nv());
                    a = j.parent;
                }
                dofs.sort_unstable();
                dofs
            })
            .collect();
        let [lower, upper, velocity, effort] = limits;
        let centroidal_inertias = inertias.iter().map(CentroidalInertia::from).collect();
        Model {
            name,
            joints,
            inertias,
            centroidal_inertias,
            frames,
            nq,
            nv,
            lower_position_limit: lower,
            upper_position_limit: upper,
            velocity_limit: velocity,
            effort_limit: effort,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            subtree_end,
            supports,
        }
    }

    /// The URDF robot name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Dimension of the configuration vector `q`.
    pub fn nq(&self) -> usize {
        self.nq
    }
    /// Dimension of the velocity vector `v`.
    pub fn nv(&self) -> usize {
        self.nv
    }
    /// Number of joints including the universe (joint 0).
    pub fn njoints(&self) -> usize {
        self.joints.len()
    }
    /// The joints, universe first.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    /// Body inertia of each joint in its own frame (index 0: the universe).
    pub fn inertias(&self) -> &[Inertia] {
        &self.inertias
    }
    /// The frames, one per URDF link, in the order of their joints.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }
    /// Index of the frame named `name`.
    pub fn frame_id(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }
    /// Index of the joint named `name`.
    pub fn joint_id(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
    /// True if joint 1 is a free-flyer.
    pub fn is_floating(&self) -> bool {
        self.joints
            .get(1)
            .is_some_and(|j| j.kind == JointKind::FreeFlyer)
    }
    /// Gravity acceleration in the world frame (m/s², default `(0, 0, -9.81)`).
    pub fn gravity(&self) -> &Vector3<f64> {
        &self.gravity
    }
    /// Sets the gravity vector (world frame, m/s²).
    pub fn set_gravity(&mut self, g: Vector3<f64>) {
        self.gravity = g;
    }
    /// Lower position limits (size nq; `-inf` where unbounded; the free-flyer's position is
    /// unbounded and its quaternion bounded by `[-1, 1]`).
    pub fn lower_position_limit(&self) -> &DVector<f64> {
        &self.lower_position_limit
    }
    /// Upper position limits (size nq).
    pub fn upper_position_limit(&self) -> &DVector<f64> {
        &self.upper_position_limit
    }
    /// Velocity limits (size nv, rad/s or m/s; `+inf` where the URDF gives none or 0).
    pub fn velocity_limit(&self) -> &DVector<f64> {
        &self.velocity_limit
    }
    /// Effort limits (size nv, N·m or N; `+inf` where the URDF gives none or 0, and on the
    /// free-flyer's six unactuated coordinates).
    pub fn effort_limit(&self) -> &DVector<f64> {
        &self.effort_limit
    }
    /// Index one past the last joint in the subtree rooted at `joint`.
    pub fn subtree_end(&self, joint: usize) -> usize {
        self.subtree_end[joint]
    }
    /// One past the last velocity index of the subtree rooted at `joint` (the subtree's
    /// velocity indices are contiguous, from the joint's own first index).
    pub fn subtree_velocity_end(&self, joint: usize) -> usize {
        self.joints
            .get(self.subtree_end[joint])
            .map_or(self.nv, |j| j.idx_v)
    }
    /// The velocity indices that move joint `joint` (its own and its ancestors'), ascending.
    pub fn supports(&self, joint: usize) -> &[usize] {
        &self.supports[joint]
    }
    /// Total mass of the moving bodies (kg).
    pub fn total_mass(&self) -> f64 {
        self.inertias[1..].iter().map(|i| i.mass).sum()
    }
    /// Names of the joints with degrees of freedom, in `v` order (a free-flyer counts once).
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints[1..].iter().map(|j| j.name.as_str()).collect()
    }
    /// For each velocity index, the joint that owns it.
    pub fn joint_of_velocity_index(&self) -> Vec<usize> {
        let mut out = vec![0; self.nv];
        for (i, j) in self.joints.iter().enumerate().skip(1) {
            out[j.idx_v..j.idx_v + j.nv()]
                .iter_mut()
                .for_each(|o| *o = i);
        }
        out
    }
}
