//! Recursive Newton-Euler inverse dynamics and the quantities derived from it.

use crate::check::{check_configuration, check_state};
use crate::data::Data;
use crate::error::InputError;
use crate::model::Model;
use crate::spatial::{Force, Motion};
use nalgebra::DVector;

/// Inverse dynamics `τ = M(q) a + C(q, v) v + g(q)` into `data.tau` (size nv), gravity
/// included as a base acceleration. Updates `li_mi`, `v`, `a_gf`, `f` (not the world
/// placements `o_mi`). For a free-flyer, `τ[0..6]` is the wrench the base needs
/// (base frame, at the base origin, `[force; moment]`).
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> Result<&'d DVector<f64>, InputError> {
    check_state(model, q, v, a)?;
    rnea_unchecked(model, data, q, v, a);
    Ok(&data.tau)
}

pub(crate) fn rnea_unchecked(model: &Model, data: &mut Data, q: &[f64], v: &[f64], a: &[f64]) {
    data.v[0] = Motion::zero();
    data.a_gf[0] = Motion::new(-model.gravity, nalgebra::Vector3::zeros());
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        let p = j.parent;
        let li = j.local_placement(&q[j.idx_q..]);
        data.li_mi[i] = li;
        let vj = j.kind.motion(&v[j.idx_v..]);
        let vi = li.act_inv_motion(&data.v[p]).add(&vj);
        let ai = li
            .act_inv_motion(&data.a_gf[p])
            .add(&j.kind.motion(&a[j.idx_v..]))
            .add(&vi.cross_motion(&vj));
        let inertia = &model.inertias[i];
        data.f[i] = inertia.apply(&ai).add(&vi.cross_force(&inertia.apply(&vi)));
        data.v[i] = vi;
        data.a_gf[i] = ai;
    }
    for i in (1..model.joints.len()).rev() {
        let j = &model.joints[i];
        let fi = data.f[i];
        j.kind
            .project_force(&fi, &mut data.tau.as_mut_slice()[j.idx_v..]);
        if j.parent > 0 {
            let fp = data.li_mi[i].act_force(&fi);
            data.f[j.parent] = data.f[j.parent].add(&fp);
        }
    }
}

