//! The `kinoretime._native` extension module. The Python package `kinoretime` re-exports it.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

mod batch;
mod path;
mod robot;

create_exception!(kinoretime, KinoretimeError, PyException, "Base class of kinoretime's errors.");
create_exception!(kinoretime, UrdfError, KinoretimeError, "A URDF could not be loaded; the message names the element.");

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<robot::Robot>()?;
    m.add_class::<path::Path>()?;
    m.add("KinoretimeError", m.py().get_type::<KinoretimeError>())?;
    m.add("UrdfError", m.py().get_type::<UrdfError>())?;
    Ok(())
}
