//! A plain reference for the solver, written for clarity, not speed: two-variable LPs by
//! enumerating the vertices of their polygon, and the constant-`s̈` discretisation of
//! `docs/method.md` §7 as a backward pass of controllable sets and a greedy forward pass.
//! Tests run the crate's solver against it on random row tables.
#![allow(dead_code)]

pub mod splines;

use topp::Row;

/// Relative slack with which a vertex counts as satisfying a row.
const FEASIBLE: f64 = 1e-9;
/// The solver's cap on `ṡ²` (`topp::feasible::X_CAP`) and a box on `s̈` that keeps every
/// polygon bounded without cutting it (the tests' rows bound `s̈` far inside it).
pub const X_CAP: f64 = 1e12;
const U_BOX: f64 = 1e9;

/// A deterministic generator (SplitMix64).
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }

    /// Uniform in `lo..hi`.
    pub fn below(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next_u64() % (hi - lo) as u64) as usize
    }
}

/// Whether `(u, x)` satisfies `row` up to round-off of its terms.
fn holds(row: &Row, u: f64, x: f64) -> bool {
    let scale = (row.a * u).abs() + (row.b * x).abs() + row.c.abs();
    row.value(u, x) <= FEASIBLE * scale.max(1e-300)
}

/// The vertices of `{(u, x) : a u + b x + c ≤ 0 for every row}`: every intersection of two
/// rows' lines that satisfies all rows. `O(m³)`.
pub fn vertices(rows: &[Row]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for (i, p) in rows.iter().enumerate() {
        for q in &rows[i + 1..] {
            let det = p.a * q.b - p.b * q.a;
            let size = (p.a.abs() + p.b.abs()) * (q.a.abs() + q.b.abs());
            if det.abs() <= 1e-14 * size {
                continue;
            }
            // Cramer's rule for a u + b x = −c on both rows.
            let u = (-p.c * q.b + q.c * p.b) / det;
            let x = (-p.a * q.c + q.a * p.c) / det;
            if rows.iter().all(|r| holds(r, u, x)) {
                out.push((u, x));
            }
        }
    }
    out
}

/// The least and the largest `x` of the polygon of `rows` within `0 ≤ x ≤ X_CAP`, or `None`
/// if it is empty.
pub fn x_range(rows: &[Row]) -> Option<(f64, f64)> {
    let mut all = rows.to_vec();
    all.extend([
        Row::new(0.0, -1.0, 0.0),
        Row::new(0.0, 1.0, -X_CAP),
        Row::new(1.0, 0.0, -U_BOX),
        Row::new(-1.0, 0.0, -U_BOX),
    ]);
    let xs: Vec<f64> = vertices(&all).into_iter().map(|(_, x)| x).collect();
    let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo <= hi).then_some((lo, hi))
}

/// The largest `u` with every row holding at `x` (rows with `a = 0` are taken to hold).
pub fn u_max(rows: &[Row], x: f64) -> f64 {
    rows.iter()
        .filter(|r| r.a > 0.0)
        .map(|r| (-r.b * x - r.c) / r.a)
        .fold(f64::INFINITY, f64::min)
}

/// The rows of the stage on segment `i` in `(u, x_i)`: point `i`'s rows, point `i + 1`'s seen
/// through `x_{i+1} = x_i + 2 Δ u`, and `lo ≤ x_{i+1} ≤ hi`.
pub fn stage(at: &[Row], next: &[Row], delta: f64, lo: f64, hi: f64) -> Vec<Row> {
    let mut rows = at.to_vec();
    rows.extend(
        next.iter()
            .map(|r| Row::new(r.a + 2.0 * delta * r.b, r.b, r.c)),
    );
    rows.push(Row::new(2.0 * delta, 1.0, -hi));
    rows.push(Row::new(-2.0 * delta, -1.0, lo));
    rows
}

