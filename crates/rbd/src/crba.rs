//! Composite rigid-body algorithm: the joint-space mass matrix.

use crate::check::check_configuration;
use crate::data::Data;
use crate::error::InputError;
use crate::jacobian::update_joint_jacobians;
use crate::kinematics::update_placements;
use crate::model::Model;
use crate::spatial::Motion;
use nalgebra::{DMatrix, Vector6};

/// The full symmetric mass matrix `M(q)` (nv x nv) into `data.mass_matrix`. Works in the world
/// frame: composite inertias `data.oycrb` and the Jacobian columns `data.jacobian` are left
/// up to date.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DMatrix<f64>, InputError> {
    check_configuration(model, q)?;
    update_placements(model, data, q);
    update_joint_jacobians(model, data);
    for i in 1..model.njoints() {
        data.oycrb[i] = model.inertias[i].transformed(&data.o_mi[i]);
    }
    for i in (1..model.njoints()).rev() {
        let j = &model.joints[i];
        let ycrb = data.oycrb[i];
        for k in j.idx_v..j.idx_v + j.nv() {
            let col: Vector6<f64> = data.jacobian.fixed_view::<6, 1>(0, k).into();
            let f = ycrb.apply(&Motion::from_vector(&col)).to_vector();
            // Row r of column k: (J_r)ᵀ f for every degree of freedom r supporting joint i.
            let mut a = i;
            while a > 0 {
                let ja = &model.joints[a];
                for r in ja.idx_v..ja.idx_v + ja.nv() {
                    let m = data.jacobian.fixed_view::<6, 1>(0, r).dot(&f);
                    data.mass_matrix[(r, k)] = m;
                    data.mass_matrix[(k, r)] = m;
                }
                a = ja.parent;
            }
        }
        if j.parent > 0 {
            data.oycrb[j.parent] = data.oycrb[j.parent].add(&ycrb);
        }
    }
    Ok(&data.mass_matrix)
}
