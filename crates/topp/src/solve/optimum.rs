//! The time-optimal profile of the constant-`s̈` discretisation where the greedy forward pass
//! may miss it (`docs/method.md` §7, "When the forward pass is the optimum").
//!
//! From `x_i = ṡ_i²` a stage reaches at most `y(x_i) = x_i + 2 Δ β(x_i)`. Where an upper line
//! steeper than `−1 / 2Δ` binds just left of the greedy `x_i` (a *steep top*), `y` falls as
//! `x_i` grows and a lower `x_i` can be faster overall. The discretisation is then solved as
//! the convex program it is, `min Σ 2 Δ_k / (√x_k + √x_{k+1})` over the stages' lines
//! ([`Program`]), by the interior-point method of `interior.rs`, and where that does not
//! converge as a second-order cone program on Clarabel; a forward pass follows its profile
//! within each stage's exact bounds on `s̈`, so the result satisfies the rows as the greedy one
//! does.

use super::blame::Blame;
use super::constant::forward_step;
use super::interior;
use super::stage::Stage;
use super::{Controllable, Forward};
use crate::feasible::{u_range, upper_slope_left, Line, Lines};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// Whether the stage `lines` (of length `delta`) has a steep top at `x`: an upper line
/// binding just left of `x` with `1 + 2 Δ slope < 0`.
pub(super) fn steep(lines: &Lines, x: f64, delta: f64) -> bool {
    1.0 + 2.0 * delta * upper_slope_left(lines, x) < -1e-9
}

/// `Σ 2 Δ / (√x_i + √x_next)` over the nodes.
pub(super) fn duration(grid: &[f64], nodes: &[usize], x: &[f64]) -> f64 {
    nodes
        .windows(2)
        .map(|w| 2.0 * (grid[w[1]] - grid[w[0]]) / (x[w[0]].sqrt() + x[w[1]].sqrt()))
        .sum()
}

/// The optimum's profile followed from `x_start` within the backward bounds, or why not: the
/// `s` where it could not be followed, if that is why, and what went wrong.
pub(super) fn optimal(
    stage: &mut Stage,
    sets: &Controllable,
    greedy: &Forward,
    x_start: f64,
    x_end: f64,
    blame: &Blame,
) -> Result<Forward, (Option<f64>, String)> {
    let program = Program::new(stage, sets, greedy, x_end, blame.nodes);
    let target = program.and_then(|p| p.solve()).map_err(|e| (None, e))?;
    let mut profile = Forward::starting_at(sets, x_start);
    for (k, w) in blame.nodes.windows(2).enumerate() {
        let (i, next) = (w[0], w[1]);
        let (x, delta) = (profile.x[i], stage.grid[next] - stage.grid[i]);
        let (u_hi, _) = forward_step(stage, sets, i, next, x, None, blame).map_err(|e| {
            let why = format!("the cone program's optimum could not be followed: {e}");
            (Some(stage.grid[i]), why)
        })?;
        let (lo, hi) = (sets.lo[next], sets.hi[next]);
        let (u_lo, _, _) = u_range(&stage.fill(i, next, lo, hi), x);
        let u = ((target[k + 1] - x) / (2.0 * delta)).max(u_lo).min(u_hi);
        let x_next = (x + 2.0 * delta * u).clamp(lo, hi).max(0.0);
        profile.record(
            stage.grid,
            i,
            next,
            (x_next - x) / (2.0 * delta),
            0.0,
            x_next,
        );
    }
    Ok(profile)
}