/// The profile of the greedy forward pass.
#[derive(Debug)]
pub struct Greedy {
    /// `ṡ²` at every grid point.
    pub x: Vec<f64>,
    /// The points `i > 0` where the stage's largest `s̈` falls faster in `ṡ²_i` than `−1 / 2Δ`,
    /// so that the largest `ṡ²_{i+1}` falls as `ṡ²_i` grows. Without any the greedy profile is
    /// at least as fast as every other at every point, so the time-optimal one.
    pub steep: usize,
}

/// The `ṡ²` at every grid point with constant `s̈` per segment, the largest `s̈` on each, from
/// `ṡ² = x_start` to `x_end`; `rows[i]` are point `i`'s rows. `Err(i)`: no profile, the
/// backward pass found stage `i` empty (or `x_start` outside the first set, `i = 0`).
pub fn solve(rows: &[Vec<Row>], grid: &[f64], x_start: f64, x_end: f64) -> Result<Greedy, usize> {
    let n = grid.len() - 1;
    // Backward pass: the controllable sets [lo_i, hi_i].
    let mut lo = vec![0.0; n + 1];
    let mut hi = vec![0.0; n + 1];
    let end = rows[n].iter().all(|r| r.a != 0.0 || holds(r, 0.0, x_end));
    if !end {
        return Err(n);
    }
    (lo[n], hi[n]) = (x_end, x_end);
    for i in (0..n).rev() {
        let delta = grid[i + 1] - grid[i];
        let rows = stage(&rows[i], &rows[i + 1], delta, lo[i + 1], hi[i + 1]);
        (lo[i], hi[i]) = x_range(&rows).ok_or(i)?;
    }
    let tolerance = 1e-9 * hi[0].max(1e-12);
    if x_start < lo[0] - tolerance || x_start > hi[0] + tolerance {
        return Err(0);
    }
    // Forward pass: the largest s̈ that keeps the next point controllable.
    let (mut x, mut steep) = (vec![0.0; n + 1], 0);
    x[0] = x_start.clamp(lo[0], hi[0]);
    for i in 0..n {
        let delta = grid[i + 1] - grid[i];
        let rows = stage(&rows[i], &rows[i + 1], delta, lo[i + 1], hi[i + 1]);
        let u = u_max(&rows, x[i]);
        // dβ/dx just left of x: the largest slope among the upper rows that bind there.
        let slope = rows
            .iter()
            .filter(|r| r.a > 0.0 && (-r.b * x[i] - r.c) / r.a <= u + 1e-12 * (1.0 + u.abs()))
            .map(|r| -r.b / r.a)
            .fold(f64::NEG_INFINITY, f64::max);
        if i > 0 && 1.0 + 2.0 * delta * slope < -1e-9 {
            steep += 1;
        }
        x[i + 1] = (x[i] + 2.0 * delta * u)
            .clamp(lo[i + 1], hi[i + 1])
            .max(0.0);
    }
    Ok(Greedy { x, steep })
}

/// `Σ 2 Δ_i / (ṡ_i + ṡ_{i+1})`.
pub fn duration(grid: &[f64], x: &[f64]) -> f64 {
    (0..grid.len() - 1)
        .map(|i| 2.0 * (grid[i + 1] - grid[i]) / (x[i].sqrt() + x[i + 1].sqrt()))
        .sum()
}

