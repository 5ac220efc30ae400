//! Linear programs on a chain of grid points, by a primal-dual interior-point method
//! (Mehrotra's predictor-corrector; `docs/method.md` §10).
//!
//! The unknowns are two per grid point, `z = (x_0, b_0, x_1, b_1, …)`; every inequality row
//! and every equality reads the four unknowns of one segment, `(x_i, b_i, x_{i+1}, b_{i+1})`.
//! The Newton system of such a program is block tridiagonal once each equality's multiplier
//! is put beside its segment's first point (blocks of three: `x_i`, `b_i`, `y_i`), and is
//! solved by block elimination along the chain in `O(N)`. That elimination pivots on each
//! diagonal block as it comes, which is exact arithmetic's answer but can lose every digit
//! where a block is nearly singular (a point no row holds near the optimum); each solve is
//! checked by its residual on the blocks, and solved again by Gaussian elimination with partial
//! pivoting in band form ([`BandLu`]) where that residual is large.

use super::band::BandLu;

/// An inequality `g · (x_i, b_i, x_{i+1}, b_{i+1}) ≤ h` on segment `seg = i`.
#[derive(Clone, Copy, Debug)]
pub struct ChainRow {
    pub seg: u32,
    /// Whether the row may be left out of an LP started near its solution (see
    /// `solve_near` in `third/mod.rs`).
    pub optional: bool,
    pub g: [f64; 4],
    pub h: f64,
}

/// Minimise `cost · z` subject to the rows, `eq[i] · (x_i, b_i, x_{i+1}, b_{i+1}) = 0` on every
/// segment and the unknowns in `fixed` held at their values. Set in place ([`ChainLp::set`],
/// [`ChainLp::subset_into`]), so that a sequence of programs of about one size allocates once.
#[derive(Default)]
pub struct ChainLp {
    /// Grid points, `N + 1`.
    points: usize,
    /// Per unknown, `2 (N + 1)`.
    cost: Vec<f64>,
    /// The rows by segment: segment `i`'s are `starts[i]..starts[i + 1]` of `g`, `h` and
    /// `optional`, in the order they were given.
    starts: Vec<usize>,
    g: Vec<[f64; 4]>,
    h: Vec<f64>,
    optional: Vec<bool>,
    /// Per segment, `N`.
    eq: Vec<[f64; 4]>,
    /// Per unknown: its value if fixed.
    fixed: Vec<Option<f64>>,
}

/// Why the method stopped without a solution.
#[derive(Debug, Clone, PartialEq)]
pub enum ChainFailure {
    /// The iterates' infeasibility stopped decreasing: the rows and equalities admit no `z`.
    Infeasible,
    /// The iteration limit was reached first.
    NotConverged { iterations: usize },
}

const MAX_ITERATIONS: usize = 100;
/// The start: each row's slack at the given `z`, at least this, and `λ s` this.
const START_SLACK: f64 = 1e-3;
const START_MU: f64 = 1e-2;
/// A warm start (multipliers given): each row's slack at least this, and `λ s` at least this.
/// Measured on the seeded splines of the tests: 13 iterations a fine LP against 21 cold.
const WARM_SLACK: f64 = 1e-6;
const WARM_MU: f64 = 1e-9;
/// The regularisation of the Newton system: `+ρ` on the unknowns, `−ρ` on the multipliers.
const REGULARISATION: f64 = 1e-11;
/// Largest residual of the chain's solve of the Newton system, relative to its right side, that
/// stands; a larger one is solved again with partial pivoting. The chain's residuals on the
/// seeded splines of the tests reach 1e-6; on kino4's stairs with `|q⃛| ≤ 500`, where the method
/// stalled with the chain alone, they reach 1e4.
const SOLVE_TOL: f64 = 1e-6;
/// A step shorter than this (of the way to the boundary) starts the checks of the chain's
/// solves, for the rest of the solve: an inaccurate direction shows as short steps, and
/// checking every solve cost 3.3 % of the instructions on the seeded splines.
const SHORT_STEP: f64 = 0.1;

type M3 = [[f64; 3]; 3];

/// The Newton system's factors: per point the inverse of the eliminated diagonal block and the
/// multiplier `L_{i−1} S_{i−1}^{-1}` of the elimination; and, made where a solve needs it, the
/// system's LU factors with partial pivoting.
#[derive(Clone, Default)]
struct Factors {
    /// The diagonal blocks before elimination.
    diagonal: Vec<M3>,
    inverse: Vec<M3>,
    multiplier: Vec<M3>,
    /// The sub-diagonal blocks `L_i` (rows of point `i + 1`, columns of point `i`).
    lower: Vec<M3>,
    /// The pivoted factors, current when `pivoted` (cleared by every new system), and whether
    /// the chain's solves are checked.
    band: BandLu,
    pivoted: bool,
    check: bool,
    /// Systems solved with partial pivoting since these factors were made (read by the tests).
    pivoted_systems: usize,
    /// The right side of the solve, three per point (work space of `solve_factored`).
    rhs: Vec<f64>,
}

