//! `kinoretime.Retimer`: a retiming problem on a path, solved to a `Retimed` result.

use crate::batch::{ArrayArg, Input};
use crate::contact::ContactSchedule;
use crate::path::Path;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::sync::{Arc, Mutex};
use topp::{
    Check, GridRows, JointAcceleration, JointVelocity, Method, RetimeError, Scheme, Timing,
};

/// `(s, ṡ, s̈)` arrays, one value per time.
type Arrays3<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);
/// A ZMP polygon on an interval: `(s_start, s_end, vertices)`.
type PolygonArg = (f64, f64, Vec<Vec<f64>>);

/// The default of `Retimer.solve(sdd=...)`.
const DEFAULT_SDD: &str = "constant";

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
        other => {
            return Err(PyValueError::new_err(format!(
                "{name} has shape {other:?}, expected a float or (n,)"
            )))
        }
    };
    if let Some(x) = values.iter().find(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!("{name} = {x} is not finite")));
    }
    Ok(values)
}

fn to_py_err(e: RetimeError) -> PyErr {
    match e {
        RetimeError::Infeasible {
            s,
            index,
            ref constraint,
            ..
        } => crate::infeasible_error(e.to_string(), s, index, constraint),
        RetimeError::Unbounded { s, index } => crate::unbounded_error(e.to_string(), s, index),
        RetimeError::Input(_) => PyValueError::new_err(e.to_string()),
        RetimeError::Solver { s, .. } => crate::solver_error(e.to_string(), s),
    }
}

