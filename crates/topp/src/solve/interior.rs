//! The optimum's program ([`Program`], `docs/method.md` §7) by a primal-dual interior-point
//! method on its chain: the duration `F(y)` is convex and couples only neighbouring nodes, and
//! so does every row, so each Newton system is tridiagonal and costs `O(m)`.
//!
//! With the rows `G y ≤ h`, slacks `s = h − G y > 0` and multipliers `λ > 0`, the method
//! follows `∇F + Gᵀ λ = 0`, `G y + s = h`, `λ_i s_i = μ` as `μ → 0` (Mehrotra's predictor and
//! corrector, from a start that need not meet the rows). Eliminating `ds` and `dλ` leaves
//! `(∇²F + Gᵀ Λ S⁻¹ G) dy = −r_d − Gᵀ S⁻¹ (Λ r_p − r_c)`, on the free nodes (a held node
//! splits the chain).

use super::optimum::{ChainRow, Program};

/// Iterations before the method gives up (Clarabel then solves the program).
const ITERATIONS: usize = 100;
/// The duality gap `s · λ` at the end, relative to `F`: the duration is within about it of
/// the optimum (once the rows hold).
const GAP: f64 = 1e-10;
/// The rows' residual at the end (they are of unit size, `y` of order 1).
const PRIMAL: f64 = 1e-9;
/// `∇F + Gᵀ λ` at the end, relative to `∇F`'s largest entry.
const DUAL: f64 = 1e-8;
/// Looser ends, for the best iterate where the method stalls short of the others (nearly
/// parallel rows at the optimum) and its steps then diverge.
const STALLED: [f64; 3] = [1e-8, 1e-8, 1e-6];
/// Iterations without a better such iterate before the method stops at the best.
const PATIENCE: usize = 8;
/// Of the largest step ([`step`]) a step goes.
const TO_BOUNDARY: f64 = 0.99;

/// `y` at every node minimising `F` on the program's rows (the held nodes as held), or `None`
/// where the method does not converge within [`ITERATIONS`] (or a Newton system is not
/// positive definite, or the steps diverge) and no iterate met the [`STALLED`] ends.
pub(super) fn solve(p: &Program) -> Option<Vec<f64>> {
    let m = p.stages();
    let free: Vec<bool> = p.held.iter().map(Option::is_none).collect();
    if !free.contains(&true) {
        return Some(p.with_held(|_| 0.0));
    }
    let rows = &p.rows;
    let n = rows.len();
    // y at every node; the held ones stay as given.
    let mut y = p.with_held(|k| p.greedy[k].max(1e-2));
    let mut s: Vec<f64> = rows
        .iter()
        .map(|r| (r.rhs - value(r, &y)).max(1e-2))
        .collect();
    let mut lambda: Vec<f64> = s.iter().map(|s| 1e-2 / (m as f64 * s)).collect();
    let mut w = Newton::new(m, n, free);
    // The iterate with the least gap among those within the looser ends, and that gap.
    let (mut best, mut best_gap, mut since) = (None::<Vec<f64>>, f64::INFINITY, 0);
    // The least gap so far: a gap 1e12 times that is a breakdown (the steps diverge).
    let mut least = f64::INFINITY;
    for _ in 0..ITERATIONS {
        let objective = w.derivatives(p, &y);
        // Residuals: dual at the free nodes, primal per row.
        w.r_d.copy_from_slice(&w.gradient);
        for (r, l) in rows.iter().zip(&lambda) {
            w.r_d[r.k] += l * r.at;
            w.r_d[r.k + 1] += l * r.next;
        }
        let mut primal = 0.0f64;
        for (i, r) in rows.iter().enumerate() {
            w.r_p[i] = value(r, &y) + s[i] - r.rhs;
            primal = primal.max(w.r_p[i].abs());
        }
        let (mut scale, mut dual) = (0.0f64, 0.0f64);
        for k in (0..=m).filter(|&k| w.free[k]) {
            scale = scale.max(w.gradient[k].abs());
            dual = dual.max(w.r_d[k].abs());
        }
        let gap: f64 = s.iter().zip(&lambda).map(|(s, l)| s * l).sum();
        let stalled = best.is_some() && since > PATIENCE;
        if !(objective.is_finite() && gap.is_finite()) || stalled || gap > 1e12 * least {
            break;
        }
        least = least.min(gap);
        if gap <= GAP * objective && primal <= PRIMAL && dual <= DUAL * scale {
            return Some(y);
        }
        let [gap_loose, primal_loose, dual_loose] = STALLED;
        let loose = gap <= gap_loose * objective && primal <= primal_loose;
        since += 1;
        if loose && dual <= dual_loose * scale && gap < best_gap {
            (best_gap, since) = (gap, 0);
            match &mut best {
                Some(b) => b.copy_from_slice(&y),
                None => best = Some(y.clone()),
            }
        }
        // The Newton matrix: ∇²F plus each row's λ / s g gᵀ, factored once for both steps.
        for (i, r) in rows.iter().enumerate() {
            let d = lambda[i] / s[i];
            w.diagonal[r.k] += d * r.at * r.at;
            w.diagonal[r.k + 1] += d * r.next * r.next;
            w.off[r.k] += d * r.at * r.next;
        }
        if !w.factor(m) {
            break;
        }
        let mu = gap / n.max(1) as f64;
        // Predictor: r_c = s λ.
        for i in 0..n {
            w.r_c[i] = s[i] * lambda[i];
        }
        w.direction(rows, &s, &lambda, m);
        let alpha = step(&y, &w.dy, &s, &w.ds, &lambda, &w.dl).min(1.0);
        let predicted: f64 = (0..n)
            .map(|i| (s[i] + alpha * w.ds[i]) * (lambda[i] + alpha * w.dl[i]))
            .sum::<f64>()
            / n.max(1) as f64;
        let sigma = (predicted / mu).powi(3).min(1.0);
        // Corrector: r_c = s λ + ds dλ − σ μ.
        for i in 0..n {
            w.r_c[i] = s[i] * lambda[i] + w.ds[i] * w.dl[i] - sigma * mu;
        }
        w.direction(rows, &s, &lambda, m);
        let alpha = (TO_BOUNDARY * step(&y, &w.dy, &s, &w.ds, &lambda, &w.dl)).min(1.0);
        // dy is zero where y is held.
        for (y, dy) in y.iter_mut().zip(&w.dy) {
            *y += alpha * dy;
        }
        for i in 0..n {
            s[i] += alpha * w.ds[i];
            lambda[i] += alpha * w.dl[i];
        }
    }
    best
}