/// The method's buffers, kept from one solve to the next so that a sequence of LPs of about
/// one size allocates once.
#[derive(Default)]
pub struct Workspace {
    it: Iterate,
    factors: Factors,
    affine: Direction,
    step: Direction,
    /// `G z` at the iterate, per row.
    gz: Vec<f64>,
    /// The complementarity target, per row.
    rc: Vec<f64>,
}

impl ChainLp {
    /// The program on `points` grid points (`cost` per unknown, `eq` per segment, `fixed` per
    /// unknown), the rows in any order, in place of this one.
    pub fn set(
        &mut self,
        points: usize,
        cost: Vec<f64>,
        rows: &[ChainRow],
        eq: Vec<[f64; 4]>,
        fixed: Vec<Option<f64>>,
    ) {
        // A row on fixed unknowns alone is a constant: it holds (and is dropped) or it does
        // not (and stays, for the method to find the program infeasible).
        let kept = |r: &ChainRow| {
            let at = 2 * r.seg as usize;
            let mut value = 0.0;
            for (k, g) in r.g.iter().enumerate() {
                match fixed[at + k] {
                    Some(v) => value += g * v,
                    None if *g != 0.0 => return true,
                    None => {}
                }
            }
            value > r.h + 1e-12 * (1.0 + r.h.abs())
        };
        // By segment: a counting sort, which keeps the rows' order within a segment.
        let starts = &mut self.starts;
        starts.clear();
        starts.resize(points, 0);
        for r in rows.iter().filter(|r| kept(r)) {
            starts[r.seg as usize + 1] += 1;
        }
        for i in 1..points {
            starts[i] += starts[i - 1];
        }
        let m = starts[points - 1];
        self.g.resize(m, [0.0; 4]);
        self.h.resize(m, 0.0);
        self.optional.resize(m, false);
        let mut next = starts.clone();
        for r in rows.iter().filter(|r| kept(r)) {
            let j = &mut next[r.seg as usize];
            (self.g[*j], self.h[*j], self.optional[*j]) = (r.g, r.h, r.optional);
            *j += 1;
        }
        (self.points, self.cost, self.eq, self.fixed) = (points, cost, eq, fixed);
    }

    /// Segments, `N`.
    pub fn segments(&self) -> usize {
        self.points - 1
    }

    /// Rows in the program.
    pub fn len(&self) -> usize {
        self.h.len()
    }

    /// Whether row `j` may be left out of an LP started near its solution.
    pub fn optional(&self, j: usize) -> bool {
        self.optional[j]
    }

    /// The same program with only the rows `keep` marks (one per row, by segment), into `out`.
    pub fn subset_into(&self, keep: &[bool], out: &mut ChainLp) {
        out.points = self.points;
        out.cost.clone_from(&self.cost);
        out.eq.clone_from(&self.eq);
        out.fixed.clone_from(&self.fixed);
        out.g.clear();
        out.h.clear();
        out.optional.clear();
        out.starts.clear();
        out.starts.push(0);
        for i in 0..self.points - 1 {
            for j in self.segment_rows(i).filter(|&j| keep[j]) {
                out.g.push(self.g[j]);
                out.h.push(self.h[j]);
                out.optional.push(self.optional[j]);
            }
            out.starts.push(out.h.len());
        }
    }

    /// Marks the rows not yet marked (`marks`, one per row, by segment) whose slack
    /// `h − g · z` at `z`, relative to the largest of `|h|` and the terms `|g_k z_k|`, is below
    /// `least` or not a number, and returns how many it marked. The slack is compared with
    /// `least` times that scale: no division, and the marked rows are not read.
    pub fn mark_below(&self, z: &[f64], least: f64, marks: &mut [bool]) -> usize {
        let mut marked = 0;
        for i in 0..self.points - 1 {
            let zs = self.segment_values(z, i);
            let range = self.segment_rows(i);
            let rows = self.g[range.clone()].iter().zip(&self.h[range.clone()]);
            for ((g, &h), mark) in rows.zip(&mut marks[range]) {
                if *mark {
                    continue;
                }
                let terms: f64 = (0..4).map(|k| (g[k] * zs[k]).abs()).sum();
                let scale = h.abs().max(terms).max(1e-300);
                let slack = h - dot4(g, &zs);
                if slack < least * scale || slack.is_nan() {
                    *mark = true;
                    marked += 1;
                }
            }
        }
        marked
    }

    /// Whether every unknown held fixed is held at zero (then `α z` holds them for any `α`).
    pub fn fixed_are_zero(&self) -> bool {
        self.fixed.iter().all(|v| v.is_none_or(|v| v == 0.0))
    }

    /// The largest `α ≤ 1` for which `α z` meets every row, or `None` where none in `[0, 1]`
    /// does. Every row `g · z ≤ h` bounds `α (g · z) ≤ h`: from above where `g · z > 0`, from
    /// below where `g · z < 0 > h`.
    pub fn towards_zero(&self, z: &[f64]) -> Option<f64> {
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        for i in 0..self.points - 1 {
            let zs = self.segment_values(z, i);
            let range = self.segment_rows(i);
            for (g, &h) in self.g[range.clone()].iter().zip(&self.h[range]) {
                let gz = dot4(g, &zs);
                if gz > 0.0 {
                    hi = hi.min(h / gz);
                } else if h < 0.0 {
                    lo = lo.max(if gz < 0.0 { h / gz } else { f64::INFINITY });
                }
            }
        }
        (lo <= hi && hi >= 0.0).then_some(hi)
    }

