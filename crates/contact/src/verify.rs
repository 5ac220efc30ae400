//! Verification of a retimed humanoid motion: at each sampled state `(q, q̇, q̈)`, is there a
//! contact force with the base equations, friction, `f_min` and `|τ| ≤ τ_max`? Solved exactly
//! (an LP per state, by [`crate::simplex`]), independent of how the rows were built.

use crate::base::BaseSolution;
use crate::dynamics::Evaluator;
use crate::error::ContactError;
use crate::lp::{DenseProblem, Outcome};
use crate::polygon::Polygon;
use crate::schedule::ContactSchedule;
use crate::simplex::{push_bounds, BasisCheck, Simplex, Status};
use crate::system::{Actuation, PhaseSystem};
use crate::zmp::ZmpRegion;
use rbd::Model;
use std::sync::Arc;
use topp::{Path, Timing};

/// Exact force-feasibility checks at single states.
#[derive(Clone)]
pub struct Verifier {
    schedule: Arc<ContactSchedule>,
    act: Actuation,
    eval: Evaluator,
    sys: PhaseSystem,
    weight: f64,
    base: BaseSolution,
    /// One LP workspace per (number of contact points, margin or ratio), warm-started from the
    /// previous state's basis.
    lps: Vec<((usize, bool), Simplex)>,
    /// Per LP, its optimal basis before the last (consecutive states often alternate between
    /// two; empty if none).
    before: Vec<Vec<usize>>,
    last: Vec<usize>,
    /// Whether the previous state's basis is still optimal, checked before an LP is loaded.
    check: BasisCheck,
    /// Whether the last [`Verifier::assess`] loaded one phase (off a support switch).
    one_phase: bool,
    bounds: Vec<(usize, usize)>,
    fp: Vec<f64>,
    /// The first index of each contact's points among all the schedule's, and their number.
    offsets: Vec<usize>,
    /// The nullspace coordinates of the last LP's forces (`f = f_p + N z`; zeros if none).
    z: Vec<f64>,
    force: Vec<f64>,
    /// The loaded phase's products both LPs take ([`Verifier::products`]): `T N`, row-major
    /// `5k x free`, `T f_p − t`, and `J_aᵀ N`, row-major `limited x free`.
    friction_nullspace: Vec<f64>,
    friction_p: Vec<f64>,
    torque_nullspace: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    /// The LP's objective, and `ID_l − J_l f_p` per limited joint.
    cost: Vec<f64>,
    tau_p: Vec<f64>,
}

/// One state's figures ([`Verifier::assess`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateCheck {
    /// The contact-force margin ([`Verifier::margin`]).
    pub margin: f64,
    /// The least worst torque ratio ([`Verifier::torque_ratio`]); `None` where it was not
    /// solved for, being below the least ratio asked about.
    pub ratio: Option<f64>,
    /// The ZMP on the floor (world `xy`), if asked for and the normal force is positive.
    pub zmp: Option<[f64; 2]>,
}

impl StateCheck {
    fn new(margin: f64, ratio: Option<f64>, zmp: Option<[f64; 2]>) -> StateCheck {
        StateCheck { margin, ratio, zmp }
    }
}

/// Bound on each nullspace coordinate of the forces, times the robot's weight.
const Z_CAP: f64 = 100.0;

impl Verifier {
    pub fn new(
        model: Arc<Model>,
        schedule: Arc<ContactSchedule>,
        tau_max: &[f64],
    ) -> Result<Verifier, ContactError> {
        let act = Actuation::new(&model, tau_max)?;
        let weight = model.total_mass() * model.gravity().norm();
        let eval = Evaluator::new(model, schedule.max_points());
        let offsets = point_offsets(&schedule);
        Ok(Verifier {
            offsets,
            schedule,
            act,
            eval,
            sys: PhaseSystem::default(),
            weight,
            base: BaseSolution::default(),
            lps: Vec::new(),
            before: Vec::new(),
            last: Vec::new(),
            check: BasisCheck::default(),
            one_phase: false,
            bounds: Vec::new(),
            fp: Vec::new(),
            z: Vec::new(),
            force: Vec::new(),
            friction_nullspace: Vec::new(),
            friction_p: Vec::new(),
            torque_nullspace: Vec::new(),
            cost: Vec::new(),
            tau_p: Vec::new(),
            a: Vec::new(),
            b: Vec::new(),
        })
    }

