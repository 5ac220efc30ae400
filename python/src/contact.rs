//! `kinoretime.Contact`, `kinoretime.ContactSchedule`, and the conversions the retimer's
//! humanoid methods need.

use contact::{ContactError, Phase, Polygon, ZmpRegion};
use nalgebra::Vector3;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use rbd::Model;
use std::sync::Arc;

/// A set of contact points fixed on a robot frame (e.g. a sole's four corners, in the frame's
/// coordinates, m) with friction coefficient `mu` and minimum normal force `f_min` (N) per
/// point, on a surface of world normal `normal` (pointing out of it, toward the robot;
/// normalized; `None`: the floor's z).
#[pyclass(module = "kinoretime._native", frozen)]
#[derive(Clone)]
pub struct Contact {
    #[pyo3(get)]
    frame: String,
    points: Vec<[f64; 3]>,
    #[pyo3(get)]
    mu: f64,
    #[pyo3(get)]
    f_min: f64,
    normal: Option<[f64; 3]>,
}

#[pymethods]
impl Contact {
    #[new]
    #[pyo3(signature = (frame, points, mu = 0.8, f_min = 0.0, normal = None))]
    fn new(
        frame: String,
        points: Vec<Vec<f64>>,
        mu: f64,
        f_min: f64,
        normal: Option<[f64; 3]>,
    ) -> PyResult<Contact> {
        let mut pts = Vec::with_capacity(points.len());
        for (k, p) in points.iter().enumerate() {
            match p.as_slice() {
                [x, y, z] if [x, y, z].iter().all(|v| v.is_finite()) => pts.push([*x, *y, *z]),
                _ => {
                    return Err(PyValueError::new_err(format!(
                        "contact '{frame}': point {k} must be 3 finite numbers, got {p:?}"
                    )))
                }
            }
        }
        if pts.is_empty() {
            return Err(PyValueError::new_err(format!(
                "contact '{frame}' needs at least one point"
            )));
        }
        let valid = mu.is_finite() && mu > 0.0 && f_min.is_finite() && f_min >= 0.0;
        if !valid {
            return Err(PyValueError::new_err(format!(
                "contact '{frame}': need mu > 0 and f_min ≥ 0, got {mu} and {f_min}"
            )));
        }
        let mut contact = Contact {
            frame,
            points: pts,
            mu,
            f_min,
            normal: None,
        };
        if let Some(n) = normal {
            let unit = contact.rust_shape().with_normal(Vector3::from(n));
            let n = unit
                .map_err(|e| PyValueError::new_err(e.to_string()))?
                .normal;
            contact.normal = (n != Vector3::z()).then(|| [n.x, n.y, n.z]);
        }
        Ok(contact)
    }

    /// The points, shape `(k, 3)`, in the frame's coordinates.
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.points)
    }

    /// The surface's world unit normal, `(3,)`.
    #[getter]
    fn normal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let n = self.rust_shape().normal;
        PyArray1::from_slice(py, n.as_slice())
    }

    /// The friction cone's axes, `(3, 3)`, columns `t1, t2, n` (world): the identity on the
    /// floor, else `t1 = ŷ × n / |ŷ × n|` (`n × x̂` normalized when `n` is within 26° of
    /// `±ŷ`), `t2 = n × t1`. The pyramid's faces are `(±t1 ± t2 − μ n) · f ≤ 0`.
    #[getter]
    fn axes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let axes = self.rust_shape().axes();
        let rows_of: Vec<[f64; 3]> = (0..3)
            .map(|r| [axes[(r, 0)], axes[(r, 1)], axes[(r, 2)]])
            .collect();
        rows(py, &rows_of)
    }

    fn __repr__(&self) -> String {
        let surface = self
            .normal
            .map_or(String::new(), |n| format!(", normal={n:?}"));
        format!(
            "Contact('{}', {} points, mu={}, f_min={}{surface})",
            self.frame,
            self.points.len(),
            self.mu,
            self.f_min
        )
    }
}

