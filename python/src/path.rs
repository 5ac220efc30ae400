//! `kinoretime.Path`: a geometric path `q(s)` with exact derivatives.

use crate::batch::{ArrayArg, Input};
use kinoretime::FloatingPath;
use numpy::ndarray::{Array2, Axis};
use numpy::{IntoPyArray, PyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::Arc;
use topp::{BoundaryCondition, SplinePath};

/// A path `q(s)` through waypoints: joint space, or a floating base (quaternion part on SO(3)).
#[pyclass(module = "kinoretime._native", frozen)]
pub struct Path {
    pub inner: Arc<dyn topp::Path>,
    waypoints: usize,
}

fn boundary_condition(
    bc_type: Option<Bound<'_, PyAny>>,
    dof: usize,
) -> PyResult<BoundaryCondition> {
    let Some(b) = bc_type else {
        return Ok(BoundaryCondition::NotAKnot);
    };
    if let Ok(name) = b.extract::<String>() {
        return match name.as_str() {
            "not-a-knot" => Ok(BoundaryCondition::NotAKnot),
            "natural" => Ok(BoundaryCondition::Natural),
            "clamped" => Ok(BoundaryCondition::Clamped {
                start: vec![0.0; dof],
                end: vec![0.0; dof],
            }),
            other => Err(PyValueError::new_err(format!(
                "unknown bc_type '{other}': use 'not-a-knot', 'natural', 'clamped' or \
                    (start_derivative, end_derivative)"
            ))),
        };
    }
    let (start, end): (Vec<f64>, Vec<f64>) = b.extract().map_err(|_| {
        PyValueError::new_err(
            "bc_type must be 'not-a-knot', 'natural', 'clamped' or \
            (start_derivative, end_derivative)",
        )
    })?;
    Ok(BoundaryCondition::Clamped { start, end })
}

#[pymethods]
impl Path {
    /// The cubic spline through `(ss[i], waypoints[i])`, `waypoints` of shape `(n, dof)`,
    /// equal to `scipy.interpolate.CubicSpline` with the same `bc_type`: `"not-a-knot"`
    /// (default), `"natural"`, `"clamped"` (zero end derivatives) or a pair of end-derivative
    /// arrays.
    ///
    /// With a floating-base `robot`, each waypoint is a configuration `[x y z qx qy qz qw,
    /// joints]`: the rotation is interpolated on SO(3) and `q_s`, `q_ss` follow the robot's
    /// velocity convention (base twist in the base frame).
    #[staticmethod]
    #[pyo3(signature = (ss, waypoints, bc_type = None, robot = None))]
    fn cubic_spline(
        ss: ArrayArg<'_>,
        waypoints: ArrayArg<'_>,
        bc_type: Option<Bound<'_, PyAny>>,
        robot: Option<&crate::robot::Robot>,
    ) -> PyResult<Path> {
        let n = match ss.shape() {
            [n] => *n,
            other => {
                return Err(PyValueError::new_err(format!(
                    "ss has shape {other:?}, expected (n,)"
                )))
            }
        };
        let s = Input::read("ss", &ss, n)?;
        let dof = match waypoints.shape() {
            [rows, dof] if *rows == n => *dof,
            other => {
                return Err(PyValueError::new_err(format!(
                    "waypoints has shape {other:?}, expected ({n}, dof)"
                )))
            }
        };
        let values = Input::read("waypoints", &waypoints, dof)?;
        let bc = boundary_condition(bc_type, dof)?;
        let error = |e: topp::PathError| PyValueError::new_err(e.to_string());
        let inner: Arc<dyn topp::Path> = match robot {
            Some(r) if r.model.is_floating() => {
                if dof != r.model.nq() {
                    return Err(PyValueError::new_err(format!(
                        "waypoints have {dof} values per row, the robot has nq = {}",
                        r.model.nq()
                    )));
                }
                Arc::new(FloatingPath::new(&s.values, &values.values, dof, &bc).map_err(error)?)
            }
            Some(r) if dof != r.model.nq() => {
                return Err(PyValueError::new_err(format!(
                    "waypoints have {dof} values per row, the robot has nq = {}",
                    r.model.nq()
                )))
            }
            _ => Arc::new(SplinePath::new(&s.values, &values.values, dof, &bc).map_err(error)?),
        };
        Ok(Path {
            inner,
            waypoints: n,
        })
    }

    /// The path of a time-sampled trajectory `(t_i, q_i)`: `s` is the original time, so the
    /// reference timing is `ṡ = 1`. A floating-base `robot` makes `q` configurations with a
    /// quaternion, as in `cubic_spline`.
    #[staticmethod]
    #[pyo3(signature = (t, q, robot = None))]
    fn from_samples(
        t: ArrayArg<'_>,
        q: ArrayArg<'_>,
        robot: Option<&crate::robot::Robot>,
    ) -> PyResult<Path> {
        Path::cubic_spline(t, q, None, robot)
    }

    /// Number of velocity coordinates (the size of `q_s`).
    #[getter]
    fn dof(&self) -> usize {
        self.inner.nv()
    }

    /// Number of configuration coordinates (the size of `q`).
    #[getter]
    fn nq(&self) -> usize {
        self.inner.nq()
    }

    /// `(s_start, s_end)`.
    #[getter]
    fn s_range(&self) -> (f64, f64) {
        (self.inner.s_start(), self.inner.s_end())
    }

    /// `q(s)` (order 0), `q_s(s)` (1), `q_ss(s)` (2) or `q_sss(s)` (3), exact for the spline;
    /// `s` a float (result `(dof,)`) or a 1-D array (result `(len(s), dof)`). Outside the
    /// range the end cubics extrapolate. `q_sss` jumps at the knots: there it is the limit
    /// from above (from below at `s_end`).
    #[pyo3(signature = (s, order = 0))]
    fn eval<'py>(
        &self,
        py: Python<'py>,
        s: ArrayArg<'py>,
        #[pyo3(from_py_with = crate::count)] order: usize,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        if order > 3 {
            return Err(PyValueError::new_err(format!(
                "order must be 0, 1, 2 or 3, got {order}"
            )));
        }
        let (scalar, values) = match s.shape() {
            [] => (
                true,
                vec![*s.as_array().first().expect("a 0-d array has one value")],
            ),
            [n] => (false, Input::read("s", &s, *n)?.values),
            other => {
                return Err(PyValueError::new_err(format!(
                    "s has shape {other:?}, expected a float or (n,)"
                )))
            }
        };
        if let Some(x) = values.iter().find(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!("s = {x} is not finite")));
        }
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        let width = if order == 0 { nq } else { nv };
        let mut out = Array2::<f64>::zeros((values.len(), width));
        let (mut q, mut qs, mut qss) = (vec![0.0; nq], vec![0.0; nv], vec![0.0; nv]);
        let mut qsss = vec![0.0; nv];
        let (start, end) = (self.inner.s_start(), self.inner.s_end());
        for (k, &x) in values.iter().enumerate() {
            if order == 3 {
                let toward = if x < end { end } else { start };
                if !self.inner.third(x, toward, &mut qsss) {
                    return Err(PyValueError::new_err("this path has no third derivative"));
                }
            } else {
                self.inner.eval(x, &mut q, &mut qs, &mut qss);
            }
            let src = [&q, &qs, &qss, &qsss][order];
            out.row_mut(k)
                .iter_mut()
                .zip(src.iter())
                .for_each(|(o, v)| *o = *v);
        }
        let out = out.into_dyn();
        Ok(if scalar {
            out.index_axis_move(Axis(0), 0).into_pyarray(py)
        } else {
            out.into_pyarray(py)
        })
    }

    fn __repr__(&self) -> String {
        let (a, b) = (self.inner.s_start(), self.inner.s_end());
        format!(
            "Path(nq={}, dof={}, s_range=({a}, {b}), waypoints={})",
            self.inner.nq(),
            self.inner.nv(),
            self.waypoints
        )
    }
}