/// Inverse dynamics along a path, affine in its `(s̈, ṡ²)` (`docs/method.md` §2). With
/// `v = q_s ṡ` and `a = q_s s̈ + q_ss ṡ²`, `rnea(q, v, a) = A s̈ + B ṡ² + G` exactly, where
/// `G = ID(q, 0, 0)`, `A = ID(q, 0, q_s) − G` and `B = ID(q, q_s, q_ss) − G` (`C(q, v) v` is
/// quadratic in `v`). Writes `A`, `B`, `G` into `coefficients` (each of size nv, in
/// [`rnea`]'s convention); no mass matrix.
///
/// The three inverse dynamics share one recursion over the tree: one placement per joint,
/// and the twist of `q_s` is both `A`'s acceleration (no velocity, no gravity) and `B`'s
/// velocity. Gravity is uniform, so `G`'s wrench on a subtree is `(M g_i, H × g_i)` with `M`
/// its mass, `H` its first moment and `g_i` gravity, all in the subtree's root frame `i`: the
/// backward pass carries `(M, H)` instead of a wrench. Leaves `li_mi` as [`rnea`] does and `v`
/// the twists of `q_s`; `a_gf`, `f` and the `path_*` buffers hold `B`'s accelerations
/// (gravity apart), `B`'s and `A`'s wrenches and the subtrees' `g_i`, `M` and `H`.
pub fn path_inverse_dynamics(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qs: &[f64],
    qss: &[f64],
    coefficients: [&mut [f64]; 3],
) -> Result<(), InputError> {
    check_state(model, q, qs, qss)?;
    let [a, b, g] = coefficients;
    for (what, out) in [("A", &*a), ("B", &*b), ("G", &*g)] {
        if out.len() != model.nv() {
            return Err(InputError::Length {
                what,
                got: out.len(),
                expected: model.nv(),
            });
        }
    }
    data.v[0] = Motion::zero();
    data.a_gf[0] = Motion::zero();
    data.path_gravity[0] = -model.gravity;
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        let p = j.parent;
        let li = j.local_placement(&q[j.idx_q..]);
        data.li_mi[i] = li;
        let sj = j.kind.motion(&qs[j.idx_v..]);
        // A's acceleration and B's velocity: the twist of q_s.
        let vi = li.act_inv_motion(&data.v[p]).add(&sj);
        let ai = li
            .act_inv_motion(&data.a_gf[p])
            .add(&j.kind.motion(&qss[j.idx_v..]))
            .add(&vi.cross_motion(&sj));
        // Gravity has no angular part: rotated only.
        data.path_gravity[i] = li.rotation.transpose() * data.path_gravity[p];
        let inertia = &model.inertias[i];
        let momentum = inertia.apply(&vi);
        data.f[i] = inertia.apply(&ai).add(&vi.cross_force(&momentum));
        data.path_f_a[i] = momentum;
        data.path_mass[i] = inertia.mass;
        data.path_lever[i] = inertia.lever;
        data.v[i] = vi;
        data.a_gf[i] = ai;
    }
    for i in (1..model.joints.len()).rev() {
        let j = &model.joints[i];
        let (fa, fb) = (data.path_f_a[i], data.f[i]);
        let (mass, lever, gi) = (data.path_mass[i], data.path_lever[i], data.path_gravity[i]);
        let fg = Force {
            linear: gi * mass,
            angular: lever.cross(&gi),
        };
        j.kind.project_force(&fa, &mut a[j.idx_v..]);
        j.kind.project_force(&fb, &mut b[j.idx_v..]);
        j.kind.project_force(&fg, &mut g[j.idx_v..]);
        if j.parent > 0 {
            let (p, li) = (j.parent, &data.li_mi[i]);
            data.path_f_a[p] = data.path_f_a[p].add(&li.act_force(&fa));
            data.f[p] = data.f[p].add(&li.act_force(&fb));
            // The subtree's first moment about the parent's origin, in the parent's frame.
            data.path_mass[p] += mass;
            data.path_lever[p] += li.rotation * lever + li.translation * mass;
        }
    }
    Ok(())
}

/// Generalised gravity `g(q)` (size nv), into `data.tau`.
pub fn gravity<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
) -> Result<&'d DVector<f64>, InputError> {
    check_configuration(model, q)?;
    let zeros = std::mem::take(&mut data.zeros);
    rnea_unchecked(model, data, q, zeros.as_slice(), zeros.as_slice());
    data.zeros = zeros;
    Ok(&data.tau)
}

/// Nonlinear effects `C(q, v) v + g(q)` (size nv), into `data.tau`.
pub fn nonlinear_effects<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
) -> Result<&'d DVector<f64>, InputError> {
    check_state(model, q, v, data.zeros.as_slice())?;
    let zeros = std::mem::take(&mut data.zeros);
    rnea_unchecked(model, data, q, v, zeros.as_slice());
    data.zeros = zeros;
    Ok(&data.tau)
}

/// The floating-base wrench: the six base rows of RNEA mapped to the world frame at the world
/// origin, `[force; moment]`. It is the total external (contact) wrench the motion needs and
/// equals `(m (c̈ − g), L̇_c + c × m (c̈ − g))` with `c` the centre of mass and `L_c` the
/// angular momentum about it. Errors with [`InputError::NotFloating`] on a fixed-base model.
pub fn base_wrench(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> Result<Force, InputError> {
    if !model.is_floating() {
        return Err(InputError::NotFloating);
    }
    rnea(model, data, q, v, a)?;
    // The free-flyer hangs from the universe: its placement in its parent is its world placement.
    Ok(data.li_mi[1].act_force(&data.f[1]))
}
