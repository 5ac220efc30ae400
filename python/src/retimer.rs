//! `kinoretime.Retimer`: a retiming problem on a path, solved to a `Retimed` result.

use crate::batch::{ArrayArg, Input};
use crate::path::Path;
use crate::InfeasibleError;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::{Arc, Mutex};
use topp::{Check, GridRows, JointAcceleration, JointVelocity, Method, RetimeError, Timing};

/// A time-optimal retiming problem: a path, a grid, and constraint families.
#[pyclass(module = "kinoretime._native")]
pub struct Retimer {
    inner: Arc<Mutex<topp::Retimer>>,
    dof: usize,
}

/// A float or a 1-D array of finite floats.
fn flat(arg: &ArrayArg<'_>, name: &str) -> PyResult<Vec<f64>> {
    let values = match arg.shape() {
        [] | [_] => arg.as_array().iter().copied().collect::<Vec<f64>>(),
        other => return Err(PyValueError::new_err(format!("{name} has shape {other:?}, expected a float or (n,)"))),
    };
    if let Some(x) = values.iter().find(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!("{name} = {x} is not finite")));
    }
    Ok(values)
}

fn to_py_err(e: RetimeError) -> PyErr {
    match e {
        RetimeError::Infeasible { s, index, ref constraint, .. } => {
            let err = InfeasibleError::new_err(e.to_string());
            Python::attach(|py| {
                let value = err.value(py);
                let _ = value.setattr("s", s);
                let _ = value.setattr("index", index);
                let _ = value.setattr("constraint", constraint.clone());
            });
            err
        }
        RetimeError::Unbounded { .. } | RetimeError::Input(_) => PyValueError::new_err(e.to_string()),
    }
}

impl Retimer {
    fn lock(&self) -> std::sync::MutexGuard<'_, topp::Retimer> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn joint_names(&self) -> Vec<String> {
        (0..self.dof).map(|j| format!("q{j}")).collect()
    }

    fn limits(&self, name: &str, arg: &ArrayArg<'_>) -> PyResult<Vec<f64>> {
        match arg.shape() {
            [] => Ok(vec![*arg.as_array().first().expect("0-d array"); self.dof]),
            _ => Ok(Input::read(name, arg, self.dof)?.values),
        }
    }
}

#[pymethods]
impl Retimer {
    /// A problem on `path` with `gridpoints` uniform segments (an int) or the given grid (an
    /// increasing array from `s_start` to `s_end`).
    #[new]
    fn new(path: &Path, gridpoints: Bound<'_, PyAny>) -> PyResult<Retimer> {
        let p = path.inner.clone();
        let inner = if let Ok(n) = gridpoints.extract::<usize>() {
            topp::Retimer::uniform(p, n)
        } else {
            let grid: Vec<f64> = gridpoints.extract().map_err(|_| PyValueError::new_err("gridpoints must be an int or a 1-D array of s values"))?;
            topp::Retimer::new(p, grid)
        }
        .map_err(to_py_err)?;
        Ok(Retimer { inner: Arc::new(Mutex::new(inner)), dof: topp::Path::nv(path.inner.as_ref()) })
    }

    /// The grid (N + 1 values of s).
    #[getter]
    fn grid<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.lock().grid())
    }

    /// `|q̇_j| ≤ vmax_j` (a float for all joints, or one per joint; inf for none).
    fn joint_velocity_limits(&mut self, vmax: ArrayArg<'_>) -> PyResult<()> {
        let v = self.limits("vmax", &vmax)?;
        let family = JointVelocity::new(v, self.joint_names()).map_err(PyValueError::new_err)?;
        self.lock().add(Box::new(family));
        Ok(())
    }

    /// `|q̈_j| ≤ amax_j`.
    fn joint_acceleration_limits(&mut self, amax: ArrayArg<'_>) -> PyResult<()> {
        let a = self.limits("amax", &amax)?;
        let family = JointAcceleration::new(a, self.joint_names()).map_err(PyValueError::new_err)?;
        self.lock().add(Box::new(family));
        Ok(())
    }

    /// `|τ_j| ≤ tau_max_j` for a fixed-base `robot` whose joints are the path's coordinates
    /// (three RNEA calls per grid point).
    fn torque_limits(&mut self, robot: &crate::robot::Robot, tau_max: ArrayArg<'_>) -> PyResult<()> {
        if robot.model.nq() != self.dof {
            return Err(PyValueError::new_err(format!("the path has {} coordinates but the robot has nq = {}", self.dof, robot.model.nq())));
        }
        let t = self.limits("tau_max", &tau_max)?;
        let family = kinoretime::TorqueLimits::new(robot.model.clone(), t).map_err(PyValueError::new_err)?;
        self.lock().add(Box::new(family));
        Ok(())
    }

    /// User rows `a s̈ + b ṡ² + c ≤ 0` on the grid, each of shape `(N + 1, m)`, named `name`.
    fn rows(&mut self, a: ArrayArg<'_>, b: ArrayArg<'_>, c: ArrayArg<'_>, name: String) -> PyResult<()> {
        let points = self.lock().grid().len();
        let m = match a.shape() {
            [n, m] if *n == points => *m,
            other => return Err(PyValueError::new_err(format!("a has shape {other:?}, expected ({points}, m)"))),
        };
        let (a, b, c) = (Input::read("a", &a, m)?, Input::read("b", &b, m)?, Input::read("c", &c, m)?);
        let family = GridRows::new(name, points, a.values, b.values, c.values).map_err(PyValueError::new_err)?;
        self.lock().add(Box::new(family));
        Ok(())
    }

    /// Forces `ṡ = sd` for `s` in `[s_start, s_end]`.
    fn fix_velocity(&mut self, s_start: f64, s_end: f64, sd: f64) -> PyResult<()> {
        self.lock().fix_velocity(s_start, s_end, sd).map_err(to_py_err)
    }

    /// Solves for the time-optimal timing. `method` is `"mvc"` (maximum velocity curve and
    /// switch points) or `"ra"` (reachability). Raises `InfeasibleError` (with `.s`, `.index`,
    /// `.constraint`) when no timing exists.
    #[pyo3(signature = (sd_start = 0.0, sd_end = 0.0, method = "mvc"))]
    fn solve(&mut self, py: Python<'_>, sd_start: f64, sd_end: f64, method: &str) -> PyResult<Retimed> {
        let method = match method {
            "mvc" => Method::Mvc,
            "ra" => Method::Reachability,
            other => return Err(PyValueError::new_err(format!("method must be 'mvc' or 'ra', not '{other}'"))),
        };
        let inner = self.inner.clone();
        let timing = py
            .detach(move || inner.lock().unwrap_or_else(|e| e.into_inner()).solve(sd_start, sd_end, method))
            .map_err(to_py_err)?;
        Ok(Retimed { timing: Arc::new(timing), retimer: self.inner.clone() })
    }
}