/// The optimum's program over the nodes `k = 0 … m` in the scaled unknowns `y_k = x_k / x̄_k`
/// (the ends' and those a window holds known): minimise the duration divided by the profile's
/// at `x̄`,
/// `F(y) = Σ_k w_k / (ω_k √y_k + (1 − ω_k) √y_{k+1})`, subject to [`ChainRow`]s of unit
/// size. `x̄_k` is the node's controllable set's top, within `[1e-3, 1]` of the greedy
/// profile's largest `ṡ²` (the greedy profile's own `x`, which can stop, left Clarabel 1 % from
/// the optimum on the stairs; one scale for all took twice the iterations); `w_k` is stage
/// `k`'s time at `x̄` over the total and `ω_k` the share of `√x̄_k` in `√x̄_k + √x̄_{k+1}`.
pub(super) struct Program {
    pub x_bar: Vec<f64>,
    /// `y` where it is known, by node: at the ends, and where the node's rows hold `ṡ²` at one
    /// value (a window's fixed `ṡ`; as two opposite rows it would leave the method no
    /// interior).
    pub held: Vec<Option<f64>>,
    /// `y` of the greedy profile at every node, a start.
    pub greedy: Vec<f64>,
    /// `w_k` by stage.
    pub weight: Vec<f64>,
    /// `ω_k` by stage.
    pub share: Vec<f64>,
    /// By stage, in the order of `k`.
    pub rows: Vec<ChainRow>,
}

/// The row `at · y_k + next · y_{k+1} ≤ rhs` of stage `k` (`next = 0` for a bound on
/// `y_k`); none is on held nodes alone.
#[derive(Clone, Copy, Debug)]
pub(super) struct ChainRow {
    pub k: usize,
    pub at: f64,
    pub next: f64,
    pub rhs: f64,
}

impl Program {
    /// The program of the stages between `nodes` on the backward pass's `sets`, from the
    /// greedy profile's start to `x_end`, or why not. Each stage line `u ≤ σ x_i + γ` (or `≥`)
    /// is, with `u = (x_next − x_i) / 2Δ`, the row `x_next − (1 + 2 Δ σ) x_i ≤ 2 Δ γ`; only the
    /// lines that bound `u` somewhere in the node's controllable interval are kept.
    pub fn new(
        stage: &mut Stage,
        sets: &Controllable,
        greedy: &Forward,
        x_end: f64,
        nodes: &[usize],
    ) -> Result<Program, String> {
        let m = nodes.len() - 1;
        let top = greedy.x.iter().copied().fold(0.0, f64::max);
        if !(top > 0.0 && top.is_finite()) {
            return Err(format!("the greedy profile's largest ṡ² is {top}"));
        }
        let x_bar: Vec<f64> = nodes
            .iter()
            .map(|&i| sets.hi[i].clamp(1e-3 * top, top))
            .collect();
        let mut held = vec![None; m + 1];
        (held[0], held[m]) = (Some(greedy.x[0] / x_bar[0]), Some(x_end / x_bar[m]));
        let grid = stage.grid;
        let mut rows = Vec::new();
        let mut envelope = Vec::new();
        for (k, w) in nodes.windows(2).enumerate() {
            let (i, next) = (w[0], w[1]);
            let delta = grid[next] - grid[i];
            let lines = stage.fill(i, next, sets.lo[next], sets.hi[next]);
            let (lo, hi) = (sets.lo[i].max(0.0), sets.hi[i]);
            if k > 0 && lines.x.hi.is_finite() && lines.x.hi - lines.x.lo <= 1e-12 * lines.x.hi {
                held[k] = Some(lines.x.hi / x_bar[k]);
            }
            let mut push = |at: f64, next: f64, rhs: f64| {
                if rhs.is_finite() {
                    rows.push(ChainRow { k, at, next, rhs });
                }
            };
            for (side, set) in [(1.0, lines.upper), (-1.0, lines.lower)] {
                envelope.clear();
                bounding(set, side, lo, hi, &mut envelope);
                for l in &envelope {
                    let (a, b) = (x_bar[k + 1], -(1.0 + 2.0 * delta * l.slope) * x_bar[k]);
                    let size = a.abs().max(b.abs());
                    let rhs = side * 2.0 * delta * l.intercept / size;
                    push(side * b / size, side * a / size, rhs);
                }
            }
            if lines.x.hi.is_finite() {
                push(1.0, 0.0, lines.x.hi / x_bar[k]);
            }
            if lines.x.lo > 0.0 && lines.x.lo.is_finite() {
                push(-1.0, 0.0, -lines.x.lo / x_bar[k]);
            }
        }
        // Rows on held nodes alone are known to hold or not: left out (a held node's own
        // bounds among them).
        let free = |k: usize, v: f64| held[k].is_none() && v != 0.0;
        rows.retain(|r| free(r.k, r.at) || free(r.k + 1, r.next));
        let root: Vec<f64> = x_bar.iter().map(|x| x.sqrt()).collect();
        let times: Vec<f64> = (0..m)
            .map(|k| 2.0 * (grid[nodes[k + 1]] - grid[nodes[k]]) / (root[k] + root[k + 1]))
            .collect();
        let total: f64 = times.iter().sum();
        Ok(Program {
            greedy: (0..=m).map(|k| greedy.x[nodes[k]] / x_bar[k]).collect(),
            weight: times.iter().map(|t| t / total).collect(),
            share: (0..m).map(|k| root[k] / (root[k] + root[k + 1])).collect(),
            x_bar,
            held,
            rows,
        })
    }

