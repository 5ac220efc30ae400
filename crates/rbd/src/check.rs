//! Dimension and value checks at the public edge of the algorithms.

use crate::error::InputError;
use crate::joint::JointKind;
use crate::model::Model;

/// Checks that `q` is a valid configuration: length nq, finite, unit free-flyer quaternion
/// (within 1e-6).
pub fn check_configuration(model: &Model, q: &[f64]) -> Result<(), InputError> {
    check_vector("q", q, model.nq())?;
    for j in &model.joints()[1..] {
        if j.kind == JointKind::FreeFlyer {
            let quat = &q[j.idx_q + 3..j.idx_q + 7];
            let norm = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
            if (norm - 1.0).abs() > 1e-6 {
                return Err(InputError::Quaternion {
                    start: j.idx_q + 3,
                    end: j.idx_q + 7,
                    norm,
                });
            }
        }
    }
    Ok(())
}

/// Checks that `x` has length `n` and finite entries.
pub fn check_vector(what: &'static str, x: &[f64], n: usize) -> Result<(), InputError> {
    if x.len() != n {
        return Err(InputError::Length {
            what,
            got: x.len(),
            expected: n,
        });
    }
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(InputError::NonFinite {
            what,
            index,
            value: x[index],
        }),
        None => Ok(()),
    }
}

/// Checks a full state `(q, v, a)`.
pub fn check_state(model: &Model, q: &[f64], v: &[f64], a: &[f64]) -> Result<(), InputError> {
    check_configuration(model, q)?;
    check_vector("v", v, model.nv())?;
    check_vector("a", a, model.nv())
}
