//! Composite rigid-body algorithm: the joint-space mass matrix.

use crate::check::check_configuration;
use crate::data::Data;
use crate::error::InputError;
use crate::jacobian::update_joint_jacobians;
use crate::kinematics::update_placements;
use crate::model::Model;
use crate::jacobian::motion_column;
use nalgebra::DMatrix;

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
    let nv = model.nv();
    let jac = data.jacobian.as_slice();
    let ag = data.momentum_columns.as_mut_slice();
    let mm = data.mass_matrix.as_mut_slice();
    for i in (1..model.njoints()).rev() {
        let j = &model.joints[i];
        let ycrb = data.oycrb[i];
        // Momentum columns of joint i with its full composite inertia: Ag_k = Ycrb_i J_k.
        for k in j.idx_v..j.idx_v + j.nv() {
            let f = ycrb.apply(&motion_column(jac, k));
            ag[6 * k..6 * k + 3].copy_from_slice(f.linear.as_slice());
            ag[6 * k + 3..6 * k + 6].copy_from_slice(f.angular.as_slice());
        }
        // M(c, k) = J_kᵀ Ag_c for k a degree of freedom of joint i and c in its subtree.
        let end = model.subtree_velocity_end(i);
        for k in j.idx_v..j.idx_v + j.nv() {
            let jk = &jac[6 * k..6 * k + 6];
            // Column k from the diagonal down (rows k.. of the subtree, contiguous in
            // depth-first order); the entries above it within a multi-dof joint come from the
            // mirror of the earlier columns, so M stays exactly symmetric.
            let (left, right) = mm.split_at_mut((k + 1) * nv);
            let column = &mut left[k * nv + k..k * nv + end];
            for (m, a) in column.iter_mut().zip(ag[6 * k..6 * end].chunks_exact(6)) {
                *m = jk[0] * a[0] + jk[1] * a[1] + jk[2] * a[2] + jk[3] * a[3] + jk[4] * a[4] + jk[5] * a[5];
            }
            // The mirror entries M(k, c), c > k, lie in the columns after column k.
            if let Some(after) = right.get_mut(k..) {
                for (mirror, m) in after.iter_mut().step_by(nv).zip(&column[1..]) {
                    *mirror = *m;
                }
            }
        }
        if j.parent > 0 {
            data.oycrb[j.parent] = data.oycrb[j.parent].add(&ycrb);
        }
    }
    Ok(&data.mass_matrix)
}