    /// Drops the LPs' last bases: the next state's LPs start cold.
    pub fn forget(&mut self) {
        self.lps.iter_mut().for_each(|(_, lp)| lp.forget());
        self.before.iter_mut().for_each(|b| b.clear());
    }

    /// The phases at `s`: one, or at a support switch the two sides (`l`, then `r`).
    fn phases(&self, s: f64) -> ([usize; 2], usize) {
        let (l, r) = self.schedule.phases_at(s, 1e-9 * (1.0 + s.abs()));
        ([l, r], if l == r { 1 } else { 2 })
    }

    /// The contact-force margin at `(q, v, a)`: the largest `m` such that some force meets the
    /// base equations with every friction and `f_min` row slack by `m` times the robot's
    /// weight and `|τ_j| ≤ (1 − m) τ_max,j`. `m ≥ 0` exactly when the state is feasible. At a
    /// support switch, the worst of the two phases.
    pub fn margin(&mut self, q: &[f64], v: &[f64], a: &[f64], s: f64) -> Result<f64, ContactError> {
        self.worst(q, v, a, s, true, 0.0)
    }

    /// The least worst torque ratio `max_j |τ_j| / τ_max,j` over the forces that meet the base
    /// equations, friction and `f_min` relaxed by `slack` times the weight (`inf` if none does).
    /// Pass the state's margin violation (`max(0, −margin)`) to judge torques of a state
    /// slightly outside friction.
    pub fn torque_ratio(
        &mut self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        s: f64,
        slack: f64,
    ) -> Result<f64, ContactError> {
        self.worst(q, v, a, s, false, slack)
    }

    /// [`Verifier::margin`], then [`Verifier::torque_ratio`] with the margin's violation as
    /// its slack, and (if `z0` is given) [`Verifier::zmp`] on the floor at `z0`: the same
    /// values, from one inverse dynamics and, off a support switch, one load of the phase.
    ///
    /// The torque ratio is given where it may reach `least_ratio` (`−∞`: everywhere). Off a
    /// support switch, the margin's forces meet the torque ratio's rows, so their worst ratio
    /// bounds it from above; where that bound is below `least_ratio` by more than `1e-9`, the
    /// torque-ratio LP is not solved (`None`).
    pub fn assess(
        &mut self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        s: f64,
        z0: Option<f64>,
        least_ratio: f64,
    ) -> Result<StateCheck, ContactError> {
        self.eval
            .inverse_dynamics(q, v, a)
            .map_err(|e| ContactError::Input(e.to_string()))?;
        let zmp = z0.and_then(|z0| crate::zmp::zmp_of(&self.eval.wrench[2], z0));
        let (phases, count) = self.phases(s);
        self.one_phase = count == 1;
        if count > 1 {
            let m = self.worst_loaded(q, s, true, 0.0)?;
            let ratio = self.worst_loaded(q, s, false, (-m).max(0.0))?;
            return Ok(StateCheck::new(m, Some(ratio), zmp));
        }
        self.sys
            .load(&mut self.eval, q, &self.schedule, phases[0], &self.act)?;
        if !self.base.factor(&self.sys) {
            self.fp.clear();
            return Ok(StateCheck::new(f64::NEG_INFINITY, Some(f64::INFINITY), zmp));
        }
        self.products();
        let m = self.solve_factored(true, 0.0);
        if m > f64::NEG_INFINITY && self.forces_ratio() + 1e-9 < least_ratio {
            return Ok(StateCheck::new(m, None, zmp));
        }
        let ratio = self.solve_factored(false, (-m).max(0.0));
        Ok(StateCheck::new(m, Some(ratio), zmp))
    }

    /// The support polygon of the phase the last [`Verifier::assess`] loaded, from the contact
    /// points it placed (the same as [`ZmpRegion::Support`]'s); `None` at a support switch.
    pub fn support_polygon(&self) -> Option<Result<Polygon, ContactError>> {
        self.one_phase
            .then(|| crate::zmp::support_polygon(&self.eval.points))
    }

