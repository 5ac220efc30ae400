//! The solver on a row table (`docs/method.md` §7): a backward pass of two-variable LPs, one
//! per stage, then a greedy forward pass of the largest `s̈`. Both [`Method`]s run these
//! passes; they differ in what the backward pass keeps.
//!
//! Both work on one of two discretisations ([`Scheme`]); `ṡ²` is `x_i` at grid point `i`.
//!
//! - Constant `s̈` on segment `i` (`u_i`), so `x_{i+1} = x_i + 2 Δ_i u_i`, with the rows of
//!   both end points holding with that `u` (`(u_i, x_i)` at `i`, `(u_i, x_{i+1})` at `i + 1`).
//!   Holding the rows at both ends keeps `s̈` from chattering and the output within the limits
//!   between grid points; families that ask for it also hold at segment midpoints. The
//!   duration is of first order in `Δ` wherever the optimal `s̈` varies along a segment: the
//!   one `s̈` must take the smaller of its two ends' bounds.
//! - Linear `s̈` on segment `i`: mean `u_i` (still `x_{i+1} = x_i + 2 Δ_i u_i`) and half-change
//!   `w_i` across it, so `s̈ = u_i ∓ w_i` at its ends and `ṡ²` is quadratic in between, below
//!   the chord by `w_i Δ_i / 2` at the middle. The rows hold at both ends with their own
//!   `s̈`, and at the middle (the families' midpoint rows, and every continuous row
//!   interpolated there from the four nearest grid points, which holds the products
//!   `a(s) s̈(s)`). Second order. A forward step is a two-variable LP in `(w, u)`; a backward
//!   step takes the larger of the constant-`s̈` stage's largest `ṡ²` and that of a two-variable
//!   LP in `(w, u)` with `ṡ²` at the next point pinned to its bound: both are controllable,
//!   and so is everything between (a stage is linear in `ṡ²`, `u` and `w` together). Where a
//!   slope would leave the rows between grid points by more than 1e-4 of their terms (a
//!   switch of `s̈` inside the segment), the segment keeps a constant `s̈`.
//!
//! Around a binding dynamic singularity a window of segments shares one `s̈`
//! ([`crate::singularity`]).
//!
//! The code: [`solve`] runs the passes once, then again with the singular windows held;
//! `constant.rs` and `linear.rs` hold each scheme's backward and forward pass, `stage.rs`
//! assembles their stages, `curve.rs` the maximum velocity curve, `blame.rs` names the row
//! that makes a problem infeasible, `switches.rs` classifies the switch points, and
//! `optimum.rs` and `interior.rs` solve for the discretisation's optimum where the greedy
//! forward pass may miss it.

mod blame;
mod constant;
mod curve;
mod interior;
mod linear;
mod optimum;
mod stage;
mod switches;

use crate::error::RetimeError;
use crate::feasible::{x_interval, X_CAP};
use crate::rows::RowTable;
use crate::stages::StageLines;
use blame::Blame;
use curve::Curve;
use linear::Between;
use stage::Stage;

/// Which solver to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Method {
    /// The backward pass keeps only the largest `ṡ²` of each stage from which the rest of the
    /// path can be passed, capped by the maximum velocity curve (each point's own largest
    /// `ṡ²`): the discrete form of integrating the least `s̈` backward from the end and from
    /// every point of the curve and taking their lower envelope. The curve is reported, and
    /// switch points are classified on it.
    #[default]
    Mvc,
    /// Reachability analysis (TOPP-RA): the backward pass keeps each stage's whole
    /// controllable interval `[lo, hi]` of `ṡ²`. The same profile as [`Method::Mvc`] (both
    /// are tested against a plain reference solver), with one more LP per stage.
    Reachability,
}

/// How `s̈` varies on a segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Scheme {
    /// Constant `s̈` on each segment, held at both ends: durations of first order in the
    /// grid step wherever the optimal `s̈` varies; rows that are linear in `s` between grid
    /// points hold between them exactly.
    #[default]
    ConstantSdd,
    /// `s̈` linear in `s` on each segment: durations of second order; rows hold at grid points
    /// and segment middles, and at the quarter points to within 1e-4 of their terms. About
    /// 4 times the solve of [`Scheme::ConstantSdd`] (3.5 times the whole call with the rows at
    /// N = 1000). After a steep top its greedy pass can stop inside the path (the stairs
    /// scene's P2 through the switches, at three support switches): there the pass is run
    /// again with `ṡ²` held under the constant scheme's optimum on each stop's approach, and
    /// kept where it then moves throughout and is faster (not an optimum of this scheme).
    LinearSdd,
}

