//! `kinoretime.Robot`: a URDF model with batched dynamics queries.

use crate::batch::{common_batch, run, ArrayArg, DataPool, Input};
use crate::UrdfError;
use nalgebra::Vector3;
use numpy::{PyArray1, PyArrayDyn};
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use rbd::{MimicPolicy, Model, Reference, UrdfOptions};
use std::sync::Arc;

/// A robot model built from a URDF (immutable). Every query takes one state or a batch with a
/// leading axis.
#[pyclass(module = "kinoretime._native", frozen)]
pub struct Robot {
    pub model: Arc<Model>,
    pool: DataPool,
}

fn options(
    floating_base: bool,
    mimic: &str,
    allow_nonphysical_inertia: bool,
) -> PyResult<UrdfOptions> {
    let mimic = match mimic {
        "independent" => MimicPolicy::Independent,
        "error" => MimicPolicy::Error,
        other => {
            return Err(PyValueError::new_err(format!(
                "mimic must be 'independent' or 'error', not '{other}'"
            )))
        }
    };
    Ok(UrdfOptions {
        floating_base,
        mimic,
        allow_nonphysical_inertia,
    })
}

fn to_py_err(e: rbd::ModelError) -> PyErr {
    UrdfError::new_err(e.to_string())
}

impl Robot {
    fn frame(&self, name: &str) -> PyResult<usize> {
        self.model
            .frame_id(name)
            .ok_or_else(|| PyKeyError::new_err(format!("unknown frame '{name}'")))
    }

    fn q(&self, q: &ArrayArg<'_>) -> PyResult<Input> {
        Input::read("q", q, self.model.nq())
    }

    fn v(&self, name: &str, v: &ArrayArg<'_>) -> PyResult<Input> {
        Input::read(name, v, self.model.nv())
    }
}