    /// The worst torque ratio `max_l |τ_l| / τ_max,l` of the last LP's forces `f_p + N z`.
    fn forces_ratio(&self) -> f64 {
        let free = self.base.free;
        let torque = |l: usize| {
            let jn = &self.torque_nullspace[l * free..(l + 1) * free];
            self.tau_p[l] - jn.iter().zip(&self.z).map(|(a, b)| a * b).sum::<f64>()
        };
        (0..self.act.limited.len())
            .map(|l| torque(l).abs() / self.act.tau_max[l])
            .fold(0.0, f64::max)
    }

    fn worst(
        &mut self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        s: f64,
        margin: bool,
        slack: f64,
    ) -> Result<f64, ContactError> {
        self.eval
            .inverse_dynamics(q, v, a)
            .map_err(|e| ContactError::Input(e.to_string()))?;
        self.worst_loaded(q, s, margin, slack)
    }

    /// [`Verifier::worst`] after the inverse dynamics.
    fn worst_loaded(
        &mut self,
        q: &[f64],
        s: f64,
        margin: bool,
        slack: f64,
    ) -> Result<f64, ContactError> {
        let mut worst = if margin { f64::INFINITY } else { 0.0f64 };
        let (phases, count) = self.phases(s);
        for &phase in &phases[..count] {
            self.sys
                .load(&mut self.eval, q, &self.schedule, phase, &self.act)?;
            let value = self.solve(margin, slack);
            worst = if margin {
                worst.min(value)
            } else {
                worst.max(value)
            };
        }
        Ok(worst)
    }

    /// One LP in `(z, m)` (margin) or `(z, r)` (torque ratio) for the loaded phase, with the
    /// forces `f = f_p + N z` solving the base equations (`f_p` minimum-norm).
    fn solve(&mut self, margin: bool, slack: f64) -> f64 {
        if !self.base.factor(&self.sys) {
            // The contacts cannot carry an arbitrary wrench: no margin, no force.
            self.fp.clear();
            return if margin {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            };
        }
        self.products();
        self.solve_factored(margin, slack)
    }

    /// The products of the loaded, factored phase that the margin and the torque-ratio LPs
    /// share: `f_p`, `T N`, `T f_p − t`, `J_aᵀ N` and `ID_l − J_l f_p` per limited joint.
    fn products(&mut self) {
        let free = self.base.free;
        let id = &self.eval.g;
        self.base.min_norm(&id[..6], &mut self.fp);
        self.friction_nullspace.clear();
        self.friction_nullspace.resize(5 * self.sys.k * free, 0.0);
        self.sys.friction_times(
            &self.base.nullspace,
            free,
            &mut self.friction_nullspace,
            free,
        );
        self.sys.friction_values(&self.fp, &mut self.friction_p);
        let limited = self.act.limited.len();
        self.base
            .times_nullspace(&self.sys.jat, limited, &mut self.torque_nullspace);
        self.tau_p.clear();
        self.tau_p.extend(
            (self.act.limited.iter().enumerate())
                .map(|(l, &v)| id[v] - self.sys.torque_of(l, &self.fp)),
        );
    }