impl Contact {
    fn to_rust(&self, model: &Model) -> Result<contact::Contact, ContactError> {
        let c = contact::Contact::new(
            model,
            &self.frame,
            self.points
                .iter()
                .map(|p| Vector3::new(p[0], p[1], p[2]))
                .collect(),
            self.mu,
            self.f_min,
        )?;
        match self.normal {
            Some(n) => c.with_normal(Vector3::from(n)),
            None => Ok(c),
        }
    }

    /// The contact without a robot (frame unresolved, no points): its friction and surface.
    fn rust_shape(&self) -> contact::Contact {
        contact::Contact {
            frame_name: self.frame.clone(),
            frame: 0,
            points: vec![],
            mu: self.mu,
            f_min: self.f_min,
            normal: self.normal.map_or(Vector3::z(), Vector3::from),
        }
    }
}

/// Contiguous phases `(s_start, s_end, [Contact, ...])` covering the path, at most one
/// contact per frame in a phase; the contact set changes at support switches.
#[pyclass(module = "kinoretime._native", frozen)]
pub struct ContactSchedule {
    contacts: Vec<Contact>,
    phases: Vec<(f64, f64, Vec<usize>)>,
}

#[pymethods]
impl ContactSchedule {
    #[new]
    fn new(phases: Vec<(f64, f64, Vec<PyRef<'_, Contact>>)>) -> PyResult<ContactSchedule> {
        let mut contacts: Vec<Contact> = Vec::new();
        let mut out = Vec::with_capacity(phases.len());
        for (a, b, list) in phases {
            let mut ids = Vec::with_capacity(list.len());
            for c in list {
                let same = |o: &Contact| {
                    o.frame == c.frame
                        && o.points == c.points
                        && o.mu == c.mu
                        && o.f_min == c.f_min
                        && o.normal == c.normal
                };
                let id = contacts.iter().position(same).unwrap_or_else(|| {
                    contacts.push((*c).clone());
                    contacts.len() - 1
                });
                ids.push(id);
            }
            out.push((a, b, ids));
        }
        let schedule = ContactSchedule {
            contacts,
            phases: out,
        };
        // Validate the phases now (frames are checked against a robot when used).
        schedule.unresolved().map_err(contact_err)?;
        Ok(schedule)
    }

    /// `(s_start, s_end, [frame names])` per phase.
    #[getter]
    fn phases(&self) -> Vec<(f64, f64, Vec<String>)> {
        self.phases
            .iter()
            .map(|(a, b, ids)| {
                (
                    *a,
                    *b,
                    ids.iter()
                        .map(|&i| self.contacts[i].frame.clone())
                        .collect(),
                )
            })
            .collect()
    }

    /// The path parameters where the contact set changes.
    #[getter]
    fn switches(&self) -> Vec<f64> {
        self.unresolved().map(|s| s.switches()).unwrap_or_default()
    }

    fn __repr__(&self) -> String {
        format!(
            "ContactSchedule({} phases, switches at {:?})",
            self.phases.len(),
            self.switches()
        )
    }
}

impl ContactSchedule {
    fn rust_phases(&self) -> Vec<Phase> {
        self.phases
            .iter()
            .map(|(a, b, ids)| Phase {
                s_start: *a,
                s_end: *b,
                contacts: ids.clone(),
            })
            .collect()
    }

    /// The schedule with frames not yet resolved on a robot (for its phase logic).
    fn unresolved(&self) -> Result<contact::ContactSchedule, ContactError> {
        let contacts = self.contacts.iter().map(Contact::rust_shape).collect();
        contact::ContactSchedule::new(contacts, self.rust_phases())
    }

