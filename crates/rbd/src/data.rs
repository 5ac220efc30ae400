//! Per-query workspace: every buffer an algorithm writes, preallocated from a [`Model`].

use crate::model::Model;
use crate::spatial::{Force, Inertia, Motion, SE3};
use nalgebra::{DMatrix, DVector, Matrix3xX, Matrix6xX, Vector3};

/// Preallocated buffers for the algorithms of one model. Algorithms write their results here
/// and return references into it; nothing allocates after [`Data::new`]. Use one `Data` per
/// thread.
///
/// Frames of each field: `li_mi`, `v`, `a`, `a_gf`, `f` are per joint in the joint's own frame
/// (Pinocchio's `liMi`, `v`, `a`, `a_gf`, `f`); `o_mi`, `jacobian`, `com*` and
/// `link_com*` are in the world frame.
#[derive(Clone, Debug)]
pub struct Data {
    /// Placement of each joint frame in its parent joint frame.
    pub li_mi: Vec<SE3>,
    /// Placement of each joint frame in the world.
    pub o_mi: Vec<SE3>,
    /// Joint twists (local frames).
    pub v: Vec<Motion>,
    /// Joint spatial accelerations without gravity (local frames), from forward kinematics.
    pub a: Vec<Motion>,
    /// Joint spatial accelerations with gravity as a base acceleration (local), from RNEA.
    pub a_gf: Vec<Motion>,
    /// Joint wrenches transmitted to each subtree (local frames), from RNEA.
    pub f: Vec<Force>,
    /// Joint torques/forces, from RNEA (size nv).
    pub tau: DVector<f64>,
    /// Joint-space mass matrix, full and symmetric, from CRBA (nv x nv).
    pub mass_matrix: DMatrix<f64>,
    /// CRBA's placement of each joint frame in the frame of its top-level ancestor joint (the
    /// root joint of its subtree; identity for that root itself).
    pub crba_placements: Vec<SE3>,
    /// CRBA's motion subspace columns, each in its top-level ancestor joint's frame (6 x nv).
    pub crba_jacobian: Matrix6xX<f64>,
    /// Composite rigid-body inertias in the top-level ancestor joint's frame, from CRBA.
    pub ycrb: Vec<Inertia>,
    /// Momentum of each joint's composite body per unit of each of its velocities (in the
    /// top-level ancestor joint's frame, 6 x nv), from CRBA.
    pub momentum_columns: Matrix6xX<f64>,
    /// Spatial Jacobian columns in the world frame at the world origin (6 x nv).
    pub jacobian: Matrix6xX<f64>,
    /// Output of frame Jacobians (6 x nv).
    pub frame_jacobian: Matrix6xX<f64>,
    /// Output of point Jacobians (3 x nv).
    pub point_jacobian: Matrix3xX<f64>,
    /// Centre of mass, its velocity and acceleration (world).
    pub com: Vector3<f64>,
    pub vcom: Vector3<f64>,
    pub acom: Vector3<f64>,
    /// Centre-of-mass Jacobian (3 x nv, world).
    pub com_jacobian: Matrix3xX<f64>,
    /// Centre of mass of each joint's body and its classical acceleration (world; index 0 unused).
    pub link_com: Vec<Vector3<f64>>,
    pub link_acom: Vec<Vector3<f64>>,
    /// Mass and first moment (world) of each joint's subtree.
    pub subtree_mass: Vec<f64>,
    pub subtree_lever: Vec<Vector3<f64>>,
    /// From [`crate::path_inverse_dynamics`], per joint in its own frame: gravity as a base
    /// acceleration (`−g`, linear; its angular part is zero), the wrenches of the `A`
    /// coefficients (its `B` wrenches go to `f`), and the mass and first moment about the
    /// joint's origin of its subtree.
    pub path_gravity: Vec<Vector3<f64>>,
    pub path_f_a: Vec<Force>,
    pub path_mass: Vec<f64>,
    pub path_lever: Vec<Vector3<f64>>,
    /// Zeros of size nv, the `v = 0` or `a = 0` argument of derived algorithms.
    pub(crate) zeros: DVector<f64>,
}

impl Data {
    pub fn new(model: &Model) -> Data {
        let nj = model.njoints();
        let nv = model.nv();
        Data {
            li_mi: vec![SE3::identity(); nj],
            o_mi: vec![SE3::identity(); nj],
            v: vec![Motion::zero(); nj],
            a: vec![Motion::zero(); nj],
            a_gf: vec![Motion::zero(); nj],
            f: vec![Force::zero(); nj],
            tau: DVector::zeros(nv),
            mass_matrix: DMatrix::zeros(nv, nv),
            crba_placements: vec![SE3::identity(); nj],
            crba_jacobian: Matrix6xX::zeros(nv),
            ycrb: vec![Inertia::zero(); nj],
            momentum_columns: Matrix6xX::zeros(nv),
            jacobian: Matrix6xX::zeros(nv),
            frame_jacobian: Matrix6xX::zeros(nv),
            point_jacobian: Matrix3xX::zeros(nv),
            com: Vector3::zeros(),
            vcom: Vector3::zeros(),
            acom: Vector3::zeros(),
            com_jacobian: Matrix3xX::zeros(nv),
            link_com: vec![Vector3::zeros(); nj],
            link_acom: vec![Vector3::zeros(); nj],
            subtree_mass: vec![0.0; nj],
            subtree_lever: vec![Vector3::zeros(); nj],
            path_gravity: vec![Vector3::zeros(); nj],
            path_f_a: vec![Force::zero(); nj],
            path_mass: vec![0.0; nj],
            path_lever: vec![Vector3::zeros(); nj],
            zeros: DVector::zeros(nv),
        }
    }
}
