//! Third-order retiming: joint jerk limits and a limit on `s⃛` (`docs/method.md` §10).
//!
//! `s̈` is continuous and linear in `s` on each segment: the unknowns are `x_i = ṡ²` and
//! `b_i = s̈` at every grid point, with `x_{i+1} = x_i + Δ_i (b_i + b_{i+1})`, and
//! `s⃛ = k_i ṡ` on segment `i` with `k_i = (b_{i+1} − b_i) / Δ_i`. Every second-order row holds
//! at every grid point with its `(b_i, x_i)`, and the midpoint rows at each segment's middle.
//! A joint's jerk `q⃛ = ṡ (q_s k + 3 q_ss s̈ + q_sss ṡ²)` is held at both ends of every
//! segment with that segment's `k`; it is largest at one of them wherever `q_s`, `q_ss` and
//! `q_sss` change little along a segment.
//!
//! From rest (`ṡ = 0`, `s̈ = 0`) `s̈` cannot be linear in `s`: the motion would never start.
//! The first `K` segments are a *rest phase* run at one constant `s⃛ = c`, where
//! `σ = s − s_0 = c t³ / 6`, so `ṡ² ∝ σ^{4/3}` and `s̈ ∝ σ^{1/3}`: every point of the phase is
//! the phase's last point scaled, `x = r^{4/3} x_K`, `b = r^{1/3} b_K` (`r = σ / σ_K`), with
//! `x_K = 3/2 σ_K b_K` and `c = b_K ṡ_K / (3 σ_K)`. The end is its mirror. `K` is chosen along
//! the sequence below: the stretch after the phase over which the jerk binds joins it, and the
//! phase gives back a segment where another row caps its `c`.
//!
//! `|g| ṡ ≤ J` is not convex in `(x, b)`; `|g| ≤ J / √x` is, on its left side, and the right
//! side is convex in `x`, so its tangent at any `x̄ > 0`, `J (3 x̄ − x) / (2 x̄^{3/2})`, lies
//! below it: the rows `±g ≤ J (3 x̄ − x) / (2 x̄^{3/2})` are linear and every profile that
//! meets them meets the jerk limit. A sequence of these LPs, each linearised at the previous
//! one's `x` (the first at the second-order optimum), only gains while the phases stay: the
//! previous profile meets the next LP's rows, so its objective cannot be worse. The objective
//! is `Σ w_i x_i` with the trapezoid weights of the grid.

mod band;
mod chain;

use crate::error::RetimeError;
use crate::feasible::X_CAP;
use crate::path::SampledPath;
use crate::rows::{PointRows, RowTable};
use crate::solve::Profile;
use crate::trajectory::Timing;
use chain::{ChainFailure, ChainLp, ChainRow, Workspace};
use std::cell::RefCell;

/// The jerk limits of a retiming: per joint (`q⃛`, same units as `q` per s³) and on `s⃛`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JerkLimits {
    pub joint: Option<Vec<f64>>,
    pub path: Option<f64>,
}

impl JerkLimits {
    pub fn is_set(&self) -> bool {
        self.joint.is_some() || self.path.is_some()
    }
}

/// LPs in the sequence, at most; it stops earlier once the phases stay and the duration
/// gains less than [`GAIN`] relative.
const MAX_LPS: usize = 10;
const GAIN: f64 = 1e-3;
/// Golden-section steps of the search between two profiles.
const SEARCH_STEPS: usize = 16;
/// The first LP's grid: every this many points.
const STRIDE: usize = 4;
/// `x̄` below this fraction of the largest is taken as this (the rows near rest).
const FLOOR: f64 = 1e-10;
/// The relative tolerance of the first LP, and of the others. On the rows near the
/// second-order optimum the first LP's solution at 1e-3 lay elsewhere than on all rows, and the
/// first fine LP, on the rows near it, left three times as many out.
const COARSE: f64 = 1e-5;
const FINE: f64 = 1e-9;
/// The relative tolerance of the sequence's fine LPs: their solutions serve as points of
/// linearisation and measure the gain; the LP whose profile is the result is solved again to
/// [`FINE`] (or [`ROUGH`]) from its solution. A warm LP met 1e-6 in 3-5 iterations and 1e-9 in
/// 7-9.
const STEP: f64 = 1e-6;
/// From and to rest, the LP whose profile is the result is solved to `ROUGH` instead, and its
/// solution scaled towards rest by at least `1 − SHRINK` so that it meets every row exactly.
const ROUGH: f64 = 1e-8;
const SHRINK: f64 = 1e-4;
/// A row is left out of a fine LP where its slack at the previous profile exceeds this
/// fraction of the largest of `|h|` and `|g| |z|`, and out of the first LP where it exceeds
/// [`NEAR_COARSE`] at the second-order optimum; every row is checked at the solution.
const NEAR: f64 = 0.05;
const NEAR_COARSE: f64 = 0.2;
/// A jerk binds where it is within this fraction of its limit.
const BINDS: f64 = 1e-3;
/// The least `x̄` of the first fine LP, relative to the second-order optimum's `ṡ²` there.
const FIRST_FLOOR: f64 = 0.01;

/// Path data the jerk rows read on every segment: `q_sss` at its start, its end and its middle,
/// each taken from inside the segment (row-major, `nv` per segment).
pub struct ThirdDerivatives {
    pub start: Vec<f64>,
    pub end: Vec<f64>,
    pub middle: Vec<f64>,
}

/// Places strictly inside grid segments with rows of their own, ascending in `s`: where the
/// path's `q_sss` jumps (a spline's knots off the grid: the rows kink there, and their extremes
/// between grid points can be there), and where an earlier solve's result exceeded a limit.
/// At `points[j]`, the second-order rows `rows.at(j)` of the families that evaluate any point
/// (joint velocities, accelerations and torques, windows) and the jerk rows.
pub struct Inside {
    pub points: Vec<InsidePoint>,
    pub rows: PointRows,
}

/// A place strictly inside grid segment `segment`: `q_s` and `q_ss` at `s`, and `q_sss` from
/// below and from above (`nv` each; they differ only where it jumps).
pub struct InsidePoint {
    pub segment: usize,
    pub s: f64,
    pub qs: Vec<f64>,
    pub qss: Vec<f64>,
    pub below: Vec<f64>,
    pub above: Vec<f64>,
}

/// The parts `g` of a jerk row in a start phase, at `r = σ / σ_K` of the phase's length
/// `sigma`, in the unknowns of its last point: `q⃛ = ṡ_K g` with `ṡ s̈ = r ṡ_K b_K`,
/// `ṡ³ = r² ṡ_K x_K` and `s⃛ = b_K ṡ_K / (3 σ_K)` (`docs/method.md` §10), for a DoF's
/// `(q_s, 3 q_ss, q_sss)` or the path's `(1, 0, 0)`.
fn start_phase(r: f64, sigma: f64) -> impl Fn(f64, f64, f64) -> [f64; 4] {
    move |dk, db, dx| [0.0, 0.0, r * r * dx, dk / (3.0 * sigma) + r * db]
}

/// [`start_phase`]'s mirror for the end phase, in the unknowns of its first point (`r` of
/// its length from the end).
fn end_phase(r: f64, sigma: f64) -> impl Fn(f64, f64, f64) -> [f64; 4] {
    move |dk, db, dx| [r * r * dx, -dk / (3.0 * sigma) + r * db, 0.0, 0.0]
}

