//! The two solvers on a row table: the maximum velocity curve with switch points and
//! integration (`Method::Mvc`), and reachability analysis (`Method::Reachability`).
//!
//! Both use one discretisation: `ṡ²` is `x_i` at grid point `i`, `s̈` is constant (`u_i`) on
//! segment `i`, so `x_{i+1} = x_i + 2 Δ_i u_i`, and the rows of both end points of a segment
//! hold with that segment's `u` (`(u_i, x_i)` at `i` and `(u_i, x_{i+1})` at `i + 1`).
//! Holding the rows at both ends is what keeps `s̈` from chattering and the output within the
//! limits between grid points; families that ask for it also hold at segment midpoints.
//! Around a binding dynamic singularity a window of segments shares one `s̈`
//! ([`crate::singularity`]).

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
    /// The rows of the solver segment from grid point `i0` to `i1` (one segment, or a window
    /// of several on which `s̈` is held constant): point `i0`'s rows, the rows of the points
    /// after it up to `i1` and of every midpoint on the way, shifted to `(u, x_{i0})`, and
    /// `lo ≤ x_{i1} ≤ hi` for the last point's set.
    fn fill(&mut self, table: &RowTable, grid: &[f64], i0: usize, i1: usize, lo: f64, hi: f64) -> &[Row] {
        let delta = grid[i1] - grid[i0];
        self.rows.clear();
        self.rows.extend_from_slice(table.at(i0));
        for k in i0 + 1..=i1 {
            let offset = grid[k] - grid[i0];
            self.rows.extend(table.at(k).iter().map(|r| r.shifted(offset)));
        }
        for k in i0..i1 {
            let offset = 0.5 * (grid[k] + grid[k + 1]) - grid[i0];
            self.rows.extend(table.mid_at(k).iter().map(|r| r.shifted(offset)));
        }
        self.rows.push(Row::new(2.0 * delta, 1.0, -hi));
        self.rows.push(Row::new(-2.0 * delta, -1.0, lo));
        &self.rows
    }
}

/// Solves for the time-optimal profile from `ṡ(start)² = x_start` to `ṡ(end)² = x_end`.
///
/// Dynamic singularities: where a row's `a` changes sign and its `ṡ²` cap there binds the
/// profile, the time-optimal `s̈` grows without bound (like `|s − s*|^(k−1)`, `0 < k < 1`).
/// There the profile is solved again with `s̈` held constant on a window of half-width
/// [`crate::singularity::SINGULAR_WINDOW`] times the path length around the singular point, with the rows of
/// every grid point and midpoint inside the window held: `ṡ` stays continuous and `s̈`
/// bounded, at a small cost in duration.
pub fn solve(
    table: &RowTable,
    grid: &[f64],
    x_start: f64,
    x_end: f64,
    method: Method,
    discontinuities: &[usize],
) -> Result<Profile, RetimeError> {
    let all: Vec<usize> = (0..grid.len()).collect();
    let first = solve_on_nodes(table, grid, &all, x_start, x_end, method, discontinuities)?;
    let windows = crate::singularity::active_windows(table, grid, &first.x, &first.u, discontinuities);
    if windows.is_empty() {
        return Ok(first);
    }
    let nodes: Vec<usize> = all.into_iter().filter(|&i| !windows.iter().any(|&(a, b)| a < i && i < b)).collect();
    let mut profile = solve_on_nodes(table, grid, &nodes, x_start, x_end, method, discontinuities)?;
    for &(a, b) in &windows {
        let at = grid.partition_point(|&g| g < 0.5 * (grid[a] + grid[b])).clamp(a, b);
        profile.switch_points.retain(|p| p.index <= a || p.index >= b);
        profile.switch_points.push(SwitchPoint { index: at, s: grid[at], sd: profile.x[at].sqrt(), kind: SwitchKind::Singular });
    }
    profile.switch_points.sort_by_key(|p| p.index);
    Ok(profile)
}