    /// [`Verifier::solve`] with the base equations of the loaded phase factored and
    /// [`Verifier::products`] taken.
    fn solve_factored(&mut self, margin: bool, slack: f64) -> f64 {
        let free = self.base.free;
        let n = free + 1;
        self.lp_rows(margin, slack);
        let key = (self.sys.k, margin);
        let at = match self.lps.iter().position(|(k, _)| *k == key) {
            Some(at) => at,
            None => {
                self.lps.push((key, Simplex::default()));
                self.before.push(Vec::new());
                self.lps.len() - 1
            }
        };
        self.z.clear();
        if self.kept_basis_optimal(at) {
            self.z.extend_from_slice(&self.check.w[..free]);
            return self.check.w[free];
        }
        let (lp, g, h, c) = (&mut self.lps[at].1, &self.a, &self.b, &self.cost);
        lp.load(g, h, n);
        let mut status = lp.solve_warm(c, &self.bounds);
        if status == Status::Failed {
            status = lp.solve(c, &self.bounds);
        }
        self.z.resize(free, 0.0);
        if status == Status::Optimal && self.last.len() == n && self.last != lp.basis() {
            std::mem::swap(&mut self.before[at], &mut self.last);
        }
        match status {
            Status::Optimal => {
                self.z.copy_from_slice(&lp.w[..free]);
                lp.w[free]
            }
            Status::Infeasible if margin => f64::NEG_INFINITY,
            Status::Infeasible => f64::INFINITY,
            // Numerical trouble in the simplex: the same LP on Clarabel.
            _ => {
                let m = self.b.len();
                let cost: Vec<f64> = c.iter().map(|v| -v).collect();
                let mut fallback = DenseProblem::new(n, 0, m, None);
                match fallback.solve(&cost, &self.a, &self.b) {
                    Outcome::Solved => {
                        self.z.copy_from_slice(&fallback.z[..free]);
                        fallback.z[free]
                    }
                    _ if margin => f64::NEG_INFINITY,
                    _ => f64::INFINITY,
                }
            }
        }
    }

    /// The rows `G w ≤ h` (in `a`, `b`), bounds and objective (`cost`) of the margin LP
    /// (`w = (z, m)`) or the torque-ratio LP (`w = (z, r)`, friction relaxed by `slack` times
    /// the weight) of the loaded, factored phase.
    fn lp_rows(&mut self, margin: bool, slack: f64) {
        let free = self.base.free;
        let n = free + 1;
        let (g, h) = (&mut self.a, &mut self.b);
        g.clear();
        h.clear();
        // Rows appended whole: written over a zeroed table they cost 4 % more instructions.
        for r in 0..5 * self.sys.k {
            g.extend_from_slice(&self.friction_nullspace[r * free..(r + 1) * free]);
            g.push(if margin { self.weight } else { 0.0 });
        }
        // The torque-ratio LP holds friction up to its slack; 1e-9 of the weight more keeps a
        // state exactly on the friction boundary (margin 0) from reading as infeasible.
        let slack = if margin {
            0.0
        } else {
            (slack + 1e-9) * self.weight
        };
        h.extend(self.friction_p.iter().map(|v| slack - v));
        // τ_l = ID_l − J_l f_p − J_l N z. Margin: ±τ_l ≤ (1 − m) τ_max; ratio: ±τ_l ≤ r τ_max.
        let limited = self.act.limited.len();
        for sign in [1.0, -1.0] {
            for l in 0..limited {
                let jn = &self.torque_nullspace[l * free..(l + 1) * free];
                g.extend(jn.iter().map(|t| -sign * t));
                let t = self.act.tau_max[l];
                g.push(if margin { t } else { -t });
                h.push(if margin { t } else { 0.0 } - sign * self.tau_p[l]);
            }
        }
        let weight = self.weight;
        let bound = |j: usize| {
            if j < free {
                (Z_CAP * weight, Z_CAP * weight)
            } else if margin {
                (1.0, 1e9)
            } else {
                (1e9, 0.0)
            }
        };
        push_bounds(g, h, n, bound, &mut self.bounds);
        self.cost.clear();
        self.cost.resize(n, 0.0);
        self.cost[free] = if margin { 1.0 } else { -1.0 };
    }

    /// Whether LP `at`'s last optimal basis, or the one before it (which then becomes the
    /// last: consecutive states often alternate between two), is optimal for the rows of
    /// [`Verifier::lp_rows`], checked without loading them; its vertex is in `check.w`. Else
    /// `last` keeps the last basis for the solve to file as the one before.
    fn kept_basis_optimal(&mut self, at: usize) -> bool {
        let (g, h, c, n) = (&self.a, &self.b, &self.cost, self.cost.len());
        let lp = &mut self.lps[at].1;
        if self.check.optimal(lp.basis(), g, h, n, c) {
            return true;
        }
        let before = &mut self.before[at];
        self.last.clear();
        self.last.extend_from_slice(lp.basis());
        if self.check.optimal(before, g, h, n, c) {
            lp.set_basis(before);
            std::mem::swap(before, &mut self.last);
            return true;
        }
        false
    }