/// What kind of point the profile touches the maximum velocity curve at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SwitchKind {
    /// The profile is tangent to a smooth part of the curve.
    Tangent,
    /// The binding row has `a → 0` there: a dynamic singularity.
    Singular,
    /// The rows jump there (e.g. a contact switch).
    Discontinuous,
}

/// A point where the optimal profile meets the maximum velocity curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwitchPoint {
    pub index: usize,
    pub s: f64,
    pub sd: f64,
    pub kind: SwitchKind,
}

/// The optimal profile on the grid.
#[derive(Clone, Debug)]
pub struct Profile {
    pub grid: Vec<f64>,
    /// `ṡ²` at each grid point.
    pub x: Vec<f64>,
    /// `s̈` at the middle of each segment (its mean over the segment).
    pub u: Vec<f64>,
    /// `ds̈/ds` on each segment (zero where `s̈` is constant).
    pub slope: Vec<f64>,
    /// The maximum velocity curve, as `ṡ²`, at each grid point.
    pub mvc: Vec<f64>,
    pub switch_points: Vec<SwitchPoint>,
    /// How many segments at the start (the end) run from (to) rest with `s̈ = 0` there and
    /// one constant `s⃛` along them (third-order profiles, `docs/method.md` §10; 0: none);
    /// their `u` and `slope` still give `s̈` at the ends of each.
    pub rest_phases: [usize; 2],
    /// Whether the greedy forward pass met a steep top (`docs/method.md` §7), where the
    /// discretisation's optimum can be faster than it: solved for with
    /// [`crate::Retimer::set_optimal`], and without it where the greedy profile stops inside
    /// the path (constant `s̈`; with a linear `s̈`, `false`: its forward pass is not checked).
    pub steep: bool,
    /// Whether the profile is that optimum, the cone program's (`docs/method.md` §7), rather
    /// than the greedy pass's (second order, constant `s̈`; `false` for a third-order one).
    pub optimum: bool,
}

impl Profile {
    /// `s̈` at the start of segment `i`.
    pub fn sdd_start(&self, i: usize) -> f64 {
        self.u[i] - 0.5 * self.slope[i] * (self.grid[i + 1] - self.grid[i])
    }

    /// `s̈` at the end of segment `i`.
    pub fn sdd_end(&self, i: usize) -> f64 {
        self.u[i] + 0.5 * self.slope[i] * (self.grid[i + 1] - self.grid[i])
    }
}

/// One solve's problem: the rows on the grid, the boundary values of `ṡ²`, the method, the
/// rows between grid points for [`Scheme::LinearSdd`] (`None`: constant `s̈`) and the grid
/// indices where the rows jump.
struct Problem<'a> {
    table: &'a RowTable,
    grid: &'a [f64],
    x_start: f64,
    x_end: f64,
    method: Method,
    between: Option<&'a Between>,
    discontinuities: &'a [usize],
    optimal: bool,
}