/// The solver on a subset of the grid points (`nodes`, ascending, from 0 to N): between two
/// nodes `s̈` is one constant.
fn solve_on_nodes(
    table: &RowTable,
    grid: &[f64],
    nodes: &[usize],
    x_start: f64,
    x_end: f64,
    method: Method,
    discontinuities: &[usize],
) -> Result<Profile, RetimeError> {
    let n = grid.len() - 1;
    let m = table.m;
    let widest = nodes.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(1);
    let mut stage = Stage { rows: Vec::with_capacity((widest + 1) * m + widest * table.m_mid + 2) };
    let infeasible = |i: usize, e: Infeasible, rows_per_stage: bool, detail: &str| {
        // A row violated at rest (ṡ = s̈ = 0) at this point or the next is the plainest cause.
        let at_rest = |p: usize| table.at(p).iter().enumerate().filter(|(_, r)| r.c > 0.0).max_by(|a, b| a.1.c.total_cmp(&b.1.c));
        // Stage rows: point i's, then m per following point of the stage, then the midpoints'.
        let span = nodes.iter().position(|&j| j > i).map_or(1, |p| nodes[p] - i);
        let constraint = match e.row {
            Some(k) if k < m => table.label(k).to_string(),
            Some(k) if rows_per_stage && k < (span + 1) * m => format!("{} (at the next grid point)", table.label(k % m)),
            Some(k) if rows_per_stage && k < (span + 1) * m + span * table.m_mid => {
                table.mid_label((k - (span + 1) * m) % table.m_mid.max(1)).to_string()
            }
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
    // Maximum velocity curve, and the least ṡ² the end point allows (for the end velocity).
    let mut mvc = vec![0.0; n + 1];
    for i in 0..n {
        mvc[i] = x_upper(table.at(i), 0.0, f64::INFINITY).map_err(|e| infeasible(i, e, false, ""))?;
    }
    let (least_end, mvc_end) = x_interval(table.at(n), 0.0, f64::INFINITY).map_err(|e| infeasible(n, e, false, ""))?;
    mvc[n] = mvc_end;
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1e-12);
    let fits = |x: f64, lo: f64, hi: f64| (x >= lo || close(x, lo)) && (x <= hi || close(x, hi));
    if !fits(x_end, least_end, mvc[n]) {
        let why = format!(": ṡ(end) = {} is outside [{}, {}]", x_end.sqrt(), least_end.sqrt(), mvc[n].sqrt());
        return Err(infeasible(n, Infeasible { row: None }, false, &why));
    }
    // Backward pass: the largest (and, for reachability, the least) ṡ² from which the end can
    // still be reached.
    let mut hi = vec![0.0; n + 1];
    let mut lo = vec![0.0; n + 1];
    hi[n] = x_end;
    lo[n] = x_end;
    for w in nodes.windows(2).rev() {
        let (i, next) = (w[0], w[1]);
        let floor = if method == Method::Reachability { lo[next] } else { 0.0 };
        let rows = stage.fill(table, grid, i, next, floor, hi[next]);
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
    for w in nodes.windows(2) {
        let (i, next) = (w[0], w[1]);
        let delta = grid[next] - grid[i];
        let floor = if method == Method::Reachability { lo[next] } else { 0.0 };
        let rows = stage.fill(table, grid, i, next, floor, hi[next]);
        let b = u_bounds(rows, x[i]);
        if b.is_empty() && !(b.x_violation.is_none() && close(b.lo, b.hi)) {
            // Round-off at the edge of the controllable set: take the bound that keeps the
            // next point reachable, and let verification judge.
            if b.hi.is_nan() || b.lo.is_nan() || (b.lo - b.hi) > 1e-6 * (1.0 + b.lo.abs()) {
                let row = b.x_violation.map(|v| v.0).or(b.hi_row).or(b.lo_row);
                return Err(infeasible(i, Infeasible { row }, true, ""));
            }
        }
        let ui = if b.hi.is_finite() { b.hi } else { (hi[next] - x[i]) / (2.0 * delta) };
        x[next] = (x[i] + 2.0 * delta * ui).clamp(lo[next], hi[next]).max(0.0);
        let ui = (x[next] - x[i]) / (2.0 * delta);
        // Inside a window: ṡ² linear in s, one s̈.
        for k in i..next {
            u[k] = ui;
            if k > i {
                x[k] = x[i] + 2.0 * ui * (grid[k] - grid[i]);
            }
        }
    }
    if let Some(i) = x.iter().position(|&v| v >= X_CAP * (1.0 - 1e-9)) {
        return Err(RetimeError::Unbounded { s: grid[i], index: i });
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