/// `g · y` of a row.
fn value(r: &ChainRow, y: &[f64]) -> f64 {
    r.at * y[r.k] + r.next * y[r.k + 1]
}

/// The largest step along `(dy, ds, dλ)` that keeps `s` and `λ` non-negative and no more
/// than halves any free `y` (`dy` is zero at the others): `F`'s quadratic model fails as
/// `y → 0`.
fn step(y: &[f64], dy: &[f64], s: &[f64], ds: &[f64], l: &[f64], dl: &[f64]) -> f64 {
    let limit = |v: &[f64], d: &[f64]| {
        v.iter()
            .zip(d)
            .filter(|(_, d)| **d < 0.0)
            .map(|(v, d)| -v / d)
            .fold(f64::INFINITY, f64::min)
    };
    let halves = 0.5 * limit(y, dy);
    halves.min(limit(s, ds)).min(limit(l, dl))
}

/// The method's workspace: `F`'s derivatives, the residuals, the tridiagonal Newton matrix's
/// factors and the direction. Node-indexed vectors have an entry at every node; the held
/// nodes' are never read as unknowns.
struct Newton {
    /// Whether node `k`'s `y` is an unknown.
    free: Vec<bool>,
    gradient: Vec<f64>,
    /// The Newton matrix's diagonal, then its factor `D`.
    diagonal: Vec<f64>,
    /// Its entries between nodes `k` and `k + 1`, then the factor `L`'s `l_k`.
    off: Vec<f64>,
    r_d: Vec<f64>,
    r_p: Vec<f64>,
    r_c: Vec<f64>,
    dy: Vec<f64>,
    ds: Vec<f64>,
    dl: Vec<f64>,
}