/// Solves for the time-optimal profile from `ṡ(start)² = x_start` to `ṡ(end)² = x_end` with
/// `scheme`; `optimal`: where a constant-`s̈` forward pass meets a steep top, the
/// discretisation's optimum by a convex program (`optimum`) instead of the greedy profile
/// (done without `optimal` too where the greedy profile stops inside the path; with a linear
/// `s̈`, there, the approach to each stop is held under the constant scheme's optimum).
///
/// Dynamic singularities: where a row's `a` changes sign and its `ṡ²` cap there binds the profile,
/// the time-optimal `s̈` grows without bound (like `|s − s*|^(k−1)`, `0 < k < 1`). There the
/// profile is solved again with `s̈` held constant on a window of half-width
/// [`crate::singularity::SINGULAR_WINDOW`] times the path length around the singular point, with
/// the rows of every grid point and midpoint inside the window held: `ṡ` stays continuous and `s̈`
/// bounded, at a small cost in duration.
pub fn solve(
    table: &RowTable,
    grid: &[f64],
    [x_start, x_end]: [f64; 2],
    method: Method,
    (scheme, optimal): (Scheme, bool),
    discontinuities: &[usize],
) -> Result<Profile, RetimeError> {
    let mut compiled = StageLines::new(table, grid);
    if !compiled.maybe_finite() {
        if let Some(e) = non_finite(table, grid) {
            return Err(e);
        }
    }
    let between = (scheme == Scheme::LinearSdd).then(|| Between::new(table, discontinuities));
    let problem = Problem {
        table,
        grid,
        x_start,
        x_end,
        method,
        between: between.as_ref(),
        discontinuities,
        optimal: optimal && scheme == Scheme::ConstantSdd,
    };
    let all: Vec<usize> = (0..grid.len()).collect();
    let first = solve_on_nodes(&problem, &mut compiled, &all)?;
    let windows = crate::singularity::active_windows(
        table,
        &compiled,
        grid,
        &first.x,
        &first.u,
        discontinuities,
    );
    if windows.is_empty() {
        return Ok(first);
    }
    let nodes: Vec<usize> = all
        .into_iter()
        .filter(|&i| !windows.iter().any(|&(a, b)| a < i && i < b))
        .collect();
    // The windows hold one s̈ over each; where that leaves no motion through them (a grid far
    // coarser than the windows, whose merged windows covered a path: at rest everywhere on 5
    // segments of a test spline), or no profile at all, the first profile stands: it meets
    // every row on the grid.
    let mut profile = match solve_on_nodes(&problem, &mut compiled, &nodes) {
        Ok(p) if !stops_where(&p.x, &first.x) => p,
        _ => return Ok(first),
    };
    for &(a, b) in &windows {
        let at = grid
            .partition_point(|&g| g < 0.5 * (grid[a] + grid[b]))
            .clamp(a, b);
        profile
            .switch_points
            .retain(|p| p.index <= a || p.index >= b);
        profile.switch_points.push(SwitchPoint {
            index: at,
            s: grid[at],
            sd: profile.x[at].sqrt(),
            kind: SwitchKind::Singular,
        });
    }
    profile.switch_points.sort_by_key(|p| p.index);
    Ok(profile)
}

/// The grid points strictly inside the path where the profile `x` (`ṡ²` on the grid) stops:
/// within 1e-12 of its largest value, ascending.
pub(crate) fn stops_inside(x: &[f64]) -> impl Iterator<Item = usize> + '_ {
    let top = x.iter().copied().fold(0.0, f64::max);
    (1..x.len().saturating_sub(1)).filter(move |&i| x[i] <= 1e-12 * top)
}

/// Whether `x` stops at a point inside the path where `moving` does not.
fn stops_where(x: &[f64], moving: &[f64]) -> bool {
    let stopped: Vec<usize> = stops_inside(moving).collect();
    stops_inside(x).any(|i| stopped.binary_search(&i).is_err())
}

/// The first row of `table` with an entry that is not finite, as an error: on the grid first,
/// then at the segment middles.
fn non_finite(table: &RowTable, grid: &[f64]) -> Option<RetimeError> {
    let error = |s: f64, index: usize, constraint: &str| RetimeError::Infeasible {
        s,
        index,
        constraint: constraint.to_string(),
        detail: ": its row is not finite".into(),
    };
    if let Some((i, k)) = table.first_non_finite() {
        return Some(error(grid[i], i, table.label(k)));
    }
    let (i, k) = table.first_non_finite_mid()?;
    Some(error(0.5 * (grid[i] + grid[i + 1]), i, table.mid_label(k)))
}