    /// The schedule with frames resolved on `model`.
    pub fn to_rust(&self, model: &Model) -> PyResult<Arc<contact::ContactSchedule>> {
        let contacts = self
            .contacts
            .iter()
            .map(|c| c.to_rust(model))
            .collect::<Result<Vec<_>, _>>()
            .map_err(contact_err)?;
        Ok(Arc::new(
            contact::ContactSchedule::new(contacts, self.rust_phases()).map_err(contact_err)?,
        ))
    }
}

/// Maps a contact error to `InfeasibleError` (with `.s`, `.index`, `.constraint`),
/// `ValueError`, `KeyError` or `SolverError` (with `.s`).
pub fn contact_err(e: ContactError) -> PyErr {
    match e {
        ContactError::Infeasible {
            s,
            index,
            ref constraint,
            ..
        } => crate::infeasible_error(e.to_string(), s, index, constraint),
        ContactError::Input(_) => PyValueError::new_err(e.to_string()),
        ContactError::UnknownFrame(_) => PyKeyError::new_err(e.to_string()),
        ContactError::Solver { s, .. } => crate::solver_error(e.to_string(), Some(s)),
    }
}

/// `"paper"` or `"extended"` sample points of the paper mode's force model.
pub fn samples(name: &str) -> PyResult<contact::Samples> {
    match name {
        "paper" => Ok(contact::Samples::Paper),
        "extended" => Ok(contact::Samples::Extended),
        other => Err(PyValueError::new_err(format!(
            "samples must be 'paper' or 'extended', not '{other}'"
        ))),
    }
}

/// `"exact"` or `"paper"`.
pub fn mode(name: &str) -> PyResult<contact::Mode> {
    match name {
        "exact" => Ok(contact::Mode::Exact),
        "paper" => Ok(contact::Mode::Paper),
        other => Err(PyValueError::new_err(format!(
            "mode must be 'exact' or 'paper', not '{other}'"
        ))),
    }
}

/// ZMP polygons `[(s_start, s_end, vertices), ...]` with `vertices` a `(k, 2)` list.
pub fn polygons(list: Vec<(f64, f64, Vec<Vec<f64>>)>) -> PyResult<ZmpRegion> {
    let mut out = Vec::with_capacity(list.len());
    for (k, (a, b, vertices)) in list.into_iter().enumerate() {
        let mut pts = Vec::with_capacity(vertices.len());
        for v in vertices {
            match v.as_slice() {
                [x, y] => pts.push([*x, *y]),
                _ => {
                    return Err(PyValueError::new_err(format!(
                        "ZMP polygon {k}: vertices must be (x, y) pairs, got {v:?}"
                    )))
                }
            }
        }
        let polygon = Polygon::convex_hull(&pts)
            .map_err(|e| PyValueError::new_err(format!("ZMP polygon {k}: {e}")))?;
        out.push((a, b, polygon));
    }
    let region = ZmpRegion::Polygons(out);
    region.validate().map_err(contact_err)?;
    Ok(region)
}

fn resolve(model: &Model, contacts: &[PyRef<'_, Contact>]) -> PyResult<Vec<contact::Contact>> {
    contacts
        .iter()
        .map(|c| c.to_rust(model))
        .collect::<Result<Vec<_>, _>>()
        .map_err(contact_err)
}

fn state(
    robot: &crate::robot::Robot,
    q: Vec<f64>,
    qs: Vec<f64>,
    qss: Vec<f64>,
) -> PyResult<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let (nq, nv) = (robot.model.nq(), robot.model.nv());
    if q.len() != nq || qs.len() != nv || qss.len() != nv {
        return Err(PyValueError::new_err(format!(
            "need q of size {nq} and qs, qss of size {nv}; got {}, {}, {}",
            q.len(),
            qs.len(),
            qss.len()
        )));
    }
    rbd::check_configuration(&robot.model, &q).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((q, qs, qss))
}

/// `(k, n)` rows as a numpy array.
fn rows<'py, const N: usize>(py: Python<'py>, values: &[[f64; N]]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = values.iter().flatten().copied().collect();
    Array2::from_shape_vec((values.len(), N), flat)
        .expect("rows of N values")
        .into_pyarray(py)
}

/// Stacked 3-D forces, `(k, 3)`: one row per contact point.
type Forces<'py> = Bound<'py, PyArray2<f64>>;