/// The least duration of the constant-`s̈` discretisation, from the raw rows (not the
/// solver's compiled lines, their envelopes or its scaling, `src/solve/optimum.rs`): the
/// convex program `min Σ 2 Δ_i / (ṡ_i + ṡ_{i+1})` over `x_i = ṡ_i²` with every row of point
/// `i` at `(u_i, x_i)` and of point `i + 1` at `(u_i, x_{i+1})`, `u_i = (x_{i+1} − x_i) / 2Δ_i`,
/// written as a second-order cone program (`c_i ≤ √x_i`, `d_i (c_i + c_{i+1}) ≥ 1`) on
/// Clarabel. `None` if Clarabel does not report it solved, to its tolerances (or almost: its
/// primal residual often stalls near 1e-8 on these tables).
pub fn optimum(rows: &[Vec<Row>], grid: &[f64], x_start: f64, x_end: f64) -> Option<f64> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    };
    let n = grid.len() - 1;
    // z = [x_0 … x_n, c_0 … c_n, d_0 … d_{n−1}]; constraints A z + s = b, s in the cones.
    let (xi, ci, di) = (|i: usize| i, |i: usize| n + 1 + i, |i: usize| 2 * n + 2 + i);
    let width = 3 * n + 2;
    let mut a: Vec<Vec<(usize, f64)>> = Vec::new();
    let mut b = Vec::new();
    let mut row = |terms: Vec<(usize, f64)>, rhs: f64| {
        a.push(terms);
        b.push(rhs);
    };
    // The ends, and their ṡ as well: ṡ² = ε at rest is ṡ = √ε.
    row(vec![(xi(0), 1.0)], x_start);
    row(vec![(xi(n), 1.0)], x_end);
    row(vec![(ci(0), 1.0)], x_start.sqrt());
    row(vec![(ci(n), 1.0)], x_end.sqrt());
    let mut inequalities = 0;
    for i in 0..n {
        let k = 1.0 / (2.0 * (grid[i + 1] - grid[i]));
        // a (x_{i+1} − x_i) k + b x_j + c ≤ 0 for j = i (point i) and j = i + 1.
        for r in &rows[i] {
            row(vec![(xi(i), r.b - r.a * k), (xi(i + 1), r.a * k)], -r.c);
            inequalities += 1;
        }
        for r in &rows[i + 1] {
            row(vec![(xi(i), -r.a * k), (xi(i + 1), r.b + r.a * k)], -r.c);
            inequalities += 1;
        }
    }
    // c_i² ≤ x_i (so x_i ≥ 0): (x_i + ½, x_i − ½, √2 c_i) in the second-order cone.
    for i in 0..=n {
        row(vec![(xi(i), -1.0)], 0.5);
        row(vec![(xi(i), -1.0)], -0.5);
        row(vec![(ci(i), -2f64.sqrt())], 0.0);
    }
    // d_i w ≥ 1 with w = c_i + c_{i+1}: (d_i + w, d_i − w, 2) in the second-order cone.
    for i in 0..n {
        row(vec![(di(i), -1.0), (ci(i), -1.0), (ci(i + 1), -1.0)], 0.0);
        row(vec![(di(i), -1.0), (ci(i), 1.0), (ci(i + 1), 1.0)], 0.0);
        row(vec![], 2.0);
    }
    let mut columns = vec![Vec::new(); width];
    for (r, terms) in a.iter().enumerate() {
        for &(c, v) in terms {
            columns[c].push((r, v));
        }
    }
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for column in columns {
        for (r, v) in column {
            rowval.push(r);
            nzval.push(v);
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(b.len(), width, colptr, rowval, nzval);
    let mut q = vec![0.0; width];
    for i in 0..n {
        q[di(i)] = 2.0 * (grid[i + 1] - grid[i]);
    }
    let mut cones = vec![
        SupportedConeT::ZeroConeT(4),
        SupportedConeT::NonnegativeConeT(inequalities),
    ];
    cones.extend((0..2 * n + 1).map(|_| SupportedConeT::SecondOrderConeT(3)));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-8)
        .max_iter(400)
        .build()
        .ok()?;
    let p = CscMatrix::zeros((width, width));
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
    solver.solve();
    matches!(
        solver.solution.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    )
    .then(|| solver.solution.obj_val)
}

/// The largest violation of any row by the profile `x` (constant `s̈` per segment), relative
/// to the size of the row's terms.
pub fn violation(rows: &[Vec<Row>], grid: &[f64], x: &[f64]) -> f64 {
    let mut worst = 0.0f64;
    for i in 0..grid.len() - 1 {
        let u = (x[i + 1] - x[i]) / (2.0 * (grid[i + 1] - grid[i]));
        for (point, xj) in [(i, x[i]), (i + 1, x[i + 1])] {
            for r in &rows[point] {
                let scale = (r.a * u).abs() + (r.b * xj).abs() + r.c.abs();
                worst = worst.max(r.value(u, xj) / scale.max(1e-300));
            }
        }
    }
    worst
}