    fn segment_values(&self, z: &[f64], seg: usize) -> [f64; 4] {
        [z[2 * seg], z[2 * seg + 1], z[2 * seg + 2], z[2 * seg + 3]]
    }

    /// The index range of segment `i`'s rows.
    pub fn segment_rows(&self, i: usize) -> std::ops::Range<usize> {
        self.starts[i]..self.starts[i + 1]
    }

    /// `G z`, row by row.
    fn rows_times(&self, z: &[f64], out: &mut [f64]) {
        for i in 0..self.points - 1 {
            let zs = self.segment_values(z, i);
            let range = self.segment_rows(i);
            for (o, g) in out[range.clone()].iter_mut().zip(&self.g[range]) {
                *o = dot4(g, &zs);
            }
        }
    }

    /// `out += Gᵀ v` on the unknowns, `v_j = f(j)` per row.
    fn rows_transpose_times(&self, v: impl Fn(usize) -> f64, out: &mut [f64]) {
        for i in 0..self.points - 1 {
            let range = self.segment_rows(i);
            let mut sum = [0.0; 4];
            for (g, j) in self.g[range.clone()].iter().zip(range) {
                let vj = v(j);
                for k in 0..4 {
                    sum[k] += g[k] * vj;
                }
            }
            for k in 0..4 {
                out[2 * i + k] += sum[k];
            }
        }
    }

    /// `E z`, segment by segment.
    fn eq_times(&self, z: &[f64], out: &mut [f64]) {
        for (i, (o, e)) in out.iter_mut().zip(&self.eq).enumerate() {
            *o = dot4(e, &self.segment_values(z, i));
        }
    }

    /// `out += Eᵀ y` on the unknowns.
    fn eq_transpose_times(&self, y: &[f64], out: &mut [f64]) {
        for (i, (e, &yi)) in self.eq.iter().zip(y).enumerate() {
            for k in 0..4 {
                out[2 * i + k] += e[k] * yi;
            }
        }
    }

    /// Factors the Newton system `[Gᵀ W G + ρ, Eᵀ; E, −ρ]` along the chain, with the rows of
    /// fixed unknowns replaced by the identity.
    fn factor(&self, w: &[f64], f: &mut Factors) {
        let n = self.points;
        let mut diagonal = std::mem::take(&mut f.diagonal);
        diagonal.clear();
        diagonal.resize(n, [[0.0; 3]; 3]);
        f.lower.clear();
        f.lower.resize(n.saturating_sub(1), [[0.0; 3]; 3]);
        // Gᵀ W G: a row of segment i adds w g gᵀ on the unknowns of points i and i + 1 (the
        // lower triangles here, mirrored below).
        for i in 0..n - 1 {
            let range = self.segment_rows(i);
            // w g gᵀ summed: [00, 10, 11] of point i, [20, 21, 30, 31] between, [22, 32, 33]
            // of point i + 1.
            let mut sum = [0.0; 10];
            for (g, &wj) in self.g[range.clone()].iter().zip(&w[range]) {
                let [g0, g1, g2, g3] = *g;
                let (w0, w1, w2, w3) = (wj * g0, wj * g1, wj * g2, wj * g3);
                sum[0] += w0 * g0;
                sum[1] += w1 * g0;
                sum[2] += w1 * g1;
                sum[3] += w2 * g0;
                sum[4] += w2 * g1;
                sum[5] += w3 * g0;
                sum[6] += w3 * g1;
                sum[7] += w2 * g2;
                sum[8] += w3 * g2;
                sum[9] += w3 * g3;
            }
            let d = &mut diagonal[i];
            d[0][0] += sum[0];
            d[1][0] += sum[1];
            d[1][1] += sum[2];
            let l = &mut f.lower[i];
            l[0][0] += sum[3];
            l[0][1] += sum[4];
            l[1][0] += sum[5];
            l[1][1] += sum[6];
            let d = &mut diagonal[i + 1];
            d[0][0] += sum[7];
            d[1][0] += sum[8];
            d[1][1] += sum[9];
        }
        for d in diagonal.iter_mut() {
            d[0][1] = d[1][0];
        }
        for (i, d) in diagonal.iter_mut().enumerate() {
            d[0][0] += REGULARISATION;
            d[1][1] += REGULARISATION;
            if i < self.eq.len() {
                let e = &self.eq[i];
                d[0][2] = e[0];
                d[1][2] = e[1];
                d[2][0] = e[0];
                d[2][1] = e[1];
                d[2][2] = -REGULARISATION;
                f.lower[i][0][2] = e[2];
                f.lower[i][1][2] = e[3];
            } else {
                d[2][2] = -1.0;
            }
        }
        for (v, fixed) in self.fixed.iter().enumerate() {
            if fixed.is_some() {
                let (p, k) = (v / 2, v % 2);
                let d = &mut diagonal[p];
                d[k] = [0.0; 3];
                for row in d.iter_mut() {
                    row[k] = 0.0;
                }
                d[k][k] = 1.0;
                if p > 0 {
                    f.lower[p - 1][k] = [0.0; 3];
                }
                if p + 1 < n {
                    for row in f.lower[p].iter_mut() {
                        row[k] = 0.0;
                    }
                }
            }
        }
        f.pivoted = false;
        f.inverse.clear();
        f.multiplier.clear();
        f.multiplier.push([[0.0; 3]; 3]);
        f.inverse.push(inverse3(&diagonal[0]));
        for (i, d) in diagonal.iter().enumerate().skip(1) {
            let m = mul3(&f.lower[i - 1], &f.inverse[i - 1]);
            let mut s = *d;
            let correction = mul3t(&m, &f.lower[i - 1]);
            for a in 0..3 {
                for b in 0..3 {
                    s[a][b] -= correction[a][b];
                }
            }
            f.multiplier.push(m);
            f.inverse.push(inverse3(&s));
        }
        f.diagonal = diagonal;
    }

