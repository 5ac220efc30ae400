//! A dense simplex method for small LPs in inequality form, `max c · w  s.t.  G w ≤ h`, with
//! warm starts: the exact projection solves one LP per polygon edge on the same constraints,
//! and each new objective starts from the last optimal vertex (a pivot or two).
//!
//! A basis is a set of `n` active rows with a nonsingular `G_B`; its vertex solves
//! `G_B w = h_B` and its multipliers `G_Bᵀ λ = c`. The dual simplex (from a basis with
//! `λ ≥ 0`, e.g. one bound row per variable) restores feasibility; the primal simplex (from a
//! feasible vertex) restores `λ ≥ 0`. Rows are scaled to unit norm, and right sides are
//! tightened by at most `1e-12` relative (a deterministic perturbation against degenerate
//! cycling), so solutions are feasible for the original rows.
//!
//! `n` is at most a few tens here, so the simplex keeps `G_B⁻¹` itself, dense: multipliers and
//! directions are its rows and columns, and a pivot (one row of `G_B` replaced) updates it by
//! a rank-one correction in `O(n²)`, against `O(n³)` for a new factorisation. It is computed
//! afresh (LU with partial pivoting) every [`REFRESH`] pivots, on a small pivot element, when
//! the updated one fails a residual check, and whenever the rows change;
//! `tests::updated_inverse_matches_a_fresh_one` checks the updates against fresh inverses.

/// The outcome of a solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Optimal,
    Infeasible,
    Unbounded,
    /// Iteration limit or a singular basis (numerical trouble).
    Failed,
}

/// The outcome of one step of [`Simplex::rotate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Turn {
    /// The basis changed at `θ + φ`: its multipliers are optimal from there on.
    Pivot(f64),
    /// The basis stays optimal beyond the limit; no pivot.
    Beyond,
    /// The basis is not optimal for `u(θ)` (a degenerate pivot can leave one that is not).
    NotOptimal,
    /// Unbounded along the edge, a singular basis, or an infeasible vertex (round-off).
    Failed,
}

/// An LP `max c · w  s.t.  G w ≤ h` with its current basis.
#[derive(Clone, Default)]
pub struct Simplex {
    n: usize,
    m: usize,
    g: Vec<f64>,
    h: Vec<f64>,
    basis: Vec<usize>,
    in_basis: Vec<bool>,
    /// Rows left out of the LP ([`Simplex::set_live`]) are `false`.
    live: Vec<bool>,
    /// The current vertex.
    pub w: Vec<f64>,
    lambda: Vec<f64>,
    /// `G_B⁻¹`, row-major `n x n` (current when `factored`).
    inverse: Vec<f64>,
    /// `1 / ‖g_i‖` per row, as loaded.
    scales: Vec<f64>,
    /// Scratch of the inversion: its row swaps and the pivot row.
    swaps: Vec<usize>,
    pivot_row: Vec<f64>,
    /// Rank-one updates of `inverse` since it was last computed afresh.
    updates: usize,
    /// `h − G w` per row, kept along primal moves (valid when `slacks_valid`).
    slacks: Vec<f64>,
    slacks_valid: bool,
    /// Per row, `(j, g_ij)` if `g_ij` is its only non-zero (a bound), else `(usize::MAX, 0)`.
    unit: Vec<(usize, f64)>,
    /// The live rows with more than one non-zero (`dense`, by index) and their entries by
    /// columns (`columns`, column-major `n x dense.len()`), for the products `G d` and `G w`;
    /// and the live rows of one non-zero (`units`). Current when `columns_valid`.
    dense: Vec<usize>,
    columns: Vec<f64>,
    units: Vec<usize>,
    columns_valid: bool,
    /// `G d` or `G w` of the rows in `dense`.
    product: Vec<f64>,
    rhs: Vec<f64>,
    sol: Vec<f64>,
    perturbed: Vec<f64>,
    /// `inverse` is that of the current `G_B` (cleared by `load` and by new bases).
    factored: bool,
    /// Pivots so far.
    pub pivots: usize,
    /// The basis [`Simplex::try_basis`] may have to put back (kept for its buffers).
    kept: Kept,
}

/// A basis and its state, put back by [`Simplex::try_basis`] when the other is not optimal:
/// `flags` are `slacks_valid`, `factored` and `updates`.
#[derive(Clone, Default)]
struct Kept {
    basis: Vec<usize>,
    inverse: Vec<f64>,
    w: Vec<f64>,
    slacks: Vec<f64>,
    flags: (bool, bool, usize),
}

const FEAS_TOL: f64 = 1e-10;
const DUAL_TOL: f64 = 1e-12;
const PIVOT_TOL: f64 = 1e-11;
/// Least pivot of the dual simplex, relative to the largest candidate.
const RELATIVE_PIVOT: f64 = 1e-7;
/// Largest violation of a (unit) row at a vertex of [`Simplex::rotate`].
const WALK_TOL: f64 = 1e-9;
/// Pivots between fresh inverses (each update is checked by its vertex; this bounds the slow
/// drift: 32 cost 1.5–2.7 % more instructions on the demos' rows, with the same polygons).
const REFRESH: usize = 64;

