//! Joint torque limits of a fixed-base robot as canonical rows (`docs/method.md` §2):
//! `τ = A s̈ + B ṡ² + G` from [`rbd::path_inverse_dynamics`] (one recursion over the tree per
//! path point, no mass matrix), two rows `±(A, B, G) − (0, 0, τ_max)` per limited joint.

use rbd::{Data, Model, PathLanes};
use std::sync::{Arc, Mutex};
use topp::{Check, ConstraintFamily, Path, PathPoint, Reads, RetimeError, Row};

/// Grid points a torque-row thread takes at a time.
const BLOCK: usize = 64;

/// `|τ_j| ≤ τ_max,j` along the path, two rows per joint.
#[derive(Clone)]
pub struct TorqueLimits {
    model: Arc<Model>,
    data: Data,
    tau_max: Vec<f64>,
    /// Scratch: A, B and G of the current point.
    a: Vec<f64>,
    b: Vec<f64>,
    g: Vec<f64>,
    /// Rows made in advance on a grid ([`TorqueLimits::on_grid`]): the grid and, per point,
    /// `A, B, G` (3 nv, row-major).
    table: Option<(Vec<f64>, Vec<f64>)>,
}

impl TorqueLimits {
    /// Torque limits `tau_max` (N·m or N, one per velocity coordinate, `inf` for none) of a
    /// fixed-base `model`.
    pub fn new(model: Arc<Model>, tau_max: Vec<f64>) -> Result<TorqueLimits, RetimeError> {
        if model.is_floating() {
            return Err(RetimeError::Input(
                "torque limits of a floating-base robot need contact forces: use the \
                contact-stability rows"
                    .into(),
            ));
        }
        if tau_max.len() != model.nv() {
            return Err(RetimeError::Input(format!(
                "tau_max has {} values for {} joints",
                tau_max.len(),
                model.nv()
            )));
        }
        if let Some(j) = tau_max.iter().position(|t| t.is_nan() || *t <= 0.0) {
            return Err(RetimeError::Input(format!(
                "tau_max[{j}] = {} must be positive (inf for none)",
                tau_max[j]
            )));
        }
        let nv = model.nv();
        Ok(TorqueLimits {
            data: Data::new(&model),
            model,
            tau_max,
            a: vec![0.0; nv],
            b: vec![0.0; nv],
            g: vec![0.0; nv],
            table: None,
        })
    }

    /// The same limits with the rows of every point of `grid` (the retimer's:
    /// [`topp::Retimer::add`] refuses any other) computed now, split over `threads` threads
    /// (0: one per core): the caller and threads of rayon's global pool (one per core, or
    /// `RAYON_NUM_THREADS`), so at most one more than the pool has. The same rows for any
    /// count. Points off the grid (the verification's) are computed when asked.
    pub fn on_grid(
        model: Arc<Model>,
        tau_max: Vec<f64>,
        path: &dyn Path,
        grid: &[f64],
        threads: usize,
    ) -> Result<TorqueLimits, RetimeError> {
        let mut family = TorqueLimits::new(model, tau_max)?;
        let (nq, nv) = (family.model.nq(), family.model.nv());
        if path.nq() != nq || path.nv() != nv {
            return Err(RetimeError::Input(format!(
                "the path has nq = {}, nv = {}; the robot {nq} and {nv}",
                path.nq(),
                path.nv()
            )));
        }
        let threads = match threads {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            n => n,
        }
        .clamp(1, grid.len().max(1));
        let mut coefficients = vec![0.0; 3 * nv * grid.len()];
        let model = &*family.model;
        let failed = if threads == 1 {
            let mut lanes = PathLanes::new(model);
            coefficients_on(
                model,
                &mut Data::new(model),
                &mut lanes,
                path,
                grid,
                &mut coefficients,
            )
        } else {
            // Blocks taken in turn, not one chunk a thread: a thread that starts late takes
            // fewer. The other threads come from rayon's pool, kept between calls: a thread
            // spawned and joined for each call cost 53-70 µs here (a fifth of the rows at
            // N = 1000), a job handed to the pool 18-24 µs (`docs/performance.md`).
            let blocks = coefficients
                .chunks_mut(3 * nv * BLOCK)
                .zip(grid.chunks(BLOCK));
            let blocks = Mutex::new(blocks);
            let work = || {
                let (mut failed, mut data, mut lanes) =
                    (None, Data::new(model), PathLanes::new(model));
                while let Some((out, ss)) = blocks.lock().ok().and_then(|mut b| b.next()) {
                    failed =
                        failed.or(coefficients_on(model, &mut data, &mut lanes, path, ss, out));
                }
                failed
            };
            // The caller works too; the first `s` refused is the least any thread found.
            let least = Mutex::new(None::<f64>);
            let report = |failed: Option<f64>| {
                if let (Some(s), Ok(mut least)) = (failed, least.lock()) {
                    *least = Some(least.map_or(s, |l| l.min(s)));
                }
            };
            rayon::in_place_scope(|scope| {
                for _ in 1..threads {
                    scope.spawn(|_| report(work()));
                }
                report(work());
            });
            least.into_inner().ok().flatten()
        };
        if let Some(s) = failed {
            return Err(RetimeError::Input(format!(
                "the path's configuration at s = {s} is not one of the robot's"
            )));
        }
        family.table = Some((grid.to_vec(), coefficients));
        Ok(family)
    }
}