    /// Solves the factored system for the right side `(r_z, r_y)` in place: `r_z` per unknown,
    /// `r_y` per segment (the solution's `z` and `y` parts). By the chain's elimination, checked
    /// by its residual where `f.check`; by the pivoted factors where that is above
    /// [`SOLVE_TOL`] of the right side, and from then on for this system.
    fn solve_factored(
        &self,
        f: &mut Factors,
        rz: &mut [f64],
        ry: &mut [f64],
        w: &mut Vec<[f64; 3]>,
    ) {
        let n = self.points;
        if !f.check {
            return self.eliminate(f, rz, ry, w);
        }
        let mut rhs = std::mem::take(&mut f.rhs);
        rhs.clear();
        rhs.extend((0..n).flat_map(|i| block(rz, ry, i)));
        if !f.pivoted {
            self.eliminate(f, rz, ry, w);
            let size = norm_inf(&rhs);
            if residual(f, &rhs, rz, ry) <= SOLVE_TOL * size || !size.is_finite() {
                f.rhs = rhs;
                return;
            }
            f.pivoted = f.band.factor(&f.diagonal, &f.lower);
            f.pivoted_systems += f.pivoted as usize;
            if !f.pivoted {
                f.rhs = rhs;
                return; // singular: the chain's solution stands
            }
        }
        f.band.solve(&mut rhs);
        for (i, v) in rhs.chunks_exact(3).enumerate() {
            store(i, v, rz, ry);
        }
        f.rhs = rhs;
    }

    /// The chain's block elimination: forward along the points, then back.
    fn eliminate(&self, f: &Factors, rz: &mut [f64], ry: &mut [f64], w: &mut Vec<[f64; 3]>) {
        let n = self.points;
        w.clear();
        w.push(block(rz, ry, 0));
        for i in 1..n {
            let prev = mul3v(&f.multiplier[i], &w[i - 1]);
            let b = block(rz, ry, i);
            w.push([b[0] - prev[0], b[1] - prev[1], b[2] - prev[2]]);
        }
        let mut next = mul3v(&f.inverse[n - 1], &w[n - 1]);
        store(n - 1, &next, rz, ry);
        for i in (0..n - 1).rev() {
            let up = mul3tv(&f.lower[i], &next);
            let b = [w[i][0] - up[0], w[i][1] - up[1], w[i][2] - up[2]];
            next = mul3v(&f.inverse[i], &b);
            store(i, &next, rz, ry);
        }
    }

    /// The Newton direction for the complementarity target `r_c` (per row, `Λ ds + S dλ = r_c`)
    /// with the residuals of `it`: `dz`, `dy`, `dλ`, `ds` into `d`; returns the largest steps
    /// (up to `1 / 0.99`) that keep `s` and `λ` non-negative.
    fn direction(
        &self,
        it: &Iterate,
        f: &mut Factors,
        rc: &[f64],
        d: &mut Direction,
    ) -> (f64, f64) {
        // dλ = W (G dz + r_g) + r_c / s, so the right side for dz is −r_d − Gᵀ t with
        // t = W r_g + r_c / s, and for dy −r_p; then ds = −(G dz + r_g).
        let m = it.s.len();
        let (w, rg, inv_s, rc) = (&it.w[..m], &it.rg[..m], &it.inv_s[..m], &rc[..m]);
        d.gt.iter_mut().for_each(|v| *v = 0.0);
        self.rows_transpose_times(|j| w[j] * rg[j] + rc[j] * inv_s[j], &mut d.gt);
        for (((dz, rd), gt), fixed) in d.z.iter_mut().zip(&it.rd).zip(&d.gt).zip(&self.fixed) {
            *dz = if fixed.is_some() { 0.0 } else { -rd - gt };
        }
        for (dy, rp) in d.y.iter_mut().zip(&it.rp) {
            *dy = -rp;
        }
        self.solve_factored(f, &mut d.z, &mut d.y, &mut d.chain);
        let inv_lambda = &it.inv_lambda[..m];
        let (dl, ds) = (&mut d.l[..m], &mut d.s[..m]);
        // The largest steps as 1 / max(−ds / s) and 1 / max(−dλ / λ): products, not quotients;
        // the maxima by comparisons, as `f64::max`'s handling of NaN (skipped either way)
        // chained every row's test on the last row's: 4 % of the third-order call.
        let (mut shrink_s, mut shrink_l) = (0.99f64, 0.99f64);
        for i in 0..self.points - 1 {
            let zs = self.segment_values(&d.z, i);
            let range = self.segment_rows(i);
            for (g, j) in self.g[range.clone()].iter().zip(range) {
                let r = dot4(g, &zs) + rg[j];
                dl[j] = w[j] * r + rc[j] * inv_s[j];
                ds[j] = -r;
                let (a, b) = (r * inv_s[j], -dl[j] * inv_lambda[j]);
                if a > shrink_s {
                    shrink_s = a;
                }
                if b > shrink_l {
                    shrink_l = b;
                }
            }
        }
        (1.0 / shrink_s, 1.0 / shrink_l)
    }

