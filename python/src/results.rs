//! Typed results handed to Python: read-only attributes, arrays as numpy arrays.

use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// What building contact-stability rows took (`Retimer.contact_stability`).
#[pyclass(module = "kinoretime._native", frozen, get_all)]
pub struct StabilityStats {
    /// Wall time of the rows (s).
    pub seconds: f64,
    /// Worker threads used.
    pub threads: usize,
    /// Exact mode: LPs solved, the most polygon edges at one point, and LPs the warm-started
    /// simplex failed on numerically (solved again cold, or by Clarabel).
    pub lps: usize,
    pub max_edges: usize,
    pub lp_fallbacks: usize,
    /// Paper mode: QPs solved, sample points whose least-norm force needed no QP, points
    /// whose force model fell back to random samples, and QPs the active-set solve left to
    /// Clarabel.
    pub qps: usize,
    pub qps_skipped: usize,
    pub sampled_points: usize,
    pub qp_fallbacks: usize,
}

#[pymethods]
impl StabilityStats {
    /// The fields as a dict (for JSON).
    fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        out.set_item("seconds", self.seconds)?;
        for (name, value) in [
            ("threads", self.threads),
            ("lps", self.lps),
            ("max_edges", self.max_edges),
            ("lp_fallbacks", self.lp_fallbacks),
            ("qps", self.qps),
            ("qps_skipped", self.qps_skipped),
            ("sampled_points", self.sampled_points),
            ("qp_fallbacks", self.qp_fallbacks),
        ] {
            out.set_item(name, value)?;
        }
        Ok(out)
    }

    fn __repr__(&self) -> String {
        format!(
            "StabilityStats(seconds={:.3}, threads={}, lps={}, max_edges={}, lp_fallbacks={}, \
             qps={}, qps_skipped={}, sampled_points={}, qp_fallbacks={})",
            self.seconds,
            self.threads,
            self.lps,
            self.max_edges,
            self.lp_fallbacks,
            self.qps,
            self.qps_skipped,
            self.sampled_points,
            self.qp_fallbacks
        )
    }
}

/// Every row on the grid, as the solver sees them: `a s̈ + b ṡ² + c ≤ 0`.
#[pyclass(module = "kinoretime._native", frozen, get_all)]
pub struct RowTable {
    /// `(N + 1, m)` each: row `k` at grid point `i` is `a[i, k] s̈ + b[i, k] ṡ² + c[i, k] ≤ 0`.
    pub a: Py<PyArray2<f64>>,
    pub b: Py<PyArray2<f64>>,
    pub c: Py<PyArray2<f64>>,
    /// The `m` rows' names (family and joint or contact), the families that bound `ṡ²` alone
    /// first.
    pub labels: Vec<String>,
}

#[pymethods]
impl RowTable {
    fn __repr__(&self, py: Python<'_>) -> String {
        let shape = self.a.bind(py).dims();
        format!("RowTable(points={}, rows={})", shape[0], shape[1])
    }
}

/// The verification series of a humanoid retiming, one value per sample time (grid points
/// excluded).
#[pyclass(module = "kinoretime._native", frozen, get_all)]
pub struct ContactSeries {
    /// Time (s) and path parameter.
    pub t: Py<PyArray1<f64>>,
    pub s: Py<PyArray1<f64>>,
    /// Contact-force margin (≥ 0 feasible) and least worst torque ratio.
    pub margin: Py<PyArray1<f64>>,
    pub torque_ratio: Py<PyArray1<f64>>,
    /// The exact ZMP (world, m) and its distance to the edge of its polygon (positive inside).
    pub zmp_x: Py<PyArray1<f64>>,
    pub zmp_y: Py<PyArray1<f64>>,
    pub zmp_margin: Py<PyArray1<f64>>,
}

/// The exact verification of a humanoid retiming (`Retimed.verify_contacts`): each worst value
/// over the sampled states and the grid points, with the `s` where it occurs.
#[pyclass(module = "kinoretime._native", frozen, get_all)]
pub struct ContactReport {
    /// Worst contact-force margin: ≥ 0 is feasible (friction rows slack by margin × weight,
    /// `|τ| ≤ (1 − margin) τ_max`); `grid_margin` at the grid points only.
    pub margin: f64,
    pub margin_s: f64,
    pub grid_margin: f64,
    pub grid_margin_s: f64,
    /// Worst least `max_j |τ_j| / τ_max,j` over the feasible forces.
    pub torque_ratio: f64,
    pub torque_ratio_s: f64,
    /// Worst distance (m) of the exact ZMP to the edge of its polygon, positive inside;
    /// `grid_zmp_margin` at the grid points only.
    pub zmp_margin: f64,
    pub zmp_margin_s: f64,
    pub grid_zmp_margin: f64,
    /// Number of states checked.
    pub samples: usize,
    pub series: Py<ContactSeries>,
}