impl Newton {
    fn new(m: usize, n: usize, free: Vec<bool>) -> Newton {
        let nodes = vec![0.0; m + 1];
        let rows = vec![0.0; n];
        Newton {
            free,
            gradient: nodes.clone(),
            diagonal: nodes.clone(),
            off: nodes.clone(),
            r_d: nodes.clone(),
            r_p: rows.clone(),
            r_c: rows.clone(),
            dy: nodes,
            ds: rows.clone(),
            dl: rows,
        }
    }

    /// `F(y)`, with `∇F` in `gradient` and `∇²F` in `diagonal` and `off`. Stage `k`'s term is
    /// `w / v` with `v = ω √y_k + (1 − ω) √y_{k+1}`: with `p = ω / 2√y_k` and
    /// `q = (1 − ω) / 2√y_{k+1}` its gradient is `−w (p, q) / v²` and its Hessian
    /// `2 w (p, q)(p, q)ᵀ / v³ + w / v² diag(p / 2y_k, q / 2y_{k+1})`.
    fn derivatives(&mut self, program: &Program, y: &[f64]) -> f64 {
        self.gradient.fill(0.0);
        self.diagonal.fill(0.0);
        self.off.fill(0.0);
        let (m, mut objective) = (program.stages(), 0.0);
        for k in 0..m {
            let (w, share) = (program.weight[k], program.share[k]);
            let (a, b) = (y[k].sqrt(), y[k + 1].sqrt());
            let v = share * a + (1.0 - share) * b;
            // Held nodes' derivatives (infinite at rest) are not needed.
            let p = if self.free[k] { share / (2.0 * a) } else { 0.0 };
            let q = if self.free[k + 1] {
                (1.0 - share) / (2.0 * b)
            } else {
                0.0
            };
            let (first, second) = (w / (v * v), 2.0 * w / (v * v * v));
            objective += w / v;
            self.gradient[k] -= first * p;
            self.gradient[k + 1] -= first * q;
            self.diagonal[k] += second * p * p + first * p / (2.0 * y[k]).max(f64::MIN_POSITIVE);
            self.diagonal[k + 1] +=
                second * q * q + first * q / (2.0 * y[k + 1]).max(f64::MIN_POSITIVE);
            self.off[k] += second * p * q;
        }
        objective
    }

    /// Factors the matrix on the free nodes as `L D Lᵀ` in place (a held node is an identity
    /// row and column: the chain splits there); `false` where it is not positive definite.
    fn factor(&mut self, m: usize) -> bool {
        for k in 0..=m {
            if !self.free[k] {
                self.diagonal[k] = 1.0;
                self.off[k] = 0.0;
                if k > 0 {
                    self.off[k - 1] = 0.0;
                }
                continue;
            }
            if k > 0 && self.free[k - 1] {
                let l = self.off[k - 1] / self.diagonal[k - 1];
                self.diagonal[k] -= l * self.off[k - 1];
                self.off[k - 1] = l;
            }
            if !(self.diagonal[k] > 0.0 && self.diagonal[k].is_finite()) {
                return false;
            }
        }
        true
    }