    /// Solves the program from `z` (its fixed unknowns set) to relative residuals and gap
    /// below `tolerance`, returning the optimal `z`; its multipliers are then in
    /// [`Workspace::duals`]. `duals` (per row, per segment) starts the method from those of a
    /// program much like this one, solved near `z`.
    pub fn solve(
        &self,
        mut z: Vec<f64>,
        duals: Option<(&[f64], &[f64])>,
        tolerance: f64,
        ws: &mut Workspace,
    ) -> Result<Vec<f64>, ChainFailure> {
        let (nz, m, ne) = (2 * self.points, self.len(), self.eq.len());
        for (v, fixed) in self.fixed.iter().enumerate() {
            if let Some(value) = fixed {
                z[v] = *value;
            }
        }
        let Workspace {
            it,
            affine,
            step,
            gz,
            rc,
            ..
        } = ws;
        it.reset(nz, ne, m);
        affine.reset(nz, ne, m);
        step.reset(nz, ne, m);
        zeros(gz, m);
        zeros(rc, m);
        self.rows_times(&z, gz);
        // A cold start's slacks in the units of the unknowns (rows are of unit norm): at least
        // START_SLACK times the start's largest, or START_SLACK.
        let (least_slack, mu) = match duals {
            Some(_) => (WARM_SLACK, WARM_MU),
            None => (START_SLACK * norm_inf(&z).max(1.0), START_MU),
        };
        for ((s, lambda), (h, g)) in
            it.s.iter_mut()
                .zip(&mut it.lambda)
                .zip(self.h.iter().zip(&*gz))
        {
            *s = (h - g).max(least_slack);
            *lambda = mu / *s;
        }
        if let Some((lambda, y)) = duals {
            for (l, given) in it.lambda.iter_mut().zip(lambda) {
                *l = l.max(*given);
            }
            it.y.copy_from_slice(y);
        }
        self.iterate(z, tolerance, ws)
    }

    /// Solves the program again to `tolerance` from the iterate of the last solve in `ws`
    /// (`z`, the solution it returned, and its slacks and multipliers, taken as they are): a
    /// tighter tolerance costs a few iterations more instead of a new start. `None` if `ws`
    /// holds no iterate of this program's size.
    pub fn resume(
        &self,
        z: Vec<f64>,
        tolerance: f64,
        ws: &mut Workspace,
    ) -> Option<Result<Vec<f64>, ChainFailure>> {
        let (nz, m, ne) = (2 * self.points, self.len(), self.eq.len());
        let it = &ws.it;
        let sizes = [
            z.len(),
            it.s.len(),
            it.lambda.len(),
            it.y.len(),
            ws.gz.len(),
        ];
        if sizes != [nz, m, m, ne, m] {
            return None;
        }
        ws.gz.fill(0.0);
        self.rows_times(&z, &mut ws.gz);
        Some(self.iterate(z, tolerance, ws))
    }

