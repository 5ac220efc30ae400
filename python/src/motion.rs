//! `kinoretime.stepping_motion` and `kinoretime.walking_motion`: quasi-static motions by
//! whole-body IK.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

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
    #[pyo3(from_py_with = crate::count)] moves: usize,
    q0: Option<Vec<f64>>,
    sole_height: f64,
    #[pyo3(from_py_with = exponent)] swing_exponent: Option<u32>,
) -> PyResult<Bound<'py, crate::results::SteppingMotion>> {
    let frame = |name: &str| frame_id(&robot.model, name);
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
    let motion = generate(py, robot, q0, move |m, q0| {
        motion::stepping_sequence(m, q0, &settings)
    })?;
    into_python(py, robot, motion, &[])
}

/// `swing_exponent`: `None` or a [`crate::count`] that fits `u32`.
fn exponent(obj: &Bound<'_, PyAny>) -> PyResult<Option<u32>> {
    let n = crate::optional_count(obj)?;
    n.map(|n| {
        u32::try_from(n)
            .map_err(|_| PyValueError::new_err(format!("swing_exponent = {n} is too large")))
    })
    .transpose()
}

/// The frame named `name`, or `KeyError`.
fn frame_id(model: &rbd::Model, name: &str) -> PyResult<usize> {
    model
        .frame_id(name)
        .ok_or_else(|| pyo3::exceptions::PyKeyError::new_err(format!("unknown frame '{name}'")))
}

/// Runs `f` (a generator) without the GIL from `q0` (default: neutral).
fn generate(
    py: Python<'_>,
    robot: &crate::robot::Robot,
    q0: Option<Vec<f64>>,
    f: impl FnOnce(
            std::sync::Arc<rbd::Model>,
            &[f64],
        ) -> Result<motion::SteppingMotion, motion::IkError>
        + Send,
) -> PyResult<motion::SteppingMotion> {
    let model = robot.model.clone();
    let q0 = match q0 {
        Some(q) => q,
        None => rbd::neutral(&model).as_slice().to_vec(),
    };
    py.detach(move || f(model, &q0))
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The Python result; contacts `2 + j` are named `hands[j]`.
fn into_python<'py>(
    py: Python<'py>,
    robot: &crate::robot::Robot,
    out: motion::SteppingMotion,
    hands: &[String],
) -> PyResult<Bound<'py, crate::results::SteppingMotion>> {
    let (n, nq) = (out.t.len(), robot.model.nq());
    let name = |k: usize| match k {
        0 => "left".to_string(),
        1 => "right".to_string(),
        _ => hands[k - 2].clone(),
    };
    let phases = out
        .phases
        .iter()
        .map(|(a, b, c)| (*a, *b, c.iter().map(|&k| name(k)).collect()))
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

/// A surface pose from `position` (3,) or `(position, rotation)`, the rotation (3, 3) world
/// from surface, its z column the surface normal.
fn surface(what: &str, value: &Bound<'_, PyAny>) -> PyResult<rbd::SE3> {
    let bad = |detail: &str| PyValueError::new_err(format!("{what}: {detail}"));
    if let Ok(p) = value.extract::<[f64; 3]>() {
        return Ok(rbd::SE3::new(
            nalgebra::Matrix3::identity(),
            nalgebra::Vector3::from(p),
        ));
    }
    let (p, r): ([f64; 3], [[f64; 3]; 3]) = value
        .extract()
        .map_err(|_| bad("expected a position [x, y, z] or (position, 3x3 rotation)"))?;
    let rotation = nalgebra::Matrix3::from_fn(|i, j| r[i][j]);
    Ok(rbd::SE3::new(rotation, nalgebra::Vector3::from(p)))
}