impl Retimer {
    fn add_zmp(
        &mut self,
        robot: &crate::robot::Robot,
        region: contact::ZmpRegion,
        mode: &str,
        floor_height: f64,
    ) -> PyResult<()> {
        let mode = crate::contact::mode(mode)?;
        let (path, grid) = {
            let r = self.lock();
            (r.path().clone(), r.grid().to_vec())
        };
        let family = contact::ZmpRows::new(
            robot.model.clone(),
            region,
            mode,
            floor_height,
            path.as_ref(),
            &grid,
        )
        .map_err(crate::contact::contact_err)?;
        self.lock().add(Box::new(family)).map_err(to_py_err)?;
        Ok(())
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, topp::Retimer> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn joint_names(&self) -> Vec<String> {
        (0..self.dof).map(|j| format!("q{j}")).collect()
    }

    /// One limit for every coordinate, or one per coordinate; `inf` means none (the families
    /// reject NaN and non-positive values with the coordinate named).
    fn limits(&self, name: &str, arg: &ArrayArg<'_>) -> PyResult<Vec<f64>> {
        match arg.shape() {
            [] => Ok(vec![*arg.as_array().first().expect("0-d array"); self.dof]),
            [n] if *n == self.dof => Ok(arg.as_array().iter().copied().collect()),
            other => Err(PyValueError::new_err(format!(
                "{name} has shape {other:?}, expected a float or ({},)",
                self.dof
            ))),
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
            let grid: Vec<f64> = gridpoints.extract().map_err(|_| {
                PyValueError::new_err("gridpoints must be an int or a 1-D array of s values")
            })?;
            topp::Retimer::new(p, grid)
        }
        .map_err(to_py_err)?;
        Ok(Retimer {
            inner: Arc::new(Mutex::new(inner)),
            dof: topp::Path::nv(path.inner.as_ref()),
        })
    }

    /// The grid (N + 1 values of s).
    #[getter]
    fn grid<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.lock().grid())
    }

    /// `|q̇_j| ≤ vmax_j` (a float for all joints, or one per joint; inf for none).
    fn joint_velocity_limits(&mut self, vmax: ArrayArg<'_>) -> PyResult<()> {
        let v = self.limits("vmax", &vmax)?;
        let family = JointVelocity::new(v, self.joint_names()).map_err(to_py_err)?;
        self.lock().add(Box::new(family)).map_err(to_py_err)?;
        Ok(())
    }

    /// `|q̈_j| ≤ amax_j`.
    fn joint_acceleration_limits(&mut self, amax: ArrayArg<'_>) -> PyResult<()> {
        let a = self.limits("amax", &amax)?;
        let family = JointAcceleration::new(a, self.joint_names()).map_err(to_py_err)?;
        self.lock().add(Box::new(family)).map_err(to_py_err)?;
        Ok(())
    }

    /// `|q⃛_j| ≤ jmax_j` (rad/s³ or m/s³; a float for all joints, or one per joint; inf for
    /// none, such as a floating base's six): `solve` becomes third order, with `s̈ = 0` at
    /// both ends and continuous in between.
    fn joint_jerk_limits(&mut self, jmax: ArrayArg<'_>) -> PyResult<()> {
        let j = self.limits("jmax", &jmax)?;
        self.lock().set_joint_jerk_limits(j).map_err(to_py_err)
    }

    /// `|s⃛| ≤ j` (units of `s` per s³): a smoothness knob for any constraint set; `solve`
    /// becomes third order.
    fn path_jerk_limit(&mut self, j: f64) -> PyResult<()> {
        self.lock().set_path_jerk_limit(j).map_err(to_py_err)
    }

    /// `|τ_j| ≤ tau_max_j` for a fixed-base `robot` whose joints are the path's coordinates.
    /// The rows are computed now, one inverse-dynamics recursion per grid point, in parallel
    /// over grid points (`threads=0`: one per core).
    #[pyo3(signature = (robot, tau_max, threads = 0))]
    fn torque_limits(
        &mut self,
        py: Python<'_>,
        robot: &crate::robot::Robot,
        tau_max: ArrayArg<'_>,
        #[pyo3(from_py_with = crate::count)] threads: usize,
    ) -> PyResult<()> {
        if robot.model.nq() != self.dof {
            return Err(PyValueError::new_err(format!(
                "the path has {} coordinates but the robot has nq = {}",
                self.dof,
                robot.model.nq()
            )));
        }
        let t = self.limits("tau_max", &tau_max)?;
        let (path, grid) = {
            let r = self.lock();
            (r.path().clone(), r.grid().to_vec())
        };
        let model = robot.model.clone();
        let family = py
            .detach(move || {
                kinoretime::TorqueLimits::on_grid(model, t, path.as_ref(), &grid, threads)
            })
            .map_err(to_py_err)?;
        self.lock().add(Box::new(family)).map_err(to_py_err)?;
        Ok(())
    }

    /// User rows `a s̈ + b ṡ² + c ≤ 0` on the grid, each of shape `(N + 1, m)`, named `name`.
    fn rows(
        &mut self,
        a: ArrayArg<'_>,
        b: ArrayArg<'_>,
        c: ArrayArg<'_>,
        name: String,
    ) -> PyResult<()> {
        let points = self.lock().grid().len();
        let m = match a.shape() {
            [n, m] if *n == points => *m,
            other => {
                return Err(PyValueError::new_err(format!(
                    "a has shape {other:?}, expected ({points}, m)"
                )))
            }
        };
        let (a, b, c) = (
            Input::read("a", &a, m)?,
            Input::read("b", &b, m)?,
            Input::read("c", &c, m)?,
        );
        let grid = self.lock().grid().to_vec();
        let family = GridRows::new(name, &grid, a.values, b.values, c.values).map_err(to_py_err)?;
        self.lock().add(Box::new(family)).map_err(to_py_err)?;
        Ok(())
    }

    /// Contact stability of a floating-base `robot` along the path with `schedule`: the base
    /// equations must be carried by contact forces within friction and `f_min`, with the
    /// actuated torques within `tau_max` (size nv with the base entries ignored, or nv − 6).
    /// `mode="exact"` (default) uses the exact admissible polygon per grid point;
    /// `mode="paper"` the paper's fixed force model from minimum-norm QPs at the sample points
    /// `samples="paper"` ((ṡ², s̈) = (1,0), (2,0), (1,1)) or `"extended"` (also (0,0) and
    /// (1,−1)). Rows are computed now, in parallel over grid points (`threads=0`: one per
    /// core), and with `midpoints` also at every segment's middle (twice the cost; it keeps
    /// `s̈` from growing past the limits between grid points where the path slows to a stop;
    /// default: on in exact mode, off in paper mode, as in the paper).
    /// Returns what that took (seconds, LPs or QPs).
    #[pyo3(signature = (
        robot, schedule, tau_max, mode = "exact", samples = "paper", threads = 0, midpoints = None
    ))]
    fn contact_stability<'py>(
        &mut self,
        py: Python<'py>,
        robot: &crate::robot::Robot,
        schedule: &ContactSchedule,
        tau_max: ArrayArg<'_>,
        mode: &str,
        samples: &str,
        #[pyo3(from_py_with = crate::count)] threads: usize,
        midpoints: Option<bool>,
    ) -> PyResult<crate::results::StabilityStats> {
        let mode = crate::contact::mode(mode)?;
        let samples = crate::contact::samples(samples)?;
        let tau: Vec<f64> = tau_max.as_array().iter().copied().collect();
        let sched = schedule.to_rust(&robot.model)?;
        let (path, grid) = {
            let r = self.lock();
            (r.path().clone(), r.grid().to_vec())
        };
        let model = robot.model.clone();
        let midpoints = midpoints.unwrap_or(mode == contact::Mode::Exact);
        let options = contact::StabilityOptions {
            mode,
            samples,
            threads,
            midpoints,
            ..Default::default()
        };
        let family = py
            .detach(move || {
                contact::ContactStability::new(model, sched, &tau, path.as_ref(), &grid, options)
            })
            .map_err(crate::contact::contact_err)?;
        let st = family.stats.clone();
        self.lock().add(Box::new(family)).map_err(to_py_err)?;
        Ok(crate::results::StabilityStats {
            seconds: st.seconds,
            threads: st.threads,
            lps: st.lps,
            max_edges: st.max_edges,
            lp_fallbacks: st.lp_fallbacks,
            qps: st.qps,
            qps_skipped: st.skipped,
            sampled_points: st.sampled_points,
            qp_fallbacks: st.qp_fallbacks,
        })
    }

    /// The ZMP of a floating-base `robot` inside `polygons`, a list of contiguous
    /// `(s_start, s_end, vertices)` with vertices `(x, y)` in the world (their convex hull is
    /// used); the floor at height `floor_height`. `mode="exact"`: the wrench from inverse
    /// dynamics, angular momentum included; `"paper"`: link centres of mass as point masses.
    #[pyo3(signature = (robot, polygons, mode = "exact", floor_height = 0.0))]
    fn zmp(
        &mut self,
        robot: &crate::robot::Robot,
        polygons: Vec<(f64, f64, Vec<Vec<f64>>)>,
        mode: &str,
        floor_height: f64,
    ) -> PyResult<()> {
        let region = crate::contact::polygons(polygons)?;
        self.add_zmp(robot, region, mode, floor_height)
    }

    /// The ZMP inside the disc of `radius` (m) around the reference centre of mass's ground
    /// projection (the paper's balance constraint), as an inscribed regular polygon with
    /// `edges` sides.
    #[pyo3(signature = (robot, radius, edges = 16, mode = "exact", floor_height = 0.0))]
    fn zmp_disc(
        &mut self,
        robot: &crate::robot::Robot,
        radius: f64,
        #[pyo3(from_py_with = crate::count)] edges: usize,
        mode: &str,
        floor_height: f64,
    ) -> PyResult<()> {
        self.add_zmp(
            robot,
            contact::ZmpRegion::Disc { radius, edges },
            mode,
            floor_height,
        )
    }

    /// The ZMP inside the support polygon of the contacts active along `schedule` (the convex
    /// hull of their points, world `xy`; both phases' at a switch).
    #[pyo3(signature = (robot, schedule, mode = "exact", floor_height = 0.0))]
    fn zmp_support(
        &mut self,
        robot: &crate::robot::Robot,
        schedule: &ContactSchedule,
        mode: &str,
        floor_height: f64,
    ) -> PyResult<()> {
        let region = contact::ZmpRegion::Support(schedule.to_rust(&robot.model)?);
        self.add_zmp(robot, region, mode, floor_height)
    }

    /// A copy of this problem (path, grid, every family with its rows, the windows), changed
    /// and solved on its own: one set of costly rows (contact stability, ZMP) serves several
    /// variants, e.g. with and without `fix_velocity` windows.
    fn copy(&self) -> PyResult<Retimer> {
        let inner = self.lock().try_clone().map_err(to_py_err)?;
        Ok(Retimer {
            inner: Arc::new(Mutex::new(inner)),
            dof: self.dof,
        })
    }

    /// All rows on the grid, as the solver sees them (`a s̈ + b ṡ² + c ≤ 0`; the families that
    /// bound `ṡ²` alone first).
    fn row_table(&mut self, py: Python<'_>) -> PyResult<crate::results::RowTable> {
        let table = self.lock().rows();
        let (n, m) = (table.rows.len() / table.m.max(1), table.m);
        let pick = |f: fn(&topp::Row) -> f64| {
            Array2::from_shape_vec((n, m), table.rows.iter().map(f).collect())
                .expect("row table shape")
        };
        Ok(crate::results::RowTable {
            a: pick(|r| r.a).into_pyarray(py).unbind(),
            b: pick(|r| r.b).into_pyarray(py).unbind(),
            c: pick(|r| r.c).into_pyarray(py).unbind(),
            labels: (0..m).map(|k| table.label(k).to_string()).collect(),
        })
    }

    /// Forces `ṡ = sd` for `s` in `[s_start, s_end]`.
    fn fix_velocity(&mut self, s_start: f64, s_end: f64, sd: f64) -> PyResult<()> {
        self.lock()
            .fix_velocity(s_start, s_end, sd)
            .map_err(to_py_err)
    }

    /// Solves for the time-optimal timing. `method` is `"mvc"` (maximum velocity curve and
    /// switch points) or `"ra"` (reachability). `sdd` is how `s̈` varies on a segment:
    /// `"linear"` (durations of second order in the grid step; rows hold at grid points and
    /// segment midpoints, between them up to O(Δ²)) or `"constant"` (first order; rows linear
    /// in `s` between grid points hold exactly); both hold the joint limits, and exact mode's
    /// ZMP rows, at a path's knots inside segments too. `hold_between=True` (with
    /// `"constant"`) also holds the joint velocity, acceleration and torque limits and exact
    /// mode's contact stability and ZMP between grid points: the result is checked at eighths
    /// of every segment and solved again with rows where it exceeds a limit by more than 8e-4
    /// (the ZMP by 1e-5 m, the contact-force margin by 8e-4 of the weight; always so with jerk
    /// limits). `optimal=True` (with `"constant"`) solves for the exact optimum of the
    /// discretisation where the greedy forward pass may miss it (`Retimed.steep`), by a cone
    /// program (`Retimer::set_optimal`; `SolverError` where it fails); without it, only where
    /// the greedy profile stops inside the path. Raises `InfeasibleError` (with `.s`,
    /// `.index`, `.constraint`) when no timing exists.
    #[pyo3(signature = (
        sd_start = 0.0, sd_end = 0.0, method = "mvc", sdd = DEFAULT_SDD, hold_between = false,
        optimal = false
    ))]
    fn solve(
        &mut self,
        py: Python<'_>,
        sd_start: f64,
        sd_end: f64,
        method: &str,
        sdd: &str,
        hold_between: bool,
        optimal: bool,
    ) -> PyResult<Retimed> {
        let method = match method {
            "mvc" => Method::Mvc,
            "ra" => Method::Reachability,
            other => {
                return Err(PyValueError::new_err(format!(
                    "method must be 'mvc' or 'ra', not '{other}'"
                )))
            }
        };
        let scheme = match sdd {
            "linear" => Scheme::LinearSdd,
            "constant" => Scheme::ConstantSdd,
            other => {
                return Err(PyValueError::new_err(format!(
                    "sdd must be 'linear' or 'constant', not '{other}'"
                )))
            }
        };
        let inner = self.inner.clone();
        let timing = py
            .detach(move || {
                let mut retimer = inner.lock().unwrap_or_else(|e| e.into_inner());
                retimer.set_scheme(scheme);
                retimer.set_hold_between(hold_between);
                retimer.set_optimal(optimal);
                let timing = retimer.solve(sd_start, sd_end, method);
                timing.map(|t| (t, retimer.revision()))
            })
            .map_err(to_py_err)?;
        let (timing, revision) = timing;
        Ok(Retimed {
            timing: Arc::new(timing),
            retimer: self.inner.clone(),
            revision,
        })
    }
}