    /// The stages.
    pub fn stages(&self) -> usize {
        self.x_bar.len() - 1
    }

    /// The optimum's `ṡ²` at the nodes: by the interior-point method on the chain
    /// (`interior.rs`), and where that does not converge by Clarabel, or why not.
    pub fn solve(&self) -> Result<Vec<f64>, String> {
        let y = match interior::solve(self) {
            Some(y) => y,
            None => self.clarabel()?,
        };
        Ok(self.x_of(&y))
    }

    /// `ṡ²` at the nodes of `y` at the nodes (the held ones as held, each at least 0).
    fn x_of(&self, y: &[f64]) -> Vec<f64> {
        let held = self.held.iter().zip(y);
        let y = held.map(|(held, y)| held.unwrap_or(y.max(0.0)));
        y.zip(&self.x_bar).map(|(y, x_bar)| y * x_bar).collect()
    }

    /// `y` at the nodes, the held ones as held and the others `free`'s.
    pub fn with_held(&self, free: impl Fn(usize) -> f64) -> Vec<f64> {
        let held = self.held.iter().enumerate();
        held.map(|(k, held)| held.unwrap_or_else(|| free(k)))
            .collect()
    }

    /// `y` at the nodes by Clarabel, as a second-order cone program, or why not: `c_k ≤ √y_k`
    /// and `d_k ≥ 1 / (ω_k c_k + (1 − ω_k) c_{k+1})` at the nodes inside (a variable held at
    /// rest would leave the cones no interior), minimising `Σ w_k d_k`.
    pub fn clarabel(&self) -> Result<Vec<f64>, String> {
        let m = self.stages();
        // Node k's y and c: a variable where it is free, the known value where it is held.
        let mut column = vec![0; m + 1];
        let mut free = 0;
        for (k, held) in self.held.iter().enumerate() {
            if held.is_none() {
                column[k] = free;
                free += 1;
            }
        }
        if free == 0 {
            return Ok(self.with_held(|_| 0.0));
        }
        let y_of = |k: usize| self.held[k].map_or(Ok(column[k]), Err);
        let c_of = |k: usize| y_of(k).map(|v| free + v).map_err(f64::sqrt);
        let d_of = |k: usize| 2 * free + k;
        let width = 2 * free + m;
        let mut rows = Rows::default();
        for r in &self.rows {
            rows.push(&[(y_of(r.k), r.at), (y_of(r.k + 1), r.next)], r.rhs);
        }
        let inequalities = rows.b.len();
        // c_k² ≤ y_k (so y_k ≥ 0): (y_k + ½, y_k − ½, √2 c_k) in the second-order cone.
        for k in (0..=m).filter(|&k| self.held[k].is_none()) {
            rows.push(&[(y_of(k), -1.0)], 0.5);
            rows.push(&[(y_of(k), -1.0)], -0.5);
            rows.push(&[(c_of(k), -std::f64::consts::SQRT_2)], 0.0);
        }
        // d_k v ≥ 1, v = ω_k c_k + (1 − ω_k) c_{k+1}: (d_k + v, d_k − v, 2) in the cone.
        for k in 0..m {
            let (d, share) = (Ok(d_of(k)), self.share[k]);
            let (c0, c1) = ((c_of(k), share), (c_of(k + 1), 1.0 - share));
            rows.push(&[(d, -1.0), (c0.0, -c0.1), (c1.0, -c1.1)], 0.0);
            rows.push(&[(d, -1.0), (c0.0, c0.1), (c1.0, c1.1)], 0.0);
            rows.push(&[], 2.0);
        }
        let mut q = vec![0.0; width];
        for (k, w) in self.weight.iter().enumerate() {
            q[d_of(k)] = *w;
        }
        let mut cones = vec![SupportedConeT::NonnegativeConeT(inequalities)];
        cones.extend((0..free + m).map(|_| SupportedConeT::SecondOrderConeT(3)));
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(1e-10)
            .tol_gap_rel(1e-10)
            .tol_feas(1e-9)
            .max_iter(200)
            .build()
            .map_err(|e| format!("Clarabel's settings: {e}"))?;
        let a = rows.matrix(width);
        let p = CscMatrix::zeros((width, width));
        let mut solver = DefaultSolver::new(&p, &q, &a, &rows.b, &cones, settings)
            .map_err(|e| format!("Clarabel refused the cone program: {e}"))?;
        solver.solve();
        let status = solver.solution.status;
        if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
            return Err(format!(
                "Clarabel ended the cone program for the optimum with {status:?}"
            ));
        }
        Ok(self.with_held(|k| solver.solution.x[column[k]]))
    }

    /// `F(y)`, `y` at every node.
    #[cfg(test)]
    pub fn objective(&self, y: &[f64]) -> f64 {
        (0..self.stages())
            .map(|k| {
                let v = self.share[k] * y[k].sqrt() + (1.0 - self.share[k]) * y[k + 1].sqrt();
                self.weight[k] / v
            })
            .sum()
    }
}