    /// The feed-forward of the state `(q, v, a)` at `s`: the contact forces of the largest
    /// margin ([`Verifier::margin`]'s LP) and the joint torques they leave. At a support
    /// switch, the phase with the larger margin.
    pub fn feedforward(
        &mut self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        s: f64,
    ) -> Result<FeedForward, ContactError> {
        self.eval
            .inverse_dynamics(q, v, a)
            .map_err(|e| ContactError::Input(e.to_string()))?;
        let mut best: Option<FeedForward> = None;
        let (phases, count) = self.phases(s);
        for &phase in &phases[..count] {
            self.sys
                .load(&mut self.eval, q, &self.schedule, phase, &self.act)?;
            let margin = self.solve(true, 0.0);
            let this = self.loaded_feedforward(margin);
            if best.as_ref().is_none_or(|b| this.margin > b.margin) {
                best = Some(this);
            }
        }
        best.ok_or_else(|| ContactError::Input(format!("no contact phase at s = {s}")))
    }

    /// The forces of the last LP of the loaded phase (none if the base equations could not
    /// be factored, margin −∞), the torques they leave and the base residual.
    fn loaded_feedforward(&mut self, margin: f64) -> FeedForward {
        let nv = self.eval.model().nv();
        let cols = 3 * self.sys.k;
        if self.fp.len() == cols {
            self.base.with_nullspace(&self.fp, &self.z, &mut self.force);
        } else {
            self.force.clear();
        }
        self.force.resize(cols, 0.0);
        let (g, jc, f) = (&self.eval.g, &self.eval.jc, &self.force);
        // (J_Cᵀ f)_v: the generalised force of the contact forces on velocity index v.
        let applied = |v: usize| (0..cols).map(|c| jc[c * nv + v] * f[c]).sum::<f64>();
        let tau = (6..nv).map(|v| g[v] - applied(v)).collect();
        let residual = (0..6)
            .map(|r| (g[r] - applied(r)).powi(2))
            .sum::<f64>()
            .sqrt();
        let offsets = &self.offsets;
        let mut forces = vec![[0.0; 3]; offsets[offsets.len() - 1]];
        for (i, &(contact, point)) in self.sys.owner.iter().enumerate() {
            forces[offsets[contact] + point] = [f[3 * i], f[3 * i + 1], f[3 * i + 2]];
        }
        FeedForward {
            tau,
            forces,
            residual,
            margin,
        }
    }

    /// The zero-moment point (world `xy`) of the contact wrench at `(q, v, a)`, angular momentum
    /// included, on the floor at height `z0`; `None` if the normal force is not positive.
    pub fn zmp(
        &mut self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        z0: f64,
    ) -> Result<Option<[f64; 2]>, ContactError> {
        self.eval
            .inverse_dynamics(q, v, a)
            .map_err(|e| ContactError::Input(e.to_string()))?;
        Ok(crate::zmp::zmp_of(&self.eval.wrench[2], z0))
    }
}

/// The feed-forward of one retimed state ([`Verifier::feedforward`]).
#[derive(Clone, Debug, PartialEq)]
pub struct FeedForward {
    /// Torques of the actuated joints (velocity indices `6..nv`, in order; N·m or N).
    pub tau: Vec<f64>,
    /// The force on the robot at every contact point of the schedule (world frame, N; the
    /// contacts in the schedule's order, each one's points in order), zero at the points of
    /// inactive contacts.
    pub forces: Vec<[f64; 3]>,
    /// Norm of the base equations' residual `ID_base − J_Cuᵀ f` (base frame; N and N·m).
    pub residual: f64,
    /// The forces' contact-force margin ([`Verifier::margin`]): ≥ 0 where they meet every
    /// friction, `f_min` and torque row; negative where no force does (the LP's least violating
    /// forces are given); `−∞` where none comes within the LP's bounds (the minimum-norm
    /// solution of the base equations is given) or the contacts cannot carry the base's
    /// wrench at all (zero forces).
    pub margin: f64,
}

/// The first index of each contact's points in [`FeedForward::forces`], and the total.
fn point_offsets(schedule: &ContactSchedule) -> Vec<usize> {
    let mut offsets = vec![0];
    for c in schedule.contacts() {
        offsets.push(offsets[offsets.len() - 1] + c.points.len());
    }
    offsets
}

