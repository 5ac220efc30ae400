//! Both passes with `s̈` linear in `s` on each segment ([`super::Scheme::LinearSdd`]).
//!
//! A segment has two stages: the constant-`s̈` one ([`super::constant`]) and the *sloped*
//! one, in which the slope of `s̈` is a variable too. Backward, the sloped stage gives the
//! largest `ṡ²` at the start from which some slope reaches `hi` at the end (a deceleration
//! onto the bound); both stages' sets are controllable, and so is everything between them (a
//! stage is linear in `ṡ²`, the mean `s̈` and the slope together), so the larger top counts.
//! Forward, a step is one LP in `(slope, mean s̈)`. Segments next to a jump of the rows, and
//! those where a slope would leave the rows between grid points, keep a constant `s̈`.

use super::blame::Blame;
use super::constant::{self, controllable, step};
use super::curve::Curve;
use super::stage::Stage;
use super::{Controllable, Forward, Method, Problem};
use crate::error::RetimeError;
use crate::feasible::{u_range, x_upper, Infeasible, Lines, Row};
use crate::rows::RowTable;

/// The rows of every segment at its middle ([`RowTable::inside`]), and which segments are
/// clear of the jumps of the rows (`s̈` stays constant on the others).
pub(super) struct Between {
    m: usize,
    half: Vec<Row>,
    smooth: Vec<bool>,
}

impl Between {
    pub fn new(table: &RowTable, breaks: &[usize]) -> Between {
        let segments = table.rows.len() / table.m.max(1) - 1;
        Between {
            m: table.m,
            half: table.inside(0.5, breaks),
            smooth: (0..segments)
                .map(|i| crate::rows::segment_is_smooth(i, breaks))
                .collect(),
        }
    }

    /// The rows interpolated to the middle of segment `i`.
    pub fn half(&self, i: usize) -> &[Row] {
        &self.half[i * self.m..(i + 1) * self.m]
    }

    /// Whether the stage from node `i` to node `next` may have a slope of `s̈`: one segment,
    /// clear of the rows' jumps.
    fn sloped(&self, i: usize, next: usize) -> bool {
        next == i + 1 && self.smooth[i]
    }
}

/// The backward pass's bounds, and on each segment the slope of `s̈` of the sloped stage
/// where its bound came from that stage (a deceleration onto `hi` at the segment's end: the
/// forward pass keeps the slope there).
pub(super) struct Backward {
    sets: Controllable,
    slope: Vec<Option<f64>>,
}

impl Backward {
    pub fn sets(&self) -> &Controllable {
        &self.sets
    }

    /// These bounds with `hi` lowered to `cap` (never below `lo`) at the nodes where it is
    /// given, and no deceleration kept on the segments into and out of them (it was onto, or
    /// from, the old `hi`).
    fn capped(&self, cap: &[Option<f64>]) -> Backward {
        let (mut hi, mut slope) = (self.sets.hi.clone(), self.slope.clone());
        for (i, c) in cap.iter().enumerate() {
            if let Some(c) = c {
                hi[i] = c.min(hi[i]).max(self.sets.lo[i]);
                for seg in [i.wrapping_sub(1), i] {
                    if let Some(k) = slope.get_mut(seg) {
                        *k = None;
                    }
                }
            }
        }
        let lo = self.sets.lo.clone();
        Backward {
            sets: Controllable { lo, hi },
            slope,
        }
    }
}