/// Rows `A z + s = b` of the cone program, as sparse terms.
#[derive(Default)]
struct Rows {
    terms: Vec<(usize, usize, f64)>,
    b: Vec<f64>,
}

impl Rows {
    /// The row `Σ v z_c ≤ rhs` (as `A z + s = b`): a term is a variable's column `Ok(c)` or a
    /// known value `Err(z)`, moved to the right side; a term of zero is left out, and so is a
    /// row of known values alone. One with no terms is a cone's constant entry.
    fn push(&mut self, terms: &[(Result<usize, f64>, f64)], mut rhs: f64) {
        if !terms.is_empty() && terms.iter().all(|t| t.0.is_err()) {
            return;
        }
        let row = self.b.len();
        for &(at, v) in terms.iter().filter(|t| t.1 != 0.0) {
            match at {
                Ok(c) => self.terms.push((row, c, v)),
                Err(z) => rhs -= v * z,
            }
        }
        self.b.push(rhs);
    }

    /// `A` in compressed columns.
    fn matrix(&mut self, width: usize) -> CscMatrix<f64> {
        self.terms.sort_by_key(|&(r, c, _)| (c, r));
        let mut colptr = vec![0; width + 1];
        for &(_, c, _) in &self.terms {
            colptr[c + 1] += 1;
        }
        for c in 0..width {
            colptr[c + 1] += colptr[c];
        }
        let rowval = self.terms.iter().map(|t| t.0).collect();
        let nzval = self.terms.iter().map(|t| t.2).collect();
        CscMatrix::new(self.b.len(), width, colptr, rowval, nzval)
    }
}