/// `ṡ²` and `s̈` at `θ` of a segment of linear `s̈` and length `delta`, in its unknowns
/// `(x_i, b_i, x_{i+1}, b_{i+1})`: `x_i + θ Δ ((2 − θ) b_i + θ b_{i+1})` and
/// `(1 − θ) b_i + θ b_{i+1}`.
fn at_theta(theta: f64, delta: f64) -> ([f64; 4], [f64; 4]) {
    let speed = [
        1.0,
        delta * theta * (2.0 - theta),
        0.0,
        delta * theta * theta,
    ];
    (speed, [0.0, 1.0 - theta, 0.0, theta])
}

/// [`at_theta`]'s `ṡ²`, and the parts `g` of a jerk row there,
/// `q_s k + 3 q_ss s̈ + q_sss ṡ²` with `k = (b_{i+1} − b_i) / Δ`.
fn inside(theta: f64, delta: f64) -> ([f64; 4], impl Fn(f64, f64, f64) -> [f64; 4]) {
    let slope = [0.0, -1.0 / delta, 0.0, 1.0 / delta];
    let (speed, sdd) = at_theta(theta, delta);
    let parts = move |dk: f64, db: f64, dx: f64| {
        std::array::from_fn(|c| dk * slope[c] + db * sdd[c] + dx * speed[c])
    };
    (speed, parts)
}

/// `(q_s, q_ss, q_sss)` at one place, `nv` each.
type PathData<'a> = (&'a [f64], &'a [f64], &'a [f64]);

/// What the jerk rows read.
struct Jerk<'a> {
    path: &'a SampledPath,
    middles: &'a SampledPath,
    third: Option<&'a ThirdDerivatives>,
    inside: &'a Inside,
    limits: &'a JerkLimits,
}