/// A retimed motion: the optimal profile, its timing and the sampled trajectory.
#[pyclass(module = "kinoretime._native", frozen)]
pub struct Retimed {
    timing: Arc<Timing>,
    retimer: Arc<Mutex<topp::Retimer>>,
}

#[pymethods]
impl Retimed {
    /// Duration of the retimed motion (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.timing.duration()
    }
    #[getter]
    fn grid<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.timing.profile.grid)
    }
    /// `ṡ` at the grid points.
    #[getter]
    fn sd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.timing.sd)
    }
    /// `s̈` on each segment (N values).
    #[getter]
    fn sdd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.timing.profile.u)
    }
    /// The maximum velocity curve as `ṡ` at the grid points.
    #[getter]
    fn mvc<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.timing.profile.mvc.iter().map(|x| x.sqrt()).collect();
        PyArray1::from_vec(py, v)
    }
    /// Time at each grid point: `t(s)` on the grid.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.timing.t)
    }
    /// `(s, ṡ, kind)` for each switch point, kind `"tangent"`, `"singular"` or `"discontinuous"`.
    #[getter]
    fn switch_points(&self) -> Vec<(f64, f64, &'static str)> {
        self.timing
            .profile
            .switch_points
            .iter()
            .map(|p| {
                let kind = match p.kind {
                    topp::SwitchKind::Tangent => "tangent",
                    topp::SwitchKind::Singular => "singular",
                    topp::SwitchKind::Discontinuous => "discontinuous",
                };
                (p.s, p.sd, kind)
            })
            .collect()
    }

    /// `s(t)`: `(s, ṡ, s̈)` at the times `t` (a float or a 1-D array; clamped to
    /// `[0, duration]`).
    fn state_at<'py>(&self, py: Python<'py>, t: ArrayArg<'py>) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
        let times = flat(&t, "t")?;
        let states: Vec<topp::PathState> = times.iter().map(|&x| self.timing.state_at(x)).collect();
        Ok((
            PyArray1::from_vec(py, states.iter().map(|p| p.s).collect()),
            PyArray1::from_vec(py, states.iter().map(|p| p.sd).collect()),
            PyArray1::from_vec(py, states.iter().map(|p| p.sdd).collect()),
        ))
    }

    /// `t(s)`: the time at which the retimed motion passes each path parameter `s`.
    fn time_at<'py>(&self, py: Python<'py>, s: ArrayArg<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let ss = flat(&s, "s")?;
        Ok(PyArray1::from_vec(py, ss.iter().map(|&x| self.timing.time_at(x)).collect()))
    }

    /// `(t, q, qd, qdd)` sampled every `dt` seconds and at the end, composed exactly with the
    /// path.
    fn sample<'py>(
        &self,
        py: Python<'py>,
        dt: f64,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
        let times = self.timing.sample_times(dt).map_err(to_py_err)?;
        let path = self.retimer.lock().unwrap_or_else(|e| e.into_inner()).path().clone();
        let (q, qd, qdd) = self.timing.sample(path.as_ref(), &times);
        let (n, nq, nv) = (times.len(), path.nq(), path.nv());
        let shape = |v: Vec<f64>, w: usize| Array2::from_shape_vec((n, w), v).expect("sample shapes").into_pyarray(py);
        Ok((PyArray1::from_vec(py, times), shape(q, nq), shape(qd, nv), shape(qdd, nv)))
    }

    /// Re-evaluates every constraint family on the trajectory sampled every `dt` (and at the
    /// grid points): a dict of family name to its worst ratio |quantity| / limit (or, for
    /// user rows, the worst row value, ≤ 0 when satisfied).
    fn verify<'py>(&self, py: Python<'py>, dt: f64) -> PyResult<Bound<'py, PyDict>> {
        let timing = self.timing.clone();
        let retimer = self.retimer.clone();
        let reports = py
            .detach(move || retimer.lock().unwrap_or_else(|e| e.into_inner()).verify(&timing, dt))
            .map_err(to_py_err)?;
        let out = PyDict::new(py);
        for r in reports {
            let value = match r.check {
                Check::Ratio(x) | Check::Residual(x) => x,
                Check::Unavailable => continue,
            };
            out.set_item(r.family, value)?;
        }
        Ok(out)
    }

    fn __repr__(&self) -> String {
        format!("Retimed(duration={:.6}, gridpoints={})", self.timing.duration(), self.timing.t.len())
    }
}

