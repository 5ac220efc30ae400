//! The contact-stability family: underactuated torque limits and frictional contact along a
//! path with a contact schedule, as canonical rows, in the paper's mode (a fixed affine force
//! model per point, [`crate::paper`]) or exactly (the admissible polygon, [`crate::exact`]).
//!
//! Rows are computed for every grid point (and segment middle) when the family is built, in
//! parallel over blocks of consecutive points; in exact mode, at any other point the solver
//! asks for (between grid points, `topp::Retimer::set_hold_between`) on the spot. Each point
//! has two blocks of rows: the phase on its left and the phase on its right, which differ only
//! at a support switch (both must hold there: the state is continuous).

use crate::contact::Contact;
use crate::dynamics::Evaluator;
use crate::error::ContactError;
use crate::exact::{polygon_rows, Empty, Projector, MAX_EDGES};
use crate::paper::{model_rows, ForceModel, NoForceModel, PaperSolver, Samples};
use crate::schedule::ContactSchedule;
use crate::system::{Actuation, PhaseSystem};
use crate::verify::Verifier;
use crate::zmp::Mode;
use rbd::Model;
use std::sync::Arc;
use std::time::Instant;
use topp::{Check, ConstraintFamily, Path, PathPoint, Row};

/// Exact polygons start from the last one's basis within blocks of this many points (and
/// cold at each block's first).
const WARM_BLOCK: usize = 64;
/// How far below zero the contact-force margin ([`Verifier::margin`], relative to the robot's
/// weight and the torque limits) may be at a point checked between grid points before the
/// rows are held there too ([`topp::Retimer::set_hold_between`]).
pub const CONTACT_SLACK: f64 = 8e-4;
/// How the family is built.
#[derive(Clone, Copy, Debug)]
pub struct StabilityOptions {
    pub mode: Mode,
    /// Sample points of the paper mode's force model.
    pub samples: Samples,
    /// Worker threads (0: one per core).
    pub threads: usize,
    /// Seed of the paper mode's random fallback samples.
    pub seed: u64,
    /// Also hold the rows at the middle of every segment (twice the row cost): near the
    /// path's stops (`q_s → 0`, every row's `s̈` coefficient vanishing) grid points alone let
    /// `s̈` grow large enough to leave the limits between them. On by default in exact mode;
    /// the paper (and paper mode's fixed force model, which can be infeasible at a middle
    /// where the grid points are not) uses grid points only.
    pub midpoints: bool,
}

impl Default for StabilityOptions {
    fn default() -> Self {
        StabilityOptions {
            mode: Mode::Exact,
            samples: Samples::Paper,
            threads: 0,
            seed: 0x5EED,
            midpoints: true,
        }
    }
}

/// What building the rows took.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StabilityStats {
    pub seconds: f64,
    /// The threads that computed the rows: at most the number asked for, and one per block
    /// of 64 points (a warm-start block) at the most.
    pub threads: usize,
    /// Exact mode: LPs solved (one per polygon, plus the walk's re-solves and any
    /// refinement's); the most polygon edges at one point.
    pub lps: usize,
    pub max_edges: usize,
    /// Exact mode: polygons the walk left to the refinement on numerical trouble, plus the
    /// refinement's LPs solved again cold (or by Clarabel).
    pub lp_fallbacks: usize,
    /// Paper mode: QPs solved, sample points whose least-norm force needed no QP, grid points
    /// whose force model fell back to random samples, and QPs the active-set solve left to
    /// Clarabel (its iteration cap).
    pub qps: usize,
    pub skipped: usize,
    pub sampled_points: usize,
    pub qp_fallbacks: usize,
}