/// Solves for the fastest jerk-limited profile: `s̈ = 0` at both ends, `ṡ² = x_start` and
/// `x_end` there. `second` is the second-order optimum on the same rows, the first point of
/// linearisation. `path` and `middles` hold `q_s`, `q_ss` at the grid points and the segments'
/// middles.
#[allow(clippy::too_many_arguments)]
pub fn solve(
    table: &RowTable,
    grid: &[f64],
    path: &SampledPath,
    middles: &SampledPath,
    third: Option<&ThirdDerivatives>,
    inside: &Inside,
    limits: &JerkLimits,
    x_start: f64,
    x_end: f64,
    second: &Profile,
) -> Result<Timing, RetimeError> {
    let n = grid.len() - 1;
    if n < 3 {
        return Err(RetimeError::Input(
            "jerk limits need a grid of at least 3 segments".into(),
        ));
    }
    for (p, x) in [(0, x_start), (n, x_end)] {
        ends_at_rest_acceleration(table, grid, p, x)?;
    }
    let jerk = Jerk {
        path,
        middles,
        third,
        inside,
        limits,
    };
    let rest = [x_start == 0.0, x_end == 0.0];
    let one = Phases {
        start: rest[0] as usize,
        end: rest[1] as usize,
    };
    // The first LP, on every STRIDE-th grid point, gives the first fine LP its point of
    // linearisation and the rows near its optimum; coarse, as it is not a result.
    let stride = if n >= 16 * STRIDE { STRIDE } else { 1 };
    let mut kept = Kept::take();
    let Kept { buffers, lp } = &mut kept;
    let coarse = Layout::new(grid, stride, one);
    let coarse_x: Vec<f64> = coarse.nodes.iter().map(|&p| second.x[p]).collect();
    // An LP of `layout` linearised at `x_bar`, set into `lp`.
    let set = |layout: &Layout, x_bar: &[f64], rows: &mut Vec<ChainRow>, lp: &mut ChainLp| {
        layout.lp(table, &jerk, (x_start, x_end), x_bar, rows, lp)
    };
    set(&coarse, &coarse_x, &mut buffers.rows, lp);
    let mut z0 = vec![0.0; 2 * coarse.s.len()];
    for (i, x) in coarse_x.iter().enumerate() {
        z0[2 * i] = 0.5 * x;
    }
    // On the rows near the second-order optimum (jerk rows it breaks included), else on all.
    let sdd: Vec<f64> = coarse
        .nodes
        .iter()
        .map(|&p| match p {
            p if p < n => second.sdd_start(p),
            _ => second.sdd_end(n - 1),
        })
        .collect();
    let near = Near {
        at: &coarse.unknowns(&coarse_x, &sdd),
        within: NEAR_COARSE,
        whole: [0, 0],
    };
    // Should the method not converge, the LP linearised at lower profiles, down to 3 % of the
    // second-order one (as a fine LP's last resort below): the tangents at the second-order
    // optimum can leave too little jerk to reach a window's `ṡ`, or to move at all where the
    // jerk limit keeps the motion far slower (kino4's P2 with windows at `|q⃛| ≤ 300` needed
    // a quarter of it, at 100 a tenth, at 20 3 %).
    let mut solved = solve_near(lp, near, z0.clone(), COARSE, buffers)
        .or_else(|_| lp.solve(z0.clone(), None, COARSE, &mut buffers.chain));
    for scale in [0.5, 0.25, 0.1, 0.03] {
        if solved.is_ok() {
            break;
        }
        let lower: Vec<f64> = coarse_x.iter().map(|x| scale * x).collect();
        set(&coarse, &lower, &mut buffers.rows, lp);
        let start: Vec<f64> = z0.iter().map(|v| scale * v).collect();
        solved = solved.or_else(|_| lp.solve(start, None, COARSE, &mut buffers.chain));
    }
    let z = solved.map_err(|e| failure(e, grid))?;
    buffers.duals = None; // of other rows
    let (x, b) = coarse.expand(&z);
    // A coarse phase of K segments holds about (K − 1) stride fine ones, at least one.
    let coarse_phases = coarse.next_phases(&jerk, &x, &b, rest);
    let fine = |k: usize| if k > 1 { (k - 1) * stride } else { k };
    let mut phases = Phases {
        start: fine(coarse_phases.start),
        end: fine(coarse_phases.end),
    };
    let (mut x_bar, b) = coarse.refine(&x, &b, grid);
    let mut previous = Layout::new(grid, 1, phases).unknowns(&x_bar, &b);
    // The first fine LP is linearised at the coarse profile, but nowhere below FIRST_FLOOR of
    // the second-order one times the largest ratio of the two (at most 1): linearised at that
    // optimum, the coarse LP can nearly stop where the optimum is fast (its objective, the
    // duration's gradient, weighs such points little), and from a near stop the sequence's LPs,
    // whose rows hold x ≤ 3 x̄, only triple x per LP (kino4's stairs, P2 through the switches,
    // |q⃛| ≤ 1000: x = 7.7e-5 at a coarse point where the optimum has 5.4e3, then 19 000 s and
    // 242 s after ten LPs; 8.16 s with the floor). The ratio keeps the floor below a profile
    // that is slow all along (|s⃛| ≤ 1e-6 on a test spline, 60 times slower than second order:
    // a floor of a hundredth of the second-order profile took it from 318.4 s to 322.3 s).
    let level = largest_ratio(&x_bar, &second.x);
    for (x, x2) in x_bar.iter_mut().zip(&second.x) {
        *x = x.max(FIRST_FLOOR * level * x2);
    }
    // Near the ends the coarse profile is a poor guide to the fine one: every row there stays
    // in the first fine LP, over the coarse phase and one coarse segment more; and where a
    // phase changes, over the longer phase and one segment more, in the next.
    let changed = |from: usize, to: usize, margin: usize| {
        if from != to {
            from.max(to) + margin
        } else {
            0
        }
    };
    let mut whole = [
        changed(stride * one.start, phases.start, stride),
        changed(stride * one.end, phases.end, stride),
    ];
    let mut last = f64::INFINITY;
    // The shortest profile so far, with the LP it came from: its phases, its point of
    // linearisation and its solution (at STEP).
    let mut best: Option<(Timing, Phases, Vec<f64>, Vec<f64>)> = None;
    // Whether the best profile is the last LP's, solved on the rows `buffers.near` still holds.
    let mut best_is_last_near = false;
    // The profile the last LP ended at, feasible for the next LP while the phases stay.
    let mut at: Option<(Vec<f64>, Vec<f64>)> = None;
    for _ in 1..MAX_LPS {
        let layout = Layout::new(grid, 1, phases);
        set(&layout, &x_bar, &mut buffers.rows, lp);
        // Should the method not converge from near the last profile: all rows from it, then
        // from half the second-order profile; then the LP linearised at half the second-order
        // profile (near a profile that almost stops, the rows `x ≤ 3 x̄` and the jerk rows
        // are nearly parallel and the method's dual residual diverges: kino4's P2 with
        // windows). Should that fail too, the shortest profile so far stands (each meets
        // every limit).
        let cold = || {
            let mut z0 = vec![0.0; 2 * grid.len()];
            for (i, x) in second.x.iter().enumerate() {
                z0[2 * i] = 0.5 * x;
            }
            z0
        };
        let near = Near {
            at: &previous,
            within: NEAR,
            whole,
        };
        // Cold: just inside, the previous profile scaled towards rest, which meets every row.
        let inside = previous.iter().map(|v| 0.9 * v).collect();
        best_is_last_near = false;
        let near_solved = solve_near(lp, near, inside, STEP, buffers);
        let from_near = near_solved.is_ok();
        let solved = near_solved
            .or_else(|_| lp.solve(previous.clone(), None, STEP, &mut buffers.chain))
            .or_else(|_| lp.solve(cold(), None, STEP, &mut buffers.chain));
        let (z, linearised_at) = match solved {
            Ok(z) => (z, x_bar.clone()),
            Err(e) => {
                let half: Vec<f64> = second.x.iter().map(|x| 0.5 * x).collect();
                set(&layout, &half, &mut buffers.rows, lp);
                match lp.solve(cold(), None, STEP, &mut buffers.chain) {
                    Ok(z) => {
                        // Other rows: the last profile need not meet them, nor the way to it.
                        at = None;
                        (z, half)
                    }
                    Err(_) if best.is_some() => break,
                    Err(_) => return Err(failure(e, grid)),
                }
            }
        };
        let (x, b) = layout.expand(&z);
        // The LP minimises the duration's first-order model; the duration itself is convex
        // along the way from the last profile to the LP's, which all meet the LP's rows: the
        // best point on it. A profile that cannot be timed (ṡ reaching zero between the rows)
        // ends the sequence like an LP that failed.
        let timed = match at.take() {
            Some((x0, b0)) => shortest_between(grid, second, phases, (&x0, &b0), (&x, &b)),
            None => {
                Timing::new(profile(grid, x.clone(), &b, second, phases)).map(|t| (x, b, t, true))
            }
        };
        let (x, b, timing, timing_is_lps) = match timed {
            Ok(timed) => timed,
            Err(_) if best.is_some() => break,
            Err(RetimeError::Infeasible { s, detail, .. }) => {
                return Err(RetimeError::Solver {
                    s: Some(s),
                    detail: format!("the jerk-limited LP's profile cannot be timed{detail}"),
                })
            }
            Err(e) => return Err(e),
        };
        let t = timing.duration();
        let next = layout.next_phases(&jerk, &x, &b, rest);
        let gained = t < last * (1.0 - GAIN);
        if best.as_ref().is_none_or(|(tb, ..)| t < tb.duration()) {
            // The timing of the LP's own solution (not of a point between it and the last
            // one): only then is the profile the LP's, which the end solves again.
            best_is_last_near = from_near && timing_is_lps;
            best = Some((timing, phases, linearised_at, z));
        }
        last = t;
        if !gained && next == phases {
            break;
        }
        if next != phases {
            buffers.duals = None; // other rows
        }
        previous = Layout::new(grid, 1, next).unknowns(&x, &b);
        whole = [
            changed(phases.start, next.start, 1),
            changed(phases.end, next.end, 1),
        ];
        if next == phases {
            at = Some((x.clone(), b));
        }
        phases = next;
        x_bar = x;
    }
    let (timing, phases, x_bar, z) = best.expect("one fine LP was solved");
    let layout = Layout::new(grid, 1, phases);
    let timed = |z: Vec<f64>| {
        let (x, b) = layout.expand(&z);
        Timing::new(profile(grid, x, &b, second, phases)).ok()
    };
    // The best profile's LP solved again, to ROUGH from and to rest (no unknown held at other
    // than zero) and to FINE otherwise. From and to rest the solution is then scaled towards
    // rest by the least that makes every row hold exactly (`ChainLp::towards_zero`; the jerk
    // rows are linear too): the duration grows by half that, at most SHRINK / 2 (1e-11 at
    // most on the test splines).
    let at_rest = lp.fixed_are_zero();
    let tolerance = if at_rest { ROUGH } else { FINE };
    let finish = |lp: &ChainLp, z: Vec<f64>, marks: &mut Vec<bool>| {
        let z = if at_rest {
            let alpha = lp.towards_zero(&z).filter(|alpha| *alpha >= 1.0 - SHRINK)?;
            z.iter().map(|v| alpha * v).collect()
        } else {
            z
        };
        marks.clear();
        marks.resize(lp.len(), false);
        (lp.mark_below(&z, -FINE, marks) == 0)
            .then(|| timed(z))
            .flatten()
    };
    // Where it is the last LP's own solution: on the same rows from the method's last iterate
    // (a few iterations), if the other rows hold there.
    if best_is_last_near {
        if let Some(Ok(z)) = buffers
            .near
            .resume(z.clone(), tolerance, &mut buffers.chain)
        {
            if let Some(timing) = finish(lp, z, &mut buffers.keep) {
                return Ok(timing);
            }
        }
    }
    // Otherwise the LP set again, from its solution; should that fail, the profile at STEP
    // stands.
    set(&layout, &x_bar, &mut buffers.rows, lp);
    let near = Near {
        at: &z,
        within: NEAR,
        whole: [0, 0],
    };
    let polished = solve_near(lp, near, z.clone(), tolerance, buffers).ok();
    let polished = polished.and_then(|z| finish(lp, z, &mut buffers.keep));
    Ok(polished.unwrap_or(timing))
}