    /// The method's iterations from `z` and the slacks and multipliers in `ws.it`.
    fn iterate(
        &self,
        mut z: Vec<f64>,
        tolerance: f64,
        ws: &mut Workspace,
    ) -> Result<Vec<f64>, ChainFailure> {
        let m = self.len();
        let Workspace {
            it,
            factors,
            affine,
            step,
            gz,
            rc,
        } = ws;
        let scale_h = self.h.iter().fold(1.0f64, |a, h| a.max(h.abs()));
        let scale_c = self.cost.iter().fold(1e-300f64, |a, c| a.max(c.abs()));
        let mut best_infeasibility = f64::INFINITY;
        let mut stalled = 0;
        // The chain's solves are checked once a step was short, for the rest of the solve.
        factors.check = false;
        for _ in 0..MAX_ITERATIONS {
            // Residuals, and what the Newton system needs of the iterate.
            it.rd.copy_from_slice(&self.cost);
            self.eq_transpose_times(&it.y, &mut it.rd);
            let lambda = &it.lambda;
            self.rows_transpose_times(|j| lambda[j], &mut it.rd);
            for (rd, fixed) in it.rd.iter_mut().zip(&self.fixed) {
                if fixed.is_some() {
                    *rd = 0.0;
                }
            }
            self.eq_times(&z, &mut it.rp);
            let mut rg_max = 0.0f64;
            for (((rg, gz), h), s) in it.rg.iter_mut().zip(gz.iter()).zip(&self.h).zip(&it.s) {
                *rg = gz + s - h;
                if rg.abs() > rg_max {
                    rg_max = rg.abs();
                }
            }
            let (s, lambda) = (&it.s[..m], &it.lambda[..m]);
            let gap = sum_by_lanes(m, |j| s[j] * lambda[j]);
            // Apart from the sums above, so that the divisions go two at a time (3 %).
            for ((s, lambda), (((inv_s, inv_lambda), w), rc)) in it.s.iter().zip(&it.lambda).zip(
                it.inv_s
                    .iter_mut()
                    .zip(it.inv_lambda.iter_mut())
                    .zip(it.w.iter_mut())
                    .zip(rc.iter_mut()),
            ) {
                *inv_s = 1.0 / s;
                *inv_lambda = 1.0 / lambda;
                *w = lambda * *inv_s;
                *rc = -s * lambda;
            }
            let mu = gap / m.max(1) as f64;
            let primal = norm_inf(&it.rp).max(rg_max) / scale_h;
            let dual = norm_inf(&it.rd) / scale_c;
            let objective: f64 = self.cost.iter().zip(&z).map(|(c, z)| c * z).sum();
            if primal <= tolerance
                && dual <= tolerance
                && gap <= tolerance * (1.0 + objective.abs())
            {
                return Ok(z);
            }
            // No progress on the infeasibility over many steps: the program has no feasible
            // point.
            if primal < 0.5 * best_infeasibility {
                best_infeasibility = primal;
                stalled = 0;
            } else if primal > tolerance {
                stalled += 1;
                if stalled >= 30 {
                    return Err(ChainFailure::Infeasible);
                }
            }
            self.factor(&it.w, factors);
            // The predictor (affine) step, then the corrector with centring.
            let (alpha_p, alpha_d) = self.direction(it, factors, rc, affine);
            let (s, lambda, ds, dl) = (&it.s[..m], &it.lambda[..m], &affine.s[..m], &affine.l[..m]);
            let mu_aff = sum_by_lanes(m, |j| {
                (s[j] + alpha_p * ds[j]) * (lambda[j] + alpha_d * dl[j])
            }) / m.max(1) as f64;
            let sigma_mu = (mu_aff / mu).powi(3).min(1.0) * mu;
            for (rc, (ds, dl)) in rc.iter_mut().zip(affine.s.iter().zip(&affine.l)) {
                *rc += sigma_mu - ds * dl;
            }
            let (alpha_p, alpha_d) = self.direction(it, factors, rc, step);
            let (alpha_p, alpha_d) = ((0.99 * alpha_p).min(1.0), (0.99 * alpha_d).min(1.0));
            factors.check |= alpha_p.min(alpha_d) < SHORT_STEP;
            // A breakdown of the Newton system (the step maxima skip NaN): not converged.
            let finite = step.z.iter().chain(&step.y).all(|v| v.is_finite());
            if !(finite && alpha_p.is_finite() && alpha_d.is_finite()) {
                break;
            }
            for (z, dz) in z.iter_mut().zip(&step.z) {
                *z += alpha_p * dz;
            }
            for (y, dy) in it.y.iter_mut().zip(&step.y) {
                *y += alpha_d * dy;
            }
            // G dz = −(ds + r_g).
            for ((s, lambda), ((gz, ds), (dl, rg))) in
                it.s.iter_mut()
                    .zip(it.lambda.iter_mut())
                    .zip(gz.iter_mut().zip(&step.s).zip(step.l.iter().zip(&it.rg)))
            {
                *s += alpha_p * ds;
                *lambda += alpha_d * dl;
                *gz -= alpha_p * (ds + rg);
            }
        }
        Err(ChainFailure::NotConverged {
            iterations: MAX_ITERATIONS,
        })
    }
}

/// The primal-dual iterate (`z` aside) and its residuals: `r_d = c + Eᵀ y + Gᵀ λ`,
/// `r_p = E z`, `r_g = G z + s − h`, and `W = Λ S⁻¹`.
#[derive(Default)]
struct Iterate {
    s: Vec<f64>,
    lambda: Vec<f64>,
    y: Vec<f64>,
    rd: Vec<f64>,
    rp: Vec<f64>,
    rg: Vec<f64>,
    w: Vec<f64>,
    inv_s: Vec<f64>,
    inv_lambda: Vec<f64>,
}

/// A Newton direction, with its work space.
#[derive(Default)]
struct Direction {
    z: Vec<f64>,
    y: Vec<f64>,
    l: Vec<f64>,
    s: Vec<f64>,
    gt: Vec<f64>,
    /// The forward elimination's blocks (work space of `solve_factored`).
    chain: Vec<[f64; 3]>,
}

impl Iterate {
    /// Zeros, for `nz` unknowns, `ne` equalities and `m` rows.
    fn reset(&mut self, nz: usize, ne: usize, m: usize) {
        zeros(&mut self.rd, nz);
        zeros(&mut self.y, ne);
        zeros(&mut self.rp, ne);
        for v in [
            &mut self.s,
            &mut self.lambda,
            &mut self.rg,
            &mut self.w,
            &mut self.inv_s,
            &mut self.inv_lambda,
        ] {
            zeros(v, m);
        }
    }
}