/// The labels of [`FeedForward::forces`]: `frame[index]` per contact point.
pub fn point_labels(schedule: &ContactSchedule) -> Vec<String> {
    schedule
        .contacts()
        .iter()
        .flat_map(|c| (0..c.points.len()).map(move |p| format!("{}[{p}]", c.frame_name)))
        .collect()
}

/// A retimed motion sampled every `dt` (from 0 to its duration, the last sample at the end),
/// with its feed-forward.
#[derive(Clone, Debug)]
pub struct FeedForwardSeries {
    /// Sample times (s) and path parameters; configurations (`nq` each), velocities and
    /// accelerations (`nv` each), sample-major.
    pub t: Vec<f64>,
    pub s: Vec<f64>,
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
    /// The feed-forward at each sample.
    pub samples: Vec<FeedForward>,
}

/// [`Verifier::feedforward`] at every `dt` of `timing` on `path`.
pub fn feedforward(
    model: Arc<Model>,
    schedule: Arc<ContactSchedule>,
    tau_max: &[f64],
    path: &dyn Path,
    timing: &Timing,
    dt: f64,
) -> Result<FeedForwardSeries, ContactError> {
    let (nq, nv) = (model.nq(), model.nv());
    if path.nq() != nq || path.nv() != nv {
        return Err(ContactError::Input(format!(
            "the path has nq = {}, nv = {}; the robot {nq} and {nv}",
            path.nq(),
            path.nv()
        )));
    }
    let mut verifier = Verifier::new(model, schedule, tau_max)?;
    let t = timing
        .sample_times(dt)
        .map_err(|e| ContactError::Input(e.to_string()))?;
    let n = t.len();
    let mut out = FeedForwardSeries {
        s: Vec::with_capacity(n),
        q: Vec::with_capacity(n * nq),
        v: Vec::with_capacity(n * nv),
        a: Vec::with_capacity(n * nv),
        samples: Vec::with_capacity(n),
        t,
    };
    let (mut q, mut qs, mut qss) = (vec![0.0; nq], vec![0.0; nv], vec![0.0; nv]);
    for &t in &out.t {
        let state = timing.state_at(t);
        path.eval(state.s, &mut q, &mut qs, &mut qss);
        let (v, a) = crate::dynamics::retimed_state(&qs, &qss, state.sd, state.sdd);
        out.samples.push(verifier.feedforward(&q, &v, &a, state.s)?);
        out.s.push(state.s);
        out.q.extend_from_slice(&q);
        out.v.extend(v);
        out.a.extend(a);
    }
    Ok(out)
}

/// The worst figures of a verified trajectory, and where (path parameter `s`).
#[derive(Clone, Debug, PartialEq)]
pub struct ContactReport {
    /// Worst contact-force margin ([`Verifier::margin`]) over all samples, and at grid points.
    pub margin: f64,
    pub margin_s: f64,
    pub grid_margin: f64,
    pub grid_margin_s: f64,
    /// Worst least torque ratio ([`Verifier::torque_ratio`], friction relaxed by each state's
    /// own margin violation).
    pub torque_ratio: f64,
    pub torque_ratio_s: f64,
    /// Worst distance (m) of the ZMP to the edge of its polygon, positive inside; NaN when
    /// not judged (a contact off the floor, no ZMP region asked for).
    pub zmp_margin: f64,
    pub zmp_margin_s: f64,
    pub grid_zmp_margin: f64,
    /// Number of states checked.
    pub samples: usize,
    /// Per sample time (grid points excluded): `[t, s, margin, torque ratio, zmp x, zmp y, zmp
    /// margin]`.
    pub series: Vec<[f64; 7]>,
}

/// States per block of [`verify_contacts`]. Each block starts its LPs cold and then warm-starts
/// them from state to state, so the report does not depend on how many threads share the
/// blocks.
const VERIFY_BLOCK: usize = 128;

/// One state's check: contact-force margin, torque ratio, ZMP (if judged) and its distance to
/// the edge of its region (positive inside).
#[derive(Clone, Copy)]
struct Assessment {
    /// The torque ratio is `None` where below the sampled states' worst.
    check: StateCheck,
    distance: f64,
}

