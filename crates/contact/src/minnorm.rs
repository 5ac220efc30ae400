//! The least-norm point of a polyhedron, `min ½‖z‖²  s.t.  A z ≤ b`, by the dual active-set
//! method of Goldfarb and Idnani (Math. Programming 27, 1983) with the identity as Hessian
//! (`docs/method.md` §4).
//!
//! The method starts at the unconstrained minimum `z = 0` and keeps the optimality conditions
//! `z + A_Wᵀ u = 0`, `u ≥ 0` of an active set `W` of rows held with equality. Each step takes
//! the most violated row `p` and moves along `z + t dz`, `u_W − t r`, `u_p = t`, which keeps
//! those conditions for every `t`: `dz` is `−a_p` projected off the span of the active rows
//! and `r` holds the coefficients of the rest of `a_p` in those rows. The step ends when row
//! `p` holds with equality (it joins `W`) or, first, when an active multiplier reaches zero
//! (that row leaves `W` and the step goes on). The cost grows strictly at each join, so no
//! active set comes back. `A z ≤ b` is infeasible when `a_p` lies in the span of the active
//! rows and no active multiplier falls as `u_p` grows.
//!
//! The active rows are kept factored as `A_Wᵀ = J₁ R`, with `J = [J₁ J₂]` orthogonal
//! (`n x n`) and `R` upper triangular (`q x q`), updated by Givens rotations as rows join and
//! leave. One product `d = Jᵀ a_p` gives both directions: `dz = −J₂ d₂` and `R r = d₁`.

/// The outcome of one solve; the solution is in [`MinNorm::z`] when it is `Solved`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solve {
    Solved,
    Infeasible,
    /// The iteration cap was hit (round-off cycling): the caller falls back to another solver.
    Failed,
}

/// Reusable workspace of the active-set solve.
#[derive(Default)]
pub struct MinNorm {
    /// The solution, `n` entries.
    pub z: Vec<f64>,
    /// `J`, column-major `n x n`.
    j: Vec<f64>,
    /// `R`, column-major `n x n`; its leading `q x q` upper triangle is used.
    r: Vec<f64>,
    /// Active rows (indices into `A`), and their multipliers, in the column order of `R`.
    active: Vec<usize>,
    u: Vec<f64>,
    /// Scratch: `d = Jᵀ a_p`, `dz`, `r` (the dual direction), row norms.
    d: Vec<f64>,
    dz: Vec<f64>,
    dual: Vec<f64>,
    norms: Vec<f64>,
    /// Which rows are active.
    is_active: Vec<bool>,
}

/// Relative tolerance of a violation of row `i` (of `‖a_i‖ max(1, max_k |b_k| / ‖a_k‖)`), and
/// of `a_p`'s part outside the span of the active rows (of `‖a_p‖`).
const TOL: f64 = 1e-12;

impl MinNorm {
    /// Solves `min ½‖z‖²  s.t.  A z ≤ b` with `A` row-major `m x n` (`m = b.len()`).
    pub fn solve(&mut self, n: usize, a: &[f64], b: &[f64]) -> Solve {
        let m = b.len();
        debug_assert_eq!(a.len(), m * n);
        self.reset(n, m);
        let row = |i: usize| &a[i * n..(i + 1) * n];
        let mut scale = 1.0f64;
        for (i, &bi) in b.iter().enumerate() {
            let norm = row(i).iter().map(|v| v * v).sum::<f64>().sqrt();
            self.norms[i] = norm;
            if norm > 0.0 {
                scale = scale.max(bi.abs() / norm);
            } else if bi < 0.0 {
                return Solve::Infeasible;
            }
        }
        let tol = TOL * scale;
        // Each join raises the cost, each drop follows a join; generous for round-off.
        for _ in 0..10 * (m + n) {
            let mut p = None;
            let mut worst = tol;
            for (i, &bi) in b.iter().enumerate() {
                if self.is_active[i] || self.norms[i] == 0.0 {
                    continue;
                }
                let v = (dot(row(i), &self.z) - bi) / self.norms[i];
                if v > worst {
                    (worst, p) = (v, Some(i));
                }
            }
            let Some(p) = p else {
                return Solve::Solved;
            };
            match self.enter(n, p, row(p), b[p]) {
                Some(true) => {}
                Some(false) => return Solve::Infeasible,
                None => return Solve::Failed,
            }
        }
        Solve::Failed
    }