/// Contact stability along a path (see the module documentation).
#[derive(Clone)]
pub struct ContactStability {
    half: usize,
    polygon_rows: bool,
    /// What the rows at any point need; and the workspace of the rows computed off the grid.
    context: Context,
    spare: Spare,
    rows: Vec<Row>,
    /// Segment middles and their rows (when [`StabilityOptions::midpoints`]).
    middles: Vec<f64>,
    mid_rows: Vec<Row>,
    labels: Vec<String>,
    switches: Vec<f64>,
    /// The grid the rows were computed on.
    grid: Vec<f64>,
    verifier: Verifier,
    pub stats: StabilityStats,
}

/// What every point's rows need besides the point.
#[derive(Clone)]
struct Context {
    model: Arc<Model>,
    schedule: Arc<ContactSchedule>,
    act: Actuation,
    /// Each contact's first row in paper mode's block of friction rows, and that block's size.
    offsets: Vec<usize>,
    friction_rows: usize,
    options: StabilityOptions,
    /// The robot's weight (N), which scales the projection's force bounds.
    weight: f64,
}

/// The family's workspace for rows off the grid, made when first needed (a copy starts
/// without one).
#[derive(Default)]
struct Spare(Option<Box<Worker>>);

impl Clone for Spare {
    fn clone(&self) -> Self {
        Spare(None)
    }
}

/// Per-thread workspaces.
struct Worker {
    eval: Evaluator,
    sys: PhaseSystem,
    paper: PaperSolver,
    projector: Projector,
    q: Vec<f64>,
    qs: Vec<f64>,
    qss: Vec<f64>,
    max_edges: usize,
    sampled: usize,
    /// Scratch: paper mode's friction rows of the active points.
    friction: Vec<Row>,
}