/// A block's index and its states' checks, or the first error among them.
type Block = (usize, Result<Vec<Assessment>, ContactError>);

/// What [`verify_contacts`] checks every state against: the ZMP's region and floor (if the ZMP
/// is judged) and the path.
struct Checker<'a> {
    model: &'a Arc<Model>,
    region: &'a ZmpRegion,
    zmp_floor: Option<f64>,
    path: &'a dyn Path,
}

impl Checker<'_> {
    /// [`Verifier::assess`] of every state `(s, ṡ, s̈, _)`, in blocks of [`VERIFY_BLOCK`]
    /// shared by the threads (one per verifier, as many as there are blocks), with the ZMP's
    /// distance to its region; the first error, by the states' order.
    fn run(
        &self,
        states: &[(f64, f64, f64, bool)],
        least_ratio: f64,
        verifiers: &mut [Verifier],
    ) -> Result<Vec<Assessment>, ContactError> {
        let blocks = states.len().div_ceil(VERIFY_BLOCK);
        let next = std::sync::atomic::AtomicUsize::new(0);
        let worker = |verifier: &mut Verifier| -> Vec<Block> {
            let mut done = Vec::new();
            loop {
                let b = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if b >= blocks {
                    return done;
                }
                let block = &states[b * VERIFY_BLOCK..((b + 1) * VERIFY_BLOCK).min(states.len())];
                done.push((b, self.block(block, least_ratio, verifier)));
            }
        };
        let worker = &worker;
        let used = verifiers.len().min(blocks);
        let mut results: Vec<Block> = std::thread::scope(|scope| {
            let handles: Vec<_> = (verifiers[..used].iter_mut())
                .map(|verifier| scope.spawn(move || worker(verifier)))
                .collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().expect("a verification worker panicked"))
                .collect()
        });
        results.sort_by_key(|(b, _)| *b);
        let mut all = Vec::with_capacity(states.len());
        for (_, block) in results {
            all.extend(block?);
        }
        Ok(all)
    }

    /// One block's checks, its LPs started cold.
    fn block(
        &self,
        block: &[(f64, f64, f64, bool)],
        least_ratio: f64,
        verifier: &mut Verifier,
    ) -> Result<Vec<Assessment>, ContactError> {
        verifier.forget();
        let path = self.path;
        let mut region_eval = Evaluator::new(self.model.clone(), self.region.max_points());
        let (mut q, mut qs, mut qss) = (
            vec![0.0; path.nq()],
            vec![0.0; path.nv()],
            vec![0.0; path.nv()],
        );
        let mut bodies = Vec::new();
        let mut found = Vec::with_capacity(block.len());
        for &(s, sd, sdd, _) in block {
            path.eval(s, &mut q, &mut qs, &mut qss);
            let (v, a) = crate::dynamics::retimed_state(&qs, &qss, sd, sdd);
            let check = verifier.assess(&q, &v, &a, s, self.zmp_floor, least_ratio)?;
            let distance = if self.zmp_floor.is_none() {
                f64::NAN
            } else if let Some(p) = check.zmp {
                match (self.region, verifier.support_polygon()) {
                    // One phase's support polygon, from the contact points the verifier placed:
                    // points on one line have none, and no ZMP is strictly inside them.
                    (ZmpRegion::Support(_), Some(polygon)) => {
                        polygon.map_or(f64::NEG_INFINITY, |poly| poly.signed_distance(p))
                    }
                    _ => {
                        (self.region).signed_distance_at(p, s, &mut region_eval, &q, &mut bodies)?
                    }
                }
            } else {
                f64::NEG_INFINITY
            };
            found.push(Assessment { check, distance });
        }
        Ok(found)
    }
}