/// Where the greedy profile stops inside the path: the forward pass again with `ṡ²` held at
/// most at the constant-`s̈` scheme's optimum (`optimum.rs`) on each stop's approach (the
/// points before it where the profile runs above that optimum, after any where it already
/// brakes below it), until it stops nowhere, at most [`APPROACHES`] times; `None` where the
/// optimum or a pass fails, or a stop stays. `stopped` is the greedy profile. The stops come
/// after steep tops at jumps of the rows (the stairs' support switches), where the segments
/// keep a constant `s̈` anyway.
pub(super) fn under_optimum(
    p: &Problem,
    between: &Between,
    stage: &mut Stage,
    backward: &Backward,
    stopped: &Forward,
    blame: &Blame,
) -> Option<Forward> {
    let n = p.grid.len() - 1;
    let constant = constant::backward(p, stage, &mut Curve::new(n + 1), blame).ok()?;
    let greedy = constant::forward(stage, &constant, p.x_start, blame).ok()?;
    let target = if greedy.steep {
        super::optimum::optimal(stage, &constant.sets, &greedy, p.x_start, p.x_end, blame).ok()?
    } else {
        greedy
    };
    let mut cap = vec![None; n + 1];
    let mut x = stopped.x.clone();
    for _ in 0..APPROACHES {
        for j in super::stops_inside(&x) {
            let mut i = j - 1;
            while i > 0 && x[i] <= target.x[i] {
                i -= 1;
            }
            while i > 0 && x[i] > target.x[i] {
                cap[i] = Some(target.x[i]);
                i -= 1;
            }
        }
        let profile = forward(between, stage, &backward.capped(&cap), p.x_start, blame).ok()?;
        if super::stops_inside(&profile.x).next().is_none() {
            return Some(profile);
        }
        x = profile.x;
    }
    None
}

/// Rounds of [`under_optimum`].
const APPROACHES: usize = 4;

/// From the end, each node's controllable interval: the constant-`s̈` stage's, with its top
/// raised to the sloped stage's where that is higher.
pub(super) fn backward(
    p: &Problem,
    between: &Between,
    stage: &mut Stage,
    curve: &mut Curve,
    blame: &Blame,
) -> Result<Backward, RetimeError> {
    let n = p.grid.len() - 1;
    let mut sets = Controllable::ending_at(n, p.x_end);
    let mut slope: Vec<Option<f64>> = vec![None; n];
    for w in blame.nodes.windows(2).rev() {
        let (i, next) = (w[0], w[1]);
        let cap = curve.at(i, stage.compiled).map_err(|e| blame.point(i, e))?;
        let may_slope = between.sloped(i, next);
        let (lo_next, hi_next) = (sets.lo[next], sets.hi[next]);
        let sloped = |stage: &mut Stage| {
            if may_slope {
                sloped_top(stage, between, i, hi_next, cap)
            } else {
                None
            }
        };
        // Along a deceleration (the next segment's bound came from its sloped stage) the
        // sloped stage goes first; while it succeeds the constant one is solved only for
        // the least ṡ² (reachability).
        let decelerating = next < n && slope[next].is_some();
        let along = if decelerating { sloped(stage) } else { None };
        // The constant-s̈ stage, and whether its top reaches hi at the next point: elsewhere
        // the sloped stage is tried only where that happens (a deceleration starts) or where
        // the constant stage fails.
        let mut reaches_next = true;
        let constant = (along.is_none() || p.method == Method::Reachability).then(|| {
            let lines = stage.fill(i, next, lo_next, hi_next);
            let bounds = controllable(&lines, cap, p.method).map(|(bounds, _)| bounds);
            if let (true, Ok((_, top))) = (may_slope, bounds) {
                let (_, u_hi, _) = u_range(&lines, top);
                // Within round-off of the terms (hi at i + 1 may be 0, at a rest end).
                reaches_next = u_hi.is_finite()
                    && top + 2.0 * (p.grid[next] - p.grid[i]) * u_hi
                        >= hi_next - 1e-9 * hi_next.max(top);
            }
            bounds
        });
        let sloped = match constant {
            _ if decelerating => along,
            Some(Ok(_)) if !reaches_next => None,
            _ => sloped(stage),
        };
        let (bounds, kept) = match (constant, sloped) {
            (Some(Ok((bottom, _))), Some((higher, k))) if along.is_some() => {
                ((bottom, higher), Some(k))
            }
            // The curve method along a deceleration: the sloped stage alone.
            (None, Some((higher, k))) => ((0.0, higher), Some(k)),
            (Some(Ok((bottom, top))), Some((higher, k))) if higher > top => {
                ((bottom, higher), Some(k))
            }
            (Some(Ok(bounds)), _) => (bounds, None),
            // The constant-s̈ stage fails: the curve method keeps the sloped one's top.
            (Some(Err(_)), Some((higher, k))) if p.method == Method::Mvc => {
                ((0.0, higher), Some(k))
            }
            (Some(Err(e)), _) => return Err(blame.stage(i, e)),
            (None, None) => return Err(blame.stage(i, Infeasible { row: None })),
        };
        (sets.lo[i], sets.hi[i]) = bounds;
        slope[i] = kept;
    }
    Ok(Backward { sets, slope })
}