/// The profile of least duration on the segment from `from` to `to` (both `(x, b)` meeting the
/// same convex rows), by golden-section search, with its timing and whether it is `to`.
fn shortest_between(
    grid: &[f64],
    second: &Profile,
    phases: Phases,
    from: (&[f64], &[f64]),
    to: (&[f64], &[f64]),
) -> Result<(Vec<f64>, Vec<f64>, Timing, bool), RetimeError> {
    let at = |alpha: f64| {
        let mix = |a: &[f64], b: &[f64]| -> Vec<f64> {
            a.iter().zip(b).map(|(a, b)| a + alpha * (b - a)).collect()
        };
        let (x, b) = (mix(from.0, to.0), mix(from.1, to.1));
        let duration = Timing::new(profile(grid, x.clone(), &b, second, phases))
            .map_or(f64::INFINITY, |t| t.duration());
        (duration, x, b)
    };
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    // The duration is convex along the way: where it still falls over the search's resolution
    // at the end, the search would end at `to` (as on every search of the test splines).
    let (end, x, b) = at(1.0);
    if end.is_finite() && at(1.0 - ratio.powi(SEARCH_STEPS as i32)).0 >= end {
        let timing = Timing::new(profile(grid, x.clone(), &b, second, phases))?;
        return Ok((x, b, timing, true));
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    let (mut p, mut q) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
    let (mut tp, mut tq) = (at(p).0, at(q).0);
    for _ in 0..SEARCH_STEPS {
        if tp <= tq {
            hi = q;
            (q, tq) = (p, tp);
            p = hi - ratio * (hi - lo);
            tp = at(p).0;
        } else {
            lo = p;
            (p, tp) = (q, tq);
            q = lo + ratio * (hi - lo);
            tq = at(q).0;
        }
    }
    // The ends too: the search brackets an interior minimum.
    let candidates = [0.0, 0.5 * (lo + hi), 1.0];
    let (duration, x, b, alpha) = candidates
        .iter()
        .map(|&alpha| {
            let (duration, x, b) = at(alpha);
            (duration, x, b, alpha)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .expect("three candidates");
    if !duration.is_finite() {
        return Err(RetimeError::Input(
            "the jerk-limited profile could not be timed".into(),
        ));
    }
    let timing = Timing::new(profile(grid, x.clone(), &b, second, phases))?;
    Ok((x, b, timing, alpha == 1.0))
}

thread_local! {
    /// The buffers and the LP of the last sequence on this thread, for the next one.
    static KEPT: RefCell<Option<(Buffers, ChainLp)>> = const { RefCell::new(None) };
}

/// Rows (at most) of the buffers kept for the next sequence: N ≈ 6000 at 7 DoF, about 40 MB.
const KEPT_ROWS: usize = 400_000;

/// A sequence's buffers and LP, from the last sequence on the thread ([`KEPT`]) and back to it
/// when dropped: allocated afresh by every call, their page faults cost a sixth of it. Kept
/// whole rather than as `crate::spare` buffers: their twenty-odd vectors would crowd its
/// sixteen, and with only the largest of them there a call still faulted 500 times.
#[derive(Default)]
struct Kept {
    buffers: Buffers,
    lp: ChainLp,
}

impl Kept {
    fn take() -> Kept {
        let (mut buffers, lp) = KEPT
            .try_with(|kept| kept.borrow_mut().take())
            .ok()
            .flatten()
            .unwrap_or_default();
        buffers.duals = None; // of another program
        Kept { buffers, lp }
    }
}

impl Drop for Kept {
    fn drop(&mut self) {
        if self.buffers.rows.capacity() <= KEPT_ROWS {
            let parts = (
                std::mem::take(&mut self.buffers),
                std::mem::take(&mut self.lp),
            );
            let _ = KEPT.try_with(|kept| *kept.borrow_mut() = Some(parts));
        }
    }
}

/// What the LPs of one sequence reuse: the rows of the LP being built, the LP on some of them,
/// the method's buffers, which rows the LP on some of them keeps, and the last LP's multipliers.
#[derive(Default)]
struct Buffers {
    rows: Vec<ChainRow>,
    /// The LP on the rows near the last profile.
    near: ChainLp,
    chain: Workspace,
    /// Per row of the whole LP, whether `near` holds it.
    keep: Vec<bool>,
    /// The last LP's: the next LP starts from them if it has the same rows.
    duals: Option<Duals>,
}

/// The multipliers of an LP's whole program: per row (zero on the rows its last solve left
/// out) and per segment.
#[derive(Default)]
struct Duals {
    lambda: Vec<f64>,
    y: Vec<f64>,
}

impl Duals {
    /// The multipliers of the rows `keep` marks, in their order.
    fn kept(&self, keep: &[bool]) -> Vec<f64> {
        let kept = self.lambda.iter().zip(keep).filter(|(_, k)| **k);
        kept.map(|(lambda, _)| *lambda).collect()
    }

    /// Those of a solve on the rows `keep` marks: `lambda` per kept row, `y` per segment.
    fn spread(&mut self, keep: &[bool], lambda: &[f64], y: &[f64]) {
        self.lambda.clear();
        self.lambda.resize(keep.len(), 0.0);
        let kept = keep.iter().enumerate().filter(|(_, k)| **k);
        for ((j, _), l) in kept.zip(lambda) {
            self.lambda[j] = *l;
        }
        self.y.clear();
        self.y.extend_from_slice(y);
    }
}

/// Which rows an LP is first solved on: those whose slack at `at`, relative to the largest of
/// `|h|` and the terms `|g_k z_k|`, is at most `within`, and every row of the first `whole[0]`
/// and the last `whole[1]` segments.
struct Near<'a> {
    at: &'a [f64],
    within: f64,
    whole: [usize; 2],
}

/// The LP on the rows `near` picks, then again with the rows its solution breaks by more than
/// `tolerance`, until it breaks none. The first solve starts from `near.at` and the last LP's
/// multipliers where `buffers` has them for these rows, else from `cold`; each later one from
/// the last one's solution and multipliers.
fn solve_near(
    lp: &ChainLp,
    near: Near<'_>,
    cold: Vec<f64>,
    tolerance: f64,
    buffers: &mut Buffers,
) -> Result<Vec<f64>, ChainFailure> {
    // Every row but the optional ones far from their limits at `near.at`.
    let mut keep = std::mem::take(&mut buffers.keep);
    keep.clear();
    keep.extend((0..lp.len()).map(|j| !lp.optional(j)));
    lp.mark_below(near.at, near.within, &mut keep);
    let segments = lp.segments();
    let [first, last] = near.whole;
    let ends = (0..first.min(segments)).chain(segments.saturating_sub(last)..segments);
    for seg in ends {
        for j in lp.segment_rows(seg) {
            keep[j] = true;
        }
    }
    let mut duals = buffers.duals.take().filter(|d| d.lambda.len() == lp.len());
    let mut start = if duals.is_some() {
        near.at.to_vec()
    } else {
        cold.clone()
    };
    loop {
        lp.subset_into(&keep, &mut buffers.near);
        let subset = &buffers.near;
        let kept = duals.as_ref().map(|d| (d.kept(&keep), &d.y[..]));
        let warm = kept.as_ref().map(|(lambda, y)| (&lambda[..], *y));
        let solved = match subset.solve(start, warm, tolerance, &mut buffers.chain) {
            Err(_) if warm.is_some() => {
                subset.solve(cold.clone(), None, tolerance, &mut buffers.chain)
            }
            solved => solved,
        };
        let solution = match solved {
            Ok(solution) => solution,
            Err(e) => {
                buffers.keep = keep;
                return Err(e);
            }
        };
        let (lambda, y) = buffers.chain.duals();
        duals
            .get_or_insert_with(Duals::default)
            .spread(&keep, lambda, y);
        // The rows left out that the solution breaks: back in, and solve again.
        if lp.mark_below(&solution, -tolerance, &mut keep) == 0 {
            buffers.duals = duals;
            buffers.keep = keep;
            return Ok(solution);
        }
        // From the solution scaled towards rest until it meets the rows put back too, where
        // that holds the fixed unknowns (from and to rest): a start inside every row, where the
        // solution breaks the rows put back (4.6 % fewer instructions on the test splines).
        let alpha = lp
            .fixed_are_zero()
            .then(|| lp.towards_zero(&solution))
            .flatten();
        start = match alpha {
            Some(alpha) => solution.iter().map(|v| alpha * v).collect(),
            None => solution,
        };
    }
}

/// A jerk limit holds `s̈ = 0` at both ends: the rows at end point `p` must allow it with
/// `ṡ² = x`, else the row that does not is named.
fn ends_at_rest_acceleration(
    table: &RowTable,
    grid: &[f64],
    p: usize,
    x: f64,
) -> Result<(), RetimeError> {
    for (k, r) in table.at(p).iter().enumerate() {
        let value = r.b * x + r.c;
        if value > 1e-9 * (r.b.abs() * x + r.c.abs()).max(1e-300) {
            return Err(RetimeError::Infeasible {
                s: grid[p],
                index: p,
                constraint: table.label(k).to_string(),
                detail: format!(
                    ": a jerk limit holds s̈ = 0 at the ends, which this row forbids with \
                     ṡ = {:.6} there",
                    x.sqrt()
                ),
            });
        }
    }
    Ok(())
}

fn failure(e: ChainFailure, grid: &[f64]) -> RetimeError {
    match e {
        ChainFailure::Infeasible => RetimeError::Infeasible {
            s: grid[0],
            index: 0,
            constraint: "the jerk limit".into(),
            detail: ": no jerk-limited profile meets the rows with s̈ = 0 at both ends".into(),
        },
        ChainFailure::NotConverged { iterations } => RetimeError::Solver {
            s: None,
            detail: format!(
                "the jerk-limited LP did not converge in {iterations} iterations (a finer or \
                 coarser grid, or another jerk limit, may pass)"
            ),
        },
    }
}

/// The largest `x / reference`, at most 1, over the points where `reference` exceeds 1e-6 of
/// its largest (near rest both vanish); 1 if there are none.
fn largest_ratio(x: &[f64], reference: &[f64]) -> f64 {
    let least = 1e-6 * reference.iter().copied().fold(0.0, f64::max);
    let ratios = x.iter().zip(reference).filter(|(_, r)| **r > least);
    let largest = ratios.map(|(x, r)| x / r).fold(f64::NAN, f64::max);
    if largest.is_nan() {
        1.0
    } else {
        largest.min(1.0)
    }
}

/// The profile of `(x, b)` at the grid points: each segment's mean `s̈` and slope.
fn profile(grid: &[f64], x: Vec<f64>, b: &[f64], second: &Profile, phases: Phases) -> Profile {
    let n = grid.len() - 1;
    let mut u = Vec::with_capacity(n);
    let mut slope = Vec::with_capacity(n);
    for i in 0..n {
        let delta = grid[i + 1] - grid[i];
        u.push(0.5 * (b[i] + b[i + 1]));
        slope.push((b[i + 1] - b[i]) / delta);
    }
    Profile {
        grid: grid.to_vec(),
        x,
        u,
        slope,
        mvc: second.mvc.clone(),
        switch_points: Vec::new(),
        rest_phases: [phases.start, phases.end],
        steep: second.steep,
        optimum: false,
    }
}

/// Segments in the rest phase at the start and at the end (0: none).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Phases {
    start: usize,
    end: usize,
}

/// Where a point's `(x, b)` are in the LP: the unknowns of a segment (`at` is 0 for its first
/// point, 2 for its second) times `fx`, `fb`.
#[derive(Clone, Copy, Debug)]
struct Place {
    seg: usize,
    at: usize,
    fx: f64,
    fb: f64,
}

impl Place {
    /// A row `cx x + cb b` of the point, on its segment's unknowns.
    fn row(&self, cx: f64, cb: f64) -> [f64; 4] {
        let mut g = [0.0; 4];
        g[self.at] = cx * self.fx;
        g[self.at + 1] = cb * self.fb;
        g
    }
}

/// The LP's points (grid points `nodes`, at `s`) and its phases: which points are unknowns.
struct Layout {
    s: Vec<f64>,
    nodes: Vec<usize>,
    phases: Phases,
}

impl Layout {
    /// Every `stride`-th point of `grid`, and its last.
    fn new(grid: &[f64], stride: usize, phases: Phases) -> Layout {
        let n = grid.len() - 1;
        let mut nodes: Vec<usize> = (0..n).step_by(stride).collect();
        nodes.push(n);
        Layout {
            s: nodes.iter().map(|&p| grid[p]).collect(),
            nodes,
            phases,
        }
    }

    fn n(&self) -> usize {
        self.s.len() - 1
    }

    /// The LP's `z` of `(x, b)` at the points (the placeholders zero).
    fn unknowns(&self, x: &[f64], b: &[f64]) -> Vec<f64> {
        let z: Vec<f64> = x.iter().zip(b).flat_map(|(x, b)| [*x, *b]).collect();
        self.placeholders_zero(z)
    }

    /// `(x, b)` of this layout's points carried to every point of `grid`, by each segment's law.
    fn refine(&self, x: &[f64], b: &[f64], grid: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let (mut xf, mut bf) = (vec![0.0; grid.len()], vec![0.0; grid.len()]);
        let (k, m) = self.anchors();
        let n = self.n();
        for c in 0..n {
            let (a, e) = (self.nodes[c], self.nodes[c + 1]);
            let delta = self.s[c + 1] - self.s[c];
            for p in a..=e {
                let sigma = grid[p] - self.s[c];
                let (xp, bp) = if self.phases.start > 0 && c < k {
                    let r = (grid[p] - self.s[0]) / (self.s[k] - self.s[0]);
                    (r.powf(4.0 / 3.0) * x[k], r.cbrt() * b[k])
                } else if self.phases.end > 0 && c >= m {
                    let r = (self.s[n] - grid[p]) / (self.s[n] - self.s[m]);
                    (r.powf(4.0 / 3.0) * x[m], r.cbrt() * b[m])
                } else {
                    let slope = (b[c + 1] - b[c]) / delta;
                    (
                        x[c] + 2.0 * b[c] * sigma + slope * sigma * sigma,
                        b[c] + slope * sigma,
                    )
                };
                xf[p] = xp.max(0.0);
                bf[p] = bp;
            }
        }
        (xf, bf)
    }

    /// The last point of the start phase, and the first of the end phase.
    fn anchors(&self) -> (usize, usize) {
        (self.phases.start, self.n() - self.phases.end)
    }

    /// The start phase's `r = σ / σ_K` at `s`, if `s` is inside it (`s_0 < s < s_K`).
    fn start_ratio(&self, s: f64) -> Option<f64> {
        let (k, _) = self.anchors();
        let g = &self.s;
        (self.phases.start > 0 && s > g[0] && s < g[k]).then(|| (s - g[0]) / (g[k] - g[0]))
    }

    /// The end phase's `r` at `s`, if `s` is inside it.
    fn end_ratio(&self, s: f64) -> Option<f64> {
        let (_, m) = self.anchors();
        let g = &self.s;
        let n = self.n();
        (self.phases.end > 0 && s > g[m] && s < g[n]).then(|| (g[n] - s) / (g[n] - g[m]))
    }

    /// Where the state at `s` is: point `p` if `s` is a grid point, else the middle of segment
    /// `p`; inside a phase it is the phase's anchor scaled.
    fn place(&self, p: usize, s: f64, on_grid: bool) -> Place {
        let (k, m) = self.anchors();
        let scaled = |seg, at, r: f64| Place {
            seg,
            at,
            fx: r.powf(4.0 / 3.0),
            fb: r.cbrt(),
        };
        if let Some(r) = self.start_ratio(s) {
            return scaled(k - 1, 2, r);
        }
        if let Some(r) = self.end_ratio(s) {
            return scaled(m, 0, r);
        }
        let n = self.n();
        let (seg, at) = if !on_grid || p < n {
            (p, 0)
        } else {
            (n - 1, 2)
        };
        Place {
            seg,
            at,
            fx: 1.0,
            fb: 1.0,
        }
    }

    /// Whether the layout holds every grid point.
    fn fine(&self) -> bool {
        self.nodes.len() == self.nodes[self.n()] + 1
    }

    /// Where the state at `s`, inside segment `i`, is in the LP: the segment, and a row
    /// `cx ṡ² + cb s̈` there on its unknowns, by the segment's law of linear `s̈` (`at_theta`)
    /// or inside a phase its anchor scaled.
    fn between(&self, i: usize, s: f64) -> (usize, impl Fn(f64, f64) -> [f64; 4]) {
        let place = self.place(i, s, false);
        let delta = self.s[i + 1] - self.s[i];
        let (speed, sdd) = at_theta((s - self.s[i]) / delta, delta);
        let row = move |cx: f64, cb: f64| {
            if place.fx == 1.0 {
                std::array::from_fn(|c| sdd[c] * cb + speed[c] * cx)
            } else {
                place.row(cx, cb)
            }
        };
        (place.seg, row)
    }

    /// Whether segment `i` is in a phase.
    fn in_phase(&self, i: usize) -> bool {
        let (k, m) = self.anchors();
        (self.phases.start > 0 && i < k) || (self.phases.end > 0 && i >= m)
    }

    /// Whether point `p` is inside a phase (not an unknown of the LP).
    fn placeholder(&self, p: usize) -> bool {
        let s = self.s[p];
        self.start_ratio(s).is_some() || self.end_ratio(s).is_some()
    }

    /// `z` with the placeholders zero.
    fn placeholders_zero(&self, mut z: Vec<f64>) -> Vec<f64> {
        for p in 0..=self.n() {
            if self.placeholder(p) {
                z[2 * p] = 0.0;
                z[2 * p + 1] = 0.0;
            }
        }
        z
    }

    /// `(x, b)` at every grid point from the LP's `z`.
    fn expand(&self, z: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let n = self.n();
        let (mut x, mut b) = (vec![0.0; n + 1], vec![0.0; n + 1]);
        for p in 0..=n {
            let place = self.place(p, self.s[p], true);
            let node = place.seg + place.at / 2;
            x[p] = (place.fx * z[2 * node]).max(0.0);
            b[p] = place.fb * z[2 * node + 1];
        }
        (x, b)
    }

    /// The LP with the jerk rows linearised at `x_bar`, from `ṡ² = x_start` to `x_end`, into
    /// `out`; `rows` is its work space.
    fn lp(
        &self,
        table: &RowTable,
        jerk: &Jerk<'_>,
        (x_start, x_end): (f64, f64),
        x_bar: &[f64],
        rows: &mut Vec<ChainRow>,
        out: &mut ChainLp,
    ) {
        let n = self.n();
        let grid = &self.s;
        let (k, m) = self.anchors();
        rows.clear();
        let mut fixed = vec![None; 2 * (n + 1)];
        let mut weights = vec![0.0; 2 * (n + 1)];
        fixed[0] = Some(x_start);
        fixed[1] = Some(0.0);
        fixed[2 * n] = Some(x_end);
        fixed[2 * n + 1] = Some(0.0);
        let span = grid[n] - grid[0];
        // The second-order rows and the bounds on x, at the grid points and the middles.
        for p in 0..=n {
            if self.placeholder(p) {
                fixed[2 * p] = Some(0.0);
                fixed[2 * p + 1] = Some(0.0);
            }
            let place = self.place(p, grid[p], true);
            let node = self.nodes[p];
            for r in &table.at(node)[table.x_only..] {
                rows.extend(unit(place.seg, place.row(r.b, r.a), -r.c));
            }
            let bounds = table.x_only_bounds(node);
            let (lo, hi) = (bounds.lo.max(0.0), bounds.hi.min(X_CAP));
            if hi - lo <= 1e-12 * hi.max(1.0) && place.fx == 1.0 {
                let node = place.seg + place.at / 2;
                fixed[2 * node] = fixed[2 * node].or(Some(hi));
            } else {
                rows.extend(required(unit(place.seg, place.row(1.0, 0.0), hi)));
                rows.extend(required(unit(place.seg, place.row(-1.0, 0.0), -lo)));
            }
            // The duration ∫ ds / ṡ: Σ w_p x_p^{-1/2} with the trapezoid weights, and inside a
            // phase exactly 3 σ / ṡ_anchor (ṡ ∝ σ^{2/3}).
            let left = if p > 0 && !self.in_phase(p - 1) {
                grid[p] - grid[p - 1]
            } else {
                0.0
            };
            let right = if p < n && !self.in_phase(p) {
                grid[p + 1] - grid[p]
            } else {
                0.0
            };
            if fixed[2 * p].is_none() {
                let mut weight = 0.5 * (left + right);
                if self.phases.start > 0 && p == k {
                    weight += 3.0 * (grid[k] - grid[0]);
                }
                if self.phases.end > 0 && p == m {
                    weight += 3.0 * (grid[n] - grid[m]);
                }
                weights[2 * p] = weight / span;
            }
        }
        let mut eq = Vec::with_capacity(n);
        for i in 0..n {
            let delta = grid[i + 1] - grid[i];
            // The rows between: the segment's middle on the full grid; a grid point near it on
            // a coarse one.
            let (a, e) = (self.nodes[i], self.nodes[i + 1]);
            let (inner, x_only, bounds, middle) = if e == a + 1 {
                (
                    table.mid_at(a),
                    table.mid_x_only,
                    table.mid_x_only_bounds(a),
                    0.5 * (grid[i] + grid[i + 1]),
                )
            } else {
                let q = (a + e) / 2;
                let s = grid[i] + (grid[i + 1] - grid[i]) * (q - a) as f64 / (e - a) as f64;
                (table.at(q), table.x_only, table.x_only_bounds(q), s)
            };
            let (seg, at_middle) = self.between(i, middle);
            for r in &inner[x_only..] {
                rows.extend(unit(seg, at_middle(r.b, r.a), -r.c));
            }
            let pinned = bounds.hi - bounds.lo <= 1e-12 * bounds.hi.max(1.0);
            // Both ends held at one ṡ (a window over the segment, whose rows are not held at
            // the middles): else s̈ could swing from one sign to the other inside the window,
            // ṡ with it, down to zero.
            let held =
                matches!((fixed[2 * i], fixed[2 * i + 2]), (Some(a), Some(e)) if a == e && a > 0.0);
            if (pinned || held) && fixed[2 * i].is_some() && fixed[2 * i + 2].is_some() {
                // ṡ held on the whole segment (a window): s̈ = 0 at both ends, which with both
                // ends' ṡ fixed holds the middle's too; as two rows it would leave the LP no
                // interior.
                fixed[2 * i + 1] = Some(0.0);
                fixed[2 * i + 3] = Some(0.0);
            } else if !pinned {
                if bounds.hi < X_CAP {
                    rows.extend(required(unit(seg, at_middle(1.0, 0.0), bounds.hi)));
                }
                if bounds.lo > 0.0 {
                    let g = at_middle(1.0, 0.0).map(|v| -v);
                    rows.extend(required(unit(seg, g, -bounds.lo)));
                }
                // ṡ² ≥ 0 inside the segment, where a profile between two positive ends can
                // dip below zero (`Timing::new` refuses it): `ṡ²` is quadratic in θ with the
                // Bernstein coefficients `x_i`, `x_i + Δ b_i`, `x_{i+1}`, so the middle one
                // `≥ 0` with the ends' keeps it from zero everywhere (a phase's is
                // `∝ r^{4/3}`). The rows near the last profile drop it where it is far.
                if !self.in_phase(i) {
                    rows.extend(unit(i, [-1.0, -delta, 0.0, 0.0], 0.0));
                }
            }
            // A pinned middle with a free end (a window's edge inside the segment) is left to
            // the grid points: as two rows it would leave the LP no interior.
            eq.push(if self.phases.start > 0 && i < k {
                // x_K = 3/2 σ_K b_K on the phase's last segment; nothing before it.
                if i + 1 == k {
                    [0.0, 0.0, 1.0, -1.5 * (grid[k] - grid[0])]
                } else {
                    [0.0; 4]
                }
            } else if self.phases.end > 0 && i >= m {
                if i == m {
                    [-1.0, -1.5 * (grid[n] - grid[m]), 0.0, 0.0]
                } else {
                    [0.0; 4]
                }
            } else {
                [-1.0, -delta, 1.0, -delta]
            });
        }
        // The rows at the places inside segments (the path's knots, where they kink, and
        // where an earlier solve exceeded a limit). On the fine grid only: a coarse LP only
        // gives the first fine one its point of linearisation.
        if self.fine() {
            let inside = jerk.inside;
            for (j, point) in inside.points.iter().enumerate() {
                let (seg, at_point) = self.between(point.segment, point.s);
                for r in &inside.rows.at(j)[inside.rows.x_only..] {
                    rows.extend(unit(seg, at_point(r.b, r.a), -r.c));
                }
                let bounds = inside.rows.x_only_bounds(j);
                let pinned = bounds.hi - bounds.lo <= 1e-12 * bounds.hi.max(1.0);
                if bounds.hi < X_CAP && !pinned {
                    rows.extend(unit(seg, at_point(1.0, 0.0), bounds.hi));
                }
            }
        }
        // Linearised at the fixed ṡ² where there is one: elsewhere a tangent at a smaller x̄
        // could forbid the fixed value (the rows hold x ≤ 3 x̄).
        let x_bar: Vec<f64> = x_bar
            .iter()
            .enumerate()
            .map(|(p, x)| fixed[2 * p].filter(|v| *v > 0.0).unwrap_or(*x))
            .collect();
        self.jerk_rows(jerk, &x_bar, rows);
        // The objective: the duration's gradient at x̄, −w / (2 x̄^{3/2}), scaled to 1.
        let top = x_bar.iter().fold(0.0f64, |a, &x| a.max(x));
        let floor = FLOOR * top.max(1e-300);
        let mut cost: Vec<f64> = weights
            .iter()
            .enumerate()
            .map(|(v, w)| {
                let x = x_bar[v / 2].max(floor);
                -0.5 * w / (x * x.sqrt())
            })
            .collect();
        let largest = cost.iter().fold(1e-300f64, |a, c| a.max(c.abs()));
        cost.iter_mut().for_each(|c| *c /= largest);
        out.set(n + 1, cost, rows, eq, fixed);
    }

    /// The jerk rows `±g ≤ J (3 x̄ − x) / (2 x̄^{3/2})` linearised at `x_bar`, into `rows`.
    fn jerk_rows(&self, jerk: &Jerk<'_>, x_bar: &[f64], rows: &mut Vec<ChainRow>) {
        let n = self.n();
        let grid = &self.s;
        let (k, m) = self.anchors();
        let top = x_bar.iter().fold(0.0f64, |a, &x| a.max(x));
        let floor = FLOOR * top.max(1e-300);
        let nv = jerk.path.nv;
        // The rows at one place of segment `seg`: `ṡ² = speed · unknowns`, linearised at `xb`;
        // per limit `g = dk k + db s̈ + dx ṡ²` in the segment's unknowns, with the parts that
        // `parts` gives for a DoF's `(q_s, 3 q_ss, q_sss)` (`data`, or the path's `(1, 0, 0)`).
        // One place of each segment (`bounds`) keeps a pair of its rows in every LP (the
        // path's, or those of the joint whose jerk is the most sensitive to s⃛): they bound s⃛,
        // so that an LP without all its rows still bounds s̈.
        let mut add = |seg: usize,
                       speed: [f64; 4],
                       xb: f64,
                       parts: &dyn Fn(f64, f64, f64) -> [f64; 4],
                       data: Option<PathData<'_>>,
                       bounds: bool| {
            let xb = xb.max(floor);
            // The tangent's slope and value per unit of the limit, once a place.
            let (per_slope, per_h) = (1.0 / (2.0 * xb * xb.sqrt()), 1.5 / xb.sqrt());
            let mut push = |g: [f64; 4], j: f64, keep: bool| {
                let (slope, h) = (j * per_slope, j * per_h);
                for sign in [1.0, -1.0] {
                    let mut row = g.map(|v| sign * v);
                    for (r, c) in row.iter_mut().zip(&speed) {
                        *r += slope * c;
                    }
                    let row = unit(seg, row, h);
                    rows.extend(if keep { required(row) } else { row });
                }
            };
            if let Some(j) = jerk.limits.path {
                push(parts(1.0, 0.0, 0.0), j, bounds);
            }
            if let (Some(jmax), Some((qs, qss, qsss))) = (&jerk.limits.joint, data) {
                // The free DoFs (an infinite limit) have no rows.
                let limited = |d: &usize| jmax[*d].is_finite();
                let sensitive = (0..nv)
                    .filter(limited)
                    .max_by(|&a, &b| (qs[a].abs() / jmax[a]).total_cmp(&(qs[b].abs() / jmax[b])))
                    .unwrap_or(0);
                for d in (0..nv).filter(limited) {
                    let keep = bounds && jerk.limits.path.is_none() && d == sensitive;
                    push(parts(qs[d], 3.0 * qss[d], qsss[d]), jmax[d], keep);
                }
            }
        };
        let unit_at = |at: usize| {
            let mut c = [0.0; 4];
            c[at] = 1.0;
            c
        };
        // The phases: s⃛ = c = ±b ṡ / (3 σ) of the anchor, q⃛ = q_s c + 3 q_ss ṡ s̈ + q_sss ṡ³
        // with ṡ = r^{2/3} ṡ_anchor, s̈ = r^{1/3} b_anchor, at every grid point of the phase.
        if self.phases.start > 0 {
            let sigma = grid[k] - grid[0];
            for p in 0..=k {
                let parts = start_phase((grid[p] - grid[0]) / sigma, sigma);
                let data = if p < k {
                    self.data(jerk, p, 0)
                } else {
                    self.data(jerk, k - 1, 1)
                };
                add(k - 1, unit_at(2), x_bar[k], &parts, data, p == k);
            }
        }
        if self.phases.end > 0 {
            let sigma = grid[n] - grid[m];
            for p in m..=n {
                let parts = end_phase((grid[n] - grid[p]) / sigma, sigma);
                let data = if p > m {
                    self.data(jerk, p - 1, 1)
                } else {
                    self.data(jerk, m, 0)
                };
                add(m, unit_at(0), x_bar[m], &parts, data, p == m);
            }
        }
        // Segments of linear s̈, k = (b_{i+1} − b_i) / Δ: at both ends, and at the middle,
        // where ṡ² = x_i + Δ (3 b_i + b_{i+1}) / 4 may exceed both ends' and s̈ is the mean.
        let (first, last) = (
            if self.phases.start > 0 { k } else { 0 },
            if self.phases.end > 0 { m } else { n },
        );
        for i in first..last {
            let delta = grid[i + 1] - grid[i];
            let slope = [0.0, -1.0 / delta, 0.0, 1.0 / delta];
            for end in 0..2 {
                let parts = move |dk: f64, db: f64, dx: f64| {
                    let mut g = slope.map(|v| dk * v);
                    g[2 * end] += dx;
                    g[2 * end + 1] += db;
                    g
                };
                let data = self.data(jerk, i, end);
                add(i, unit_at(2 * end), x_bar[i + end], &parts, data, end == 0);
            }
            let (speed, parts) = inside(0.5, delta);
            let xb = 0.5 * (x_bar[i] + x_bar[i + 1]);
            add(i, speed, xb, &parts, self.data(jerk, i, 2), false);
        }
        // The rows at the places inside segments, from both sides where q_sss jumps (a
        // spline's knot off the grid), on the fine grid only.
        let points = if self.fine() {
            &jerk.inside.points[..]
        } else {
            &[]
        };
        for point in points {
            let i = point.segment;
            let sides = if point.below == point.above { 1 } else { 2 };
            for qsss in [&point.below, &point.above].into_iter().take(sides) {
                let data = Some((&point.qs[..], &point.qss[..], &qsss[..]));
                if self.phases.start > 0 && i < k {
                    let sigma = grid[k] - grid[0];
                    let parts = start_phase((point.s - grid[0]) / sigma, sigma);
                    add(k - 1, unit_at(2), x_bar[k], &parts, data, false);
                } else if self.phases.end > 0 && i >= m {
                    let sigma = grid[n] - grid[m];
                    let parts = end_phase((grid[n] - point.s) / sigma, sigma);
                    add(m, unit_at(0), x_bar[m], &parts, data, false);
                } else {
                    let theta = (point.s - grid[i]) / (grid[i + 1] - grid[i]);
                    let (speed, parts) = inside(theta, grid[i + 1] - grid[i]);
                    let xb = (1.0 - theta) * x_bar[i] + theta * x_bar[i + 1];
                    add(i, speed, xb, &parts, data, false);
                }
            }
        }
    }

    /// `(q_s, q_ss, q_sss)` for segment `i`'s jerk rows at its start (`at` 0), its end (1) or
    /// its middle (2), `q_sss` from inside the segment; `None` without joint limits.
    fn data<'a>(&self, jerk: &Jerk<'a>, i: usize, at: usize) -> Option<PathData<'a>> {
        let third = jerk.third?;
        let nv = jerk.path.nv;
        let (a, e) = (self.nodes[i], self.nodes[i + 1]);
        let row = |v: &'a [f64], p: usize| &v[p * nv..(p + 1) * nv];
        Some(match at {
            0 => (
                row(&jerk.path.qs, a),
                row(&jerk.path.qss, a),
                row(&third.start, a),
            ),
            1 => (
                row(&jerk.path.qs, e),
                row(&jerk.path.qss, e),
                row(&third.end, e - 1),
            ),
            // A coarse segment's middle is the grid point there.
            _ if e > a + 1 => {
                let q = (a + e) / 2;
                (
                    row(&jerk.path.qs, q),
                    row(&jerk.path.qss, q),
                    row(&third.start, q),
                )
            }
            _ => (
                row(&jerk.middles.qs, a),
                row(&jerk.middles.qss, a),
                row(&third.middle, a),
            ),
        })
    }

    /// The exact jerk ratio `max |q⃛| / J` (and `|s⃛| / J`) of `(x, b)` at the end of segment
    /// `i` (of linear `s̈`), where `ṡ` is larger when the segment speeds up.
    fn ratio_at_end(&self, jerk: &Jerk<'_>, x: &[f64], b: &[f64], i: usize) -> f64 {
        let k = (b[i + 1] - b[i]) / (self.s[i + 1] - self.s[i]);
        let end = usize::from(x[i + 1] >= x[i]);
        let (p, sd) = (i + end, x[i + end].sqrt());
        jerk_ratio(jerk.limits, self.data(jerk, i, end), k * sd, sd, b[p])
    }

    /// The jerk ratio inside the start phase (`from_start`) or the end phase.
    fn phase_ratio(&self, jerk: &Jerk<'_>, x: &[f64], b: &[f64], from_start: bool) -> f64 {
        let (n, g) = (self.n(), &self.s);
        let (k, m) = self.anchors();
        let (anchor, sigma, points) = if from_start {
            (k, g[k] - g[0], 0..=k)
        } else {
            (m, g[n] - g[m], m..=n)
        };
        // s⃛ = c: b ṡ / (3 σ) of the anchor from rest, −b ṡ / (3 σ) to rest.
        let sign = if from_start { 1.0 } else { -1.0 };
        let c = sign * b[anchor] * x[anchor].sqrt() / (3.0 * sigma);
        points
            .map(|p| {
                // q_sss from the right, and from the left at the last point.
                let data = if p < n {
                    self.data(jerk, p, 0)
                } else {
                    self.data(jerk, n - 1, 1)
                };
                jerk_ratio(jerk.limits, data, c, x[p].sqrt(), b[p])
            })
            .fold(0.0, f64::max)
    }

    /// The phases of the next LP: a phase whose jerk binds takes in the segments after it
    /// whose jerk binds too (less the last, as the linear `s̈` lags behind a constant `s⃛`); one
    /// whose jerk does not bind gives back a segment.
    fn next_phases(&self, jerk: &Jerk<'_>, x: &[f64], b: &[f64], rest: [bool; 2]) -> Phases {
        let n = self.n();
        let (k, m) = self.anchors();
        let binds = |r: f64| r >= 1.0 - BINDS;
        let mut next = self.phases;
        if rest[0] {
            next.start = if binds(self.phase_ratio(jerk, x, b, true)) {
                let mut end = k;
                while end < m && binds(self.ratio_at_end(jerk, x, b, end)) {
                    end += 1;
                }
                k.max(end.saturating_sub(1))
            } else {
                (k - 1).max(1)
            };
        }
        if rest[1] {
            next.end = if binds(self.phase_ratio(jerk, x, b, false)) {
                let mut start = m;
                while start > k && binds(self.ratio_at_end(jerk, x, b, start - 1)) {
                    start -= 1;
                }
                (n - m).max(n - (start + 1).min(n))
            } else {
                (n - m - 1).max(1)
            };
        }
        // At least one segment of linear s̈ between the phases.
        while next.start + next.end > n - 1 {
            if next.start >= next.end {
                next.start -= 1;
            } else {
                next.end -= 1;
            }
        }
        next
    }
}