/// Checks `timing` on `path` at every `dt` and at every grid point (with the `s̈` of both
/// adjacent segments). The ZMP (on the floor at height `floor`) is judged against `zmp` if
/// given, else against the support polygon of the active contacts. The states are checked in
/// blocks of 128 on `threads` threads (0: one per core), the samples first; the report is the
/// same for any count. The torque-ratio LP of a grid point is solved only where it may exceed
/// the samples' worst ([`Verifier::assess`]).
#[allow(clippy::too_many_arguments)]
pub fn verify_contacts(
    model: Arc<Model>,
    schedule: Arc<ContactSchedule>,
    tau_max: &[f64],
    zmp: Option<&ZmpRegion>,
    floor: f64,
    path: &dyn Path,
    timing: &Timing,
    dt: f64,
    threads: usize,
) -> Result<ContactReport, ContactError> {
    let times = timing
        .sample_times(dt)
        .map_err(|e| ContactError::Input(e.to_string()))?;
    let mut states: Vec<(f64, f64, f64, bool)> = times
        .iter()
        .map(|&t| timing.state_at(t))
        .map(|p| (p.s, p.sd, p.sdd, false))
        .collect();
    let timed = states.len();
    let profile = &timing.profile;
    for (i, &s) in profile.grid.iter().enumerate() {
        let sd = timing.sd[i];
        if i > 0 {
            states.push((s, sd, profile.sdd_end(i - 1), true));
        }
        if i < profile.u.len() {
            states.push((s, sd, profile.sdd_start(i), true));
        }
    }
    // The ZMP is judged on the floor: with a contact off it, only where asked (an error).
    let judge_zmp = match zmp {
        Some(_) => schedule.require_floor("the ZMP check").map(|()| true)?,
        None => schedule.contacts().iter().all(|c| c.on_floor()),
    };
    let support = ZmpRegion::Support(schedule.clone());
    let region = zmp.unwrap_or(&support);
    let threads = match threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    }
    .clamp(1, states.len().div_ceil(VERIFY_BLOCK).max(1));
    // One verifier per thread, made here: bad limits or contacts are reported before any
    // thread starts.
    let mut verifiers = (0..threads)
        .map(|_| Verifier::new(model.clone(), schedule.clone(), tau_max))
        .collect::<Result<Vec<_>, _>>()?;
    let checker = Checker {
        model: &model,
        region,
        zmp_floor: judge_zmp.then_some(floor),
        path,
    };
    // The sampled states first, with every torque ratio (the series has them); then the grid
    // points, whose torque ratios only count where they may exceed the samples' worst.
    let mut assessed = checker.run(&states[..timed], f64::NEG_INFINITY, &mut verifiers)?;
    let least = (assessed.iter())
        .filter_map(|a| a.check.ratio)
        .fold(f64::NEG_INFINITY, f64::max);
    assessed.extend(checker.run(&states[timed..], least, &mut verifiers)?);
    let inf = f64::INFINITY;
    let mut r = ContactReport {
        margin: inf,
        margin_s: 0.0,
        grid_margin: inf,
        grid_margin_s: 0.0,
        torque_ratio: 0.0,
        torque_ratio_s: 0.0,
        zmp_margin: inf,
        zmp_margin_s: 0.0,
        grid_zmp_margin: inf,
        samples: states.len(),
        series: Vec::with_capacity(timed),
    };
    for (a, &(s, _, _, on_grid)) in assessed.iter().zip(&states) {
        let (a, distance) = (a.check, a.distance);
        if a.margin < r.margin {
            (r.margin, r.margin_s) = (a.margin, s);
        }
        if on_grid && a.margin < r.grid_margin {
            (r.grid_margin, r.grid_margin_s) = (a.margin, s);
        }
        // A ratio not solved for is below the samples' worst, which is already counted.
        let ratio = a.ratio.unwrap_or(f64::NEG_INFINITY);
        if ratio > r.torque_ratio {
            (r.torque_ratio, r.torque_ratio_s) = (ratio, s);
        }
        if distance < r.zmp_margin {
            (r.zmp_margin, r.zmp_margin_s) = (distance, s);
        }
        if on_grid {
            r.grid_zmp_margin = r.grid_zmp_margin.min(distance);
        } else {
            let p = a.zmp.unwrap_or([f64::NAN; 2]);
            let t = times[r.series.len()];
            r.series.push([t, s, a.margin, ratio, p[0], p[1], distance]);
        }
    }
    if !judge_zmp {
        (r.zmp_margin, r.grid_zmp_margin) = (f64::NAN, f64::NAN);
    }
    Ok(r)
}