impl ContactStability {
    /// The rows of `model` (floating base) with `schedule` along `path` at `grid`; `tau_max`
    /// has `nv` entries (base ones ignored) or `nv − 6`; `inf` leaves a joint unlimited.
    pub fn new(
        model: Arc<Model>,
        schedule: Arc<ContactSchedule>,
        tau_max: &[f64],
        path: &dyn Path,
        grid: &[f64],
        options: StabilityOptions,
    ) -> Result<ContactStability, ContactError> {
        let started = Instant::now();
        let act = Actuation::new(&model, tau_max)?;
        if path.nq() != model.nq() || path.nv() != model.nv() {
            return Err(ContactError::Input(format!(
                "the path has nq = {}, nv = {}; the robot {} and {}",
                path.nq(),
                path.nv(),
                model.nq(),
                model.nv()
            )));
        }
        let tol = 1e-9 * (1.0 + path.s_end().abs());
        if schedule.s_start() > path.s_start() + tol || schedule.s_end() < path.s_end() - tol {
            return Err(ContactError::Input(format!(
                "the contact schedule covers [{}, {}] but the path runs over [{}, {}]",
                schedule.s_start(),
                schedule.s_end(),
                path.s_start(),
                path.s_end()
            )));
        }
        let offsets: Vec<usize> = schedule
            .contacts()
            .iter()
            .scan(0, |acc, c| {
                let start = *acc;
                *acc += 5 * c.points.len();
                Some(start)
            })
            .collect();
        let friction_rows = 5 * schedule
            .contacts()
            .iter()
            .map(|c| c.points.len())
            .sum::<usize>();
        let half = match options.mode {
            Mode::Paper => friction_rows + 2 * act.limited.len(),
            Mode::Exact => MAX_EDGES,
        };
        let mut labels = Vec::with_capacity(2 * half);
        for side in ["", " (after the switch)"] {
            match options.mode {
                Mode::Paper => {
                    for c in schedule.contacts() {
                        for p in 0..c.points.len() {
                            labels.extend((0..5).map(|k| format!("{}{side}", c.row_name(p, k))));
                        }
                    }
                    for name in &act.names {
                        labels.push(format!("torque[{name}] (upper){side}"));
                        labels.push(format!("torque[{name}] (lower){side}"));
                    }
                }
                Mode::Exact => labels.extend(
                    (0..half).map(|k| format!("contact stability (exact polygon edge {k}){side}")),
                ),
            }
        }
        let threads = match options.threads {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            n => n,
        }
        .clamp(1, grid.len().max(1));
        let context = Context {
            model: model.clone(),
            schedule: schedule.clone(),
            act,
            offsets,
            friction_rows,
            options,
            weight: model.total_mass() * model.gravity().norm(),
        };
        let mut stats = StabilityStats {
            threads,
            ..Default::default()
        };
        // Rows at the grid points, and (if asked) at the middle of every segment: at points
        // `(index, s)`, the index naming the point in errors and seeding paper mode's samples.
        let mut evaluate = |points: &[(usize, f64)]| -> Result<Vec<Row>, ContactError> {
            let mut rows = vec![Row::new(0.0, 0.0, -1.0); points.len() * 2 * half];
            if points.is_empty() {
                return Ok(rows);
            }
            // Whole blocks per thread: a warm start never crosses threads, so the rows do not
            // depend on their number.
            let chunk = points.len().div_ceil(threads).next_multiple_of(WARM_BLOCK);
            let results: Vec<Result<Worker, ContactError>> = std::thread::scope(|scope| {
                let handles: Vec<_> = rows
                    .chunks_mut(chunk * 2 * half)
                    .enumerate()
                    .map(|(c, out)| {
                        let context = &context;
                        scope.spawn(move || {
                            let mut w = Worker::new(context);
                            for (j, point) in out.chunks_mut(2 * half).enumerate() {
                                let at = c * chunk + j;
                                w.projector.warm = at % WARM_BLOCK != 0;
                                let (i, s) = points[at];
                                path.eval(s, &mut w.q, &mut w.qs, &mut w.qss);
                                w.point(context, i, s, point)?;
                            }
                            Ok(w)
                        })
                    })
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().expect("a row worker panicked"))
                    .collect()
            });
            stats.threads = results.len();
            for r in results {
                let w = r?;
                stats.lps += w.projector.lps;
                stats.lp_fallbacks += w.projector.fallbacks;
                stats.qps += w.paper.qps;
                stats.skipped += w.paper.skipped;
                stats.qp_fallbacks += w.paper.fallbacks;
                stats.max_edges = stats.max_edges.max(w.max_edges);
                stats.sampled_points += w.sampled;
            }
            Ok(rows)
        };
        let middles: Vec<f64> = if options.midpoints {
            grid.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect()
        } else {
            Vec::new()
        };
        // In the order of s, so that each polygon starts from its neighbour's basis half a
        // segment away (grid point i, the middle of segment i, grid point i + 1, …).
        let mut points = Vec::with_capacity(grid.len() + middles.len());
        for (i, &s) in grid.iter().enumerate() {
            points.push((i, s));
            if let Some(&m) = middles.get(i) {
                points.push((i, m));
            }
        }
        let all = evaluate(&points)?;
        let block = 2 * half;
        let mut rows = Vec::with_capacity(grid.len() * block);
        let mut mid_rows = Vec::with_capacity(middles.len() * block);
        for (k, point) in all.chunks(block).enumerate() {
            let to = if middles.is_empty() || k % 2 == 0 {
                &mut rows
            } else {
                &mut mid_rows
            };
            to.extend_from_slice(point);
        }
        stats.seconds = started.elapsed().as_secs_f64();
        let verifier = Verifier::new(model, schedule.clone(), tau_max)?;
        let polygon_rows = options.mode == Mode::Exact;
        Ok(ContactStability {
            half,
            polygon_rows,
            context,
            spare: Spare::default(),
            rows,
            middles,
            mid_rows,
            labels,
            switches: schedule.switches(),
            grid: grid.to_vec(),
            verifier,
            stats,
        })
    }

    /// The rows at grid point `i` (both blocks).
    pub fn rows_at(&self, i: usize) -> &[Row] {
        &self.rows[i * 2 * self.half..(i + 1) * 2 * self.half]
    }

    /// Exact mode's rows at a point off the grid, computed on the spot (each polygon's walk
    /// starting from the last one's basis); a failure leaves rows the solver reports (NaN).
    fn rows_off_grid(&mut self, p: &PathPoint, out: &mut [Row]) {
        let context = &self.context;
        let w = self
            .spare
            .0
            .get_or_insert_with(|| Box::new(Worker::new(context)));
        let sizes = (w.q.len(), w.qs.len(), w.qss.len());
        if (p.q.len(), p.qs.len(), p.qss.len()) != sizes {
            out.fill(Row::new(0.0, 0.0, f64::NAN));
            return;
        }
        w.q.copy_from_slice(p.q);
        w.qs.copy_from_slice(p.qs);
        w.qss.copy_from_slice(p.qss);
        out.fill(Row::new(0.0, 0.0, -1.0));
        // Errors are reported by the solver, from the rows; the index names nothing here.
        if w.point(context, 0, p.s, out).is_err() {
            out.fill(Row::new(0.0, 0.0, f64::NAN));
        }
        w.projector.warm = true;
    }
}

