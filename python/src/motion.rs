//! `kinoretime.stepping_motion`: the paper's stepping sequence by whole-body IK.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// The paper's quasi-static stepping sequence for a floating-base `robot`: centre of mass
/// over the left foot; right foot lifted by `step_height`, moved `step_length` forward and
/// lowered; centre of mass over the right foot; the same with the left foot; centre of mass
/// to the middle — nine moves of `chunk` seconds, IK every `dt` with both soles held exactly
/// (stance soles fixed, the swing sole on its path), the base upright, the centre of mass at
/// its target and the joints near `q0` (default: neutral) within their limits.
///
/// `left_foot`/`right_foot` are sole frames whose origins stand `sole_height` above the floor
/// when the soles are flat on it, `sole_center` the sole's centre in them; the soles start
/// flat on the floor (z = 0), `stance_width` apart (between
/// centres); in single support the centre of mass stands `com_inset` from the stance sole's
/// centre toward the other foot, at `com_height`. `moves < 9` generates the first moves only.
/// The swing sole rises over its lift move as `step_height (1 − (1 − τ)ⁿ (1 + nτ))`, n =
/// `swing_exponent` ≥ 2 (zero vertical velocity at lift-off, clear of the floor sooner the
/// larger n), and lowers the same way; `None` moves it on the paper's `(1 − cos πτ) / 2`.
///
/// Returns a [`crate::results::SteppingMotion`]: `t` (n,), `q` (n, nq), `phases`
/// [(t_start, t_end, ["left", "right"])], `com` (n, 3) targets, `foot_error` and `com_error`
/// (worst IK residuals, m / rad).
#[pyfunction]
#[pyo3(signature = (
    robot, left_foot, right_foot, sole_center, stance_width, com_inset, com_height,
    step_length = 0.15, step_height = 0.04, chunk = 5.9, dt = 0.1, moves = 9, q0 = None,
    sole_height = 0.0, swing_exponent = Some(4)
))]
pub fn stepping_motion<'py>(
    py: Python<'py>,
    robot: &crate::robot::Robot,
    left_foot: &str,
    right_foot: &str,
    sole_center: [f64; 3],
    stance_width: f64,
    com_inset: f64,
    com_height: f64,
    step_length: f64,
    step_height: f64,
    chunk: f64,
    dt: f64,
    moves: usize,
    q0: Option<Vec<f64>>,
    sole_height: f64,
    swing_exponent: Option<u32>,
) -> PyResult<Bound<'py, crate::results::SteppingMotion>> {
    let model = robot.model.clone();
    let frame = |name: &str| {
        model
            .frame_id(name)
            .ok_or_else(|| pyo3::exceptions::PyKeyError::new_err(format!("unknown frame '{name}'")))
    };
    let settings = motion::SequenceSettings {
        left_foot: frame(left_foot)?,
        right_foot: frame(right_foot)?,
        sole_center: nalgebra::Vector3::from(sole_center),
        sole_height,
        stance_width,
        com_inset,
        com_height,
        step_length,
        step_height,
        swing_exponent,
        chunk,
        dt,
        moves,
    };
    let q0 = match q0 {
        Some(q) => q,
        None => rbd::neutral(&model).as_slice().to_vec(),
    };
    let nq = model.nq();
    let m = model.clone();
    let out = py
        .detach(move || motion::stepping_sequence(m, &q0, &settings))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let n = out.t.len();
    let names = ["left", "right"];
    let phases = out
        .phases
        .iter()
        .map(|(a, b, c)| (*a, *b, c.iter().map(|&k| names[k].to_string()).collect()))
        .collect();
    let com = Array2::from_shape_vec((n, 3), out.com.concat()).expect("com shape");
    let motion = crate::results::SteppingMotion {
        t: PyArray1::from_vec(py, out.t).unbind(),
        q: Array2::from_shape_vec((n, nq), out.q)
            .expect("q shape")
            .into_pyarray(py)
            .unbind(),
        phases,
        com: com.into_pyarray(py).unbind(),
        foot_error: out.foot_error,
        com_error: out.com_error,
    };
    Bound::new(py, motion)
}