/// The controllable sets of the backward pass: at each node, `lo[i] ≤ ṡ² ≤ hi[i]` from which
/// the end can still be reached (for the curve method `lo` is 0 inside the path).
struct Controllable {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Controllable {
    /// Only `ṡ(end)² = x_end` at the end point `n` so far.
    fn ending_at(n: usize, x_end: f64) -> Controllable {
        let (mut lo, mut hi) = (vec![0.0; n + 1], vec![0.0; n + 1]);
        (lo[n], hi[n]) = (x_end, x_end);
        Controllable { lo, hi }
    }
}

/// The forward pass's profile: `ṡ²` at the grid points, and on each segment the mean of `s̈`
/// and its slope.
struct Forward {
    x: Vec<f64>,
    u: Vec<f64>,
    slope: Vec<f64>,
    /// Whether a stage has a steep top at the profile (`optimum::steep`), where the greedy
    /// pass may not be the optimum.
    steep: bool,
    /// Whether the profile is the cone program's (`optimum::optimal`).
    optimum: bool,
}

impl Forward {
    /// At `ṡ(start)² = x_start` (within round-off of the start's controllable set).
    fn starting_at(sets: &Controllable, x_start: f64) -> Forward {
        let n = sets.hi.len() - 1;
        let mut x = vec![0.0; n + 1];
        x[0] = x_start.clamp(sets.lo[0], sets.hi[0]);
        Forward {
            x,
            u: vec![0.0; n],
            slope: vec![0.0; n],
            steep: false,
            optimum: false,
        }
    }

    /// The duration with each segment's `s̈` as recorded (linear in `s` where it has a slope;
    /// the chord time of `optimum::duration` is exact only for a constant one); infinite at
    /// rest on a whole segment.
    fn duration(&self, grid: &[f64]) -> f64 {
        let sd = |i: usize| self.x[i].max(0.0).sqrt();
        let segment = |i: usize| {
            let delta = grid[i + 1] - grid[i];
            let start = self.u[i] - 0.5 * self.slope[i] * delta;
            if sd(i) + sd(i + 1) > 0.0 {
                crate::trajectory::time_to(sd(i), start, self.slope[i], delta, sd(i + 1))
            } else {
                f64::INFINITY
            }
        };
        (0..grid.len() - 1).map(segment).sum()
    }

