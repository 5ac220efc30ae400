//! Centre of mass: position, velocity, acceleration, Jacobian, per-body centres of mass.

use crate::check::check_configuration;
use crate::data::Data;
use crate::error::InputError;
use crate::jacobian::{motion_column, update_joint_jacobians};
use crate::kinematics::{forward_kinematics_second_order, update_placements};
use crate::model::Model;
use nalgebra::{Matrix3xX, Vector3};

/// Centre of mass `data.com` (world), and with a velocity and acceleration also `data.vcom`
/// and `data.acom` (world; gravity not included). Fills `data.link_com` and `data.link_acom`:
/// each joint's body centre of mass and its classical acceleration (world). Bodies of zero
/// mass sit at their joint origin. `v` and `a` default to zero.
pub fn center_of_mass(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: Option<&[f64]>,
    a: Option<&[f64]>,
) -> Result<Vector3<f64>, InputError> {
    let zeros = std::mem::take(&mut data.zeros);
    let result = forward_kinematics_second_order(
        model,
        data,
        q,
        v.unwrap_or(zeros.as_slice()),
        a.unwrap_or(zeros.as_slice()),
    );
    data.zeros = zeros;
    result?;
    let mut lever = Vector3::zeros();
    let mut momentum = Vector3::zeros();
    let mut momentum_rate = Vector3::zeros();
    for i in 1..model.njoints() {
        let inertia = &model.inertias[i];
        let (m, h) = (inertia.mass, inertia.lever);
        let c = inertia.com();
        let (vi, ai) = (&data.v[i], &data.a[i]);
        let om = &data.o_mi[i];
        // Local-frame velocity and classical acceleration of the body's centre of mass.
        let vc = vi.linear + vi.angular.cross(&c);
        let ac = ai.linear + ai.angular.cross(&c) + vi.angular.cross(&vc);
        data.link_com[i] = om.act_point(&c);
        data.link_acom[i] = om.rotation * ac;
        lever += om.rotation * h + om.translation * m;
        momentum += om.rotation * (vc * m);
        momentum_rate += om.rotation * (ac * m);
    }
    let mass = model.total_mass();
    let inv = if mass > 0.0 { 1.0 / mass } else { 0.0 };
    data.com = lever * inv;
    data.vcom = momentum * inv;
    data.acom = momentum_rate * inv;
    Ok(data.com)
}

/// The centre-of-mass Jacobian (3 x nv, world) into `data.com_jacobian`; also sets `data.com`,
/// the subtree masses and first moments, and the joint Jacobian columns.
pub fn com_jacobian<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
) -> Result<&'d Matrix3xX<f64>, InputError> {
    check_configuration(model, q)?;
    update_placements(model, data, q);
    update_joint_jacobians(model, data);
    for i in 0..model.njoints() {
        let inertia = &model.inertias[i];
        let om = &data.o_mi[i];
        data.subtree_mass[i] = inertia.mass;
        data.subtree_lever[i] = om.rotation * inertia.lever + om.translation * inertia.mass;
    }
    for i in (1..model.njoints()).rev() {
        let p = model.joints[i].parent;
        if p > 0 {
            data.subtree_mass[p] += data.subtree_mass[i];
            let l = data.subtree_lever[i];
            data.subtree_lever[p] += l;
        }
    }
    let mass = model.total_mass();
    let inv = if mass > 0.0 { 1.0 / mass } else { 0.0 };
    let mut lever = Vector3::zeros();
    for i in 1..model.njoints() {
        let j = &model.joints[i];
        if j.parent == 0 {
            lever += data.subtree_lever[i];
        }
        let jac = data.jacobian.as_slice();
        let out = data.com_jacobian.as_mut_slice();
        for k in j.idx_v..j.idx_v + j.nv() {
            let m = motion_column(jac, k);
            let col =
                (m.linear * data.subtree_mass[i] + m.angular.cross(&data.subtree_lever[i])) * inv;
            out[3 * k..3 * k + 3].copy_from_slice(col.as_slice());
        }
    }
    data.com = lever * inv;
    Ok(&data.com_jacobian)
}