impl Simplex {
    /// Loads `G` (row-major `m x n`) and `h`; rows are normalized. Rows of zero norm must
    /// have `h ≥ 0` (else the problem is infeasible: reported by the solves).
    pub fn load(&mut self, g: &[f64], h: &[f64], n: usize) {
        self.factored = false;
        let m = h.len();
        self.n = n;
        self.m = m;
        self.g.clear();
        self.g.extend_from_slice(g);
        self.h.clear();
        self.unit.clear();
        // The rows' scales first, in a loop of their own (its square roots and divisions
        // vectorize).
        self.scales.clear();
        self.scales.extend(
            self.g
                .chunks_exact(n.max(1))
                .take(m)
                .map(|row| dot(row, row)),
        );
        self.scales
            .iter_mut()
            .for_each(|v| *v = if *v > 0.0 { 1.0 / v.sqrt() } else { 1.0 });
        for (i, &h_i) in h.iter().enumerate() {
            let row = &mut self.g[i * n..(i + 1) * n];
            let scale = self.scales[i];
            row.iter_mut().for_each(|v| *v *= scale);
            // A dense row stops the search at its second non-zero, mostly its second entry.
            let mut nonzeros = (0..n).filter(|&j| row[j] != 0.0);
            self.unit.push(match (nonzeros.next(), nonzeros.next()) {
                (Some(j), None) => (j, row[j]),
                _ => (usize::MAX, 0.0),
            });
            let hi = h_i * scale;
            // Deterministic tightening in [0, 1e-12 (1 + |h|)] against degeneracy.
            let jitter =
                ((i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11) as f64 / (1u64 << 53) as f64;
            self.h.push(hi - 1e-12 * (1.0 + hi.abs()) * jitter);
        }
        self.live.clear();
        self.live.resize(m, true);
        self.columns_valid = false;
        self.slacks.resize(m, 0.0);
        self.slacks_valid = false;
        self.w.resize(n, 0.0);
        self.lambda.resize(n, 0.0);
        self.rhs.resize(n, 0.0);
        self.sol.resize(n, 0.0);
        self.swaps.resize(n, 0);
        self.pivot_row.resize(n, 0.0);
        self.inverse.resize(n * n, 0.0);
    }

    /// Solves from scratch: the start basis takes, per variable `j`, the row `bounds[j].0`
    /// (`w_j ≤ …`) if `c_j > 0`, else `bounds[j].1` (`−w_j ≤ …`), which has `λ ≥ 0`.
    ///
    /// The dual simplex runs on a perturbed objective (every variable's cost moved by up to
    /// `1e-6` of the largest cost) so that no start multiplier is zero (a zero multiplier makes
    /// every dual step degenerate); the primal simplex then finishes on the true `c`.
    pub fn solve(&mut self, c: &[f64], bounds: &[(usize, usize)]) -> Status {
        let scale = largest_cost(c);
        let mut perturbed = std::mem::take(&mut self.perturbed);
        perturbed.clear();
        perturbed.extend(c.iter().enumerate().map(|(j, &v)| {
            let jitter = 0.5
                + ((j as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11) as f64
                    / (1u64 << 53) as f64;
            v + if v >= 0.0 { 1.0 } else { -1.0 } * 1e-6 * scale * jitter
        }));
        self.factored = false;
        self.basis.clear();
        self.basis.extend((0..self.n).map(|j| {
            if perturbed[j] > 0.0 {
                bounds[j].0
            } else {
                bounds[j].1
            }
        }));
        self.in_basis.clear();
        self.in_basis.resize(self.m, false);
        for &r in &self.basis {
            self.in_basis[r] = true;
        }
        let status = if self.vertex() {
            self.dual(&perturbed)
        } else {
            Status::Failed
        };
        self.perturbed = perturbed;
        match status {
            Status::Optimal => self.primal(c),
            other => other,
        }
    }

    /// Solves new rows of the same shape from the last basis when it still fits (consecutive
    /// states of a trajectory differ little): its vertex is optimized by the primal simplex if
    /// it is still feasible, and otherwise repaired by the dual simplex first. Where its
    /// multipliers are negative too, the repair runs on an objective shifted to make them
    /// positive (`c + G_Bᵀ (λ' − λ)`: the basis's rows' normals added), and the primal
    /// simplex then finishes on `c`. A cold [`Simplex::solve`] if any of it fails.
    pub fn solve_warm(&mut self, c: &[f64], bounds: &[(usize, usize)]) -> Status {
        if self.basis.len() == self.n && self.in_basis.len() == self.m && self.vertex() {
            let primal_feasible = (0..self.m).all(|i| !self.open(i) || self.slack(i) >= -FEAS_TOL);
            let status = if primal_feasible {
                self.primal(c)
            } else {
                let shifted = self.dual_feasible_objective(c);
                let status = self.dual(&shifted);
                self.perturbed = shifted;
                match status {
                    Status::Optimal => self.primal(c),
                    other => other,
                }
            };
            if status == Status::Optimal {
                return status;
            }
        }
        self.solve(c, bounds)
    }

    /// Solves for `c` from `basis` (rows of the loaded LP, one per variable) where it can
    /// start a simplex: by the primal simplex if its vertex is feasible to `1e-10` in every
    /// live row (no pivot if its multipliers are non-negative too), by the dual simplex and
    /// then the primal if its multipliers are. Otherwise, or if that fails, the current
    /// basis, its inverse and its slacks stay as they were, and false.
    pub fn try_basis(&mut self, basis: &[usize], c: &[f64]) -> bool {
        if basis.len() != self.n || basis.iter().any(|&r| r >= self.m || !self.live[r]) {
            return false;
        }
        let mut kept = std::mem::take(&mut self.kept);
        kept.basis.clone_from(&self.basis);
        kept.inverse.clone_from(&self.inverse);
        kept.w.clone_from(&self.w);
        kept.slacks.clone_from(&self.slacks);
        kept.flags = (self.slacks_valid, self.factored, self.updates);
        self.set_basis(basis);
        let solved = self.vertex() && {
            self.ensure_slacks();
            let feasible = self.live_slacks_above(-FEAS_TOL);
            self.apply_transpose_into_lambda(c);
            let scale = largest_cost(c);
            let status = if feasible {
                self.primal(c)
            } else if self.lambda.iter().all(|&l| l >= -DUAL_TOL * scale) {
                match self.dual(c) {
                    Status::Optimal => self.primal(c),
                    other => other,
                }
            } else {
                Status::Failed
            };
            status == Status::Optimal
        };
        if !solved {
            self.set_basis(&kept.basis);
            std::mem::swap(&mut self.inverse, &mut kept.inverse);
            std::mem::swap(&mut self.w, &mut kept.w);
            std::mem::swap(&mut self.slacks, &mut kept.slacks);
            (self.slacks_valid, self.factored, self.updates) = kept.flags;
        }
        self.kept = kept;
        solved
    }

    /// `basis` (rows of the loaded LP, one per variable) as the current basis, not factored:
    /// the next warm solve starts from it.
    pub fn set_basis(&mut self, basis: &[usize]) {
        for &r in &self.basis {
            self.in_basis[r] = false;
        }
        self.basis.clear();
        self.basis.extend_from_slice(basis);
        for &r in &self.basis {
            self.in_basis[r] = true;
        }
        self.factored = false;
    }

    /// The current basis.
    pub fn basis(&self) -> &[usize] {
        &self.basis
    }

    /// An objective the current basis is dual feasible for (in `self.perturbed`'s buffer):
    /// `c` if it is (multipliers above `−1e-9` of its largest cost), else `c` with the
    /// multipliers below `1e-6` of it raised to that.
    fn dual_feasible_objective(&mut self, c: &[f64]) -> Vec<f64> {
        let n = self.n;
        self.apply_transpose_into_lambda(c);
        let scale = largest_cost(c);
        let mut shifted = std::mem::take(&mut self.perturbed);
        shifted.clear();
        shifted.extend_from_slice(c);
        if self.lambda.iter().all(|&l| l >= -1e-9 * scale) {
            return shifted;
        }
        for (k, &r) in self.basis.iter().enumerate() {
            let raise = 1e-6 * scale - self.lambda[k];
            if raise > 0.0 {
                let row = &self.g[r * n..(r + 1) * n];
                shifted
                    .iter_mut()
                    .zip(row)
                    .for_each(|(c, g)| *c += raise * g);
            }
        }
        shifted
    }

    /// Drops the basis: the next [`Simplex::solve_warm`] starts cold.
    pub fn forget(&mut self) {
        self.basis.clear();
    }

    /// Solves for a new objective from the last optimal vertex (same rows).
    pub fn resolve(&mut self, c: &[f64]) -> Status {
        self.primal(c)
    }

    /// One step of the parametric simplex on the objectives `u(θ) = cos θ e₀ + sin θ e₁`
    /// (`θ` in radians): the current basis, optimal for `u(theta)`, stays optimal for
    /// `u(theta + φ)` up to the returned `φ ∈ [0, π]`, where the multiplier of one of its
    /// rows reaches zero; that row leaves and the vertex moves along the edge the objective
    /// `u(theta + φ)` is constant on, to the first row that blocks it. The new basis is
    /// optimal for `u(theta + φ)`: successive steps walk the vertices of the projection of
    /// the feasible set onto `(w₀, w₁)` counter-clockwise, one pivot per edge.
    ///
    /// The basis is left as it is when `φ > limit`. The current vertex must be feasible to
    /// `1e-9` in every row ([`Turn::Failed`] otherwise), by slacks kept along the moves and
    /// computed afresh with every fresh inverse.
    pub fn rotate(&mut self, theta: f64, limit: f64) -> Turn {
        let n = self.n;
        if n < 2 || !self.factored && !self.factor() {
            return Turn::Failed;
        }
        // Row k's multiplier is a cos φ + b sin φ at u(theta + φ): zero at φ = atan2(a, −b).
        // The rows are compared by the pseudo-angle 1 − x / (|x| + y) of (x, y) = (−b, a),
        // which grows with φ on [0, π] as the angle does; one atan2 gives the least.
        let (cos, sin) = (theta.cos(), theta.sin());
        let mut leave = None;
        let mut least = f64::INFINITY;
        for k in 0..n {
            // The multipliers of e₀ and e₁: the first two rows of G_B⁻¹.
            let (l0, l1) = (self.inverse[k], self.inverse[n + k]);
            if l0 * l0 + l1 * l1 <= DUAL_TOL * DUAL_TOL {
                continue;
            }
            let a = cos * l0 + sin * l1;
            let b = cos * l1 - sin * l0;
            if a < -DUAL_TOL {
                return Turn::NotOptimal;
            }
            let a = a.max(0.0);
            let pseudo = 1.0 + b / (b.abs() + a);
            if pseudo < least {
                least = pseudo;
                leave = Some((k, a, b));
            }
        }
        let Some((k, a, b)) = leave else {
            return Turn::Beyond;
        };
        let phi = a.atan2(-b);
        if phi > limit {
            return Turn::Beyond;
        }
        // Direction d = −G_B⁻¹ e_k, then the first blocking row.
        for t in 0..n {
            self.sol[t] = -self.inverse[t * n + k];
        }
        // Every row's slack: the walk's vertices are checked feasible as it goes (the basis
        // rows' slacks are zero).
        self.ensure_slacks();
        if !self.live_slacks_above(-WALK_TOL) {
            return Turn::Failed;
        }
        match self.ratio_test() {
            Some((i, step)) if self.move_to(k, i, step) => Turn::Pivot(phi),
            _ => Turn::Failed,
        }
    }

    /// Is the current vertex feasible to `1e-9` in every live row (slacks computed afresh)?
    pub fn feasible(&self) -> bool {
        (0..self.m).all(|i| !self.live[i] || self.slack(i) >= -WALK_TOL)
    }

    /// Leaves row `i` out of the LP (`live = false`) or puts it back, until the next
    /// [`Simplex::load`] (which makes every row live). A row of the basis stays live.
    pub fn set_live(&mut self, i: usize, live: bool) {
        let live = live || self.in_basis.get(i).copied().unwrap_or(false);
        if live && !self.live[i] {
            // Its slack was not kept along the moves.
            self.slacks_valid = false;
        }
        self.columns_valid &= live == self.live[i];
        self.live[i] = live;
    }

    /// Is row `i` in the LP?
    pub fn is_live(&self, i: usize) -> bool {
        self.live[i]
    }

    /// A live row outside the basis (one the ratio tests and feasibility checks look at).
    fn open(&self, i: usize) -> bool {
        self.live[i] && !self.in_basis[i]
    }

    /// The slacks `h − G w` of every live row, if the kept ones are not current.
    fn ensure_slacks(&mut self) {
        if !self.slacks_valid {
            let w = std::mem::take(&mut self.w);
            self.multiply(&w);
            self.w = w;
            for (&i, p) in self.dense.iter().zip(&self.product) {
                self.slacks[i] = self.h[i] - p;
            }
            for &i in &self.units {
                let (j, v) = self.unit[i];
                self.slacks[i] = self.h[i] - v * self.w[j];
            }
            self.slacks_valid = true;
        }
    }

    /// Whether every live row's kept slack is at least `least` (needs current slacks).
    fn live_slacks_above(&self, least: f64) -> bool {
        let live = self.dense.iter().chain(&self.units);
        live.into_iter().all(|&i| self.slacks[i] >= least)
    }

    /// `self.product = G x` over the rows in `dense`, by sweeps down four columns at a time
    /// (G1's ratio tests with a dot product per row, as [`Simplex::slack`] takes, cost 1.4
    /// times the instructions; `tests::column_products_match_the_rows`).
    fn multiply(&mut self, x: &[f64]) {
        if !self.columns_valid {
            self.gather_columns();
        }
        let rows = self.dense.len();
        self.product.clear();
        self.product.resize(rows, 0.0);
        // Four columns a sweep: the product is loaded and stored once for four of them.
        let (x4, rest) = x.split_at(x.len() - x.len() % 4);
        for (q, x) in x4.chunks_exact(4).enumerate() {
            let at = |c: usize| &self.columns[(4 * q + c) * rows..(4 * q + c + 1) * rows];
            let (c0, c1, c2, c3) = (at(0), at(1), at(2), at(3));
            for (k, p) in self.product.iter_mut().enumerate() {
                *p += (x[0] * c0[k] + x[1] * c1[k]) + (x[2] * c2[k] + x[3] * c3[k]);
            }
        }
        for (j, &x_j) in rest.iter().enumerate() {
            let column = &self.columns[(x4.len() + j) * rows..(x4.len() + j + 1) * rows];
            self.product
                .iter_mut()
                .zip(column)
                .for_each(|(p, g)| *p += x_j * g);
        }
    }

    /// The live rows into `dense` (with `columns`) and `units`.
    fn gather_columns(&mut self) {
        let n = self.n;
        self.dense.clear();
        self.units.clear();
        for i in (0..self.m).filter(|&i| self.live[i]) {
            if self.unit[i].0 < n {
                self.units.push(i);
            } else {
                self.dense.push(i);
            }
        }
        let rows = self.dense.len();
        self.columns.clear();
        self.columns.resize(n * rows, 0.0);
        for (k, &i) in self.dense.iter().enumerate() {
            for (j, &g) in self.g[i * n..(i + 1) * n].iter().enumerate() {
                self.columns[j * rows + k] = g;
            }
        }
        self.columns_valid = true;
    }

    /// The first non-basic row that blocks the move from the vertex along `d = self.sol`:
    /// `(row, step)` with the smallest `slack / (g · d)` over rows with `g · d > 0` (ties to
    /// the lowest row). Needs current slacks; leaves `G d` of the dense rows in
    /// `self.product` for [`Simplex::move_to`].
    fn ratio_test(&mut self) -> Option<(usize, f64)> {
        let sol = std::mem::take(&mut self.sol);
        self.multiply(&sol);
        self.sol = sol;
        let mut enter = usize::MAX;
        let mut step = f64::INFINITY;
        // `slack / gd < step` without the division, for rows with `gd > 0`.
        let mut consider = |i: usize, gd: f64, slack: f64| {
            let slack = slack.max(0.0);
            if slack < step * gd || slack == step * gd && i < enter {
                step = slack / gd;
                enter = i;
            }
        };
        for (&i, &gd) in self.dense.iter().zip(&self.product) {
            if gd > PIVOT_TOL && !self.in_basis[i] {
                consider(i, gd, self.slacks[i]);
            }
        }
        for &i in &self.units {
            let (j, v) = self.unit[i];
            let gd = v * self.sol[j];
            if gd > PIVOT_TOL && !self.in_basis[i] {
                consider(i, gd, self.slacks[i]);
            }
        }
        (enter < self.m).then_some((enter, step))
    }

    /// The move of [`Simplex::ratio_test`]: basis position `k` leaves for row `i` after
    /// `step` along `d`; the slacks follow (`h − g·(w + step d)`, from the ratio test's
    /// `G d`). False if singular.
    fn move_to(&mut self, k: usize, i: usize, step: f64) -> bool {
        let leaving = self.basis[k];
        // The basis rows' `g · d` are zero (−1 for the leaving one, set below): every live
        // row is moved, without asking which are open.
        for (&r, &gd) in self.dense.iter().zip(&self.product) {
            self.slacks[r] -= step * gd;
        }
        for &r in &self.units {
            let (j, v) = self.unit[r];
            self.slacks[r] -= step * v * self.sol[j];
        }
        // The leaving row had g · d = −1 (d = −G_B⁻¹ e_k), the entering one is now active.
        self.slacks[leaving] = step;
        self.slacks[i] = 0.0;
        let kept = self.slacks_valid;
        let ok = self.pivot(k, i);
        // A fresh inverse recomputes the vertex: the slacks too, when next needed.
        self.slacks_valid = kept && ok && self.updates > 0;
        ok
    }

    /// `G_B⁻¹` afresh into `self.inverse`; false if `G_B` is (numerically) singular.
    fn factor(&mut self) -> bool {
        let n = self.n;
        for (k, &r) in self.basis.iter().enumerate() {
            self.inverse[k * n..(k + 1) * n].copy_from_slice(&self.g[r * n..(r + 1) * n]);
        }
        self.factored = invert(&mut self.inverse, n, &mut self.swaps, &mut self.pivot_row);
        self.updates = 0;
        self.factored
    }

    /// `x = G_B⁻¹ b`.
    fn apply(&self, b: &[f64], x: &mut [f64]) {
        let n = self.n;
        for (t, x_t) in x.iter_mut().enumerate() {
            *x_t = dot(&self.inverse[t * n..(t + 1) * n], b);
        }
    }

    /// `x = G_B⁻ᵀ c` (the multipliers of objective `c`).
    fn apply_transpose(&self, c: &[f64], x: &mut [f64]) {
        let n = self.n;
        x.fill(0.0);
        for (t, &c_t) in c.iter().enumerate() {
            if c_t != 0.0 {
                let row = &self.inverse[t * n..(t + 1) * n];
                x.iter_mut().zip(row).for_each(|(x_j, r)| *x_j += c_t * r);
            }
        }
    }

    /// The vertex of the basis into `self.w`, from a fresh inverse.
    fn vertex(&mut self) -> bool {
        self.slacks_valid = false;
        if !self.factor() {
            return false;
        }
        self.solve_vertex();
        true
    }

    /// `w = G_B⁻¹ h_B`.
    fn solve_vertex(&mut self) {
        for (k, &r) in self.basis.iter().enumerate() {
            self.rhs[k] = self.h[r];
        }
        let mut w = std::mem::take(&mut self.w);
        self.apply(&self.rhs, &mut w);
        self.w = w;
    }

    /// Row `i` replaces basis position `k`; the new vertex and inverse (false if singular).
    ///
    /// With `u = G_B⁻¹ e_k` and `r = g_iᵀ G_B⁻¹`, the new inverse is
    /// `G_B⁻¹ − u (r − e_kᵀ) / r_k` (Sherman–Morrison for a replaced row).
    fn pivot(&mut self, k: usize, i: usize) -> bool {
        let n = self.n;
        self.slacks_valid = false;
        self.in_basis[self.basis[k]] = false;
        self.basis[k] = i;
        self.in_basis[i] = true;
        self.pivots += 1;
        if !self.factored || self.updates >= REFRESH {
            return self.vertex();
        }
        self.apply_transpose_row(i);
        let (u, r) = (&mut self.rhs, &mut self.sol);
        for (t, u_t) in u.iter_mut().enumerate() {
            *u_t = self.inverse[t * n + k];
        }
        let size = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let pivot = r[k];
        if pivot.abs() <= 1e-7 * size {
            return self.vertex();
        }
        r[k] -= 1.0;
        for (t, &u_t) in u.iter().enumerate() {
            let f = u_t / pivot;
            if f != 0.0 {
                let row = &mut self.inverse[t * n..(t + 1) * n];
                row.iter_mut()
                    .zip(r.iter())
                    .for_each(|(a, r_j)| *a -= f * r_j);
            }
        }
        self.updates += 1;
        self.solve_vertex();
        // Updates lose accuracy on ill-conditioned bases: the new vertex must solve
        // G_B w = h_B (its rows' slacks zero), else the inverse is computed afresh. That
        // catches the errors of the updated inverse: on the demo scenes a check of its new
        // column too (G_B x = e_k, n² more a pivot) failed at 2 of 172k pivots, both caught
        // by this one.
        let accurate = self
            .basis
            .iter()
            .all(|&r| self.slack(r).abs() <= 1e-11 * (1.0 + self.h[r].abs()));
        accurate || self.vertex()
    }

    /// `self.lambda = G_B⁻ᵀ c`.
    fn apply_transpose_into_lambda(&mut self, c: &[f64]) {
        let mut lambda = std::mem::take(&mut self.lambda);
        self.apply_transpose(c, &mut lambda);
        self.lambda = lambda;
    }

    /// `self.sol = g_iᵀ G_B⁻¹`.
    fn apply_transpose_row(&mut self, i: usize) {
        let n = self.n;
        let mut sol = std::mem::take(&mut self.sol);
        self.apply_transpose(&self.g[i * n..(i + 1) * n], &mut sol);
        self.sol = sol;
    }

    fn row(&self, i: usize) -> &[f64] {
        &self.g[i * self.n..(i + 1) * self.n]
    }

    #[inline(always)]
    fn slack(&self, i: usize) -> f64 {
        match self.unit[i] {
            (j, v) if j < self.n => self.h[i] - v * self.w[j],
            _ => self.h[i] - dot(self.row(i), &self.w),
        }
    }

    /// Dual simplex: keeps `λ ≥ 0` and makes the most violated row active until none is.
    fn dual(&mut self, c: &[f64]) -> Status {
        let (n, m) = (self.n, self.m);
        for _ in 0..20 * (n + m) {
            // The slacks by the column sweeps of `G w` (`Simplex::multiply`), not a dot product
            // per row: 0.6–0.7 % fewer instructions in the exact rows of the flat and stairs
            // demos (`tests::column_products_match_the_rows`).
            self.ensure_slacks();
            let Some((i, worst)) = (0..m)
                .filter(|&i| self.open(i))
                .map(|i| (i, self.slacks[i]))
                .min_by(|a, b| a.1.total_cmp(&b.1))
            else {
                return Status::Optimal;
            };
            if worst >= -FEAS_TOL {
                return Status::Optimal;
            }
            // The inverse of G_B is current (`vertex` or `pivot` made it).
            self.apply_transpose_into_lambda(c);
            self.apply_transpose_row(i);
            let (lambda, alpha) = (&self.lambda, &self.sol);
            // Largest θ with λ − θ α ≥ 0; the row reaching zero leaves. Entries of α below
            // RELATIVE_PIVOT of the largest are not pivoted on: the new basis would be nearly
            // singular (a multiplier they leave slightly negative, the primal simplex frees).
            let tol = alpha
                .iter()
                .fold(PIVOT_TOL, |t, &a| t.max(RELATIVE_PIVOT * a));
            let mut leave = None;
            let mut theta = f64::INFINITY;
            for k in 0..n {
                if alpha[k] > tol {
                    let t = lambda[k].max(0.0) / alpha[k];
                    if t < theta {
                        theta = t;
                        leave = Some(k);
                    }
                }
            }
            let Some(k) = leave else {
                return Status::Infeasible;
            };
            if !self.pivot(k, i) {
                return Status::Failed;
            }
        }
        Status::Failed
    }

    /// Primal simplex from a feasible vertex: frees the row with the most negative multiplier
    /// and moves along the edge until a new row becomes active.
    fn primal(&mut self, c: &[f64]) -> Status {
        let (n, m) = (self.n, self.m);
        let scale = largest_cost(c);
        for iteration in 0..20 * (n + m) {
            // The factors are current after a vertex (same basis, same rows): the same LU.
            if iteration == 0 && !self.factored && !self.factor() {
                return Status::Failed;
            }
            self.apply_transpose_into_lambda(c);
            // Most negative multiplier (Bland's smallest index after many pivots).
            let candidates = (0..n).filter(|&k| self.lambda[k] < -DUAL_TOL * scale);
            let leave = if iteration < 5 * n {
                candidates.min_by(|&a, &b| self.lambda[a].total_cmp(&self.lambda[b]))
            } else {
                candidates.min_by_key(|&k| self.basis[k])
            };
            let Some(k) = leave else {
                return Status::Optimal;
            };
            // Direction d = −G_B⁻¹ e_k.
            for t in 0..n {
                self.sol[t] = -self.inverse[t * n + k];
            }
            self.ensure_slacks();
            let Some((i, step)) = self.ratio_test() else {
                return Status::Unbounded;
            };
            if !self.move_to(k, i, step) {
                return Status::Failed;
            }
        }
        Status::Failed
    }
}

/// A torque row is in the next LP if its slack at one of the last solutions was at most
/// `NEAR` of its limit (the joint's torque there beyond a quarter of the limit, that way).
const NEAR: f64 = 0.75;

/// The torque-limit rows of a sequence of LPs (consecutive states of a path), left out of an
/// LP while the last solutions came nowhere near them (the other joints' torques bind).
///
/// Leaving rows out relaxes the LP; a solution that holds them too solves the whole LP.
/// [`TorqueRows::check`] puts back the rows a solution violates (then the LP is solved again)
/// and marks the rows it comes [`NEAR`], which the next LP keeps. On G1's and kino4's
/// polygons 4–13 of 58–64 torque rows are kept.
#[derive(Clone, Default)]
pub struct TorqueRows {
    /// The rows, in the LP: the upper limits of the limited joints, then their lower ones.
    pub rows: std::ops::Range<usize>,
    near: Vec<bool>,
}

impl TorqueRows {
    /// Leaves out of the loaded `lp` the rows no checked solution came near, if the last
    /// check was of rows of the same layout (a fresh start otherwise: every row stays).
    pub fn leave_out(&self, lp: &mut Simplex) {
        if self.near.len() == self.rows.len() {
            for (r, &near) in self.rows.clone().zip(&self.near) {
                if !near {
                    lp.set_live(r, false);
                }
            }
        }
    }

    /// Forgets the checks: the next LP keeps every row.
    pub fn forget(&mut self) {
        self.near.clear();
    }

    /// Starts the checks of one LP's solutions.
    pub fn start(&mut self) {
        self.near.clear();
        self.near.resize(self.rows.len(), false);
    }

    /// Checks the point `w` against the rows `g w ≤ h` (as loaded into `lp`, unscaled,
    /// row-major of width `w.len()`), with `tau_max` per limited joint: puts the rows left
    /// out that it violates back into `lp` (true if any) and marks the rows it comes near.
    pub fn check(
        &mut self,
        lp: &mut Simplex,
        g: &[f64],
        h: &[f64],
        w: &[f64],
        tau_max: &[f64],
    ) -> bool {
        let n = w.len();
        let mut revived = false;
        for (j, r) in self.rows.clone().enumerate() {
            let slack = h[r] - dot(&g[r * n..(r + 1) * n], w);
            if slack < 0.0 && !lp.is_live(r) {
                lp.set_live(r, true);
                revived = true;
            }
            self.near[j] |= slack <= NEAR * tau_max[j % tau_max.len()];
        }
        revived
    }
}

/// Whether a basis is optimal for an LP `max c · w  s.t.  G w ≤ h` that is not loaded into a
/// [`Simplex`]: the verification's LPs at consecutive states mostly keep the last state's
/// optimal basis, and this check costs an LU of `G_B` and one pass over the rows, against a
/// load, an inverse and the simplex's own checks (`docs/performance.md`).
///
/// The tolerances are the simplex's: every row feasible to `1e-10` of its norm, every
/// multiplier above `−1e-12` of the largest cost. Unlike a loaded LP, the right sides are not
/// tightened (no pivot follows), so the vertex is that of the rows as given.
#[derive(Clone, Default)]
pub struct BasisCheck {
    /// `G_B` with unit rows, then its LU factors (`L` unit lower, below the diagonal).
    lu: Vec<f64>,
    swaps: Vec<usize>,
    /// The vertex of the last basis found optimal.
    pub w: Vec<f64>,
    lambda: Vec<f64>,
}

impl BasisCheck {
    /// Whether `basis` (one row of `G`, row-major `m x n`, per variable) is optimal for
    /// `max c · w  s.t.  G w ≤ h`: its vertex feasible and its multipliers non-negative. If
    /// so, the vertex is in [`BasisCheck::w`]. False for a basis of the wrong size, a row out
    /// of range or a singular `G_B`.
    pub fn optimal(&mut self, basis: &[usize], g: &[f64], h: &[f64], n: usize, c: &[f64]) -> bool {
        let m = h.len();
        if n == 0 || basis.len() != n || basis.iter().any(|&r| r >= m) {
            return false;
        }
        self.lu.clear();
        self.w.clear();
        for &r in basis {
            let row = &g[r * n..(r + 1) * n];
            let norm = dot(row, row).sqrt();
            if norm == 0.0 {
                return false;
            }
            self.lu.extend(row.iter().map(|v| v / norm));
            self.w.push(h[r] / norm);
        }
        self.swaps.resize(n, 0);
        if !lu_factor(&mut self.lu, n, &mut self.swaps) {
            return false;
        }
        self.lambda.clear();
        self.lambda.extend_from_slice(c);
        lu_solve(&self.lu, n, &self.swaps, &mut self.w);
        lu_solve_transpose(&self.lu, n, &self.swaps, &mut self.lambda);
        let least = -DUAL_TOL * largest_cost(c);
        if self.lambda.iter().any(|&l| l < least) {
            return false;
        }
        // The norm of a row only where its slack is negative: rarely.
        g.chunks_exact(n).zip(h).all(|(row, &h_i)| {
            let slack = h_i - dot(row, &self.w);
            slack >= 0.0 || slack >= -FEAS_TOL * dot(row, row).sqrt()
        })
    }
}

/// Step `k` of an elimination with partial pivoting on the row-major `n x n` matrix `a`: the
/// row at or below `k` with the largest `|a_ik|` swapped into row `k`; its index, or `None` if
/// that entry is below `PIVOT_TOL`.
#[inline(always)]
fn partial_pivot(a: &mut [f64], n: usize, k: usize) -> Option<usize> {
    let (mut best, mut at) = (0.0, k);
    for i in k..n {
        let v = a[i * n + k].abs();
        if v > best {
            (best, at) = (v, i);
        }
    }
    if best <= PIVOT_TOL {
        return None;
    }
    if at != k {
        for j in 0..n {
            a.swap(k * n + j, at * n + j);
        }
    }
    Some(at)
}

/// LU factorization with partial pivoting of the row-major `n x n` matrix `a` in place
/// (`swaps[k]`: the row swapped with row `k` at step `k`); false if a pivot is below
/// `PIVOT_TOL` (the rows are normalized).
fn lu_factor(a: &mut [f64], n: usize, swaps: &mut [usize]) -> bool {
    for k in 0..n {
        let Some(at) = partial_pivot(a, n, k) else {
            return false;
        };
        swaps[k] = at;
        let (top, below) = a.split_at_mut((k + 1) * n);
        let pivot = &top[k * n..];
        let inv = 1.0 / pivot[k];
        for row in below.chunks_exact_mut(n) {
            let f = row[k] * inv;
            row[k] = f;
            if f != 0.0 {
                row[k + 1..]
                    .iter_mut()
                    .zip(&pivot[k + 1..])
                    .for_each(|(v, p)| *v -= f * p);
            }
        }
    }
    true
}

/// `x ← A⁻¹ x` from [`lu_factor`]'s factors of `A`.
fn lu_solve(lu: &[f64], n: usize, swaps: &[usize], x: &mut [f64]) {
    for (k, &p) in swaps.iter().enumerate() {
        x.swap(k, p);
    }
    for i in 0..n {
        let below: f64 = (0..i).map(|j| lu[i * n + j] * x[j]).sum();
        x[i] -= below;
    }
    for i in (0..n).rev() {
        let above: f64 = (i + 1..n).map(|j| lu[i * n + j] * x[j]).sum();
        x[i] = (x[i] - above) / lu[i * n + i];
    }
}

/// `x ← A⁻ᵀ x` from [`lu_factor`]'s factors of `A` (`P A = L U`, so `Aᵀ = Uᵀ Lᵀ P`).
fn lu_solve_transpose(lu: &[f64], n: usize, swaps: &[usize], x: &mut [f64]) {
    for i in 0..n {
        let before: f64 = (0..i).map(|j| lu[j * n + i] * x[j]).sum();
        x[i] = (x[i] - before) / lu[i * n + i];
    }
    for i in (0..n).rev() {
        let after: f64 = (i + 1..n).map(|j| lu[j * n + i] * x[j]).sum();
        x[i] -= after;
    }
    for (k, &p) in swaps.iter().enumerate().rev() {
        x.swap(k, p);
    }
}

/// The largest `|c_j|` of an objective (at least `1e-300`): the scale of its multipliers'
/// tolerances.
fn largest_cost(c: &[f64]) -> f64 {
    c.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300)
}

/// `a · b`, summed in four lanes (which the compiler vectorises; a plain sum it cannot).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut lanes = [0.0; 4];
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = a4
        .remainder()
        .iter()
        .zip(b4.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in a4.zip(b4) {
        for l in 0..4 {
            lanes[l] += x[l] * y[l];
        }
    }
    (lanes[0] + lanes[2]) + (lanes[1] + lanes[3]) + tail
}

/// Appends the two bound rows `w_j ≤ upper_j` and `−w_j ≤ lower_j` of every variable to `g`
/// (row-major, width `n`) and `h`, and their indices to `bounds` (the start basis of
/// [`Simplex::solve`]).
pub fn push_bounds(
    g: &mut Vec<f64>,
    h: &mut Vec<f64>,
    n: usize,
    bound: impl Fn(usize) -> (f64, f64),
    bounds: &mut Vec<(usize, usize)>,
) {
    bounds.clear();
    for j in 0..n {
        let (upper, lower) = bound(j);
        let start = h.len();
        for (sign, b) in [(1.0, upper), (-1.0, lower)] {
            let at = g.len();
            g.resize(at + n, 0.0);
            g[at + j] = sign;
            h.push(b);
        }
        bounds.push((start, start + 1));
    }
}

/// Inverts the row-major `n x n` matrix `a` in place by Gauss–Jordan elimination with partial
/// pivoting; false if a pivot is below `PIVOT_TOL` (the rows are normalized). Its pivots are
/// those of an LU factorization with partial pivoting. Every step is a sweep along whole rows,
/// which vectorizes: an LU solved for each column of the identity took about twice as long
/// at `n = 19` (G1's verification LPs, docs/performance.md).
fn invert(a: &mut [f64], n: usize, swaps: &mut [usize], pivot_row: &mut [f64]) -> bool {
    for k in 0..n {
        let Some(at) = partial_pivot(a, n, k) else {
            return false;
        };
        swaps[k] = at;
        // Row k becomes the pivot row over the pivot; its column k holds the inverse's.
        let inv = 1.0 / a[k * n + k];
        a[k * n + k] = 1.0;
        let row_k = &mut a[k * n..(k + 1) * n];
        row_k.iter_mut().for_each(|v| *v *= inv);
        pivot_row.copy_from_slice(row_k);
        for i in (0..n).filter(|&i| i != k) {
            let row = &mut a[i * n..(i + 1) * n];
            let f = row[k];
            if f != 0.0 {
                row[k] = 0.0;
                row.iter_mut()
                    .zip(&*pivot_row)
                    .for_each(|(v, p)| *v -= f * p);
            }
        }
    }
    // The row swaps of the elimination are column swaps of the inverse, last first.
    for k in (0..n).rev() {
        let p = swaps[k];
        if p != k {
            for i in 0..n {
                a.swap(i * n + k, i * n + p);
            }
        }
    }
    true
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Deterministic uniform numbers in `[−1, 1)` (a linear congruential generator).
    pub(crate) fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    fn boxed(
        extra: &[(Vec<f64>, f64)],
        n: usize,
        big: f64,
    ) -> (Vec<f64>, Vec<f64>, Vec<(usize, usize)>) {
        let (mut g, mut h, mut bounds) = (Vec::new(), Vec::new(), Vec::new());
        for (row, b) in extra {
            g.extend_from_slice(row);
            h.push(*b);
        }
        for j in 0..n {
            let base = h.len();
            for sign in [1.0, -1.0] {
                let mut row = vec![0.0; n];
                row[j] = sign;
                g.extend(row);
                h.push(big);
            }
            bounds.push((base, base + 1));
        }
        (g, h, bounds)
    }

    /// `x + 2y ≤ 4`, `3x + y ≤ 6`, `x, y ≥ 0` (rows 0–3), in a box of 1e6 (rows 4–7).
    fn small_lp() -> (Vec<f64>, Vec<f64>, Vec<(usize, usize)>) {
        let rows = [
            (vec![1.0, 2.0], 4.0),
            (vec![3.0, 1.0], 6.0),
            (vec![-1.0, 0.0], 0.0),
            (vec![0.0, -1.0], 0.0),
        ];
        boxed(&rows, 2, 1e6)
    }

    #[test]
    fn small_lps_with_warm_starts() {
        // max x + y: (1.6, 1.2).
        let (g, h, bounds) = small_lp();
        let mut lp = Simplex::default();
        lp.load(&g, &h, 2);
        assert_eq!(lp.solve(&[1.0, 1.0], &bounds), Status::Optimal);
        assert!(
            (lp.w[0] - 1.6).abs() < 1e-9 && (lp.w[1] - 1.2).abs() < 1e-9,
            "{:?}",
            lp.w
        );
        assert_eq!(lp.resolve(&[1.0, 0.0]), Status::Optimal);
        assert!(
            (lp.w[0] - 2.0).abs() < 1e-9 && lp.w[1].abs() < 1e-9,
            "{:?}",
            lp.w
        );
        assert_eq!(lp.resolve(&[-1.0, -1.0]), Status::Optimal);
        assert!(lp.w[0].abs() < 1e-9 && lp.w[1].abs() < 1e-9);
        assert_eq!(lp.resolve(&[0.0, 1.0]), Status::Optimal);
        assert!((lp.w[1] - 2.0).abs() < 1e-9);
        // Infeasible: x + y ≤ −1 with x, y ≥ 0.
        let (g, h, bounds) = boxed(
            &[
                (vec![1.0, 1.0], -1.0),
                (vec![-1.0, 0.0], 0.0),
                (vec![0.0, -1.0], 0.0),
            ],
            2,
            1e6,
        );
        lp.load(&g, &h, 2);
        assert_eq!(lp.solve(&[1.0, 0.0], &bounds), Status::Infeasible);
    }

    #[test]
    fn warm_starts_match_cold_solves_on_drifting_rows() {
        let mut warm = Simplex::default();
        for step in 0..40 {
            let t = step as f64 * 0.05;
            let rows: Vec<(Vec<f64>, f64)> = (0..9)
                .map(|k| {
                    let a = k as f64 * 0.7 + t;
                    (
                        vec![a.cos(), a.sin(), 0.3 * (a * 2.0).sin()],
                        1.0 + 0.2 * (a + t).cos(),
                    )
                })
                .collect();
            let (g, h, bounds) = boxed(&rows, 3, 10.0);
            let c = [0.3, 1.0, -0.2];
            warm.load(&g, &h, 3);
            assert_eq!(warm.solve_warm(&c, &bounds), Status::Optimal);
            let mut cold = Simplex::default();
            cold.load(&g, &h, 3);
            assert_eq!(cold.solve(&c, &bounds), Status::Optimal);
            let value = |w: &[f64]| c.iter().zip(w).map(|(a, b)| a * b).sum::<f64>();
            assert!(
                (value(&warm.w) - value(&cold.w)).abs() < 1e-9,
                "step {step}"
            );
        }
    }

    /// `count` random rows `(g, h)` of width `n`, `h` in `[0.5, 1.5)`.
    fn random_rows(rnd: &mut impl FnMut() -> f64, count: usize, n: usize) -> Vec<(Vec<f64>, f64)> {
        (0..count)
            .map(|_| ((0..n).map(|_| rnd()).collect(), 0.5 + rnd().abs()))
            .collect()
    }

    /// `base` drifted to time `t`: every row's entries and right side moved along sines.
    fn drifted(base: &[(Vec<f64>, f64)], t: f64) -> Vec<(Vec<f64>, f64)> {
        (base.iter().enumerate())
            .map(|(k, (g, h))| {
                let g = g.iter().map(|v| v + 0.3 * (t + k as f64).sin()).collect();
                (g, h + 0.2 * (1.7 * t + k as f64).cos())
            })
            .collect()
    }

    #[test]
    fn a_start_neither_primal_nor_dual_feasible_is_repaired_on_a_shifted_objective() {
        // Random rows that drift, and an objective that turns, between consecutive solves: the
        // last basis then often violates a row and has a negative multiplier too. The dual
        // simplex on the shifted objective, then the primal on the true one, must reach the
        // cold solve's optimum without starting over.
        let mut rnd = uniform(5);
        let n = 4;
        let base = random_rows(&mut rnd, 30, n);
        let mut lp = Simplex::default();
        let mut repaired = 0;
        for step in 0..60 {
            let t = 0.5 * step as f64;
            let rows = drifted(&base, t);
            let (g, h, bounds) = boxed(&rows, n, 10.0);
            let c: Vec<f64> = (0..n).map(|j| (t + j as f64).cos()).collect();
            lp.load(&g, &h, n);
            let warm = step > 0 && lp.vertex();
            if warm {
                lp.apply_transpose_into_lambda(&c);
                let scale = c.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                let dual_infeasible = lp.lambda.iter().any(|&l| l < -1e-9 * scale);
                let primal_infeasible = (0..lp.m).any(|i| lp.open(i) && lp.slack(i) < -FEAS_TOL);
                if dual_infeasible && primal_infeasible {
                    let shifted = lp.dual_feasible_objective(&c);
                    lp.apply_transpose_into_lambda(&shifted);
                    let least = lp.lambda.iter().fold(f64::INFINITY, |a, &l| a.min(l));
                    assert!(
                        least >= 0.99e-6 * scale,
                        "step {step}: a multiplier {least}"
                    );
                    assert_eq!(lp.dual(&shifted), Status::Optimal, "step {step}");
                    assert_eq!(lp.primal(&c), Status::Optimal, "step {step}");
                    repaired += 1;
                } else {
                    assert_eq!(lp.solve_warm(&c, &bounds), Status::Optimal);
                }
            } else {
                assert_eq!(lp.solve(&c, &bounds), Status::Optimal);
            }
            let mut cold = Simplex::default();
            cold.load(&g, &h, n);
            assert_eq!(cold.solve(&c, &bounds), Status::Optimal);
            let value = |w: &[f64]| c.iter().zip(w).map(|(a, b)| a * b).sum::<f64>();
            let (ours, theirs) = (value(&lp.w), value(&cold.w));
            assert!(
                (ours - theirs).abs() <= 1e-9 * (1.0 + theirs.abs()),
                "step {step}"
            );
        }
        assert!(
            repaired >= 10,
            "only {repaired} starts needed the shifted objective"
        );
    }

    #[test]
    fn a_basis_check_agrees_with_the_simplex_from_that_basis() {
        // Drifting random rows: the last optimal basis is checked on the new rows before they
        // are loaded. Where the check finds it optimal, the simplex from it makes no pivot and
        // reaches the same vertex; where not, the simplex pivots away from it.
        let mut rnd = uniform(11);
        let n = 5;
        let base = random_rows(&mut rnd, 40, n);
        let c: Vec<f64> = (0..n).map(|_| rnd()).collect();
        let (mut lp, mut check) = (Simplex::default(), BasisCheck::default());
        let (mut kept, mut left) = (0, 0);
        for step in 0..200 {
            let t = 0.08 * step as f64;
            let rows = drifted(&base, t);
            let (g, h, bounds) = boxed(&rows, n, 10.0);
            let optimal = check.optimal(lp.basis(), &g, &h, n, &c);
            let before = lp.basis().to_vec();
            lp.load(&g, &h, n);
            let pivots = lp.pivots;
            assert_eq!(lp.solve_warm(&c, &bounds), Status::Optimal, "step {step}");
            if optimal {
                kept += 1;
                assert_eq!(lp.pivots, pivots, "step {step}");
                assert_eq!(lp.basis(), &before[..], "step {step}");
                let gap =
                    (check.w.iter().zip(&lp.w)).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                assert!(gap <= 1e-9, "step {step}: the vertices differ by {gap}");
            } else if step > 0 {
                left += 1;
                assert!(lp.basis() != &before[..], "step {step}");
            }
        }
        assert!(kept >= 20 && left >= 20, "{kept} bases kept, {left} left");
        // A basis of the wrong size, a row out of range, a singular one: not optimal.
        let (g, h, _) = small_lp();
        assert!(!check.optimal(&[0], &g, &h, 2, &[1.0, 1.0]));
        assert!(!check.optimal(&[0, 8], &g, &h, 2, &[1.0, 1.0]));
        assert!(!check.optimal(&[4, 5], &g, &h, 2, &[1.0, 1.0]));
        assert!(check.optimal(&[0, 1], &g, &h, 2, &[1.0, 1.0]));
        assert!((check.w[0] - 1.6).abs() < 1e-12 && (check.w[1] - 1.2).abs() < 1e-12);
        assert!(!check.optimal(&[0, 1], &g, &h, 2, &[1.0, -1.0]));
    }

    #[test]
    fn degenerate_vertex_does_not_cycle() {
        // Many rows through the optimum (0, 1) of max y: a pyramid apex.
        let mut rows = Vec::new();
        for k in 0..12 {
            let t = k as f64 * 0.5;
            rows.push((vec![t.cos(), 1.0], 1.0));
            rows.push((vec![-t.cos(), 1.0], 1.0));
        }
        let (g, h, bounds) = boxed(&rows, 2, 10.0);
        let mut lp = Simplex::default();
        lp.load(&g, &h, 2);
        assert_eq!(lp.solve(&[0.0, 1.0], &bounds), Status::Optimal);
        assert!(
            (lp.w[1] - 1.0).abs() < 1e-9 && lp.w[0].abs() < 1e-9,
            "{:?}",
            lp.w
        );
    }

    #[test]
    fn random_lps_match_vertex_enumeration() {
        // 3 variables, 10 random rows plus a box: compare with brute force over all vertices.
        let mut rnd = uniform(7);
        for _ in 0..50 {
            let rows: Vec<(Vec<f64>, f64)> = (0..10)
                .map(|_| (vec![rnd(), rnd(), rnd()], 0.5 + rnd().abs()))
                .collect();
            let (g, h, bounds) = boxed(&rows, 3, 5.0);
            let c = [rnd(), rnd(), rnd()];
            let mut lp = Simplex::default();
            lp.load(&g, &h, 3);
            assert_eq!(lp.solve(&c, &bounds), Status::Optimal);
            let value: f64 = c.iter().zip(&lp.w).map(|(a, b)| a * b).sum();
            let m = h.len();
            let mut best = f64::NEG_INFINITY;
            for i in 0..m {
                for j in i + 1..m {
                    for k in j + 1..m {
                        let a = nalgebra::Matrix3::from_fn(|r, col| g[[i, j, k][r] * 3 + col]);
                        let Some(inv) = a.try_inverse() else { continue };
                        let w = inv * nalgebra::Vector3::new(h[i], h[j], h[k]);
                        let feasible = (0..m).all(|r| {
                            (0..3).map(|col| g[r * 3 + col] * w[col]).sum::<f64>() <= h[r] + 1e-9
                        });
                        if feasible {
                            best = best.max(c[0] * w[0] + c[1] * w[1] + c[2] * w[2]);
                        }
                    }
                }
            }
            assert!(
                (value - best).abs() < 1e-8 * (1.0 + best.abs()),
                "{value} vs {best}"
            );
        }
    }

    #[test]
    fn updated_inverse_matches_a_fresh_one() {
        // 5 variables, 40 random rows plus a box: walk the projection onto (w₀, w₁) and
        // compare the updated inverse with a fresh one after every pivot.
        let mut rnd = uniform(11);
        let n = 5;
        let mut updated = 0;
        for _ in 0..20 {
            let rows: Vec<(Vec<f64>, f64)> = (0..40)
                .map(|_| ((0..n).map(|_| rnd()).collect(), 0.5 + rnd().abs()))
                .collect();
            let (g, h, bounds) = boxed(&rows, n, 5.0);
            let mut lp = Simplex::default();
            lp.load(&g, &h, n);
            let theta0 = 1.9f64;
            let mut c = vec![0.0; n];
            c[0] = theta0.cos();
            c[1] = theta0.sin();
            assert_eq!(lp.solve(&c, &bounds), Status::Optimal);
            let mut theta = theta0;
            let turn = theta0 + 2.0 * std::f64::consts::PI;
            while let Turn::Pivot(phi) = lp.rotate(theta, turn - theta) {
                theta += phi;
                updated += usize::from(lp.updates > 0);
                let inverse = lp.inverse.clone();
                assert!(lp.factor());
                let scale = lp.inverse.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                for (a, b) in inverse.iter().zip(&lp.inverse) {
                    assert!((a - b).abs() <= 1e-10 * scale, "{a} vs {b}");
                }
            }
            assert!(theta > theta0 + 1.0, "the walk stopped early at {theta}");
        }
        assert!(updated > 100, "only {updated} updated inverses");
    }

    #[test]
    fn column_products_match_the_rows() {
        // G x by columns against one dot product per row, with rows left out and bounds.
        let mut rnd = uniform(5);
        for n in [1, 3, 4, 7, 9] {
            let m = 3 * n + 5;
            let mut g: Vec<f64> = (0..m * n).map(|_| rnd()).collect();
            let mut h: Vec<f64> = (0..m).map(|_| 1.0 + rnd().abs()).collect();
            let mut bounds = Vec::new();
            push_bounds(&mut g, &mut h, n, |_| (10.0, 10.0), &mut bounds);
            let mut lp = Simplex::default();
            lp.load(&g, &h, n);
            lp.basis = bounds.iter().map(|b| b.0).collect();
            lp.in_basis = (0..lp.m).map(|i| lp.basis.contains(&i)).collect();
            (0..m).step_by(3).for_each(|i| lp.set_live(i, false));
            lp.w = (0..n).map(|_| rnd()).collect();
            lp.ensure_slacks();
            assert_eq!(
                lp.dense.len() + lp.units.len(),
                lp.live.iter().filter(|l| **l).count()
            );
            for i in (0..lp.m).filter(|&i| lp.live[i]) {
                let (a, b) = (lp.slacks[i], lp.slack(i));
                assert!(
                    (a - b).abs() <= 1e-14 * (1.0 + b.abs()),
                    "row {i}: {a} vs {b}"
                );
            }
        }
    }

    #[test]
    fn a_basis_starts_the_simplex_that_suits_it() {
        // Rows 0..4: x + 2y ≤ 4, 3x + y ≤ 6, x ≥ 0, y ≥ 0; row 4: x ≤ 1e6.
        let (g, h, bounds) = small_lp();
        let mut lp = Simplex::default();
        lp.load(&g, &h, 2);
        assert_eq!(lp.solve(&[1.0, 1.0], &bounds), Status::Optimal);
        let first = lp.basis().to_vec();
        assert_eq!(lp.resolve(&[1.0, 0.0]), Status::Optimal);
        let (second, w) = (lp.basis().to_vec(), lp.w.clone());
        // Optimal: taken without a pivot, its vertex computed afresh.
        let pivots = lp.pivots;
        assert!(lp.try_basis(&second, &[1.0, 0.0]));
        assert_eq!((lp.pivots, lp.basis()), (pivots, &second[..]));
        assert!((0..2).all(|j| (lp.w[j] - w[j]).abs() < 1e-12));
        // Feasible, a negative multiplier for max x: the primal simplex from (1.6, 1.2).
        assert!(lp.try_basis(&first, &[1.0, 0.0]));
        assert!((lp.w[0] - 2.0).abs() < 1e-9 && lp.w[1].abs() < 1e-9);
        assert!(lp.pivots > pivots);
        // y ≥ 0 and x ≤ 1e6 give (1e6, 0), outside x + 2y ≤ 4. For max x − y their
        // multipliers are non-negative: the dual simplex from there.
        assert!(lp.try_basis(&[3, 4], &[1.0, -1.0]));
        assert!((lp.w[0] - 2.0).abs() < 1e-9 && lp.w[1].abs() < 1e-9);
        // For max x + y they are not (y's is −1): from the first optimum, refused, and the
        // state kept.
        assert!(lp.try_basis(&first, &[1.0, 1.0]));
        let (kept, w) = (lp.basis().to_vec(), lp.w.clone());
        assert!(!lp.try_basis(&[3, 4], &[1.0, 1.0]));
        assert_eq!((lp.basis(), &lp.w), (&kept[..], &w));
        assert!((lp.w[0] - 1.6).abs() < 1e-9 && (lp.w[1] - 1.2).abs() < 1e-9);
        assert_eq!(lp.resolve(&[1.0, 1.0]), Status::Optimal);
        assert_eq!(lp.w, w);
    }
}
