//! Jacobians: world spatial joint columns, frame Jacobians and point Jacobians.

use crate::check::check_configuration;
use crate::data::Data;
use crate::error::InputError;
use crate::kinematics::{frame_placement, update_placements, Reference};
use crate::model::Model;
use nalgebra::{Matrix3xX, Matrix6xX, Vector3};

/// Placements and the spatial Jacobian columns `data.jacobian` (6 x nv): column `k` is the
/// twist, in the world frame at the world origin, produced by a unit `v[k]`.
pub fn compute_joint_jacobians<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
) -> Result<&'d Matrix6xX<f64>, InputError> {
    check_configuration(model, q)?;
    update_placements(model, data, q);
    update_joint_jacobians(model, data);
    Ok(&data.jacobian)
}

/// Jacobian columns from the placements already in `data`.
pub(crate) fn update_joint_jacobians(model: &Model, data: &mut Data) {
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        for k in 0..j.nv() {
            let col = data.o_mi[i].act_motion(&j.kind.subspace_column(k));
            data.jacobian.fixed_view_mut::<6, 1>(0, j.idx_v + k).copy_from(&col.to_vector());
        }
    }
}

/// Calls `visit(column)` for every velocity index that moves joint `joint`, i.e. the degrees
/// of freedom of the joint and of its ancestors.
pub(crate) fn for_each_supporting_column(model: &Model, joint: usize, mut visit: impl FnMut(usize)) {
    let mut i = joint;
    while i > 0 {
        let j = &model.joints[i];
        (j.idx_v..j.idx_v + j.nv()).for_each(&mut visit);
        i = j.parent;
    }
}

/// The 6 x nv Jacobian of frame `frame` (`[linear; angular]` velocity of the frame origin per
/// unit `v`) in `reference`, into `data.frame_jacobian`. Needs [`compute_joint_jacobians`] first.
pub fn frame_jacobian<'d>(
    model: &Model,
    data: &'d mut Data,
    frame: usize,
    reference: Reference,
) -> &'d Matrix6xX<f64> {
    let o_mf = frame_placement(model, data, frame);
    let p = o_mf.translation;
    let rt = o_mf.rotation.transpose();
    data.frame_jacobian.fill(0.0);
    let (jac, out) = (&data.jacobian, &mut data.frame_jacobian);
    for_each_supporting_column(model, model.frames[frame].joint, |k| {
        let v: Vector3<f64> = jac.fixed_view::<3, 1>(0, k).into();
        let w: Vector3<f64> = jac.fixed_view::<3, 1>(3, k).into();
        let mut lin = v + w.cross(&p);
        let mut ang = w;
        if reference == Reference::Local {
            lin = rt * lin;
            ang = rt * ang;
        }
        out.fixed_view_mut::<3, 1>(0, k).copy_from(&lin);
        out.fixed_view_mut::<3, 1>(3, k).copy_from(&ang);
    });
    &data.frame_jacobian
}

/// The 3 x nv world-aligned Jacobian of the point `point` fixed on frame `frame` (coordinates
/// in that frame), into `data.point_jacobian`. Needs [`compute_joint_jacobians`] first.
pub fn point_jacobian<'d>(
    model: &Model,
    data: &'d mut Data,
    frame: usize,
    point: &Vector3<f64>,
) -> &'d Matrix3xX<f64> {
    let p = frame_placement(model, data, frame).act_point(point);
    data.point_jacobian.fill(0.0);
    let (jac, out) = (&data.jacobian, &mut data.point_jacobian);
    for_each_supporting_column(model, model.frames[frame].joint, |k| {
        let v: Vector3<f64> = jac.fixed_view::<3, 1>(0, k).into();
        let w: Vector3<f64> = jac.fixed_view::<3, 1>(3, k).into();
        out.fixed_view_mut::<3, 1>(0, k).copy_from(&(v + w.cross(&p)));
    });
    &data.point_jacobian
}
