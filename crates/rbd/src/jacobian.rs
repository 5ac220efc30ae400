//! Jacobians: world spatial joint columns, frame Jacobians and point Jacobians.

use crate::check::check_configuration;
use crate::data::Data;
use crate::error::InputError;
use crate::kinematics::{frame_placement, update_placements, Reference};
use crate::model::Model;
use crate::spatial::Motion;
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

/// [`compute_joint_jacobians`] at the configuration whose local placements `data.li_mi` the
/// last [`crate::rnea`] or [`crate::path_inverse_dynamics`] left: the world placements are
/// composed from them without evaluating the joints again (no trigonometry).
pub fn joint_jacobians_from_local_placements<'d>(
    model: &Model,
    data: &'d mut Data,
) -> &'d Matrix6xX<f64> {
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        data.o_mi[i] = j.compose_after(&data.o_mi[j.parent], &data.li_mi[i]);
    }
    update_joint_jacobians(model, data);
    &data.jacobian
}

/// Jacobian columns from the placements already in `data`.
pub(crate) fn update_joint_jacobians(model: &Model, data: &mut Data) {
    let jac = data.jacobian.as_mut_slice();
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        for k in 0..j.nv() {
            let col = j.subspace_column_in(&data.o_mi[i], k);
            let c = 6 * (j.idx_v + k);
            jac[c..c + 3].copy_from_slice(col.linear.as_slice());
            jac[c + 3..c + 6].copy_from_slice(col.angular.as_slice());
        }
    }
}

/// Column `k` of a 6 x nv Jacobian stored column-major, as a motion vector.
#[inline]
pub(crate) fn motion_column(jac: &[f64], k: usize) -> Motion {
    let c = &jac[6 * k..6 * k + 6];
    Motion::new(
        Vector3::new(c[0], c[1], c[2]),
        Vector3::new(c[3], c[4], c[5]),
    )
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
    data.frame_jacobian.as_mut_slice().fill(0.0);
    let jac = data.jacobian.as_slice();
    let out = data.frame_jacobian.as_mut_slice();
    let local = reference == Reference::Local;
    for &k in model.supports(model.frames[frame].joint) {
        let m = motion_column(jac, k);
        let mut lin = m.linear + m.angular.cross(&p);
        let mut ang = m.angular;
        if local {
            lin = rt * lin;
            ang = rt * ang;
        }
        out[6 * k..6 * k + 3].copy_from_slice(lin.as_slice());
        out[6 * k + 3..6 * k + 6].copy_from_slice(ang.as_slice());
    }
    &data.frame_jacobian
}

/// [`point_jacobian`] of a point of frame `frame` given by its world position `world`, written
/// row-major into `out[..3 nv]` (row `r`: the point's world velocity component `r` per unit
/// `v`). The same values, without the frame placement or the copy out of a matrix. Needs
/// [`compute_joint_jacobians`] first.
pub fn point_jacobian_rows(
    model: &Model,
    data: &Data,
    frame: usize,
    world: &Vector3<f64>,
    out: &mut [f64],
) {
    let nv = model.nv();
    out[..3 * nv].fill(0.0);
    let jac = data.jacobian.as_slice();
    for &k in model.supports(model.frames[frame].joint) {
        let m = motion_column(jac, k);
        let v = m.linear + m.angular.cross(world);
        for r in 0..3 {
            out[r * nv + k] = v[r];
        }
    }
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
    data.point_jacobian.as_mut_slice().fill(0.0);
    let jac = data.jacobian.as_slice();
    let out = data.point_jacobian.as_mut_slice();
    for &k in model.supports(model.frames[frame].joint) {
        let m = motion_column(jac, k);
        out[3 * k..3 * k + 3].copy_from_slice((m.linear + m.angular.cross(&p)).as_slice());
    }
    &data.point_jacobian
}