    /// The direction for the residuals and `r_c`, with the factored matrix.
    fn direction(&mut self, rows: &[ChainRow], s: &[f64], lambda: &[f64], m: usize) {
        // The right side −r_d − Gᵀ S⁻¹ (Λ r_p − r_c), into dy.
        for k in 0..=m {
            self.dy[k] = -self.r_d[k];
        }
        for (i, r) in rows.iter().enumerate() {
            let v = (lambda[i] * self.r_p[i] - self.r_c[i]) / s[i];
            self.dy[r.k] -= r.at * v;
            self.dy[r.k + 1] -= r.next * v;
        }
        // L D Lᵀ dy = right side on the free nodes, dy = 0 on the held ones.
        for (dy, free) in self.dy.iter_mut().zip(&self.free) {
            if !free {
                *dy = 0.0;
            }
        }
        for k in 1..=m {
            self.dy[k] -= self.off[k - 1] * self.dy[k - 1];
        }
        for k in 0..=m {
            self.dy[k] /= self.diagonal[k];
        }
        for k in (0..m).rev() {
            self.dy[k] -= self.off[k] * self.dy[k + 1];
        }
        for (i, r) in rows.iter().enumerate() {
            self.ds[i] = -self.r_p[i] - value(r, &self.dy);
            self.dl[i] = -(self.r_c[i] + lambda[i] * self.ds[i]) / s[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solve::testing::uniform;

    /// A random program with a known feasible `y*`: 1–6 rows of random directions per stage,
    /// tight at `y*` or not, an upper bound at every free node, the ends and one node in
    /// twenty held at `y*`; the ends at rest in a third of the cases.
    fn program(state: &mut u64) -> Program {
        let m = 2 + (uniform(state, 0.0, 120.0) as usize);
        let rest = uniform(state, 0.0, 3.0) < 1.0;
        let feasible: Vec<f64> = (0..=m)
            .map(|k| {
                if rest && (k == 0 || k == m) {
                    0.0
                } else {
                    uniform(state, 0.05, 1.0)
                }
            })
            .collect();
        // The ends, and one node in twenty inside (a window's fixed ṡ), held at y*.
        let held: Vec<Option<f64>> = (0..=m)
            .map(|k| {
                let held = k == 0 || k == m || uniform(state, 0.0, 1.0) < 0.05;
                held.then_some(feasible[k])
            })
            .collect();
        let mut rows = Vec::new();
        for k in 0..m {
            for _ in 0..1 + uniform(state, 0.0, 6.0) as usize {
                let angle = uniform(state, 0.0, std::f64::consts::TAU);
                let (at, next) = (angle.cos(), angle.sin());
                let size = at.abs().max(next.abs());
                let (at, next) = (at / size, next / size);
                let tight = uniform(state, 0.0, 1.0) < 0.3;
                let slack = if tight { 0.0 } else { uniform(state, 0.0, 0.5) };
                let rhs = at * feasible[k] + next * feasible[k + 1] + slack;
                if held[k].is_none() || held[k + 1].is_none() {
                    rows.push(ChainRow { k, at, next, rhs });
                }
            }
            if held[k].is_none() {
                let rhs = feasible[k] + uniform(state, 0.0, 0.3);
                rows.push(ChainRow {
                    k,
                    at: 1.0,
                    next: 0.0,
                    rhs,
                });
            }
        }
        let x_bar: Vec<f64> = (0..=m).map(|_| uniform(state, 0.1, 1.0)).collect();
        let root: Vec<f64> = x_bar.iter().map(|x| x.sqrt()).collect();
        let times: Vec<f64> = (0..m)
            .map(|k| uniform(state, 0.5, 2.0) / (root[k] + root[k + 1]))
            .collect();
        let total: f64 = times.iter().sum();
        Program {
            held,
            greedy: (0..=m).map(|_| uniform(state, 0.0, 1.0)).collect(),
            weight: times.iter().map(|t| t / total).collect(),
            share: (0..m).map(|k| root[k] / (root[k] + root[k + 1])).collect(),
            x_bar,
            rows,
        }
    }

    /// The method's optimum meets every row and is Clarabel's, on 500 random programs.
    #[test]
    fn the_chain_method_finds_clarabels_optimum() {
        let mut state = 11;
        let (mut worst, mut best, mut worst_row) = (0.0f64, 0.0f64, 0.0f64);
        let mut failures = 0;
        for case in 0..500 {
            let p = program(&mut state);
            let Some(ours) = solve(&p) else {
                failures += 1;
                continue;
            };
            let theirs = p.clarabel().expect("Clarabel solves it");
            for r in &p.rows {
                worst_row = worst_row.max(value(r, &ours) - r.rhs);
            }
            let (f, g) = (p.objective(&ours), p.objective(&theirs));
            worst = worst.max(f / g - 1.0);
            best = best.min(f / g - 1.0);
            // Clarabel's solution meets the rows within its tolerance (up to 5.6e-11 here),
            // and at a degenerate optimum (rows tight at y*, held nodes) with large
            // multipliers that is worth up to 1.4e-8 of F; it also stops farther from the
            // optimum at times (5.6e-8 above ours once in 5000). As `tests/reference.rs`:
            assert!(
                f <= g * (1.0 + 1e-7),
                "case {case}: {f} against Clarabel's {g}"
            );
        }
        eprintln!(
            "F over Clarabel's: {best:.1e} to {worst:.1e}; the rows within {worst_row:.1e}; \
             {failures} left to Clarabel"
        );
        assert!(worst_row <= 1e-10, "a row violated by {worst_row:.1e}");
        assert_eq!(failures, 0, "programs the method left to Clarabel");
    }
}