/// The sloped stage of segment `i`: the largest `ṡ²` at `i` from which `s̈` with some slope
/// reaches `hi_next` at `i + 1`, below the curve's `cap` and without leaving the rows between
/// grid points (as the forward pass requires), and that slope (the one nearest zero).
fn sloped_top(
    stage: &mut Stage,
    between: &Between,
    i: usize,
    hi_next: f64,
    cap: f64,
) -> Option<(f64, f64)> {
    let delta = stage.grid[i + 1] - stage.grid[i];
    let lines = stage.backward(between, i, hi_next);
    let top_v = (cap - hi_next) / (2.0 * delta);
    let v = x_upper(&lines, -hi_next / (2.0 * delta), top_v)
        .ok()
        .filter(|&v| v < top_v)?;
    let (u_lo, u_hi, _) = u_range(&lines, v);
    let k = 2.0 * nearest_zero(u_lo, u_hi) / delta;
    let top = hi_next + 2.0 * delta * v;
    (!leaves_rows_inside(stage, between, i, top, -v, k)).then_some((top, k))
}

/// From `ṡ(start)²`, the largest mean `s̈` on each segment, over all slopes where the segment
/// may have one.
pub(super) fn forward(
    between: &Between,
    stage: &mut Stage,
    backward: &Backward,
    x_start: f64,
    blame: &Blame,
) -> Result<Forward, RetimeError> {
    let sets = &backward.sets;
    let mut profile = Forward::starting_at(sets, x_start);
    for w in blame.nodes.windows(2) {
        let (i, next) = (w[0], w[1]);
        let x = profile.x[i];
        let (u, k, x_next) = if between.sloped(i, next) {
            let at = Segment {
                i,
                x,
                hi: sets.hi[i],
                lo_next: sets.lo[next],
                hi_next: sets.hi[next],
                slope: backward.slope[i],
            };
            let (u, k) = sloped_step(stage, between, &at).map_err(|e| blame.stage(i, e))?;
            let delta = stage.grid[next] - stage.grid[i];
            let x_next = (x + 2.0 * delta * u).clamp(at.lo_next, at.hi_next).max(0.0);
            (u, k, x_next)
        } else {
            let (u, x_next) = constant::forward_step(stage, sets, i, next, x, None, blame)?;
            (u, 0.0, x_next)
        };
        profile.record(stage.grid, i, next, u, k, x_next);
    }
    Ok(profile)
}

/// A segment of the forward pass: its index, `ṡ²` there and the backward bound `hi` there,
/// the backward bounds at its end, and the backward pass's slope on it if its bound came from
/// the sloped stage.
struct Segment {
    i: usize,
    x: f64,
    hi: f64,
    lo_next: f64,
    hi_next: f64,
    slope: Option<f64>,
}