    /// One step from node `i` to node `next` with mean `s̈` `u` and slope `slope`, to
    /// `ṡ² = x_next`: across a window (several segments, one `s̈`) `ṡ²` is linear in `s`.
    fn record(&mut self, grid: &[f64], i: usize, next: usize, u: f64, slope: f64, x_next: f64) {
        self.x[next] = x_next;
        self.slope[i] = slope;
        for k in i..next {
            self.u[k] = u;
            if k > i {
                self.x[k] = self.x[i] + 2.0 * u * (grid[k] - grid[i]);
            }
        }
    }
}

/// The passes on a subset of the grid points (`nodes`, ascending, from 0 to N): between two
/// nodes more than one segment apart `s̈` is one constant. An infeasible problem is reported
/// at the first point whose own rows fail, if one does, and otherwise where it fails.
fn solve_on_nodes(
    p: &Problem,
    compiled: &mut StageLines,
    nodes: &[usize],
) -> Result<Profile, RetimeError> {
    let n = p.grid.len() - 1;
    let blame = Blame {
        table: p.table,
        grid: p.grid,
        nodes,
    };
    let mut stage = Stage::new(p.table, p.grid, compiled, nodes);
    let result = passes(p, &mut stage, &blame);
    result.map_err(|e| match e {
        RetimeError::Infeasible { .. } => match curve::first_failing(stage.compiled, n) {
            Some((i, failing)) => blame.point(i, failing),
            None => e,
        },
        e => e,
    })
}

/// The end point's check, the backward pass, the curve, the start's check and the forward
/// pass of `p`'s scheme; then the switch points.
fn passes(p: &Problem, stage: &mut Stage, blame: &Blame) -> Result<Profile, RetimeError> {
    let n = p.grid.len() - 1;
    let mut curve = Curve::new(n + 1);
    // The end point's own interval of ṡ² must hold ṡ(end)².
    let (least_end, top_end) =
        x_interval(&stage.compiled.point(n), 0.0, f64::INFINITY).map_err(|e| blame.point(n, e))?;
    curve.note(n, top_end);
    if !fits(p.x_end, least_end, top_end) {
        let (x, lo, hi) = (p.x_end, least_end, top_end);
        let why = format!(
            ": ṡ(end) = {} is outside [{}, {}]",
            x.sqrt(),
            lo.sqrt(),
            hi.sqrt()
        );
        return Err(blame.boundary(n, why));
    }
    let (profile, mvc) = match p.between {
        None => {
            let backward = constant::backward(p, stage, &mut curve, blame)?;
            let mvc = complete(curve, stage, blame)?;
            check_start(p.x_start, &backward.sets, blame)?;
            let mut forward = constant::forward(stage, &backward, p.x_start, blame)?;
            // After a steep top the greedy profile can brake to rest inside the path where
            // the optimum keeps moving (the stairs scene's P2 at six points): the optimum is
            // solved for there even when not asked for, and where its program fails the
            // greedy profile stands.
            let stops = || stops_inside(&forward.x).next().is_some();
            if forward.steep && (p.optimal || stops()) {
                let sets = &backward.sets;
                match optimum::optimal(stage, sets, &forward, p.x_start, p.x_end, blame) {
                    Ok(optimal) => {
                        // Where the greedy profile is the optimum all the same, it is kept.
                        let time = |f: &Forward| optimum::duration(p.grid, blame.nodes, &f.x);
                        if time(&optimal) < time(&forward) {
                            forward = Forward {
                                steep: true,
                                optimum: true,
                                ..optimal
                            };
                        }
                    }
                    Err((s, detail)) if p.optimal => {
                        return Err(RetimeError::Solver { s, detail });
                    }
                    Err(_) => {}
                }
            }
            (forward, mvc)
        }
        Some(between) => {
            let backward = linear::backward(p, between, stage, &mut curve, blame)?;
            let mvc = complete(curve, stage, blame)?;
            check_start(p.x_start, backward.sets(), blame)?;
            let mut forward = linear::forward(between, stage, &backward, p.x_start, blame)?;
            // Where the greedy profile stops inside the path (after a steep top, as with a
            // constant s̈: the stairs scene's P2 at three support switches), its approach to
            // each stop is held under the constant scheme's optimum.
            if stops_inside(&forward.x).next().is_some() {
                let moving = linear::under_optimum(p, between, stage, &backward, &forward, blame);
                if let Some(moving) = moving {
                    if moving.duration(p.grid) < forward.duration(p.grid) {
                        forward = moving;
                    }
                }
            }
            (forward, mvc)
        }
    };
    if let Some(i) = profile.x.iter().position(|&v| v >= X_CAP * (1.0 - 1e-9)) {
        return Err(RetimeError::Unbounded {
            s: p.grid[i],
            index: i,
        });
    }
    let switch_points = switches::classify(
        p.table,
        stage.compiled,
        p.grid,
        &profile.x,
        &mvc,
        p.discontinuities,
    );
    Ok(Profile {
        grid: p.grid.to_vec(),
        x: profile.x,
        u: profile.u,
        slope: profile.slope,
        mvc,
        switch_points,
        rest_phases: [0; 2],
        steep: profile.steep,
        optimum: profile.optimum,
    })
}

/// The curve at every point.
fn complete(curve: Curve, stage: &Stage, blame: &Blame) -> Result<Vec<f64>, RetimeError> {
    curve
        .complete(stage.compiled)
        .map_err(|(i, e)| blame.point(i, e))
}

/// Within round-off (1e-9 relative) of `[lo, hi]`.
fn fits(x: f64, lo: f64, hi: f64) -> bool {
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1e-12);
    (x >= lo || close(x, lo)) && (x <= hi || close(x, hi))
}

/// `ṡ(start)²` must be in the start's controllable set.
fn check_start(x_start: f64, sets: &Controllable, blame: &Blame) -> Result<(), RetimeError> {
    let (lo, hi) = (sets.lo[0], sets.hi[0]);
    if fits(x_start, lo, hi) {
        return Ok(());
    }
    let why = format!(
        ": ṡ(start) = {} is outside the reachable [{}, {}]",
        x_start.sqrt(),
        lo.sqrt(),
        hi.sqrt()
    );
    Err(blame.boundary(0, why))
}

/// What the solver's unit tests share.
#[cfg(test)]
pub(crate) mod testing {
    /// SplitMix64, uniform in `[lo, hi)`.
    pub fn uniform(state: &mut u64, lo: f64, hi: f64) -> f64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        lo + (hi - lo) * ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}