/// The lines of `set` that bound `u` somewhere on `lo ≤ x ≤ hi`, pushed to `out`: the lower
/// envelope of the upper lines (`side = 1`) or the upper envelope of the lower ones
/// (`side = −1`), walked from `lo` one breakpoint at a time. The others cannot bind.
fn bounding(set: &[Line], side: f64, lo: f64, hi: f64, out: &mut Vec<Line>) {
    // On side · line the envelope is the least: moving right, the next line has less slope.
    let value = |l: &Line, x: f64| side * (l.slope * x + l.intercept);
    let slope = |l: &Line| side * l.slope;
    let least = |x: f64| {
        set.iter().min_by(|p, q| {
            let by_value = value(p, x).total_cmp(&value(q, x));
            by_value.then(slope(p).total_cmp(&slope(q)))
        })
    };
    let Some(mut active) = least(lo) else {
        return;
    };
    let mut x = lo;
    for _ in 0..set.len() {
        out.push(*active);
        let mut next: Option<(f64, &Line)> = None;
        for l in set.iter().filter(|l| slope(l) < slope(active)) {
            let crossing = (value(l, 0.0) - value(active, 0.0)) / (slope(active) - slope(l));
            let crossing = crossing.max(x);
            let better = match next {
                None => true,
                Some((at, best)) => crossing < at || (crossing == at && slope(l) < slope(best)),
            };
            if better {
                next = Some((crossing, l));
            }
        }
        match next {
            Some((at, l)) if at <= hi => (x, active) = (at, l),
            _ => return,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::feasible::{LineBuffer, Row};
    use crate::solve::testing::uniform;

    /// The bounding lines give the same envelope as all lines, at every `x` of the interval
    /// (its ends, 200 points between and every crossing of two lines inside).
    #[test]
    fn the_bounding_lines_keep_the_envelope() {
        let mut state = 7;
        for case in 0..2000 {
            let count = 1 + case % 40;
            let rows: Vec<Row> = (0..count)
                .map(|_| {
                    let a = uniform(&mut state, -1.0, 1.0);
                    let a = if a.abs() < 0.05 { 0.5 } else { a };
                    let b = uniform(&mut state, -3.0, 3.0);
                    // Some lines repeated or parallel, as stages' rows are.
                    let b = if case % 7 == 0 { b.round() } else { b };
                    Row::new(a, b, uniform(&mut state, -5.0, 1.0))
                })
                .collect();
            let buffer = LineBuffer::of(&rows);
            let (lo, hi) = (uniform(&mut state, 0.0, 2.0), uniform(&mut state, 2.0, 9.0));
            for (side, set) in [(1.0, &buffer.upper), (-1.0, &buffer.lower)] {
                let mut kept = Vec::new();
                bounding(set, side, lo, hi, &mut kept);
                let envelope = |lines: &[Line], x: f64| {
                    let values = lines.iter().map(|l| side * (l.slope * x + l.intercept));
                    values.fold(f64::INFINITY, f64::min)
                };
                let mut xs: Vec<f64> = (0..=200)
                    .map(|k| lo + (hi - lo) * k as f64 / 200.0)
                    .collect();
                for p in set.iter() {
                    for q in set.iter().filter(|q| q.slope != p.slope) {
                        let x = (q.intercept - p.intercept) / (p.slope - q.slope);
                        if lo < x && x < hi {
                            xs.push(x);
                        }
                    }
                }
                for x in xs {
                    let (all, some) = (envelope(set, x), envelope(&kept, x));
                    let scale = 1.0 + all.abs() + x.abs() * 3.0;
                    assert!(
                        all == some || (all - some).abs() <= 1e-12 * scale,
                        "case {case} side {side}: {some} against {all} at x = {x}"
                    );
                }
                assert!(kept.len() <= set.len());
            }
        }
    }

    /// A narrow top: `u ≤ 1 − 10 x` binds at `x = 0.09` on a segment of length 0.1 (1 + 2 Δ
    /// slope = −1 < 0), and not once `u ≤ 0.2 − x` binds instead (1 + 2 Δ slope = 0.8).
    #[test]
    fn a_steep_top_is_one_whose_binding_line_falls_faster_than_minus_one_over_two_delta() {
        let rows = [Row::new(1.0, 10.0, -1.0), Row::new(1.0, 1.0, -0.2)];
        let buffer = LineBuffer::of(&rows);
        // At x = 0.09: 1 − 0.9 = 0.1 against 0.2 − 0.09 = 0.11: the steep line binds.
        assert!(steep(&buffer.lines(), 0.09, 0.1));
        // At x = 0.05: 0.5 against 0.15: the shallow line binds.
        assert!(!steep(&buffer.lines(), 0.05, 0.1));
        // On a segment of 0.01 the same line is not steep (1 + 2 Δ slope = 0.8).
        assert!(!steep(&buffer.lines(), 0.09, 0.01));
    }
}