/// `A, B, G` (3 nv per point, row-major) at the path parameters `ss` into `out`, `data` and
/// `lanes` (a manipulator's, [`PathLanes::new`]) the workspaces; the first `s` whose
/// configuration the model refuses, if any.
fn coefficients_on(
    model: &Model,
    data: &mut Data,
    lanes: &mut Option<PathLanes>,
    path: &dyn Path,
    ss: &[f64],
    out: &mut [f64],
) -> Option<f64> {
    let (nq, nv, n) = (model.nq(), model.nv(), ss.len());
    let (mut q, mut qs, mut qss) = (vec![0.0; n * nq], vec![0.0; n * nv], vec![0.0; n * nv]);
    path.eval_many(ss, &mut q, &mut qs, &mut qss);
    // A manipulator's points go LANES at a time (the same rows to round-off: rbd's tests); a
    // group with a configuration the model refuses is done again point by point below.
    let mut done = 0;
    if let Some(work) = lanes {
        let lanes = rbd::LANES;
        while done + lanes <= n {
            let (at, point) = (
                done * nq..(done + lanes) * nq,
                done * nv..(done + lanes) * nv,
            );
            let coefficients = &mut out[3 * done * nv..3 * (done + lanes) * nv];
            let (qs, qss) = (&qs[point.clone()], &qss[point]);
            if rbd::path_inverse_dynamics_lanes(model, work, &q[at], qs, qss, coefficients).is_err()
            {
                break;
            }
            done += lanes;
        }
    }
    for (i, point) in out.chunks_mut(3 * nv).enumerate().skip(done) {
        let (a, rest) = point.split_at_mut(nv);
        let (b, g) = rest.split_at_mut(nv);
        let (q, qs, qss) = (
            &q[i * nq..(i + 1) * nq],
            &qs[i * nv..(i + 1) * nv],
            &qss[i * nv..(i + 1) * nv],
        );
        if rbd::path_inverse_dynamics(model, data, q, qs, qss, [a, b, g]).is_err() {
            return Some(ss[i]);
        }
    }
    None
}

impl ConstraintFamily for TorqueLimits {
    fn boxed_clone(&self) -> Option<Box<dyn ConstraintFamily>> {
        Some(Box::new(self.clone()))
    }

    fn name(&self) -> &str {
        "torque"
    }
    fn rows_per_point(&self) -> usize {
        2 * self.tau_max.len()
    }
    fn row_label(&self, k: usize) -> String {
        let name = self.model.joint_names()[self.model.joint_of_velocity_index()[k / 2] - 1];
        format!(
            "torque[{name}]{}",
            if k.is_multiple_of(2) {
                " (upper)"
            } else {
                " (lower)"
            }
        )
    }
    fn grid(&self) -> Option<&[f64]> {
        self.table.as_ref().map(|(grid, _)| &grid[..])
    }
    /// Rows made in advance on the grid, and computed at any other point.
    fn evaluates_anywhere(&self) -> bool {
        true
    }
    fn rows(&mut self, p: &PathPoint, out: &mut [Row]) {
        let nv = self.tau_max.len();
        let (a, b, g): (&[f64], &[f64], &[f64]) =
            if let (Some(i), Some((_, table))) = (p.index, &self.table) {
                let point = &table[3 * nv * i..3 * nv * (i + 1)];
                (&point[..nv], &point[nv..2 * nv], &point[2 * nv..])
            } else {
                let (m, d) = (&*self.model, &mut self.data);
                // The path was checked against the model when the family was added, so these
                // succeed; a failure leaves non-finite rows that the solver reports by name.
                let coefficients = [&mut self.a[..], &mut self.b[..], &mut self.g[..]];
                if rbd::path_inverse_dynamics(m, d, p.q, p.qs, p.qss, coefficients).is_err() {
                    self.g.fill(f64::NAN);
                }
                (&self.a, &self.b, &self.g)
            };
        for (j, &limit) in self.tau_max.iter().enumerate() {
            if limit.is_finite() {
                out[2 * j] = Row::new(a[j], b[j], g[j] - limit);
                out[2 * j + 1] = Row::new(-a[j], -b[j], -g[j] - limit);
            } else {
                out[2 * j] = Row::new(0.0, 0.0, -1.0);
                out[2 * j + 1] = Row::new(0.0, 0.0, -1.0);
            }
        }
    }
    /// Rows made in advance on the grid read nothing of the path there.
    fn reads(&self) -> Reads {
        if self.table.is_some() {
            Reads::QS
        } else {
            Reads::ALL
        }
    }
    fn check(&mut self, p: &PathPoint, sd: f64, sdd: f64) -> Check {
        let nv = self.tau_max.len();
        for j in 0..nv {
            self.a[j] = sd * p.qs[j];
            self.b[j] = sdd * p.qs[j] + sd * sd * p.qss[j];
        }
        match rbd::rnea(&self.model, &mut self.data, p.q, &self.a, &self.b) {
            Ok(tau) => Check::Ratio(
                tau.iter()
                    .zip(&self.tau_max)
                    .map(|(t, l)| t.abs() / l)
                    .fold(0.0, f64::max),
            ),
            Err(_) => Check::Ratio(f64::NAN),
        }
    }
}