/// The worst of `|s⃛| / J` and `|q⃛_j| / J_j` at a state `(ṡ, s̈, s⃛)` with the path's
/// `(q_s, q_ss, q_sss)` there: `q⃛ = q_s s⃛ + 3 q_ss ṡ s̈ + q_sss ṡ³`.
fn jerk_ratio(
    limits: &JerkLimits,
    data: Option<PathData<'_>>,
    sddd: f64,
    sd: f64,
    sdd: f64,
) -> f64 {
    let mut worst = limits.path.map_or(0.0, |j| sddd.abs() / j);
    if let (Some(jmax), Some((qs, qss, qsss))) = (&limits.joint, data) {
        for d in 0..qs.len() {
            let v = qs[d] * sddd + 3.0 * qss[d] * sd * sdd + qsss[d] * sd * sd * sd;
            worst = worst.max(v.abs() / jmax[d]);
        }
    }
    worst
}

/// A row that every LP keeps.
fn required(row: Option<ChainRow>) -> Option<ChainRow> {
    row.map(|r| ChainRow {
        optional: false,
        ..r
    })
}

/// `g · z ≤ h` scaled to a unit `g` (nothing if `g` is zero).
fn unit(seg: usize, g: [f64; 4], h: f64) -> Option<ChainRow> {
    let norm = g.iter().map(|v| v * v).sum::<f64>().sqrt();
    (norm > 0.0).then(|| {
        let inverse = 1.0 / norm;
        ChainRow {
            seg: seg as u32,
            optional: true,
            g: g.map(|v| v * inverse),
            h: h * inverse,
        }
    })
}
