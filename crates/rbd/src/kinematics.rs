//! Forward kinematics: joint and frame placements, frame velocities and accelerations.

use crate::check::{check_configuration, check_vector};
use crate::data::Data;
use crate::error::InputError;
use crate::model::Model;
use crate::spatial::{Motion, SE3};

/// The frame in which a frame's velocity or Jacobian is expressed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Reference {
    /// At the frame origin, in world-aligned axes (Pinocchio's `LOCAL_WORLD_ALIGNED`).
    #[default]
    WorldAligned,
    /// At the frame origin, in the frame's own axes (Pinocchio's `LOCAL`).
    Local,
}

/// Joint placements `data.li_mi` and `data.o_mi` for configuration `q` (size nq).
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), InputError> {
    check_configuration(model, q)?;
    update_placements(model, data, q);
    Ok(())
}

/// Placements, joint twists `data.v` and accelerations `data.a` (local frames, gravity not
/// included) for the state `(q, v, a)`.
pub fn forward_kinematics_second_order(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> Result<(), InputError> {
    check_configuration(model, q)?;
    check_vector("v", v, model.nv())?;
    check_vector("a", a, model.nv())?;
    data.v[0] = Motion::zero();
    data.a[0] = Motion::zero();
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        let p = j.parent;
        let li = j.local_placement(&q[j.idx_q..]);
        data.li_mi[i] = li;
        data.o_mi[i] = data.o_mi[p].compose(&li);
        let vj = j.kind.motion(&v[j.idx_v..]);
        let vi = li.act_inv_motion(&data.v[p]).add(&vj);
        data.a[i] = li
            .act_inv_motion(&data.a[p])
            .add(&j.kind.motion(&a[j.idx_v..]))
            .add(&vi.cross_motion(&vj));
        data.v[i] = vi;
    }
    Ok(())
}

/// Unchecked placement pass shared by the algorithms.
pub(crate) fn update_placements(model: &Model, data: &mut Data, q: &[f64]) {
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        let li = j.local_placement(&q[j.idx_q..]);
        data.o_mi[i] = j.compose_after(&data.o_mi[j.parent], &li);
        data.li_mi[i] = li;
    }
}

/// Placement `oMf` of frame `frame` in the world, after [`forward_kinematics`].
pub fn frame_placement(model: &Model, data: &Data, frame: usize) -> SE3 {
    let f = &model.frames[frame];
    data.o_mi[f.joint].compose(&f.placement)
}

/// Twist of frame `frame` (linear velocity of its origin, angular velocity) in `reference`,
/// after [`forward_kinematics_second_order`].
pub fn frame_velocity(model: &Model, data: &Data, frame: usize, reference: Reference) -> Motion {
    let f = &model.frames[frame];
    let local = f.placement.act_inv_motion(&data.v[f.joint]);
    express(model, data, frame, reference, local)
}

/// Classical acceleration of frame `frame`: the second time derivative of its origin and its
/// angular acceleration, in `reference`, after [`forward_kinematics_second_order`].
pub fn frame_classical_acceleration(
    model: &Model,
    data: &Data,
    frame: usize,
    reference: Reference,
) -> Motion {
    let f = &model.frames[frame];
    let v = f.placement.act_inv_motion(&data.v[f.joint]);
    let mut a = f.placement.act_inv_motion(&data.a[f.joint]);
    a.linear += v.angular.cross(&v.linear);
    express(model, data, frame, reference, a)
}

fn express(model: &Model, data: &Data, frame: usize, reference: Reference, m: Motion) -> Motion {
    match reference {
        Reference::Local => m,
        Reference::WorldAligned => {
            let r = frame_placement(model, data, frame).rotation;
            Motion::new(r * m.linear, r * m.angular)
        }
    }
}