/// A quasi-static walk of a floating-base `robot` over `footholds`, by whole-body IK every
/// `dt` with the soles (and held hands) exactly on their targets, the base upright, the
/// centre of mass on its target and the other joints near `q0` (default: neutral).
///
/// `start` is the left and right soles' start surfaces and `footholds` a list of
/// `(foot, surface)`, `foot` `"left"` or `"right"`; a surface is a position `[x, y, z]` (a
/// horizontal surface) or `(position, rotation)` with `rotation` (3, 3) world from surface,
/// its z column the surface's normal. The sole frame stands `sole_height` above its surface
/// with the surface's orientation. For each foothold, in `chunk`-second moves: the centre of
/// mass moves over the other sole (its centre `sole_center`, `com_inset` toward the moving
/// foot, `com_height` above its surface); the foot rises vertically to `step_height` above
/// the higher of its two surfaces (as `stepping_motion`'s `swing_exponent`), moves over and
/// lowers. At the end the centre of mass moves to the middle of the soles.
///
/// `hands` is a list of dicts `{"frame", "point", "target", "normal", "steps"}`: the point
/// `point` of `frame` (frame coordinates) reaches the world `target` on a surface of outward
/// unit `normal` during one move before the weight shift of foothold `steps[0]`, bears there
/// until foothold `steps[1] - 1` has landed, then leaves by `hand_clearance` along the normal
/// in one more move. `max_posture_step` bounds the IK's posture step per iteration (rad; see
/// `IkSettings::max_posture_step`: far from the start posture a full step can cycle). The
/// hand's chain (its joints up to the first branching: the arm up to its shoulder) is moved
/// by the IK while the hand is held and keeps its angles after. The phases name the hand by its
/// frame. An unknown frame raises `KeyError`; other bad input (a non-rotation, steps out of
/// order, a normal not unit, a key of `hands` not in the list, heights not finite,
/// `com_height ≤ 0`, `step_height < 0`) `ValueError`, and an unreachable target `ValueError`
/// naming the time.
#[pyfunction]
#[pyo3(signature = (
    robot, left_foot, right_foot, sole_center, start, footholds, com_inset, com_height,
    step_height = 0.04, chunk = 5.9, dt = 0.1, moves = None, q0 = None, sole_height = 0.0,
    swing_exponent = Some(4), hands = Vec::new(), hand_clearance = 0.05, max_posture_step = 0.02
))]
pub fn walking_motion<'py>(
    py: Python<'py>,
    robot: &crate::robot::Robot,
    left_foot: &str,
    right_foot: &str,
    sole_center: [f64; 3],
    start: (Bound<'py, PyAny>, Bound<'py, PyAny>),
    footholds: Vec<(String, Bound<'py, PyAny>)>,
    com_inset: f64,
    com_height: f64,
    step_height: f64,
    chunk: f64,
    dt: f64,
    #[pyo3(from_py_with = crate::optional_count)] moves: Option<usize>,
    q0: Option<Vec<f64>>,
    sole_height: f64,
    #[pyo3(from_py_with = exponent)] swing_exponent: Option<u32>,
    hands: Vec<Bound<'py, PyDict>>,
    hand_clearance: f64,
    max_posture_step: f64,
) -> PyResult<Bound<'py, crate::results::SteppingMotion>> {
    let frame = |name: &str| frame_id(&robot.model, name);
    let steps = footholds
        .iter()
        .enumerate()
        .map(|(k, (foot, place))| {
            let foot = match foot.as_str() {
                "left" => motion::Foot::Left,
                "right" => motion::Foot::Right,
                other => {
                    return Err(PyValueError::new_err(format!(
                        "foothold {k}: foot '{other}' must be 'left' or 'right'"
                    )))
                }
            };
            Ok(motion::Foothold {
                foot,
                surface: surface(&format!("foothold {k}"), place)?,
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    let mut names = Vec::new();
    let mut supports = Vec::new();
    const HAND_KEYS: [&str; 5] = ["frame", "point", "target", "normal", "steps"];
    for (j, hand) in hands.iter().enumerate() {
        for key in hand.keys() {
            let key: String = key.extract()?;
            if !HAND_KEYS.contains(&key.as_str()) {
                return Err(PyValueError::new_err(format!(
                    "hand support {j}: unknown key '{key}' (the keys are {})",
                    HAND_KEYS.join(", ")
                )));
            }
        }
        let item = |key: &str| {
            hand.get_item(key)?
                .ok_or_else(|| PyValueError::new_err(format!("hand support {j}: missing '{key}'")))
        };
        let vector = |key: &str| -> PyResult<nalgebra::Vector3<f64>> {
            let v: [f64; 3] = item(key)?.extract().map_err(|_| {
                PyValueError::new_err(format!("hand support {j}: '{key}' must be 3 numbers"))
            })?;
            Ok(nalgebra::Vector3::from(v))
        };
        let name: String = item("frame")?.extract()?;
        let steps: (usize, usize) = item("steps")?.extract().map_err(|_| {
            PyValueError::new_err(format!(
                "hand support {j}: 'steps' must be two foothold indices"
            ))
        })?;
        supports.push(motion::HandSupport {
            frame: frame(&name)?,
            point: vector("point")?,
            target: vector("target")?,
            normal: vector("normal")?,
            steps,
        });
        names.push(name);
    }
    let walk = motion::Walk {
        left_foot: frame(left_foot)?,
        right_foot: frame(right_foot)?,
        sole_center: nalgebra::Vector3::from(sole_center),
        sole_height,
        start: [
            surface("start[0]", &start.0)?,
            surface("start[1]", &start.1)?,
        ],
        footholds: steps,
        hands: supports,
        com_inset,
        com_height,
        step_height,
        swing_exponent,
        hand_clearance,
        chunk,
        dt,
        moves,
        ik: motion::IkSettings {
            max_posture_step,
            ..Default::default()
        },
    };
    let motion = generate(py, robot, q0, move |m, q0| motion::walk(m, q0, &walk))?;
    into_python(py, robot, motion, &names)
}