impl Worker {
    fn new(context: &Context) -> Worker {
        let (nq, nv) = (context.model.nq(), context.model.nv());
        Worker {
            eval: Evaluator::new(context.model.clone(), context.schedule.max_points()),
            sys: PhaseSystem::default(),
            paper: PaperSolver::default(),
            projector: Projector::default(),
            q: vec![0.0; nq],
            qs: vec![0.0; nv],
            qss: vec![0.0; nv],
            max_edges: 0,
            sampled: 0,
            friction: Vec::new(),
        }
    }

    /// The rows at path point `s` (grid index or segment `i`, naming it in errors), the path
    /// there in `self.q`, `self.qs`, `self.qss`.
    fn point(
        &mut self,
        context: &Context,
        i: usize,
        s: f64,
        out: &mut [Row],
    ) -> Result<(), ContactError> {
        let (schedule, act, options) = (&context.schedule, &context.act, &context.options);
        self.eval
            .evaluate(&self.q, &self.qs, &self.qss)
            .map_err(|e| ContactError::Input(format!("at s = {s}: {e}")))?;
        let (left, right) = schedule.phases_at(s, 1e-9 * (1.0 + s.abs()));
        let half = out.len() / 2;
        let phases: &[usize] =
            if schedule.phases()[left].contacts == schedule.phases()[right].contacts {
                &[left]
            } else {
                &[left, right]
            };
        for (side, &phase) in phases.iter().enumerate() {
            self.sys
                .load(&mut self.eval, &self.q, schedule, phase, act)?;
            let block = &mut out[side * half..(side + 1) * half];
            let names = || {
                schedule.phases()[phase]
                    .contacts
                    .iter()
                    .map(|&c| schedule.contacts()[c].frame_name.as_str())
                    .collect::<Vec<_>>()
                    .join(" + ")
            };
            match options.mode {
                Mode::Paper => {
                    let seed = options.seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
                    let model = self
                        .paper
                        .force_model(&self.eval, &self.sys, options.samples, seed)
                        .map_err(|e| match e {
                            NoForceModel::Unsupported => unsupported(s, i, &names(), self.sys.k),
                            NoForceModel::Infeasible => ContactError::Infeasible {
                                s,
                                index: i,
                                constraint: format!("friction and f_min of {}", names()),
                                detail: ": no force distribution meets them at the sample \
                                     points, nor at 64 random (ṡ², s̈) in (0, 2) x [0, 1]"
                                    .into(),
                            },
                        })?;
                    self.sampled += model.sampled as usize;
                    self.friction.clear();
                    self.friction.resize(5 * self.sys.k, Row::default());
                    let (fr, torque) = block.split_at_mut(context.friction_rows);
                    model_rows(
                        &self.eval,
                        &self.sys,
                        act,
                        &model,
                        &mut self.friction,
                        torque,
                    );
                    for (p, &(c, point)) in self.sys.owner.iter().enumerate() {
                        let at = context.offsets[c] + 5 * point;
                        fr[at..at + 5].copy_from_slice(&self.friction[5 * p..5 * p + 5]);
                    }
                }
                Mode::Exact => {
                    match self
                        .projector
                        .polygon(&self.eval, &self.sys, act, context.weight)
                    {
                        Ok(vertices) => {
                            self.max_edges = self.max_edges.max(vertices.len());
                            polygon_rows(&vertices, block);
                        }
                        Err(Empty::Infeasible) => {
                            return Err(ContactError::Infeasible {
                                s,
                                index: i,
                                constraint: format!("contact stability on {}", names()),
                                detail:
                                    ": no contact force meets the base equations, friction, f_min \
                                and the torque limits at any (ṡ², s̈)"
                                        .into(),
                            })
                        }
                        Err(Empty::Unsupported) => {
                            return Err(unsupported(s, i, &names(), self.sys.k))
                        }
                        Err(Empty::Failed) => {
                            return Err(ContactError::Solver {
                                s,
                                detail: format!(
                                    "the projection LP failed numerically on {}",
                                    names()
                                ),
                            })
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

impl ConstraintFamily for ContactStability {
    fn boxed_clone(&self) -> Option<Box<dyn ConstraintFamily>> {
        Some(Box::new(self.clone()))
    }

    fn name(&self) -> &str {
        "contact stability"
    }
    fn grid(&self) -> Option<&[f64]> {
        Some(&self.grid)
    }
    fn rows_per_point(&self) -> usize {
        2 * self.half
    }
    fn row_label(&self, k: usize) -> String {
        self.labels[k].clone()
    }
    fn rows(&mut self, p: &PathPoint, out: &mut [Row]) {
        let width = 2 * self.half;
        match p.index {
            Some(i) => out.copy_from_slice(self.rows_at(i)),
            None => {
                // A segment middle: the rows computed there when the family was built; any
                // other point, in exact mode, on the spot.
                let k = self
                    .middles
                    .partition_point(|&m| m < p.s - 1e-12 * (1.0 + p.s.abs()));
                match self.mid_rows.get(k * width..(k + 1) * width) {
                    Some(rows) if (self.middles[k] - p.s).abs() <= 1e-9 * (1.0 + p.s.abs()) => {
                        out.copy_from_slice(rows)
                    }
                    _ if self.polygon_rows => self.rows_off_grid(p, out),
                    _ => out.fill(Row::new(0.0, 0.0, f64::NAN)),
                }
            }
        }
    }
    fn on_segment_midpoints(&self) -> bool {
        !self.middles.is_empty()
    }
    /// Exact mode computes the polygon at any point (paper mode's force model is made for
    /// the grid's points).
    fn evaluates_anywhere(&self) -> bool {
        self.polygon_rows
    }
    /// A polygon per point costs a projection: held at knots only with the limits held
    /// between grid points.
    fn held_at_knots(&self) -> bool {
        false
    }
    /// [`CONTACT_SLACK`] (of the robot's weight and of the torque limits).
    fn residual_slack(&self) -> Option<f64> {
        Some(CONTACT_SLACK)
    }
    /// Minus the exact contact-force margin ([`Verifier::margin`]): ≤ 0 is feasible.
    fn check(&mut self, p: &PathPoint, sd: f64, sdd: f64) -> Check {
        let (v, a) = crate::dynamics::retimed_state(p.qs, p.qss, sd, sdd);
        match self.verifier.margin(p.q, &v, &a, p.s) {
            Ok(m) => Check::Residual(-m),
            Err(_) => Check::Residual(f64::NAN),
        }
    }
    fn discontinuities(&self) -> Vec<f64> {
        self.switches.clone()
    }
    /// Exact-mode rows are the edges of a new polygon at every point.
    fn rows_continuous(&self) -> bool {
        !self.polygon_rows
    }
}

/// One point, one contact set: the evaluator and system loaded for `(q, q_s, q_ss)`.
fn load_point(
    model: &Arc<Model>,
    contacts: Vec<Contact>,
    tau_max: &[f64],
    q: &[f64],
    qs: &[f64],
    qss: &[f64],
) -> Result<(Evaluator, PhaseSystem, Actuation), ContactError> {
    let act = Actuation::new(model, tau_max)?;
    let ids = (0..contacts.len()).collect();
    let schedule = ContactSchedule::new(
        contacts,
        vec![crate::schedule::Phase {
            s_start: 0.0,
            s_end: 1.0,
            contacts: ids,
        }],
    )?;
    let mut eval = Evaluator::new(model.clone(), schedule.max_points());
    eval.evaluate(q, qs, qss)
        .map_err(|e| ContactError::Input(e.to_string()))?;
    let mut sys = PhaseSystem::default();
    sys.load(&mut eval, q, &schedule, 0, &act)?;
    Ok((eval, sys, act))
}

/// The paper mode's force model at one path point `(q, q_s, q_ss)` with `contacts` all active
/// (for inspection and tests); `None` if no force distribution meets friction and `f_min`.
pub fn force_model_at(
    model: &Arc<Model>,
    contacts: Vec<Contact>,
    q: &[f64],
    qs: &[f64],
    qss: &[f64],
    samples: Samples,
) -> Result<Option<ForceModel>, ContactError> {
    let tau = vec![f64::INFINITY; model.nv()];
    let names = frame_names(&contacts);
    let (eval, sys, _) = load_point(model, contacts, &tau, q, qs, qss)?;
    let seed = StabilityOptions::default().seed;
    match PaperSolver::default().force_model(&eval, &sys, samples, seed) {
        Ok(model) => Ok(Some(model)),
        Err(NoForceModel::Infeasible) => Ok(None),
        Err(NoForceModel::Unsupported) => Err(unsupported(0.0, 0, &names, sys.k)),
    }
}

/// The exact admissible polygon `(s̈, ṡ²)` at one path point with `contacts` all active:
/// its counter-clockwise vertices.
pub fn polygon_at(
    model: &Arc<Model>,
    contacts: Vec<Contact>,
    tau_max: &[f64],
    q: &[f64],
    qs: &[f64],
    qss: &[f64],
) -> Result<Vec<[f64; 2]>, ContactError> {
    let names = frame_names(&contacts);
    let (eval, sys, act) = load_point(model, contacts, tau_max, q, qs, qss)?;
    let weight = model.total_mass() * model.gravity().norm();
    Projector::default()
        .polygon(&eval, &sys, &act, weight)
        .map_err(|e| match e {
            Empty::Infeasible => ContactError::Infeasible {
                s: 0.0,
                index: 0,
                constraint: "contact stability".into(),
                detail: ": the polygon is empty".into(),
            },
            Empty::Unsupported => unsupported(0.0, 0, &names, sys.k),
            Empty::Failed => ContactError::Solver {
                s: 0.0,
                detail: "the projection failed".into(),
            },
        })
}

/// The contacts' frames, joined by ` + ` (as errors name a phase's contacts).
fn frame_names(contacts: &[Contact]) -> String {
    let names: Vec<&str> = contacts.iter().map(|c| c.frame_name.as_str()).collect();
    names.join(" + ")
}

/// The error of contact points that cannot carry the base's wrench, at `s` (grid index `i`)
/// on the contacts `names` with `k` points in all.
fn unsupported(s: f64, index: usize, names: &str, k: usize) -> ContactError {
    ContactError::Infeasible {
        s,
        index,
        constraint: format!("contact stability on {names}"),
        detail: format!(
            ": its {k} contact point{} cannot carry the base's moments (at least three not on \
             one line are needed)",
            if k == 1 { "" } else { "s" }
        ),
    }
}
