//! Composite rigid-body algorithm: the joint-space mass matrix.

use crate::check::check_configuration;
use crate::data::Data;
use crate::error::InputError;
use crate::jacobian::motion_column;
use crate::joint::JointKind;
use crate::model::Model;
use crate::spatial::SE3;
use nalgebra::DMatrix;

/// The full symmetric mass matrix `M(q)` (nv x nv) into `data.mass_matrix`.
///
/// `M` does not depend on the frame in which the bodies' inertias and motion subspaces are
/// expressed, so each top-level subtree is computed in the frame of its own root joint (for a
/// floating base, the base frame): a free-flyer root then has the identity as motion subspace
/// and its six rows of `M` are momenta read off directly, with no products, and the base pose
/// never enters. Left in `data` (frames of each subtree's root joint): `crba_placements`,
/// `crba_jacobian`, the composite inertias `ycrb` and `momentum_columns`.
pub fn crba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
) -> Result<&'d DMatrix<f64>, InputError> {
    check_configuration(model, q)?;
    let nv = model.nv();
    // Placements, motion subspaces and body inertias in the root joint's frame.
    let jac = data.crba_jacobian.as_mut_slice();
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        let root = j.parent == 0;
        let placement = if root {
            SE3::identity()
        } else {
            j.placement_after(&data.crba_placements[j.parent], &q[j.idx_q..])
        };
        for k in 0..j.nv() {
            let col = if root {
                j.kind.subspace_column(k)
            } else {
                j.subspace_column_in(&placement, k)
            };
            let c = 6 * (j.idx_v + k);
            jac[c..c + 3].copy_from_slice(col.linear.as_slice());
            jac[c + 3..c + 6].copy_from_slice(col.angular.as_slice());
        }
        data.ycrb[i] = if root {
            model.inertias[i]
        } else {
            model.centroidal_inertias[i].transformed(&placement)
        };
        // Stored last: copied right after it is computed, the value stalls on store forwarding.
        data.crba_placements[i] = placement;
    }
    let jac = data.crba_jacobian.as_slice();
    let ag = data.momentum_columns.as_mut_slice();
    let mm = data.mass_matrix.as_mut_slice();
    for i in (1..model.njoints()).rev() {
        let j = &model.joints[i];
        let ycrb = data.ycrb[i];
        let dofs = j.idx_v..j.idx_v + j.nv();
        let end = model.subtree_velocity_end(i);
        let free_root = j.parent == 0 && j.kind == JointKind::FreeFlyer;
        // Momentum columns of joint i with its full composite inertia: Ag_k = Ycrb_i J_k (for
        // a free-flyer root, J = 1 and these are the columns of the spatial inertia).
        if free_root {
            let (m, h, r) = (ycrb.mass, &ycrb.lever, &ycrb.rotational);
            let columns = [
                [m, 0.0, 0.0, 0.0, h.z, -h.y],
                [0.0, m, 0.0, -h.z, 0.0, h.x],
                [0.0, 0.0, m, h.y, -h.x, 0.0],
                [0.0, -h.z, h.y, r.m11, r.m21, r.m31],
                [h.z, 0.0, -h.x, r.m12, r.m22, r.m32],
                [-h.y, h.x, 0.0, r.m13, r.m23, r.m33],
            ];
            ag[6 * j.idx_v..6 * j.idx_v + 36].copy_from_slice(columns.as_flattened());
            // Motion subspace = identity: M(k, c) = Ag_c[k - idx_v] for every c of the tree.
            let first = j.idx_v;
            for (r, k) in dofs.enumerate() {
                let column = &mut mm[k * nv + first..k * nv + end];
                for (m, a) in column
                    .iter_mut()
                    .zip(ag[6 * first..6 * end].chunks_exact(6))
                {
                    *m = a[r];
                }
            }
            for c in first + 6..end {
                mm[c * nv + first..c * nv + first + 6].copy_from_slice(&ag[6 * c..6 * c + 6]);
            }
        } else {
            for k in dofs.clone() {
                let f = ycrb.apply(&motion_column(jac, k));
                ag[6 * k..6 * k + 3].copy_from_slice(f.linear.as_slice());
                ag[6 * k + 3..6 * k + 6].copy_from_slice(f.angular.as_slice());
            }
            // M(c, k) = J_kᵀ Ag_c for k a degree of freedom of joint i and c in its subtree.
            for k in dofs {
                let jk = &jac[6 * k..6 * k + 6];
                // Column k from the diagonal down (rows k.. of the subtree, contiguous in
                // depth-first order) and, in the same pass, its mirror M(k, c): M is exactly
                // symmetric and the short loops are not split in two.
                for (c, a) in (k..end).zip(ag[6 * k..6 * end].chunks_exact(6)) {
                    let m = (jk[0] * a[0] + jk[2] * a[2] + jk[4] * a[4])
                        + (jk[1] * a[1] + jk[3] * a[3] + jk[5] * a[5]);
                    mm[k * nv + c] = m;
                    mm[c * nv + k] = m;
                }
            }
        }
        if j.parent > 0 {
            data.ycrb[j.parent] = data.ycrb[j.parent].add(&ycrb);
        }
    }
    Ok(&data.mass_matrix)
}
