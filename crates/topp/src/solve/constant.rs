//! Both passes with constant `s̈` on each stage ([`super::Scheme::ConstantSdd`], and the
//! windows of either scheme): a stage is one two-variable LP in `(s̈, ṡ²)`.

use super::blame::Blame;
use super::curve::Curve;
use super::optimum::steep;
use super::stage::Stage;
use super::{Controllable, Forward, Method, Problem};
use crate::error::RetimeError;
use crate::feasible::{
    u_bounds, u_range, u_range_with, x_interval_noting, x_upper_noting, Extremes, Infeasible, Lines,
};

/// The backward pass's bounds, and at each node the `(α, β)` of its stage's lines at `hi[i]`
/// where the LP ended there (the forward step from `hi[i]` needs no other).
pub(super) struct Backward {
    pub sets: Controllable,
    at_hi: Vec<Option<Extremes>>,
}

/// From the end, each stage's controllable interval at its start: the `ṡ²` from which some
/// `s̈` satisfies the stage and reaches the next node's interval.
pub(super) fn backward(
    p: &Problem,
    stage: &mut Stage,
    curve: &mut Curve,
    blame: &Blame,
) -> Result<Backward, RetimeError> {
    let n = p.grid.len() - 1;
    let mut sets = Controllable::ending_at(n, p.x_end);
    let mut at_hi = vec![None; n];
    for w in blame.nodes.windows(2).rev() {
        let (i, next) = (w[0], w[1]);
        // Where the next point's curve did not come from its stage, this one's is likely
        // below its own bound on ṡ² too (rows with a ≠ 0 set it): found first, it is where
        // the stage's search starts.
        let cap = if next < n && !curve.known(next) {
            curve.at(i, stage.compiled).map_err(|e| blame.point(i, e))?
        } else {
            f64::INFINITY
        };
        let own = stage.compiled.point_x(i).hi;
        let lines = stage.fill(i, next, sets.lo[next], sets.hi[next]);
        let start = lines.x.hi;
        let ((bottom, top), at_top) =
            controllable(&lines, cap, p.method).map_err(|e| blame.stage(i, e))?;
        (sets.lo[i], sets.hi[i], at_hi[i]) = (bottom, top, at_top);
        // A stage that holds at its point's own bound on ṡ² puts the curve there.
        if at_top.is_some() && start == own {
            curve.note(i, top);
        }
    }
    Ok(Backward { sets, at_hi })
}

/// From `ṡ(start)²`, the largest `s̈` on each stage that stays within the backward bounds;
/// `steep` notes whether a stage after the first has a steep top there ([`steep`]).
pub(super) fn forward(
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
        let known = backward.at_hi[i].filter(|_| x == sets.hi[i]);
        let (u, x_next) = forward_step(stage, sets, i, next, x, known, blame)?;
        if i > 0 && !profile.steep {
            let delta = stage.grid[next] - stage.grid[i];
            profile.steep = steep(&stage.fill(i, next, sets.lo[next], sets.hi[next]), x, delta);
        }
        profile.record(stage.grid, i, next, u, 0.0, x_next);
    }
    Ok(profile)
}

/// One forward step from node `i` at `ṡ² = x` to node `next` with one `s̈`: the largest `s̈`
/// and the `ṡ²` it reaches. `known`: the stage's `(α, β)` at `x`, if an LP noted them.
pub(super) fn forward_step(
    stage: &mut Stage,
    sets: &Controllable,
    i: usize,
    next: usize,
    x: f64,
    known: Option<Extremes>,
    blame: &Blame,
) -> Result<(f64, f64), RetimeError> {
    let (lo, hi) = (sets.lo[next], sets.hi[next]);
    let delta = stage.grid[next] - stage.grid[i];
    step(&stage.fill(i, next, lo, hi), x, delta, lo, hi, known)
        .map_err(|row| blame.stage(i, Infeasible { row }))
}

/// The `ṡ²` interval at a stage's start from which its end is reached, below `cap`: the
/// least and the largest for reachability, `0` and the largest for the MVC method; and
/// `(α, β)` at the largest if the LP ended where it started.
#[inline(always)]
pub(super) fn controllable(
    lines: &Lines,
    cap: f64,
    method: Method,
) -> Result<((f64, f64), Option<Extremes>), Infeasible> {
    match method {
        Method::Reachability => x_interval_noting(lines, 0.0, cap),
        Method::Mvc => x_upper_noting(lines, 0.0, cap).map(|(top, at_top)| ((0.0, top), at_top)),
    }
}

/// One forward step from `ṡ² = x` over a stage of length `delta` with one `s̈`, whose lines
/// include `lo ≤ x_next ≤ hi`: the largest `s̈` and the `ṡ²` it reaches, or the row that
/// makes the stage infeasible. `known`: the bounds on `s̈` at `x`, if an LP noted them.
pub(super) fn step(
    lines: &Lines,
    x: f64,
    delta: f64,
    lo: f64,
    hi: f64,
    known: Option<Extremes>,
) -> Result<(f64, f64), Option<usize>> {
    let (b_lo, b_hi, x_violation) = match known {
        Some(bounds) => u_range_with(lines, x, bounds),
        None => u_range(lines, x),
    };
    let close = (b_lo - b_hi).abs() <= 1e-9 * b_lo.abs().max(b_hi.abs()).max(1e-12);
    if (x_violation.is_some() || b_lo > b_hi) && !(x_violation.is_none() && close) {
        // Round-off at the edge of the controllable set: take the bound that keeps the
        // next point reachable, and let verification judge.
        if b_hi.is_nan() || b_lo.is_nan() || (b_lo - b_hi) > 1e-6 * (1.0 + b_lo.abs()) {
            let b = u_bounds(lines, x);
            return Err(b.x_violation.map(|v| v.0).or(b.hi_row).or(b.lo_row));
        }
    }
    let u = if b_hi.is_finite() {
        b_hi
    } else {
        (hi - x) / (2.0 * delta)
    };
    let x_next = (x + 2.0 * delta * u).clamp(lo, hi).max(0.0);
    Ok(((x_next - x) / (2.0 * delta), x_next))
}