/// A retimed motion: the optimal profile, its timing and the sampled trajectory.
#[pyclass(module = "kinoretime._native", frozen)]
pub struct Retimed {
    timing: Arc<Timing>,
    retimer: Arc<Mutex<topp::Retimer>>,
    /// The retimer's revision at the solve: `verify` checks the constraints of the solve.
    revision: u64,
}

impl Retimed {
    /// The retimed path.
    fn path(&self) -> Arc<dyn topp::Path> {
        self.retimer
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .path()
            .clone()
    }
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
    /// `s̈` on each segment (N values): its mean, the value at the segment's middle.
    #[getter]
    fn sdd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.timing.profile.u)
    }
    /// `s̈` at the start of each segment (N values; equal to `sdd` with `sdd="constant"`).
    #[getter]
    fn sdd_start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let p = &self.timing.profile;
        PyArray1::from_vec(py, (0..p.u.len()).map(|i| p.sdd_start(i)).collect())
    }
    /// `s̈` at the end of each segment (N values).
    #[getter]
    fn sdd_end<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let p = &self.timing.profile;
        PyArray1::from_vec(py, (0..p.u.len()).map(|i| p.sdd_end(i)).collect())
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
    /// Whether the greedy forward pass met a steep top, where the discretisation's optimum
    /// can be faster (solved for with `solve(optimal=True)`).
    #[getter]
    fn steep(&self) -> bool {
        self.timing.profile.steep
    }
    /// Whether the profile is the discretisation's optimum by the cone program rather than
    /// the greedy pass's (`Profile::optimum`).
    #[getter]
    fn optimum(&self) -> bool {
        self.timing.profile.optimum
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
    fn state_at<'py>(&self, py: Python<'py>, t: ArrayArg<'py>) -> PyResult<Arrays3<'py>> {
        let times = flat(&t, "t")?;
        let states: Vec<topp::PathState> = times.iter().map(|&x| self.timing.state_at(x)).collect();
        Ok((
            PyArray1::from_vec(py, states.iter().map(|p| p.s).collect()),
            PyArray1::from_vec(py, states.iter().map(|p| p.sd).collect()),
            PyArray1::from_vec(py, states.iter().map(|p| p.sdd).collect()),
        ))
    }

    /// `t(s)`: the time at which the retimed motion passes each path parameter `s`.
    fn time_at<'py>(
        &self,
        py: Python<'py>,
        s: ArrayArg<'py>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let ss = flat(&s, "s")?;
        Ok(PyArray1::from_vec(
            py,
            ss.iter().map(|&x| self.timing.time_at(x)).collect(),
        ))
    }

    /// `(t, q, qd, qdd)` sampled every `dt` seconds and at the end, composed exactly with the
    /// path; with `qddd=True` also the joint jerks `q⃛ = s⃛ q_s + 3 ṡ s̈ q_ss + ṡ³ q_sss`
    /// (`(t, q, qd, qdd, qddd)`; a path with a third derivative only).
    #[pyo3(signature = (dt, qddd = false))]
    fn sample<'py>(&self, py: Python<'py>, dt: f64, qddd: bool) -> PyResult<Bound<'py, PyTuple>> {
        let times = self.timing.sample_times(dt).map_err(to_py_err)?;
        let path = self.path();
        let (q, qd, qdd) = self.timing.sample(path.as_ref(), &times);
        let (n, nq, nv) = (times.len(), path.nq(), path.nv());
        let shape = |v: Vec<f64>, w: usize| {
            Array2::from_shape_vec((n, w), v)
                .expect("sample shapes")
                .into_pyarray(py)
        };
        let jerk = if qddd {
            let jerk = self
                .timing
                .sample_jerk(path.as_ref(), &times)
                .ok_or_else(|| {
                    PyValueError::new_err(
                        "qddd needs a path with a third derivative (a joint spline)",
                    )
                })?;
            Some(shape(jerk, nv))
        } else {
            None
        };
        let mut items: Vec<Bound<'py, PyAny>> = vec![
            PyArray1::from_vec(py, times).into_any(),
            shape(q, nq).into_any(),
            shape(qd, nv).into_any(),
            shape(qdd, nv).into_any(),
        ];
        items.extend(jerk.map(|j| j.into_any()));
        PyTuple::new(py, items)
    }

    /// The feed-forward of the retimed motion sampled every `dt` (from 0 to the end, the last
    /// sample at the end): `t`, `q`, `qd`, `qdd`, and `tau`, the actuated joints' torques. For a
    /// floating-base robot (`schedule` and `tau_max` required) the contact forces come from the
    /// LP of the largest contact-force margin (friction, `f_min`, `|τ| ≤ (1 − margin) τ_max`)
    /// and `tau` is what they leave of the inverse dynamics; for a fixed base (no schedule)
    /// `tau` is the inverse dynamics.
    #[pyo3(signature = (robot, schedule = None, tau_max = None, dt = 0.001))]
    fn feedforward(
        &self,
        py: Python<'_>,
        robot: &crate::robot::Robot,
        schedule: Option<&ContactSchedule>,
        tau_max: Option<ArrayArg<'_>>,
        dt: f64,
    ) -> PyResult<crate::results::FeedForward> {
        let path = self.path();
        let model = robot.model.clone();
        let (nq, nv) = (model.nq(), model.nv());
        if path.nq() != nq || path.nv() != nv {
            return Err(PyValueError::new_err(format!(
                "the retimed path has nq = {}, nv = {}; the robot {nq} and {nv}",
                path.nq(),
                path.nv()
            )));
        }
        let timing = self.timing.clone();
        let samples = |py: Python<'_>, t: &[f64], q: Vec<f64>, v: Vec<f64>, a: Vec<f64>| {
            let n = t.len();
            let shape = |x: Vec<f64>, w: usize| {
                Array2::from_shape_vec((n, w), x)
                    .expect("sample shapes")
                    .into_pyarray(py)
                    .unbind()
            };
            (
                PyArray1::from_slice(py, t).unbind(),
                shape(q, nq),
                shape(v, nv),
                shape(a, nv),
            )
        };
        if !model.is_floating() {
            if schedule.is_some() {
                return Err(PyValueError::new_err(
                    "a contact schedule needs a floating-base robot (load it with \
                     floating_base=True)",
                ));
            }
            let t = timing.sample_times(dt).map_err(to_py_err)?;
            let (q, v, a) = timing.sample(path.as_ref(), &t);
            let tau = py
                .detach(|| {
                    let mut data = rbd::Data::new(&model);
                    let mut tau = Vec::with_capacity(t.len() * nv);
                    for k in 0..t.len() {
                        let (q, v, a) =
                            (&q[k * nq..][..nq], &v[k * nv..][..nv], &a[k * nv..][..nv]);
                        tau.extend_from_slice(rbd::rnea(&model, &mut data, q, v, a)?.as_slice());
                    }
                    Ok::<_, rbd::InputError>(tau)
                })
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            let tau = Array2::from_shape_vec((t.len(), nv), tau).expect("tau shape");
            let s = PyArray1::from_iter(py, t.iter().map(|&t| timing.state_at(t).s)).unbind();
            let (t, q, qd, qdd) = samples(py, &t, q, v, a);
            return Ok(crate::results::FeedForward {
                t,
                s,
                q,
                qd,
                qdd,
                tau: tau.into_pyarray(py).unbind(),
                forces: None,
                points: None,
                residual: None,
                margin: None,
            });
        }
        let (Some(schedule), Some(tau_max)) = (schedule, tau_max) else {
            return Err(PyValueError::new_err(
                "a floating-base robot's feed-forward needs its contact schedule and tau_max",
            ));
        };
        let tau_max: Vec<f64> = tau_max.as_array().iter().copied().collect();
        let sched = schedule.to_rust(&model)?;
        let points = contact::point_labels(&sched);
        let series = py
            .detach(|| contact::feedforward(model, sched, &tau_max, path.as_ref(), &timing, dt))
            .map_err(crate::contact::contact_err)?;
        let (n, k) = (series.t.len(), points.len());
        let tau: Vec<f64> = series
            .samples
            .iter()
            .flat_map(|f| f.tau.iter().copied())
            .collect();
        let forces: Vec<f64> = series
            .samples
            .iter()
            .flat_map(|f| f.forces.iter().flatten().copied())
            .collect();
        let column = |f: fn(&contact::FeedForward) -> f64| {
            PyArray1::from_iter(py, series.samples.iter().map(f)).unbind()
        };
        let (residual, margin) = (column(|f| f.residual), column(|f| f.margin));
        let tau = Array2::from_shape_vec((n, nv - 6), tau).expect("tau shape");
        let forces = numpy::ndarray::Array3::from_shape_vec((n, k, 3), forces).expect("shape");
        let s = PyArray1::from_slice(py, &series.s).unbind();
        let (t, q, qd, qdd) = samples(py, &series.t, series.q, series.v, series.a);
        Ok(crate::results::FeedForward {
            t,
            s,
            q,
            qd,
            qdd,
            tau: tau.into_pyarray(py).unbind(),
            forces: Some(forces.into_pyarray(py).unbind()),
            points: Some(points),
            residual: Some(residual),
            margin: Some(margin),
        })
    }

    /// Re-evaluates every constraint family on the trajectory sampled every `dt` (and at the
    /// grid points): a dict of family name to its worst ratio |quantity| / limit (or, for
    /// user rows, the worst row value, ≤ 0 when satisfied).
    fn verify<'py>(&self, py: Python<'py>, dt: f64) -> PyResult<Bound<'py, PyDict>> {
        let timing = self.timing.clone();
        let retimer = self.retimer.clone();
        let revision = self.revision;
        let reports = py
            .detach(move || {
                let mut retimer = retimer.lock().unwrap_or_else(|e| e.into_inner());
                if retimer.revision() != revision {
                    return Err(RetimeError::Input(
                        "constraints were added to the retimer after this solve: solve again \
                         to verify against them"
                            .into(),
                    ));
                }
                retimer.verify(&timing, dt)
            })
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

    /// Verifies the retimed motion of a floating-base `robot` against `schedule` at every `dt`
    /// and at every grid point, solving the exact contact-force problem at each state (a
    /// `ContactReport`). The ZMP is judged in `polygons` (as in `Retimer.zmp`), in a disc of
    /// `disc_radius`, or by default in the support polygon of the active contacts; the floor
    /// at `floor_height`. The states are checked on `threads` threads (0: one per core), with
    /// the same report for any count. The torque ratio is solved at every sample (the series)
    /// and at the grid points whose ratio may exceed the samples' worst (the report's worst).
    #[pyo3(signature = (
        robot, schedule, tau_max, dt = 0.01, polygons = None, disc_radius = None, disc_edges = 16,
        floor_height = 0.0, threads = 0
    ))]
    fn verify_contacts<'py>(
        &self,
        py: Python<'py>,
        robot: &crate::robot::Robot,
        schedule: &ContactSchedule,
        tau_max: ArrayArg<'_>,
        dt: f64,
        polygons: Option<Vec<PolygonArg>>,
        disc_radius: Option<f64>,
        #[pyo3(from_py_with = crate::count)] disc_edges: usize,
        floor_height: f64,
        #[pyo3(from_py_with = crate::count)] threads: usize,
    ) -> PyResult<crate::results::ContactReport> {
        let region = match (polygons, disc_radius) {
            (Some(_), Some(_)) => {
                return Err(PyValueError::new_err(
                    "give polygons or disc_radius, not both",
                ))
            }
            (Some(p), None) => Some(crate::contact::polygons(p)?),
            (None, Some(r)) => {
                let region = contact::ZmpRegion::Disc {
                    radius: r,
                    edges: disc_edges,
                };
                region.validate().map_err(crate::contact::contact_err)?;
                Some(region)
            }
            (None, None) => None,
        };
        let tau: Vec<f64> = tau_max.as_array().iter().copied().collect();
        let sched = schedule.to_rust(&robot.model)?;
        let path = self.path();
        let (model, timing) = (robot.model.clone(), self.timing.clone());
        let r = py
            .detach(move || {
                contact::verify_contacts(
                    model,
                    sched,
                    &tau,
                    region.as_ref(),
                    floor_height,
                    path.as_ref(),
                    &timing,
                    dt,
                    threads,
                )
            })
            .map_err(crate::contact::contact_err)?;
        let column = |k: usize| PyArray1::from_iter(py, r.series.iter().map(|row| row[k])).unbind();
        let series = crate::results::ContactSeries {
            t: column(0),
            s: column(1),
            margin: column(2),
            torque_ratio: column(3),
            zmp_x: column(4),
            zmp_y: column(5),
            zmp_margin: column(6),
        };
        Ok(crate::results::ContactReport {
            margin: r.margin,
            margin_s: r.margin_s,
            grid_margin: r.grid_margin,
            grid_margin_s: r.grid_margin_s,
            torque_ratio: r.torque_ratio,
            torque_ratio_s: r.torque_ratio_s,
            zmp_margin: r.zmp_margin,
            zmp_margin_s: r.zmp_margin_s,
            grid_zmp_margin: r.grid_zmp_margin,
            samples: r.samples,
            series: Py::new(py, series)?,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Retimed(duration={:.6}, gridpoints={})",
            self.timing.duration(),
            self.timing.t.len()
        )
    }
}
