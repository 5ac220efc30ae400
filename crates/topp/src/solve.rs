//! The two solvers on a row table: the maximum velocity curve with switch points and
//! integration (`Method::Mvc`), and reachability analysis (`Method::Reachability`).
//!
//! Both use one discretisation: `ṡ²` is `x_i` at grid point `i`, `s̈` is constant (`u_i`) on
//! segment `i`, so `x_{i+1} = x_i + 2 Δ_i u_i`, and the rows of both end points of a segment
//! hold with that segment's `u` (`(u_i, x_i)` at `i` and `(u_i, x_{i+1})` at `i + 1`).
//! Holding the rows at both ends is what keeps `s̈` from chattering and the output within the
//! limits between grid points.

use crate::error::RetimeError;
use crate::feasible::{u_bounds, x_interval, x_upper, Infeasible, Row, X_CAP};
use crate::rows::RowTable;

/// Which solver to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Method {
    /// Maximum velocity curve, backward integration of minimum deceleration from the end and
    /// from every point of the curve (the lower envelope of the switch-point profiles), then
    /// forward integration of maximum acceleration.
    #[default]
    Mvc,
    /// Reachability analysis (TOPP-RA): controllable sets by a backward pass of two-variable
    /// LPs, then a greedy forward pass.
    Reachability,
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
    /// `s̈` on each segment.
    pub u: Vec<f64>,
    /// The maximum velocity curve, as `ṡ²`, at each grid point.
    pub mvc: Vec<f64>,
    pub switch_points: Vec<SwitchPoint>,
}

/// Scratch buffers of the solvers (allocated once per solve).
struct Stage {
    rows: Vec<Row>,
}

impl Stage {
    /// The rows of segment `i`: point `i`'s rows, point `i + 1`'s rows and the segment's
    /// midpoint rows shifted to `(u, x_i)`, and `lo ≤ x_i + 2 Δ u ≤ hi` for the next point's
    /// set.
    fn fill(&mut self, table: &RowTable, grid: &[f64], i: usize, lo: f64, hi: f64) -> &[Row] {
        let delta = grid[i + 1] - grid[i];
        self.rows.clear();
        self.rows.extend_from_slice(table.at(i));
        self.rows.extend(table.at(i + 1).iter().map(|r| r.shifted(delta)));
        self.rows.extend(table.mid_at(i).iter().map(|r| r.shifted(0.5 * delta)));
        self.rows.push(Row::new(2.0 * delta, 1.0, -hi));
        self.rows.push(Row::new(-2.0 * delta, -1.0, lo));
        &self.rows
    }
}