#[pymethods]
impl Robot {
    /// Loads a URDF file. `floating_base` attaches the root link through a free-flyer named
    /// `root_joint`; `mimic` is `"independent"` (load mimic joints as ordinary joints, as
    /// Pinocchio does) or `"error"`; `allow_nonphysical_inertia` accepts inertias that violate
    /// positivity or the triangle inequality as given (as Pinocchio does) instead of raising.
    #[staticmethod]
    #[pyo3(signature = (
        path, floating_base = false, mimic = "independent", allow_nonphysical_inertia = false
    ))]
    fn from_urdf(
        py: Python<'_>,
        path: std::path::PathBuf,
        floating_base: bool,
        mimic: &str,
        allow_nonphysical_inertia: bool,
    ) -> PyResult<Robot> {
        let opts = options(floating_base, mimic, allow_nonphysical_inertia)?;
        let model = py
            .detach(|| rbd::model_from_urdf_file(&path, opts))
            .map_err(to_py_err)?;
        Ok(Robot {
            model: Arc::new(model),
            pool: DataPool::default(),
        })
    }

    /// Builds a robot from URDF text.
    #[staticmethod]
    #[pyo3(signature = (
        xml, floating_base = false, mimic = "independent", allow_nonphysical_inertia = false
    ))]
    fn from_urdf_string(
        py: Python<'_>,
        xml: &str,
        floating_base: bool,
        mimic: &str,
        allow_nonphysical_inertia: bool,
    ) -> PyResult<Robot> {
        let opts = options(floating_base, mimic, allow_nonphysical_inertia)?;
        let model = py
            .detach(|| rbd::model_from_urdf_str(xml, opts))
            .map_err(to_py_err)?;
        Ok(Robot {
            model: Arc::new(model),
            pool: DataPool::default(),
        })
    }

    #[getter]
    fn name(&self) -> &str {
        self.model.name()
    }
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq()
    }
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv()
    }
    #[getter]
    fn is_floating(&self) -> bool {
        self.model.is_floating()
    }
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model
            .joint_names()
            .into_iter()
            .map(String::from)
            .collect()
    }
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frames().iter().map(|f| f.name.clone()).collect()
    }
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }
    /// The gravity acceleration in the world frame (m/s²).
    #[getter]
    fn gravity_vector<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.model.gravity().as_slice())
    }
    #[getter]
    fn lower_position_limit<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.model.lower_position_limit().as_slice())
    }
    #[getter]
    fn upper_position_limit<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.model.upper_position_limit().as_slice())
    }
    #[getter]
    fn velocity_limit<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.model.velocity_limit().as_slice())
    }
    #[getter]
    fn effort_limit<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.model.effort_limit().as_slice())
    }
    /// For each joint name, its first index in `q` and in `v`.
    #[getter]
    fn joint_indices(&self) -> Vec<(String, usize, usize)> {
        self.model.joints()[1..]
            .iter()
            .map(|j| (j.name.clone(), j.idx_q, j.idx_v))
            .collect()
    }

    /// The neutral configuration (zeros, identity base quaternion).
    fn neutral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, rbd::neutral(&self.model).as_slice())
    }

    /// A seeded random configuration within the position limits.
    fn random_configuration<'py>(&self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, rbd::random_configuration(&self.model, seed).as_slice())
    }

    /// Inverse dynamics `M a + C v + g` (nv,), gravity included.
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
        v: ArrayArg<'py>,
        a: ArrayArg<'py>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (q, v, a) = (self.q(&q)?, self.v("v", &v)?, self.v("a", &a)?);
        let batch = common_batch(&[("q", &q), ("v", &v), ("a", &a)])?;
        let m = &*self.model;
        run(py, m, &self.pool, batch, &[m.nv()], |d, i, out| {
            out.copy_from_slice(rbd::rnea(m, d, q.row(i), v.row(i), a.row(i))?.as_slice());
            Ok(())
        })
    }

    /// Joint-space mass matrix (nv, nv).
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = self.q(&q)?;
        let m = &*self.model;
        let nv = m.nv();
        run(py, m, &self.pool, q.batch, &[nv, nv], |d, i, out| {
            let mm = rbd::crba(m, d, q.row(i))?;
            // Row-major output of a symmetric matrix: the column-major storage is the same.
            out.copy_from_slice(mm.as_slice());
            Ok(())
        })
    }

    /// Generalised gravity `g(q)` (nv,).
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = self.q(&q)?;
        let m = &*self.model;
        run(py, m, &self.pool, q.batch, &[m.nv()], |d, i, out| {
            out.copy_from_slice(rbd::gravity(m, d, q.row(i))?.as_slice());
            Ok(())
        })
    }

    /// Nonlinear effects `C(q, v) v + g(q)` (nv,).
    fn nonlinear_effects<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
        v: ArrayArg<'py>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (q, v) = (self.q(&q)?, self.v("v", &v)?);
        let batch = common_batch(&[("q", &q), ("v", &v)])?;
        let m = &*self.model;
        run(py, m, &self.pool, batch, &[m.nv()], |d, i, out| {
            out.copy_from_slice(rbd::nonlinear_effects(m, d, q.row(i), v.row(i))?.as_slice());
            Ok(())
        })
    }

    /// Centre of mass (3,) in the world frame; with `v` (and `a`), the tuple `(com, vcom,
    /// acom)` with the centre-of-mass velocity and acceleration (zero velocity/acceleration
    /// where not given).
    #[pyo3(signature = (q, v = None, a = None))]
    fn com<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
        v: Option<ArrayArg<'py>>,
        a: Option<ArrayArg<'py>>,
    ) -> PyResult<Py<PyAny>> {
        let q = self.q(&q)?;
        let m = &*self.model;
        if v.is_none() && a.is_none() {
            let c = run(py, m, &self.pool, q.batch, &[3], |d, i, out| {
                out.copy_from_slice(rbd::center_of_mass(m, d, q.row(i), None, None)?.as_slice());
                Ok(())
            })?;
            return Ok(c.into_any().unbind());
        }
        let v = match &v {
            Some(v) => self.v("v", v)?,
            None => Input::zeros(&q, m.nv()),
        };
        let a = match &a {
            Some(a) => self.v("a", a)?,
            None => Input::zeros(&q, m.nv()),
        };
        let batch = common_batch(&[("q", &q), ("v", &v), ("a", &a)])?;
        let all = run(py, m, &self.pool, batch, &[3, 3], |d, i, out| {
            rbd::center_of_mass(m, d, q.row(i), Some(v.row(i)), Some(a.row(i)))?;
            out[..3].copy_from_slice(d.com.as_slice());
            out[3..6].copy_from_slice(d.vcom.as_slice());
            out[6..].copy_from_slice(d.acom.as_slice());
            Ok(())
        })?;
        let take = |k: usize| {
            all.call_method1(
                "__getitem__",
                ((py.Ellipsis(), k, pyo3::types::PySlice::full(py)),),
            )
        };
        let tuple = pyo3::types::PyTuple::new(py, [take(0)?, take(1)?, take(2)?])?;
        Ok(tuple.into_any().unbind())
    }

    /// Centre-of-mass Jacobian (3, nv), world frame.
    fn com_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = self.q(&q)?;
        let m = &*self.model;
        run(py, m, &self.pool, q.batch, &[3, m.nv()], |d, i, out| {
            let j = rbd::com_jacobian(m, d, q.row(i))?;
            write_row_major(j.nrows(), j.ncols(), |r, c| j[(r, c)], out);
            Ok(())
        })
    }

    /// Placement of frame `frame` in the world as a 4 x 4 homogeneous matrix.
    fn frame_placement<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
        frame: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (q, f) = (self.q(&q)?, self.frame(frame)?);
        let m = &*self.model;
        run(py, m, &self.pool, q.batch, &[4, 4], |d, i, out| {
            rbd::forward_kinematics(m, d, q.row(i))?;
            let h = rbd::frame_placement(m, d, f).to_homogeneous();
            write_row_major(4, 4, |r, c| h[(r, c)], out);
            Ok(())
        })
    }

    /// World-aligned Jacobian of frame `frame`: (6, nv) `[linear; angular]` at the frame
    /// origin, or with `point` (coordinates in the frame) the (3, nv) Jacobian of that point.
    /// `local=True` gives the 6 x nv Jacobian in the frame's own axes instead.
    #[pyo3(signature = (q, frame, point = None, local = false))]
    fn frame_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
        frame: &str,
        point: Option<[f64; 3]>,
        local: bool,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (q, f) = (self.q(&q)?, self.frame(frame)?);
        let m = &*self.model;
        let nv = m.nv();
        if let Some(p) = point {
            if local {
                return Err(PyValueError::new_err(
                    "point Jacobians are world-aligned; local=True is not available with point",
                ));
            }
            let p = Vector3::from(p);
            if !p.iter().all(|x| x.is_finite()) {
                return Err(PyValueError::new_err("point is not finite"));
            }
            return run(py, m, &self.pool, q.batch, &[3, nv], |d, i, out| {
                rbd::compute_joint_jacobians(m, d, q.row(i))?;
                let j = rbd::point_jacobian(m, d, f, &p);
                write_row_major(3, nv, |r, c| j[(r, c)], out);
                Ok(())
            });
        }
        let reference = if local {
            Reference::Local
        } else {
            Reference::WorldAligned
        };
        run(py, m, &self.pool, q.batch, &[6, nv], |d, i, out| {
            rbd::compute_joint_jacobians(m, d, q.row(i))?;
            let j = rbd::frame_jacobian(m, d, f, reference);
            write_row_major(6, nv, |r, c| j[(r, c)], out);
            Ok(())
        })
    }

    /// Twist of frame `frame` (6,): `[linear; angular]` velocity of its origin, world-aligned.
    fn frame_velocity<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
        v: ArrayArg<'py>,
        frame: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (q, v, f) = (self.q(&q)?, self.v("v", &v)?, self.frame(frame)?);
        let batch = common_batch(&[("q", &q), ("v", &v)])?;
        let m = &*self.model;
        let zeros = vec![0.0; m.nv()];
        run(py, m, &self.pool, batch, &[6], |d, i, out| {
            rbd::forward_kinematics_second_order(m, d, q.row(i), v.row(i), &zeros)?;
            out.copy_from_slice(
                rbd::frame_velocity(m, d, f, Reference::WorldAligned)
                    .to_vector()
                    .as_slice(),
            );
            Ok(())
        })
    }

    /// Classical acceleration of frame `frame` (6,): second derivative of its origin and
    /// angular acceleration, world-aligned.
    fn frame_acceleration<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
        v: ArrayArg<'py>,
        a: ArrayArg<'py>,
        frame: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (q, v, a, f) = (
            self.q(&q)?,
            self.v("v", &v)?,
            self.v("a", &a)?,
            self.frame(frame)?,
        );
        let batch = common_batch(&[("q", &q), ("v", &v), ("a", &a)])?;
        let m = &*self.model;
        run(py, m, &self.pool, batch, &[6], |d, i, out| {
            rbd::forward_kinematics_second_order(m, d, q.row(i), v.row(i), a.row(i))?;
            out.copy_from_slice(
                rbd::frame_classical_acceleration(m, d, f, Reference::WorldAligned)
                    .to_vector()
                    .as_slice(),
            );
            Ok(())
        })
    }

    /// Floating-base wrench (6,): the base rows of RNEA as a world-frame `[force; moment]` at
    /// the world origin, the total contact wrench the motion needs.
    fn base_wrench<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
        v: ArrayArg<'py>,
        a: ArrayArg<'py>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        if !self.model.is_floating() {
            return Err(PyValueError::new_err(
                "base_wrench needs a floating-base robot (floating_base=True)",
            ));
        }
        let (q, v, a) = (self.q(&q)?, self.v("v", &v)?, self.v("a", &a)?);
        let batch = common_batch(&[("q", &q), ("v", &v), ("a", &a)])?;
        let m = &*self.model;
        run(py, m, &self.pool, batch, &[6], |d, i, out| {
            out.copy_from_slice(
                rbd::base_wrench(m, d, q.row(i), v.row(i), a.row(i))?
                    .to_vector()
                    .as_slice(),
            );
            Ok(())
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name='{}', nq={}, nv={}, floating_base={}, mass={:.3} kg)",
            self.model.name(),
            self.model.nq(),
            self.model.nv(),
            self.model.is_floating(),
            self.model.total_mass()
        )
    }
}

fn write_row_major(rows: usize, cols: usize, at: impl Fn(usize, usize) -> f64, out: &mut [f64]) {
    for r in 0..rows {
        for c in 0..cols {
            out[r * cols + c] = at(r, c);
        }
    }
}