/// The paper mode's affine force model `f(s̈, ṡ²) = ṡ² F1 + (1 − ṡ²) F0 + s̈ Fm` at one path
/// point `(q, qs, qss)` with all `contacts` active: `(F1, F0, Fm)`, each `(k, 3)` (world forces
/// on the robot, point by point), or `None` if no force meets friction and `f_min`.
#[pyfunction]
#[pyo3(signature = (robot, contacts, q, qs, qss, samples = "paper"))]
pub fn force_model<'py>(
    py: Python<'py>,
    robot: &crate::robot::Robot,
    contacts: Vec<PyRef<'_, Contact>>,
    q: Vec<f64>,
    qs: Vec<f64>,
    qss: Vec<f64>,
    samples: &str,
) -> PyResult<Option<(Forces<'py>, Forces<'py>, Forces<'py>)>> {
    let samples = self::samples(samples)?;
    let (q, qs, qss) = state(robot, q, qs, qss)?;
    let model = contact::force_model_at(
        &robot.model,
        resolve(&robot.model, &contacts)?,
        &q,
        &qs,
        &qss,
        samples,
    )
    .map_err(contact_err)?;
    let triples = |f: &[f64]| {
        let points: Vec<[f64; 3]> = f.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
        rows(py, &points)
    };
    Ok(model.map(|m| (triples(&m.f1), triples(&m.f0), triples(&m.fm))))
}

/// The exact admissible polygon in `(s̈, ṡ²)` at one path point with all `contacts` active
/// and torque limits `tau_max`: counter-clockwise vertices, `(V, 2)`.
#[pyfunction]
pub fn admissible_polygon<'py>(
    py: Python<'py>,
    robot: &crate::robot::Robot,
    contacts: Vec<PyRef<'_, Contact>>,
    tau_max: Vec<f64>,
    q: Vec<f64>,
    qs: Vec<f64>,
    qss: Vec<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (q, qs, qss) = state(robot, q, qs, qss)?;
    let vertices = contact::polygon_at(
        &robot.model,
        resolve(&robot.model, &contacts)?,
        &tau_max,
        &q,
        &qs,
        &qss,
    )
    .map_err(contact_err)?;
    Ok(rows(py, &vertices))
}

/// `(tau, forces, margin)` of one state.
type StateForces<'py> = (
    Bound<'py, numpy::PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
    f64,
);

/// The feed-forward at single states (`kinoretime.ContactForces`): for a floating-base
/// `robot` with `schedule` and `tau_max`, the contact forces of the largest margin at
/// `(q, v, a)` on the path at `s`, and the actuated torques they leave (as
/// `Retimed.feedforward` gives along a timing). For controllers that recompute it each step.
#[pyclass(module = "kinoretime._native", frozen)]
pub struct ContactForces {
    verifier: std::sync::Mutex<contact::Verifier>,
    nq: usize,
    nv: usize,
}

#[pymethods]
impl ContactForces {
    #[new]
    fn new(
        robot: &crate::robot::Robot,
        schedule: &ContactSchedule,
        tau_max: crate::batch::ArrayArg<'_>,
    ) -> PyResult<ContactForces> {
        let tau: Vec<f64> = tau_max.as_array().iter().copied().collect();
        let sched = schedule.to_rust(&robot.model)?;
        let verifier =
            contact::Verifier::new(robot.model.clone(), sched, &tau).map_err(contact_err)?;
        Ok(ContactForces {
            verifier: std::sync::Mutex::new(verifier),
            nq: robot.model.nq(),
            nv: robot.model.nv(),
        })
    }

    /// `(tau, forces, margin)` at `(q, v, a)` and path parameter `s`: `tau` `(nv − 6,)`,
    /// `forces` `(k, 3)` (world frame, N, every contact point of the schedule, zero where
    /// inactive), `margin` as in `Retimed.feedforward`.
    fn solve<'py>(
        &self,
        py: Python<'py>,
        q: Vec<f64>,
        v: Vec<f64>,
        a: Vec<f64>,
        s: f64,
    ) -> PyResult<StateForces<'py>> {
        if q.len() != self.nq || v.len() != self.nv || a.len() != self.nv {
            return Err(PyValueError::new_err(format!(
                "q, v, a have {}, {}, {} values; the robot nq = {}, nv = {}",
                q.len(),
                v.len(),
                a.len(),
                self.nq,
                self.nv
            )));
        }
        let ff = self
            .verifier
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .feedforward(&q, &v, &a, s)
            .map_err(contact_err)?;
        let k = ff.forces.len();
        let forces = Array2::from_shape_vec((k, 3), ff.forces.concat()).expect("forces shape");
        Ok((
            numpy::PyArray1::from_vec(py, ff.tau),
            forces.into_pyarray(py),
            ff.margin,
        ))
    }
}