impl Direction {
    /// Zeros, for `nz` unknowns, `ne` equalities and `m` rows.
    fn reset(&mut self, nz: usize, ne: usize, m: usize) {
        zeros(&mut self.z, nz);
        zeros(&mut self.gt, nz);
        zeros(&mut self.y, ne);
        zeros(&mut self.l, m);
        zeros(&mut self.s, m);
    }
}

impl Workspace {
    /// The multipliers of the last solve: per row, per segment.
    pub fn duals(&self) -> (&[f64], &[f64]) {
        (&self.it.lambda, &self.it.y)
    }
}

/// Point `i`'s part of a right side or solution: `(z_{2i}, z_{2i+1}, y_i)`, with `y_i = 0` at the
/// last point (which has no segment after it).
fn block(z: &[f64], y: &[f64], i: usize) -> [f64; 3] {
    [z[2 * i], z[2 * i + 1], y.get(i).copied().unwrap_or(0.0)]
}

/// [`block`]'s inverse.
fn store(i: usize, v: &[f64], z: &mut [f64], y: &mut [f64]) {
    z[2 * i] = v[0];
    z[2 * i + 1] = v[1];
    if let Some(y) = y.get_mut(i) {
        *y = v[2];
    }
}

/// `‖rhs − K (z, y)‖∞` for the block-tridiagonal `K` of `f`'s diagonal and lower blocks.
fn residual(f: &Factors, rhs: &[f64], z: &[f64], y: &[f64]) -> f64 {
    let n = f.diagonal.len();
    let mut largest = 0.0f64;
    for (i, d) in f.diagonal.iter().enumerate() {
        let mut r = mul3v(d, &block(z, y, i));
        if i > 0 {
            let below = mul3v(&f.lower[i - 1], &block(z, y, i - 1));
            (0..3).for_each(|k| r[k] += below[k]);
        }
        if i + 1 < n {
            let above = mul3tv(&f.lower[i], &block(z, y, i + 1));
            (0..3).for_each(|k| r[k] += above[k]);
        }
        for k in 0..3 {
            let e = (rhs[3 * i + k] - r[k]).abs();
            // A NaN residual is as large as any.
            if e > largest || e.is_nan() {
                largest = e;
            }
        }
    }
    largest
}

/// `v` as `len` zeros, in its own memory.
fn zeros(v: &mut Vec<f64>, len: usize) {
    v.clear();
    v.resize(len, 0.0);
}

/// `Σ_j f(j)` over `j < n` in four partial sums: with one, every addition waits for the last.
fn sum_by_lanes(n: usize, f: impl Fn(usize) -> f64) -> f64 {
    let mut lanes = [0.0; 4];
    let full = n - n % 4;
    for j in (0..full).step_by(4) {
        for (k, lane) in lanes.iter_mut().enumerate() {
            *lane += f(j + k);
        }
    }
    for j in full..n {
        lanes[0] += f(j);
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
}

fn dot4(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, x| a.max(x.abs()))
}

fn mul3(a: &M3, b: &M3) -> M3 {
    let mut out = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    out
}

/// `a bᵀ`.
fn mul3t(a: &M3, b: &M3) -> M3 {
    let mut out = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = a[i][0] * b[j][0] + a[i][1] * b[j][1] + a[i][2] * b[j][2];
        }
    }
    out
}

fn mul3v(a: &M3, v: &[f64; 3]) -> [f64; 3] {
    [
        a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2],
        a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2],
        a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2],
    ]
}

/// `aᵀ v`.
fn mul3tv(a: &M3, v: &[f64; 3]) -> [f64; 3] {
    [
        a[0][0] * v[0] + a[1][0] * v[1] + a[2][0] * v[2],
        a[0][1] * v[0] + a[1][1] * v[1] + a[2][1] * v[2],
        a[0][2] * v[0] + a[1][2] * v[1] + a[2][2] * v[2],
    ]
}