    /// The active rows and their multipliers: `z = −Σ u_k a_k` over them.
    #[cfg(test)]
    fn multipliers(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.active.iter().copied().zip(self.u.iter().copied())
    }

    fn reset(&mut self, n: usize, m: usize) {
        self.z.clear();
        self.z.resize(n, 0.0);
        self.j.clear();
        self.j.resize(n * n, 0.0);
        (0..n).for_each(|c| self.j[c * n + c] = 1.0);
        self.r.clear();
        self.r.resize(n * n, 0.0);
        self.active.clear();
        self.u.clear();
        self.d.resize(n, 0.0);
        self.dz.resize(n, 0.0);
        self.dual.resize(n, 0.0);
        self.norms.clear();
        self.norms.resize(m, 0.0);
        self.is_active.clear();
        self.is_active.resize(m, false);
    }

    /// Moves until violated row `p` (`a_p · z ≤ b_p`) holds with equality and joins the active
    /// set: `Some(true)`; `Some(false)` if the rows are infeasible; `None` on a step cap.
    fn enter(&mut self, n: usize, p: usize, ap: &[f64], bp: f64) -> Option<bool> {
        let mut up = 0.0;
        for _ in 0..=n {
            let q = self.active.len();
            for c in 0..n {
                self.d[c] = dot(&self.j[c * n..(c + 1) * n], ap);
            }
            // dz = −J₂ d₂, and ‖dz‖² = ‖d₂‖².
            let outside: f64 = self.d[q..].iter().map(|v| v * v).sum();
            self.dz.iter_mut().for_each(|v| *v = 0.0);
            for c in q..n {
                let (dc, col) = (self.d[c], &self.j[c * n..(c + 1) * n]);
                self.dz.iter_mut().zip(col).for_each(|(v, j)| *v -= dc * j);
            }
            // R r = d₁, back substitution.
            for i in (0..q).rev() {
                let tail: f64 = (i + 1..q).map(|c| self.r[c * n + i] * self.dual[c]).sum();
                self.dual[i] = (self.d[i] - tail) / self.r[i * n + i];
            }
            // The longest step before an active multiplier reaches zero.
            let mut partial = (f64::INFINITY, usize::MAX);
            for k in 0..q {
                if self.dual[k] > 0.0 && self.u[k] / self.dual[k] < partial.0 {
                    partial = (self.u[k] / self.dual[k], k);
                }
            }
            let norm2 = ap.iter().map(|v| v * v).sum::<f64>();
            let full = if outside > TOL * TOL * norm2 {
                Some((dot(ap, &self.z) - bp) / outside)
            } else {
                None
            };
            let t = match full {
                Some(t) => t.min(partial.0),
                None if partial.1 == usize::MAX => return Some(false),
                None => partial.0,
            };
            if full.is_some() {
                self.z
                    .iter_mut()
                    .zip(&self.dz)
                    .for_each(|(z, d)| *z += t * d);
            }
            for k in 0..q {
                self.u[k] -= t * self.dual[k];
            }
            up += t;
            if full == Some(t) {
                self.join(n, p, up);
                return Some(true);
            }
            self.leave(n, partial.1);
        }
        None
    }

    /// Row `p` joins with multiplier `u`: rotations on `d = Jᵀ a_p` zero its entries past
    /// index `q`, and its first `q + 1` entries are `R`'s new column.
    fn join(&mut self, n: usize, p: usize, u: f64) {
        let q = self.active.len();
        for c in (q + 1..n).rev() {
            let (x, y) = (self.d[c - 1], self.d[c]);
            if y == 0.0 {
                continue;
            }
            let h = x.hypot(y);
            let (cos, sin) = (x / h, y / h);
            self.d[c - 1] = h;
            self.d[c] = 0.0;
            self.rotate_columns(n, c - 1, cos, sin);
        }
        self.r[q * n..q * n + q + 1].copy_from_slice(&self.d[..=q]);
        self.active.push(p);
        self.u.push(u);
        self.is_active[p] = true;
    }