#[pymethods]
impl ContactReport {
    /// The scalar fields as a dict (for JSON; `series` left out).
    fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        for (name, value) in [
            ("margin", self.margin),
            ("margin_s", self.margin_s),
            ("grid_margin", self.grid_margin),
            ("grid_margin_s", self.grid_margin_s),
            ("torque_ratio", self.torque_ratio),
            ("torque_ratio_s", self.torque_ratio_s),
            ("zmp_margin", self.zmp_margin),
            ("zmp_margin_s", self.zmp_margin_s),
            ("grid_zmp_margin", self.grid_zmp_margin),
        ] {
            out.set_item(name, value)?;
        }
        out.set_item("samples", self.samples)?;
        Ok(out)
    }

    fn __repr__(&self) -> String {
        format!(
            "ContactReport(grid_margin={:.3e}, margin={:.3e}, torque_ratio={:.4}, \
             zmp_margin={:.3e}, samples={})",
            self.grid_margin, self.margin, self.torque_ratio, self.zmp_margin, self.samples
        )
    }
}

/// A whole-body motion from `stepping_motion` or `walking_motion`: the IK samples and their
/// contact schedule.
#[pyclass(module = "kinoretime._native", frozen, get_all)]
pub struct SteppingMotion {
    /// Sample times (s), `(n,)`, and configurations, `(n, nq)`.
    pub t: Py<PyArray1<f64>>,
    pub q: Py<PyArray2<f64>>,
    /// The support phases `(t_start, t_end, contacts)`, `contacts` a list of `"left"`,
    /// `"right"` and the frames of held hands.
    pub phases: Vec<(f64, f64, Vec<String>)>,
    /// The centre-of-mass target at each sample (world, m), `(n, 3)`.
    pub com: Py<PyArray2<f64>>,
    /// Worst IK residuals over the samples: the soles' (m / rad) and the centre of mass's (m).
    pub foot_error: f64,
    pub com_error: f64,
}

#[pymethods]
impl SteppingMotion {
    /// The fields as a dict.
    fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        out.set_item("t", self.t.bind(py))?;
        out.set_item("q", self.q.bind(py))?;
        out.set_item("phases", self.phases.clone())?;
        out.set_item("com", self.com.bind(py))?;
        out.set_item("foot_error", self.foot_error)?;
        out.set_item("com_error", self.com_error)?;
        Ok(out)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let t = self.t.bind(py).readonly();
        let t = t.as_slice().unwrap_or(&[]);
        format!(
            "SteppingMotion(samples={}, duration={:.3}, phases={})",
            t.len(),
            t.last().copied().unwrap_or(0.0),
            self.phases.len()
        )
    }
}

/// The feed-forward of a retimed motion (`Retimed.feedforward`), one row per sample.
#[pyclass(module = "kinoretime._native", frozen, get_all)]
pub struct FeedForward {
    /// Sample times (s) and path parameters, `(n,)`; configurations `(n, nq)`, velocities
    /// and accelerations `(n, nv)` (Pinocchio's conventions).
    pub t: Py<PyArray1<f64>>,
    pub s: Py<PyArray1<f64>>,
    pub q: Py<PyArray2<f64>>,
    pub qd: Py<PyArray2<f64>>,
    pub qdd: Py<PyArray2<f64>>,
    /// Actuated joint torques (N·m or N): `(n, nv − 6)` for a floating base, `(n, nv)` fixed.
    pub tau: Py<PyArray2<f64>>,
    /// Floating base only (`None` otherwise): the force on the robot at each contact point
    /// (world frame, N), `(n, k, 3)`, zero at inactive points; the points' labels
    /// (`frame[index]`, the schedule's contacts in order); the norm of the base equations'
    /// residual (N and N·m), `(n,)`; and the forces' contact-force margin, `(n,)`: ≥ 0 where
    /// they meet friction, `f_min` and `|τ| ≤ (1 − margin) τ_max`, negative where no force
    /// does (the least violating ones are given), `-inf` where none is within the LP's bounds.
    pub forces: Option<Py<PyArray3<f64>>>,
    pub points: Option<Vec<String>>,
    pub residual: Option<Py<PyArray1<f64>>>,
    pub margin: Option<Py<PyArray1<f64>>>,
}

#[pymethods]
impl FeedForward {
    /// The arrays as a dict (the floating-base ones only where present), e.g. for `np.savez`.
    fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        out.set_item("t", self.t.bind(py))?;
        out.set_item("s", self.s.bind(py))?;
        out.set_item("q", self.q.bind(py))?;
        out.set_item("qd", self.qd.bind(py))?;
        out.set_item("qdd", self.qdd.bind(py))?;
        out.set_item("tau", self.tau.bind(py))?;
        if let (Some(f), Some(p), Some(r), Some(m)) =
            (&self.forces, &self.points, &self.residual, &self.margin)
        {
            out.set_item("forces", f.bind(py))?;
            out.set_item("points", p.clone())?;
            out.set_item("residual", r.bind(py))?;
            out.set_item("margin", m.bind(py))?;
        }
        Ok(out)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let n = self.t.bind(py).len();
        format!("FeedForward(samples={n})")
    }
}