/// One forward step on a segment that may have a slope: the largest mean `s̈` over all
/// slopes, and its slope (where the largest mean leaves the slope free, the backward pass's
/// if it fits, else the one nearest zero).
fn sloped_step(
    stage: &mut Stage,
    between: &Between,
    at: &Segment,
) -> Result<(f64, f64), Infeasible> {
    let (i, x) = (at.i, at.x);
    let delta = stage.grid[i + 1] - stage.grid[i];
    let backward_slope = at.slope.unwrap_or(0.0);
    if at.slope.is_some() && x >= at.hi * (1.0 - 1e-12) {
        // On the backward pass's deceleration: it reaches hi at i + 1, the most there is.
        return Ok(((at.hi_next - x) / (2.0 * delta), backward_slope));
    }
    let backward = 0.5 * backward_slope * delta;
    let with_slope = |lines: &Lines, ui: f64| {
        let (lo, hi, _) = u_range(lines, ui);
        // At a vertex the interval is a point, up to round-off.
        let tolerance = 1e-6 * (lo.abs() + hi.abs()) + 1e-15;
        let w = if lo - tolerance <= backward && backward <= hi + tolerance {
            backward
        } else {
            nearest_zero(lo, hi)
        };
        (ui, 2.0 * w / delta)
    };
    // The stage the backward pass left: the sloped one where it kept its slope.
    let backward_stage = |stage: &mut Stage| {
        let (lo, hi) = (at.lo_next, at.hi_next);
        let lines = match at.slope {
            Some(k) => stage.sloped(between, i, k, lo, hi),
            None => stage.fill(i, i + 1, lo, hi),
        };
        step(&lines, x, delta, lo, hi, None)
    };
    let (u_lo, u_hi) = (
        (at.lo_next - x) / (2.0 * delta),
        (at.hi_next - x) / (2.0 * delta),
    );
    let lines = stage.forward(between, i, x);
    let (ui, k) = match x_upper(&lines, u_lo, u_hi) {
        Ok(ui) => with_slope(&lines, ui),
        Err(e) => {
            // Newton on the nearly vertical midpoint rows can lose its bracket: again from a
            // feasible mean s̈, the backward pass's stage's, which holds from any ṡ² up to hi.
            let (held, _) = backward_stage(stage).map_err(|_| e)?;
            let lines = stage.forward(between, i, x);
            match x_upper(&lines, held, u_hi) {
                Ok(ui) => with_slope(&lines, ui),
                Err(_) => (held, backward_slope),
            }
        }
    };
    // A jump of s̈ spread over the segment (a switch inside it) leaves the rows between grid
    // points by O(Δ) (the products a(s) s̈(s)): there s̈ is held constant.
    if k != 0.0 && leaves_rows_inside(stage, between, i, x, ui, k) {
        let lines = stage.fill(i, i + 1, at.lo_next, at.hi_next);
        if let Ok((held, _)) = step(&lines, x, delta, at.lo_next, at.hi_next, None) {
            return Ok((held, 0.0));
        }
    }
    Ok((ui, k))
}

/// The value nearest zero in `[lo, hi]` (its middle if round-off left it empty).
fn nearest_zero(lo: f64, hi: f64) -> f64 {
    if lo > hi {
        0.5 * (lo + hi)
    } else {
        0.0f64.clamp(lo, hi)
    }
}

/// Whether segment `i`, entered at `ṡ² = x` with mean `s̈` `u` and slope `slope`, leaves its
/// continuous rows by more than 1e-4 of their terms at its quarter points (the rows there
/// interpolated quadratically from both ends and the middle), where a row that holds at both
/// ends and the middle is furthest out. Where the optimal `s̈` is smooth the excess is
/// `O(Δ²)` and below that once the grid resolves the path; where the segment spreads a jump
/// of `s̈`, `O(Δ)`.
fn leaves_rows_inside(
    stage: &Stage,
    between: &Between,
    i: usize,
    x: f64,
    u: f64,
    slope: f64,
) -> bool {
    let (table, grid) = (stage.table, stage.grid);
    let delta = grid[i + 1] - grid[i];
    let start = u - 0.5 * slope * delta;
    // Lagrange weights of the start, middle and end at θ = 1/4 and 3/4.
    [(0.25, [0.375, 0.75, -0.125]), (0.75, [-0.125, 0.75, 0.375])]
        .iter()
        .any(|&(theta, [w0, wm, w1])| {
            let sigma = theta * delta;
            let (sdd, sd2) = (
                start + slope * sigma,
                x + 2.0 * start * sigma + slope * sigma * sigma,
            );
            table
                .at(i)
                .iter()
                .zip(between.half(i))
                .zip(table.at(i + 1))
                .zip(&table.continuous)
                .any(|(((r0, rm), r1), &continuous)| {
                    let (a, b, c) = (
                        w0 * r0.a + wm * rm.a + w1 * r1.a,
                        w0 * r0.b + wm * rm.b + w1 * r1.b,
                        w0 * r0.c + wm * rm.c + w1 * r1.c,
                    );
                    let value = a * sdd + b * sd2 + c;
                    continuous && value > 1e-4 * ((a * sdd).abs() + (b * sd2).abs() + c.abs())
                })
        })
}