    /// Active row `k` (position in `R`) leaves: its column is removed, and rotations on rows
    /// `k..q` bring the Hessenberg rest back to triangular.
    fn leave(&mut self, n: usize, k: usize) {
        let q = self.active.len();
        for c in k..q - 1 {
            let (dst, src) = self.r.split_at_mut((c + 1) * n);
            dst[c * n..c * n + c + 2].copy_from_slice(&src[..c + 2]);
        }
        for c in k..q - 1 {
            let (x, y) = (self.r[c * n + c], self.r[c * n + c + 1]);
            let h = x.hypot(y);
            let (cos, sin) = (x / h, y / h);
            for cc in c..q - 1 {
                let (ri, rj) = (self.r[cc * n + c], self.r[cc * n + c + 1]);
                self.r[cc * n + c] = cos * ri + sin * rj;
                self.r[cc * n + c + 1] = -sin * ri + cos * rj;
            }
            self.rotate_columns(n, c, cos, sin);
        }
        self.is_active[self.active[k]] = false;
        self.active.remove(k);
        self.u.remove(k);
    }

    /// `J ← J Gᵀ` on columns `c, c + 1`, for the rotation `G = [cos sin; −sin cos]` applied to
    /// the rows `c, c + 1` of `Jᵀ a` (or of `R`).
    fn rotate_columns(&mut self, n: usize, c: usize, cos: f64, sin: f64) {
        let (left, right) = self.j.split_at_mut((c + 1) * n);
        let (a, b) = (&mut left[c * n..], &mut right[..n]);
        for (x, y) in a.iter_mut().zip(b.iter_mut()) {
            (*x, *y) = (cos * *x + sin * *y, -sin * *x + cos * *y);
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lp::{DenseProblem, Outcome};

    /// SplitMix64 in [−1, 1).
    fn generator(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            2.0 * (((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64) - 1.0
        }
    }

    #[test]
    fn small_cases_by_hand() {
        let mut qp = MinNorm::default();
        // z0 + z1 ≥ 2: (1, 1).
        assert_eq!(qp.solve(2, &[-1.0, -1.0], &[-2.0]), Solve::Solved);
        assert!((qp.z[0] - 1.0).abs() < 1e-15 && (qp.z[1] - 1.0).abs() < 1e-15);
        // And z0 ≤ 0.5: (0.5, 1.5), the first row leaving no room.
        assert_eq!(
            qp.solve(2, &[-1.0, -1.0, 1.0, 0.0], &[-2.0, 0.5]),
            Solve::Solved
        );
        assert!((qp.z[0] - 0.5).abs() < 1e-15 && (qp.z[1] - 1.5).abs() < 1e-15);
        // z0 ≥ 1 and z0 ≤ 0: infeasible. A zero row with b < 0: infeasible.
        assert_eq!(qp.solve(1, &[-1.0, 1.0], &[-1.0, 0.0]), Solve::Infeasible);
        assert_eq!(qp.solve(2, &[0.0, 0.0], &[-1.0]), Solve::Infeasible);
        // The origin feasible: it is the solution.
        assert_eq!(qp.solve(2, &[1.0, 1.0], &[1.0]), Solve::Solved);
        assert_eq!(qp.z, [0.0, 0.0]);
    }

    /// Degenerate optima: many rows (and duplicates) through the solution `z*`, every one of
    /// them nearly along `−z*`, so that `−z*` lies in their cone and more rows are tight at
    /// `z*` than there are unknowns.
    #[test]
    fn degenerate_vertices_are_solved() {
        let mut rand = generator(11);
        let mut qp = MinNorm::default();
        for case in 0..50 {
            let n = 2 + case % 6;
            let star: Vec<f64> = (0..n).map(|_| 2.0 * rand()).collect();
            let norm = dot(&star, &star).sqrt();
            let (mut a, mut b) = (Vec::new(), Vec::new());
            for i in 0..4 * n {
                let row: Vec<f64> = star.iter().map(|s| -s / norm + 0.3 * rand()).collect();
                b.push(dot(&row, &star));
                a.extend_from_slice(&row);
                if i % 3 == 0 {
                    // The same row again.
                    b.push(dot(&row, &star));
                    a.extend_from_slice(&row);
                }
            }
            assert_eq!(qp.solve(n, &a, &b), Solve::Solved, "case {case}");
            for (x, y) in qp.z.iter().zip(&star) {
                assert!(
                    (x - y).abs() <= 1e-10 * (1.0 + norm),
                    "case {case}: {:?} {star:?}",
                    qp.z
                );
            }
        }
    }

    /// Random polyhedra around a random interior point (feasible) and with a pair of opposite
    /// rows that exclude each other (infeasible), against Clarabel.
    #[test]
    fn matches_clarabel_on_random_polyhedra() {
        let mut rand = generator(7);
        let mut qp = MinNorm::default();
        let (mut feasible, mut infeasible) = (0, 0);
        for case in 0..300 {
            let n = 2 + case % 17;
            let m = n + case % 60;
            let inside: Vec<f64> = (0..n).map(|_| 3.0 * rand()).collect();
            let mut a: Vec<f64> = (0..m * n).map(|_| rand()).collect();
            let mut b: Vec<f64> = (0..m)
                .map(|i| dot(&a[i * n..(i + 1) * n], &inside) + 0.5 * (rand() + 1.0))
                .collect();
            let empty = case % 5 == 4;
            if empty {
                // a_0 z ≤ b_0 and −a_0 z ≤ −b_0 − 0.1.
                let a0: Vec<f64> = a[..n].to_vec();
                a.extend(a0.iter().map(|v| -v));
                b.push(-b[0] - 0.1);
            }
            let rows = b.len();
            let mut clarabel = DenseProblem::new(n, 0, rows, Some(vec![1.0; n]));
            let theirs = clarabel.solve(&vec![0.0; n], &a, &b);
            let ours = qp.solve(n, &a, &b);
            if empty {
                assert_eq!((ours, theirs), (Solve::Infeasible, Outcome::Infeasible));
                infeasible += 1;
                continue;
            }
            assert_eq!(
                (ours, theirs),
                (Solve::Solved, Outcome::Solved),
                "case {case}"
            );
            // Our solution is certified by its optimality conditions: feasible, and
            // z = −Σ u_k a_k with u ≥ 0 over rows held with equality.
            let size = 1.0 + qp.z.iter().map(|v| v * v).sum::<f64>().sqrt();
            for i in 0..rows {
                assert!(dot(&a[i * n..(i + 1) * n], &qp.z) <= b[i] + 1e-12 * size);
            }
            let mut stationary = qp.z.clone();
            for (k, u) in qp.multipliers() {
                assert!(u >= 0.0);
                let row = &a[k * n..(k + 1) * n];
                assert!(
                    (dot(row, &qp.z) - b[k]).abs() <= 1e-12 * size,
                    "case {case}"
                );
                stationary
                    .iter_mut()
                    .zip(row)
                    .for_each(|(s, r)| *s += u * r);
            }
            assert!(
                stationary.iter().all(|s| s.abs() <= 1e-12 * size),
                "case {case}"
            );
            // Clarabel's interior point agrees to its own accuracy: the cost to second order,
            // the point less closely on degenerate vertices (1e-6 of it seen).
            let cost = |z: &[f64]| 0.5 * dot(z, z);
            assert!((cost(&qp.z) - cost(&clarabel.z)).abs() <= 1e-8 * size * size);
            for (x, y) in qp.z.iter().zip(&clarabel.z) {
                assert!(
                    (x - y).abs() <= 1e-5 * size,
                    "case {case}: {:?} {:?}",
                    qp.z,
                    clarabel.z
                );
            }
            feasible += 1;
        }
        assert_eq!((feasible, infeasible), (240, 60));
    }
}