/// The inverse of a 3×3 matrix by its adjugate.
fn inverse3(a: &M3) -> M3 {
    let c00 = a[1][1] * a[2][2] - a[1][2] * a[2][1];
    let c01 = a[1][2] * a[2][0] - a[1][0] * a[2][2];
    let c02 = a[1][0] * a[2][1] - a[1][1] * a[2][0];
    let det = a[0][0] * c00 + a[0][1] * c01 + a[0][2] * c02;
    let r = 1.0 / det;
    [
        [
            c00 * r,
            (a[0][2] * a[2][1] - a[0][1] * a[2][2]) * r,
            (a[0][1] * a[1][2] - a[0][2] * a[1][1]) * r,
        ],
        [
            c01 * r,
            (a[0][0] * a[2][2] - a[0][2] * a[2][0]) * r,
            (a[0][2] * a[1][0] - a[0][0] * a[1][2]) * r,
        ],
        [
            c02 * r,
            (a[0][1] * a[2][0] - a[0][0] * a[2][1]) * r,
            (a[0][0] * a[1][1] - a[0][1] * a[1][0]) * r,
        ],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(seg: u32, g: [f64; 4], h: f64) -> ChainRow {
        ChainRow {
            seg,
            optional: true,
            g,
            h,
        }
    }

    /// Three points, so `z = (x_0, b_0, x_1, b_1, x_2, b_2)`.
    fn lp(rows: &[ChainRow]) -> ChainLp {
        let mut lp = ChainLp::default();
        lp.set(3, vec![0.0; 6], rows, vec![[0.0; 4]; 2], vec![None; 6]);
        lp
    }

    #[test]
    fn towards_zero_is_the_largest_scaling_that_meets_every_row() {
        // x_0 ≤ 1 (broken by a quarter), b_1 + x_2 ≤ 4 (met), x_2 ≥ 0.5 (rest breaks it).
        let rows = [
            row(0, [1.0, 0.0, 0.0, 0.0], 1.0),
            row(1, [0.0, 1.0, 1.0, 0.0], 4.0),
            row(1, [0.0, 0.0, -1.0, 0.0], -0.5),
        ];
        let z = [1.25, 0.0, 0.0, 1.0, 2.0, 0.0];
        let alpha = lp(&rows).towards_zero(&z).unwrap();
        assert_eq!(alpha, 0.8);
        let scaled = |a: f64| z.map(|v| a * v);
        let mut marks = vec![false; 3];
        assert_eq!(lp(&rows).mark_below(&scaled(alpha), 0.0, &mut marks), 0);
        assert_eq!(lp(&rows).mark_below(&scaled(0.81), 0.0, &mut marks), 1);
        assert_eq!(marks, [true, false, false]);
        // x_2 ≥ 1.8 wants α ≥ 0.9: no scaling meets both.
        let rows = [rows[0], rows[1], row(1, [0.0, 0.0, -1.0, 0.0], -1.8)];
        assert_eq!(lp(&rows).towards_zero(&z), None);
    }

    #[test]
    fn mark_below_marks_rows_under_a_relative_slack_and_skips_the_marked() {
        // Slacks relative to max(|h|, Σ |g_k z_k|): 0.5 / 2, −0.5 / 1.5, 1 / 1.
        let rows = [
            row(0, [1.0, 0.0, 0.0, 0.0], 2.0),
            row(1, [0.0, 0.0, 1.0, 0.0], 1.0),
            row(1, [0.0, 1.0, 0.0, 0.0], 1.0),
        ];
        let lp = lp(&rows);
        let z = [1.5, 0.0, 0.0, 0.0, 1.5, 0.0];
        let mut marks = vec![false; 3];
        assert_eq!(lp.mark_below(&z, 0.3, &mut marks), 2);
        assert_eq!(marks, [true, true, false]);
        let mut marks = vec![false, true, false];
        assert_eq!(lp.mark_below(&z, -0.3, &mut marks), 0);
        let mut marks = vec![false; 3];
        assert_eq!(lp.mark_below(&z.map(|v| v * f64::NAN), 0.0, &mut marks), 3);
    }

    /// A stretch of eight segments whose rows hardly count in the Newton system (weights 1e-14,
    /// as rows far from their limits near an optimum) among rows that count a lot (1e12): an
    /// ill-conditioned system (its solution here about 5e11). The chain's elimination leaves a
    /// residual of 4e2 times the right side, the checked solve (pivoting) 7e-5.
    #[test]
    fn a_nearly_singular_stretch_is_solved_with_pivoting() {
        let points = 40;
        let delta = 0.01;
        let mut rows = Vec::new();
        for seg in 0..points as u32 - 1 {
            rows.push(row(seg, [1.0, 0.0, 0.0, 0.0], 1.0));
            rows.push(row(seg, [0.0, 1.0, 0.0, 0.0], 1.0));
            rows.push(row(seg, [0.3, 0.2, -0.5, 0.7], 1.0));
        }
        let eq = vec![[-1.0, -delta, 1.0, -delta]; points - 1];
        let mut lp = ChainLp::default();
        lp.set(
            points,
            vec![0.0; 2 * points],
            &rows,
            eq,
            vec![None; 2 * points],
        );
        let w: Vec<f64> = (0..lp.len())
            .map(|j| match (j / 3, j % 3) {
                (10..18, _) => 1e-14,
                (_, 2) => 1e12,
                _ => 1.0,
            })
            .collect();
        let mut f = Factors::default();
        lp.factor(&w, &mut f);
        let z: Vec<f64> = (0..2 * points)
            .map(|i| ((i * 37) % 11) as f64 - 5.0)
            .collect();
        let y: Vec<f64> = (0..points - 1)
            .map(|i| ((i * 13) % 7) as f64 - 3.0)
            .collect();
        let rhs: Vec<f64> = (0..points).flat_map(|i| block(&z, &y, i)).collect();
        let relative = |f: &Factors, check: bool| {
            let (mut rz, mut ry, mut chain) = (z.clone(), y.clone(), Vec::new());
            let mut f = f.clone();
            f.check = check;
            lp.solve_factored(&mut f, &mut rz, &mut ry, &mut chain);
            (
                residual(&f, &rhs, &rz, &ry) / norm_inf(&rhs),
                f.pivoted_systems,
            )
        };
        let (unchecked, pivoted) = relative(&f, false);
        assert!(unchecked > 100.0 && pivoted == 0, "{unchecked:e}");
        let (checked, pivoted) = relative(&f, true);
        assert!(checked < 1e-4 && pivoted == 1, "{checked:e}");
    }
}