/// Solves for the time-optimal profile from `ṡ(start)² = x_start` to `ṡ(end)² = x_end`.
pub fn solve(
    table: &RowTable,
    grid: &[f64],
    x_start: f64,
    x_end: f64,
    method: Method,
    discontinuities: &[usize],
) -> Result<Profile, RetimeError> {
    let n = grid.len() - 1;
    let m = table.m;
    let mut stage = Stage { rows: Vec::with_capacity(2 * m + table.m_mid + 2) };
    let infeasible = |i: usize, e: Infeasible, rows_per_stage: bool, detail: &str| {
        // A row violated at rest (ṡ = s̈ = 0) at this point or the next is the plainest cause.
        let at_rest = |p: usize| table.at(p).iter().enumerate().filter(|(_, r)| r.c > 0.0).max_by(|a, b| a.1.c.total_cmp(&b.1.c));
        let constraint = match e.row {
            Some(k) if k < m => table.label(k).to_string(),
            Some(k) if rows_per_stage && k < 2 * m => format!("{} (at the next grid point)", table.label(k - m)),
            Some(k) if rows_per_stage && k < 2 * m + table.m_mid => table.mid_label(k - 2 * m).to_string(),
            Some(_) | None if rows_per_stage => match (at_rest(i), at_rest((i + 1).min(n))) {
                (Some((k, _)), _) => format!("{} (even at rest)", table.label(k)),
                (None, Some((k, _))) => format!("{} (even at rest, at the next grid point)", table.label(k)),
                (None, None) => "reaching the rest of the path".to_string(),
            },
            Some(_) => "reaching the rest of the path".to_string(),
            None => "the boundary velocity".to_string(),
        };
        RetimeError::Infeasible { s: grid[i], index: i, constraint, detail: detail.to_string() }
    };
    // Maximum velocity curve (and the least ṡ² each point allows).
    let mut mvc = vec![0.0; n + 1];
    let mut least = vec![0.0; n + 1];
    for i in 0..=n {
        // The least ṡ² matters at the end (the end velocity) and, for reachability, everywhere.
        if i == n || method == Method::Reachability {
            let (lo, hi) = x_interval(table.at(i), 0.0, f64::INFINITY).map_err(|e| infeasible(i, e, false, ""))?;
            mvc[i] = hi;
            least[i] = lo;
        } else {
            mvc[i] = x_upper(table.at(i), 0.0, f64::INFINITY).map_err(|e| infeasible(i, e, false, ""))?;
        }
    }
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1e-12);
    let fits = |x: f64, lo: f64, hi: f64| (x >= lo || close(x, lo)) && (x <= hi || close(x, hi));
    if !fits(x_end, least[n], mvc[n]) {
        let why = format!(": ṡ(end) = {} is outside [{}, {}]", x_end.sqrt(), least[n].sqrt(), mvc[n].sqrt());
        return Err(infeasible(n, Infeasible { row: None }, false, &why));
    }
    // Backward pass: the largest (and, for reachability, the least) ṡ² from which the end can
    // still be reached.
    let mut hi = vec![0.0; n + 1];
    let mut lo = vec![0.0; n + 1];
    hi[n] = x_end;
    lo[n] = x_end;
    for i in (0..n).rev() {
        let floor = if method == Method::Reachability { lo[i + 1] } else { 0.0 };
        let rows = stage.fill(table, grid, i, floor, hi[i + 1]);
        if method == Method::Reachability {
            (lo[i], hi[i]) = x_interval(rows, 0.0, mvc[i]).map_err(|e| infeasible(i, e, true, ""))?;
        } else {
            hi[i] = x_upper(rows, 0.0, mvc[i]).map_err(|e| infeasible(i, e, true, ""))?;
        }
    }
    if !fits(x_start, lo[0], hi[0]) {
        let why = format!(": ṡ(start) = {} is outside the reachable [{}, {}]", x_start.sqrt(), lo[0].sqrt(), hi[0].sqrt());
        return Err(infeasible(0, Infeasible { row: None }, false, &why));
    }
    // Forward pass: maximum acceleration within the backward bounds.
    let mut x = vec![0.0; n + 1];
    let mut u = vec![0.0; n];
    x[0] = x_start.clamp(lo[0], hi[0]);
    for i in 0..n {
        let delta = grid[i + 1] - grid[i];
        let floor = if method == Method::Reachability { lo[i + 1] } else { 0.0 };
        let rows = stage.fill(table, grid, i, floor, hi[i + 1]);
        let b = u_bounds(rows, x[i]);
        if b.is_empty() && !(b.x_violation.is_none() && close(b.lo, b.hi)) {
            // Round-off at the edge of the controllable set: take the bound that keeps the
            // next point reachable, and let verification judge.
            if b.hi.is_nan() || b.lo.is_nan() || (b.lo - b.hi) > 1e-6 * (1.0 + b.lo.abs()) {
                let row = b.x_violation.map(|v| v.0).or(b.hi_row).or(b.lo_row);
                return Err(infeasible(i, Infeasible { row }, true, ""));
            }
        }
        let ui = if b.hi.is_finite() { b.hi } else { (hi[i + 1] - x[i]) / (2.0 * delta) };
        let next = (x[i] + 2.0 * delta * ui).clamp(lo[i + 1], hi[i + 1]).max(0.0);
        x[i + 1] = next;
        u[i] = (next - x[i]) / (2.0 * delta);
    }
    let switch_points = classify_switch_points(table, grid, &x, &mvc, discontinuities);
    Ok(Profile { grid: grid.to_vec(), x, u, mvc, switch_points })
}

/// Points where the profile touches the maximum velocity curve that the rows with `a ≠ 0` set
/// (touching a pure `ṡ²` bound, such as a velocity limit, is not a switch point).
fn classify_switch_points(table: &RowTable, grid: &[f64], x: &[f64], mvc: &[f64], discontinuities: &[usize]) -> Vec<SwitchPoint> {
    let n = grid.len() - 1;
    let mut out = Vec::new();
    let mut i = 1;
    while i < n {
        let touches = |k: usize| mvc[k] < X_CAP && x[k] > 0.0 && x[k] >= mvc[k] * (1.0 - 1e-9);
        if !touches(i) {
            i += 1;
            continue;
        }
        let start = i;
        while i + 1 < n && touches(i + 1) {
            i += 1;
        }
        // One switch point per contact arc, at its middle.
        let k = (start + i) / 2;
        let rows = table.at(k);
        let b = u_bounds(rows, mvc[k]);
        let direct = rows.iter().any(|r| crate::feasible::bounds_x_only(r) && r.b > 0.0 && (r.b * mvc[k] + r.c).abs() <= 1e-9 * r.c.abs().max(1e-12));
        let kind = if discontinuities.iter().any(|&d| (start.saturating_sub(1)..=i + 1).contains(&d)) {
            Some(SwitchKind::Discontinuous)
        } else if direct {
            None
        } else {
            let small = |r: Option<usize>| {
                r.is_some_and(|r| {
                    let row = &rows[r];
                    row.a.abs() <= 1e-3 * (row.b.abs() * mvc[k] + row.c.abs())
                })
            };
            Some(if small(b.lo_row) || small(b.hi_row) { SwitchKind::Singular } else { SwitchKind::Tangent })
        };
        if let Some(kind) = kind {
            out.push(SwitchPoint { index: k, s: grid[k], sd: x[k].sqrt(), kind });
        }
        i += 1;
    }
    out
}
