//! The `kinoretime._native` extension module. The Python package `kinoretime` re-exports it.

// A Python function's arguments are its keyword arguments: their number is the Python API's.
#![allow(clippy::too_many_arguments)]

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

mod batch;
mod contact;
mod motion;
mod path;
mod results;
mod retimer;
mod robot;

create_exception!(
    kinoretime,
    KinoretimeError,
    PyException,
    "Base class of kinoretime's errors."
);
create_exception!(
    kinoretime,
    UrdfError,
    KinoretimeError,
    "A URDF could not be loaded; the message names the element."
);
create_exception!(
    kinoretime,
    InfeasibleError,
    KinoretimeError,
    "No timing satisfies the constraints: `.s`, `.index` (grid index) and `.constraint` (the row) \
        say where and why."
);

create_exception!(
    kinoretime,
    UnboundedError,
    KinoretimeError,
    "No constraint limits the speed somewhere on the path: `.s` and `.index` say where."
);

create_exception!(
    kinoretime,
    SolverError,
    KinoretimeError,
    "A solver stopped short of a solution (a numerical limit, not a property of the input): \
        `.s` says where, or is None."
);

/// An argument that counts (threads, edges, moves), for `#[pyo3(from_py_with = count)]`: an
/// integer ≥ 0, whose negative values raise `ValueError` (a plain `usize` argument raises
/// `OverflowError`).
pub(crate) fn count(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    let value: i64 = obj.extract()?;
    usize::try_from(value).map_err(|_| {
        pyo3::exceptions::PyValueError::new_err(format!(
            "expected a count (an integer ≥ 0), got {value}"
        ))
    })
}

/// [`count`] of an argument that may be `None`.
pub(crate) fn optional_count(obj: &Bound<'_, PyAny>) -> PyResult<Option<usize>> {
    if obj.is_none() {
        Ok(None)
    } else {
        count(obj).map(Some)
    }
}

/// `SolverError(message)` with `.s` set (None where unknown).
pub(crate) fn solver_error(message: String, s: Option<f64>) -> PyErr {
    let err = SolverError::new_err(message);
    Python::attach(|py| {
        let _ = err.value(py).setattr("s", s);
    });
    err
}

/// `UnboundedError(message)` with `.s` and `.index` set.
pub(crate) fn unbounded_error(message: String, s: f64, index: usize) -> PyErr {
    let err = UnboundedError::new_err(message);
    Python::attach(|py| {
        let value = err.value(py);
        let _ = value.setattr("s", s);
        let _ = value.setattr("index", index);
    });
    err
}

/// `InfeasibleError(message)` with `.s`, `.index` and `.constraint` set.
pub(crate) fn infeasible_error(message: String, s: f64, index: usize, constraint: &str) -> PyErr {
    let err = InfeasibleError::new_err(message);
    Python::attach(|py| {
        let value = err.value(py);
        let _ = value.setattr("s", s);
        let _ = value.setattr("index", index);
        let _ = value.setattr("constraint", constraint);
    });
    err
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<robot::Robot>()?;
    m.add_class::<path::Path>()?;
    m.add_class::<retimer::Retimer>()?;
    m.add_class::<retimer::Retimed>()?;
    m.add_class::<results::StabilityStats>()?;
    m.add_class::<results::RowTable>()?;
    m.add_class::<results::ContactReport>()?;
    m.add_class::<results::ContactSeries>()?;
    m.add_class::<results::SteppingMotion>()?;
    m.add_class::<results::FeedForward>()?;
    m.add_class::<contact::Contact>()?;
    m.add_class::<contact::ContactSchedule>()?;
    m.add_class::<contact::ContactForces>()?;
    m.add_function(wrap_pyfunction!(contact::force_model, m)?)?;
    m.add_function(wrap_pyfunction!(contact::admissible_polygon, m)?)?;
    m.add_function(wrap_pyfunction!(motion::stepping_motion, m)?)?;
    m.add_function(wrap_pyfunction!(motion::walking_motion, m)?)?;
    m.add("InfeasibleError", m.py().get_type::<InfeasibleError>())?;
    m.add("UnboundedError", m.py().get_type::<UnboundedError>())?;
    m.add("SolverError", m.py().get_type::<SolverError>())?;
    m.add("KinoretimeError", m.py().get_type::<KinoretimeError>())?;
    m.add("UrdfError", m.py().get_type::<UrdfError>())?;
    Ok(())
}
