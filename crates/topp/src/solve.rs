//! The solver on a row table (`docs/method.md` §7): a backward pass of two-variable LPs, one
//! per stage, then a greedy forward pass of the largest `s̈`. Both [`Method`]s run these
//! passes; they differ in what the backward pass keeps.
//!
//! Both work on one of two discretisations ([`Scheme`]); `ṡ²` is `x_i` at grid point `i`.
//!
//! - Constant `s̈` on segment `i` (`u_i`), so `x_{i+1} = x_i + 2 Δ_i u_i`, with the rows of
//!   both end points holding with that `u` (`(u_i, x_i)` at `i`, `(u_i, x_{i+1})` at `i + 1`).
//!   Holding the rows at both ends keeps `s̈` from chattering and the output within the limits
//!   between grid points; families that ask for it also hold at segment midpoints. The
//!   duration is of first order in `Δ` wherever the optimal `s̈` varies along a segment: the
//!   one `s̈` must take the smaller of its two ends' bounds.
//! - Linear `s̈` on segment `i`: mean `u_i` (still `x_{i+1} = x_i + 2 Δ_i u_i`) and half-change
//!   `w_i` across it, so `s̈ = u_i ∓ w_i` at its ends and `ṡ²` is quadratic in between, below
//!   the chord by `w_i Δ_i / 2` at the middle. The rows hold at both ends with their own
//!   `s̈`, and at the middle (the families' midpoint rows, and every continuous row
//!   interpolated there from the four nearest grid points, which holds the products
//!   `a(s) s̈(s)`). Second order. A forward step is a two-variable LP in `(w, u)`; a backward
//!   step takes the larger of the constant-`s̈` stage's largest `ṡ²` and that of a two-variable
//!   LP in `(w, u)` with `ṡ²` at the next point pinned to its bound: both are controllable,
//!   and so is everything between (a stage is linear in `ṡ²`, `u` and `w` together). Where a
//!   slope would leave the rows between grid points by more than 1e-4 of their terms (a
//!   switch of `s̈` inside the segment), the segment keeps a constant `s̈`.
//!
//! Around a binding dynamic singularity a window of segments shares one `s̈`
//! ([`crate::singularity`]).

use crate::error::RetimeError;
use crate::feasible::{
    u_bounds, u_range, u_range_with, x_interval, x_interval_noting, x_upper, x_upper_noting,
    Extremes, Infeasible, LineBuffer, Lines, Row, X_CAP,
};
use crate::rows::RowTable;
use crate::stages::StageLines;

/// Which solver to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Method {
    /// The backward pass keeps only the largest `ṡ²` of each stage from which the rest of the
    /// path can be passed, capped by the maximum velocity curve (each point's own largest
    /// `ṡ²`): the discrete form of integrating the least `s̈` backward from the end and from
    /// every point of the curve and taking their lower envelope. The curve is reported, and
    /// switch points are classified on it.
    #[default]
    Mvc,
    /// Reachability analysis (TOPP-RA): the backward pass keeps each stage's whole
    /// controllable interval `[lo, hi]` of `ṡ²`. The same profile as [`Method::Mvc`] (both
    /// are tested against a plain reference solver), with one more LP per stage.
    Reachability,
}

/// How `s̈` varies on a segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Scheme {
    /// Constant `s̈` on each segment, held at both ends: durations of first order in the
    /// grid step wherever the optimal `s̈` varies; rows that are linear in `s` between grid
    /// points hold between them exactly.
    #[default]
    ConstantSdd,
    /// `s̈` linear in `s` on each segment: durations of second order; rows hold at grid points
    /// and segment middles, and at the quarter points to within 1e-4 of their terms. About
    /// 4 times the solve of [`Scheme::ConstantSdd`] (3.5 times the whole call with the rows at
    /// N = 1000).
    LinearSdd,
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
    /// `s̈` at the middle of each segment (its mean over the segment).
    pub u: Vec<f64>,
    /// `ds̈/ds` on each segment (zero where `s̈` is constant).
    pub slope: Vec<f64>,
    /// The maximum velocity curve, as `ṡ²`, at each grid point.
    pub mvc: Vec<f64>,
    pub switch_points: Vec<SwitchPoint>,
}

impl Profile {
    /// `s̈` at the start of segment `i`.
    pub fn sdd_start(&self, i: usize) -> f64 {
        self.u[i] - 0.5 * self.slope[i] * (self.grid[i + 1] - self.grid[i])
    }

    /// `s̈` at the end of segment `i`.
    pub fn sdd_end(&self, i: usize) -> f64 {
        self.u[i] + 0.5 * self.slope[i] * (self.grid[i + 1] - self.grid[i])
    }
}

/// The stages of a solve: single segments with constant `s̈` from the compiled table, the
/// others assembled as rows and compiled in scratch buffers (allocated once per solve).
struct Stage<'t> {
    table: &'t RowTable,
    grid: &'t [f64],
    compiled: &'t mut StageLines,
    rows: Vec<Row>,
    lines: LineBuffer,
}

impl Stage<'_> {
    /// The stage of the solver segment from grid point `i0` to `i1` (one segment, or a window of
    /// several on which `s̈` is held constant), compiled: point `i0`'s rows, the rows of the points
    /// after it up to `i1` and of every midpoint on the way, shifted to `(u, x_{i0})`, and `lo ≤
    /// x_{i1} ≤ hi` for the last point's set. With [`Scheme::LinearSdd`] (`slope` given, a single
    /// segment) `s̈` has that slope (`ds̈/ds`): the variable `u` is its mean and the rows take `s̈`
    /// and `ṡ²` where they sit (`u ∓ slope Δ / 2` at the ends, `ṡ²` below the chord by `slope Δ² /
    /// 4` at the middle), and the rows interpolated to the middle hold there too
    /// ([`Stage::fill_forward`]).
    #[inline(always)]
    fn fill(
        &mut self,
        i0: usize,
        i1: usize,
        lo: f64,
        hi: f64,
        slope: Option<(f64, &Between)>,
    ) -> Lines<'_> {
        if slope.is_none() && i1 == i0 + 1 {
            return self.compiled.stage(i0, lo, hi);
        }
        self.assemble(i0, i1, lo, hi, slope)
    }

    /// [`Stage::fill`] for a window or a sloped segment: the rows assembled and compiled here.
    #[inline(never)]
    fn assemble(
        &mut self,
        i0: usize,
        i1: usize,
        lo: f64,
        hi: f64,
        slope: Option<(f64, &Between)>,
    ) -> Lines<'_> {
        let (table, grid) = (self.table, self.grid);
        let delta = grid[i1] - grid[i0];
        self.rows.clear();
        if let Some((slope, between)) = slope {
            debug_assert_eq!(i1, i0 + 1, "a slope on a single segment only");
            let h = 0.5 * slope * delta;
            let below_chord = -0.5 * h * delta;
            let mid = |r: &Row| Row::new(r.a + delta * r.b, r.b, r.c + r.b * below_chord);
            self.rows.extend(
                table
                    .at(i0)
                    .iter()
                    .map(|r| Row::new(r.a, r.b, r.c - r.a * h)),
            );
            self.rows.extend(
                table
                    .at(i1)
                    .iter()
                    .map(|r| Row::new(r.a + 2.0 * delta * r.b, r.b, r.c + r.a * h)),
            );
            self.rows.extend(table.mid_at(i0).iter().map(mid));
            self.rows.extend(between.half(i0).iter().map(mid));
            // |slope| Δ² ≤ (x_i0 + x_i1) / 2 (see `fill_forward`).
            self.rows
                .push(Row::new(-delta, -1.0, slope.abs() * delta * delta));
        } else {
            self.rows.extend_from_slice(table.at(i0));
            for k in i0 + 1..=i1 {
                let offset = grid[k] - grid[i0];
                self.rows
                    .extend(table.at(k).iter().map(|r| r.shifted(offset)));
            }
            for k in i0..i1 {
                let offset = 0.5 * (grid[k] + grid[k + 1]) - grid[i0];
                self.rows
                    .extend(table.mid_at(k).iter().map(|r| r.shifted(offset)));
            }
        }
        self.rows.push(Row::new(2.0 * delta, 1.0, -hi));
        self.rows.push(Row::new(-2.0 * delta, -1.0, lo));
        self.compile()
    }

    fn compile(&mut self) -> Lines<'_> {
        self.lines.compile(&self.rows);
        self.lines.lines()
    }

    /// The rows of a forward step over segment `i` from `ṡ² = x`, in `(w, u)` — `u` the mean
    /// of `s̈` on the segment, `w = slope Δ / 2` half its change across it (`Row { a, b, c }`
    /// reads `a w + b u + c ≤ 0`): point `i`'s rows at `s̈ = u − w`, point `i + 1`'s at
    /// `u + w` and `x + 2 Δ u`, the midpoint's at `u` and `x + Δ u − w Δ / 2` — the families'
    /// midpoint rows, and the continuous rows of both ends averaged (which hold the bilinear
    /// terms, `a(s) s̈(s)`, between grid points: without them a large slope where `a ≈ 0` would
    /// satisfy the ends and leave the rows in between); and `|slope| Δ² ≤ x + Δ u`, the mean of
    /// the end values of `ṡ²`, which keeps `ṡ²` above `x (1 − σ/Δ)(1 − σ/2Δ) +
    /// x_{i+1} (σ/Δ)(1 + σ/Δ) / 2` inside (positive, and at least linear from a rest point, so
    /// the segment takes a finite time).
    fn fill_forward(&mut self, between: &Between, i: usize, x: f64) -> Lines<'_> {
        let (table, grid) = (self.table, self.grid);
        let delta = grid[i + 1] - grid[i];
        let mid = |r: &Row| Row::new(-0.5 * delta * r.b, r.a + delta * r.b, r.b * x + r.c);
        self.rows.clear();
        self.rows.extend(
            table
                .at(i)
                .iter()
                .map(|r| Row::new(-r.a, r.a, r.b * x + r.c)),
        );
        self.rows.extend(
            table
                .at(i + 1)
                .iter()
                .map(|r| Row::new(r.a, r.a + 2.0 * delta * r.b, r.b * x + r.c)),
        );
        self.rows.extend(table.mid_at(i).iter().map(mid));
        self.rows.extend(between.half(i).iter().map(mid));
        self.rows.push(Row::new(2.0 * delta, -delta, -x));
        self.rows.push(Row::new(-2.0 * delta, -delta, -x));
        self.compile()
    }

    /// The rows of a backward step over segment `i` to `ṡ² = x_next` at its end, in `(w, v)`
    /// with `v = −u` (so that the largest `v` is the largest `ṡ²` at the start,
    /// `x_next + 2 Δ v`): the rows of [`Stage::fill_forward`] seen from the other end.
    fn fill_backward(&mut self, between: &Between, i: usize, x_next: f64) -> Lines<'_> {
        let (table, grid) = (self.table, self.grid);
        let delta = grid[i + 1] - grid[i];
        let mid = |r: &Row| Row::new(-0.5 * delta * r.b, delta * r.b - r.a, r.b * x_next + r.c);
        self.rows.clear();
        self.rows.extend(
            table
                .at(i)
                .iter()
                .map(|r| Row::new(-r.a, 2.0 * delta * r.b - r.a, r.b * x_next + r.c)),
        );
        self.rows.extend(
            table
                .at(i + 1)
                .iter()
                .map(|r| Row::new(r.a, -r.a, r.b * x_next + r.c)),
        );
        self.rows.extend(table.mid_at(i).iter().map(mid));
        self.rows.extend(between.half(i).iter().map(mid));
        self.rows.push(Row::new(2.0 * delta, -delta, -x_next));
        self.rows.push(Row::new(-2.0 * delta, -delta, -x_next));
        self.compile()
    }
}

/// Solves for the time-optimal profile from `ṡ(start)² = x_start` to `ṡ(end)² = x_end`.
///
/// Dynamic singularities: where a row's `a` changes sign and its `ṡ²` cap there binds the profile,
/// the time-optimal `s̈` grows without bound (like `|s − s*|^(k−1)`, `0 < k < 1`). There the
/// profile is solved again with `s̈` held constant on a window of half-width
/// [`crate::singularity::SINGULAR_WINDOW`] times the path length around the singular point, with
/// the rows of every grid point and midpoint inside the window held: `ṡ` stays continuous and `s̈`
/// bounded, at a small cost in duration.
pub fn solve(
    table: &RowTable,
    grid: &[f64],
    x_start: f64,
    x_end: f64,
    method: Method,
    scheme: Scheme,
    discontinuities: &[usize],
) -> Result<Profile, RetimeError> {
    let mut compiled = StageLines::new(table, grid);
    if !compiled.maybe_finite() {
        if let Some(e) = non_finite(table, grid) {
            return Err(e);
        }
    }
    let all: Vec<usize> = (0..grid.len()).collect();
    let between = (scheme == Scheme::LinearSdd).then(|| Between::new(table, discontinuities));
    let between = between.as_ref();
    let first = solve_on_nodes(
        table,
        &mut compiled,
        grid,
        &all,
        x_start,
        x_end,
        method,
        between,
        discontinuities,
    )?;
    let windows = crate::singularity::active_windows(
        table,
        &compiled,
        grid,
        &first.x,
        &first.u,
        discontinuities,
    );
    if windows.is_empty() {
        return Ok(first);
    }
    let nodes: Vec<usize> = all
        .into_iter()
        .filter(|&i| !windows.iter().any(|&(a, b)| a < i && i < b))
        .collect();
    let mut profile = solve_on_nodes(
        table,
        &mut compiled,
        grid,
        &nodes,
        x_start,
        x_end,
        method,
        between,
        discontinuities,
    )?;
    for &(a, b) in &windows {
        let at = grid
            .partition_point(|&g| g < 0.5 * (grid[a] + grid[b]))
            .clamp(a, b);
        profile
            .switch_points
            .retain(|p| p.index <= a || p.index >= b);
        profile.switch_points.push(SwitchPoint {
            index: at,
            s: grid[at],
            sd: profile.x[at].sqrt(),
            kind: SwitchKind::Singular,
        });
    }
    profile.switch_points.sort_by_key(|p| p.index);
    Ok(profile)
}

/// The first row of `table` with an entry that is not finite, as an error: on the grid first,
/// then at the segment middles.
fn non_finite(table: &RowTable, grid: &[f64]) -> Option<RetimeError> {
    let error = |s: f64, index: usize, constraint: &str| RetimeError::Infeasible {
        s,
        index,
        constraint: constraint.to_string(),
        detail: ": its row is not finite".into(),
    };
    if let Some((i, k)) = table.first_non_finite() {
        return Some(error(grid[i], i, table.label(k)));
    }
    let (i, k) = table.first_non_finite_mid()?;
    Some(error(0.5 * (grid[i] + grid[i + 1]), i, table.mid_label(k)))
}

/// The solver on a subset of the grid points (`nodes`, ascending, from 0 to N): between two
/// nodes more than one segment apart `s̈` is one constant. With `between` (the rows inside
/// segments), [`Scheme::LinearSdd`].
#[allow(clippy::too_many_arguments)]
fn solve_on_nodes(
    table: &RowTable,
    compiled: &mut StageLines,
    grid: &[f64],
    nodes: &[usize],
    x_start: f64,
    x_end: f64,
    method: Method,
    between: Option<&Between>,
    discontinuities: &[usize],
) -> Result<Profile, RetimeError> {
    let n = grid.len() - 1;
    let m = table.m;
    let widest = nodes.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(1);
    let rows = Vec::with_capacity((widest + 2) * m + widest * table.m_mid + 3);
    let mut stage = Stage {
        table,
        grid,
        compiled,
        rows,
        lines: LineBuffer::default(),
    };
    let infeasible = |i: usize, e: Infeasible, rows_per_stage: bool, detail: &str| {
        // A row violated at rest (ṡ = s̈ = 0) at this point or the next is the plainest cause.
        let at_rest = |p: usize| {
            table
                .at(p)
                .iter()
                .enumerate()
                .filter(|(_, r)| r.c > 0.0)
                .max_by(|a, b| a.1.c.total_cmp(&b.1.c))
        };
        // Stage rows: point i's, then m per following point of the stage, then the midpoints'.
        let span = nodes
            .iter()
            .position(|&j| j > i)
            .map_or(1, |p| nodes[p] - i);
        let constraint = match e.row {
            Some(k) if k < m => table.label(k).to_string(),
            Some(k) if rows_per_stage && k < (span + 1) * m => {
                format!("{} (at the next grid point)", table.label(k % m))
            }
            Some(k) if rows_per_stage && k < (span + 1) * m + span * table.m_mid => table
                .mid_label((k - (span + 1) * m) % table.m_mid.max(1))
                .to_string(),
            Some(_) | None if rows_per_stage => match (at_rest(i), at_rest((i + 1).min(n))) {
                (Some((k, _)), _) => format!("{} (even at rest)", table.label(k)),
                (None, Some((k, _))) => {
                    format!("{} (even at rest, at the next grid point)", table.label(k))
                }
                (None, None) => "reaching the rest of the path".to_string(),
            },
            Some(_) => "reaching the rest of the path".to_string(),
            None => "the boundary velocity".to_string(),
        };
        RetimeError::Infeasible {
            s: grid[i],
            index: i,
            constraint,
            detail: detail.to_string(),
        }
    };
    // Maximum velocity curve: each point's own LP. With constant s̈ most points take it from
    // the backward pass instead (a stage that holds at its point's own bound on ṡ² puts the
    // curve there); the others after it. Either way a failure is reported as the curve's
    // first: at the first point whose own rows fail, if one does.
    let point_mvc = |compiled: &StageLines, i: usize| {
        x_upper(&compiled.point(i), 0.0, f64::INFINITY).map_err(|e| infeasible(i, e, false, ""))
    };
    let curve_later = between.is_none();
    let first_failing = |compiled: &StageLines, e: RetimeError| {
        if curve_later {
            (0..n)
                .find_map(|i| point_mvc(compiled, i).err())
                .unwrap_or(e)
        } else {
            e
        }
    };
    let mut mvc = vec![f64::NAN; n + 1];
    if !curve_later {
        for (i, cap) in mvc[..n].iter_mut().enumerate() {
            *cap = point_mvc(stage.compiled, i)?;
        }
    }
    // The least ṡ² the end point allows (for the end velocity).
    let (least_end, mvc_end) = x_interval(&stage.compiled.point(n), 0.0, f64::INFINITY)
        .map_err(|e| first_failing(stage.compiled, infeasible(n, e, false, "")))?;
    mvc[n] = mvc_end;
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1e-12);
    let fits = |x: f64, lo: f64, hi: f64| (x >= lo || close(x, lo)) && (x <= hi || close(x, hi));
    if !fits(x_end, least_end, mvc[n]) {
        let why = format!(
            ": ṡ(end) = {} is outside [{}, {}]",
            x_end.sqrt(),
            least_end.sqrt(),
            mvc[n].sqrt()
        );
        return Err(first_failing(
            stage.compiled,
            infeasible(n, Infeasible { row: None }, false, &why),
        ));
    }
    // Backward pass: the largest (and, for reachability, the least) ṡ² from which the end can
    // still be reached.
    let mut hi = vec![0.0; n + 1];
    let mut lo = vec![0.0; n + 1];
    let mut slope = vec![0.0; n];
    // Per segment (linear s̈): whether its bound came from the sloped stage, a deceleration
    // onto hi at i + 1, rather than from the constant-s̈ one.
    let mut pinned = vec![false; n];
    // (α, β) of stage i's lines at hi[i] where its LP ended at its start: the forward step
    // from there needs no other.
    let mut at_hi = vec![None; n];
    hi[n] = x_end;
    lo[n] = x_end;
    for w in nodes.windows(2).rev() {
        let (i, next) = (w[0], w[1]);
        // The least ṡ² the next point must keep: its controllable set's for reachability; for
        // the curve method 0 inside the path and ṡ(end)² at the end.
        let floor = lo[next];
        if between.is_none() {
            // Constant s̈: the stage's controllable interval, nothing else. Where it holds at
            // the point's own bound on ṡ², so does the point: the curve is there. Where the
            // next point's did not, the curve is likely below that bound here too (rows with
            // a ≠ 0 set it): found first, it is where the stage's search starts.
            let own = stage.compiled.point_x(i).hi;
            let cap = if next < n && mvc[next].is_nan() {
                mvc[i] =
                    point_mvc(stage.compiled, i).map_err(|e| first_failing(stage.compiled, e))?;
                mvc[i]
            } else {
                f64::INFINITY
            };
            let lines = stage.fill(i, next, floor, hi[next], None);
            let start = lines.x.hi;
            match controllable(&lines, cap, method) {
                Ok(((bottom, top), at_top)) => {
                    ((lo[i], hi[i]), at_hi[i]) = ((bottom, top), at_top);
                    if at_top.is_some() && start == own && mvc[i].is_nan() {
                        mvc[i] = top;
                    }
                }
                Err(e) => return Err(first_failing(stage.compiled, infeasible(i, e, true, ""))),
            }
            continue;
        }
        let single = between.filter(|b| next == i + 1 && b.smooth[i]);
        // The sloped stage: the largest ṡ² at i from which s̈ (any slope) reaches hi at i + 1,
        // if it keeps within the rows between grid points (as the forward pass requires) and
        // below the curve's cap.
        let sloped = |stage: &mut Stage, between: &Between| {
            let delta = grid[next] - grid[i];
            let lines = stage.fill_backward(between, i, hi[next]);
            let top_v = (mvc[i] - hi[next]) / (2.0 * delta);
            let v = x_upper(&lines, -hi[next] / (2.0 * delta), top_v)
                .ok()
                .filter(|&v| v < top_v)?;
            let (u_lo, u_hi, _) = u_range(&lines, v);
            let k = 2.0 * nearest_zero(u_lo, u_hi) / delta;
            let top = hi[next] + 2.0 * delta * v;
            (!leaves_rows_inside(stage, between, i, top, -v, k)).then_some((top, k))
        };
        // Along a deceleration the sloped stage goes first, and while it succeeds the
        // constant one is solved only for the least ṡ² (reachability).
        let decelerating = next < n && pinned[next];
        let first = if decelerating {
            single.and_then(|b| sloped(&mut stage, b))
        } else {
            None
        };
        // Elsewhere the sloped stage is tried where the constant one reaches hi at i + 1 (a
        // deceleration starts), or fails.
        let mut reaches_next = true;
        let constant = (first.is_none() || method == Method::Reachability).then(|| {
            let lines = stage.fill(i, next, floor, hi[next], None);
            let bounds = controllable(&lines, mvc[i], method).map(|(bounds, _)| bounds);
            if let (Some(_), Ok((_, top))) = (single, bounds) {
                let (_, u_hi, _) = u_range(&lines, top);
                // Within round-off of the terms (hi at i + 1 may be 0, at a rest end).
                reaches_next = u_hi.is_finite()
                    && top + 2.0 * (grid[next] - grid[i]) * u_hi
                        >= hi[next] - 1e-9 * hi[next].max(top);
            }
            bounds
        });
        let sloped = match constant {
            _ if first.is_some() || decelerating => first,
            Some(Ok(_)) if !reaches_next => None,
            _ => single.and_then(|b| sloped(&mut stage, b)),
        };
        // Both are controllable, and so is everything between them (a stage is linear in ṡ²,
        // the mean s̈ and its slope together): the larger counts, and along a deceleration the
        // sloped one (both solvers alike).
        let along = first.is_some();
        (lo[i], hi[i]) = match (constant, sloped) {
            (Some(Ok((bottom, _))), Some((higher, k))) if along => {
                (slope[i], pinned[i]) = (k, true);
                (bottom, higher)
            }
            (Some(Ok((bottom, top))), Some((higher, k))) if higher > top => {
                (slope[i], pinned[i]) = (k, true);
                (bottom, higher)
            }
            (Some(Ok(bounds)), _) => bounds,
            (_, Some((higher, k))) if method == Method::Mvc => {
                (slope[i], pinned[i]) = (k, true);
                (0.0, higher)
            }
            (Some(Err(e)), _) => return Err(infeasible(i, e, true, "")),
            (None, _) => return Err(infeasible(i, Infeasible { row: None }, true, "")),
        };
    }
    for (i, cap) in mvc[..n]
        .iter_mut()
        .enumerate()
        .filter(|(_, cap)| cap.is_nan())
    {
        *cap = point_mvc(stage.compiled, i).map_err(|e| first_failing(stage.compiled, e))?;
    }
    if !fits(x_start, lo[0], hi[0]) {
        let why = format!(
            ": ṡ(start) = {} is outside the reachable [{}, {}]",
            x_start.sqrt(),
            lo[0].sqrt(),
            hi[0].sqrt()
        );
        return Err(infeasible(0, Infeasible { row: None }, false, &why));
    }
    // Forward pass: maximum acceleration within the backward bounds; on a single segment with
    // linear s̈ the slope is a variable of the step (`linear_step`).
    let mut x = vec![0.0; n + 1];
    let mut u = vec![0.0; n];
    x[0] = x_start.clamp(lo[0], hi[0]);
    for w in nodes.windows(2) {
        let (i, next) = (w[0], w[1]);
        let delta = grid[next] - grid[i];
        let floor = lo[next];
        let (ui, x_next) = if let Some(between) = between.filter(|b| next == i + 1 && b.smooth[i]) {
            let at = Segment {
                i,
                x: x[i],
                hi: hi[i],
                lo_next: lo[next],
                hi_next: hi[next],
                floor,
                slope: slope[i],
                pinned: pinned[i],
            };
            let (ui, k) =
                linear_step(&mut stage, between, &at).map_err(|e| infeasible(i, e, true, ""))?;
            slope[i] = k;
            (
                ui,
                (x[i] + 2.0 * delta * ui).clamp(lo[next], hi[next]).max(0.0),
            )
        } else {
            let known = at_hi[i].filter(|_| x[i] == hi[i]);
            step(
                &stage.fill(i, next, floor, hi[next], None),
                x[i],
                delta,
                lo[next],
                hi[next],
                known,
            )
            .map_err(|row| infeasible(i, Infeasible { row }, true, ""))?
        };
        x[next] = x_next;
        // Inside a window: ṡ² linear in s, one s̈.
        for k in i..next {
            u[k] = ui;
            if k > i {
                x[k] = x[i] + 2.0 * ui * (grid[k] - grid[i]);
                slope[k] = 0.0;
            }
        }
    }
    if let Some(i) = x.iter().position(|&v| v >= X_CAP * (1.0 - 1e-9)) {
        return Err(RetimeError::Unbounded {
            s: grid[i],
            index: i,
        });
    }
    let switch_points =
        classify_switch_points(table, stage.compiled, grid, &x, &mvc, discontinuities);
    Ok(Profile {
        grid: grid.to_vec(),
        x,
        u,
        slope,
        mvc,
        switch_points,
    })
}

/// The `ṡ²` interval at a stage's start from which its end is reached, below `cap`: the
/// least and the largest for reachability, `0` and the largest for the MVC method; and
/// `(α, β)` at the largest if the LP ended where it started.
#[inline(always)]
fn controllable(
    lines: &Lines,
    cap: f64,
    method: Method,
) -> Result<((f64, f64), Option<Extremes>), Infeasible> {
    if method == Method::Reachability {
        x_interval_noting(lines, 0.0, cap)
    } else {
        x_upper_noting(lines, 0.0, cap).map(|(top, at_top)| ((0.0, top), at_top))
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

/// The rows of every segment at its middle ([`RowTable::inside`]), and which segments are
/// clear of the jumps of the rows, for [`Scheme::LinearSdd`] (s̈ stays constant on the others).
struct Between {
    m: usize,
    half: Vec<Row>,
    smooth: Vec<bool>,
}

impl Between {
    fn new(table: &RowTable, breaks: &[usize]) -> Between {
        let segments = table.rows.len() / table.m.max(1) - 1;
        Between {
            m: table.m,
            half: table.inside(0.5, breaks),
            smooth: (0..segments)
                .map(|i| crate::rows::segment_is_smooth(i, breaks))
                .collect(),
        }
    }
    fn half(&self, i: usize) -> &[Row] {
        &self.half[i * self.m..(i + 1) * self.m]
    }
}

/// A segment of the forward pass with linear s̈: its index, `ṡ²` there and the backward
/// bound `hi` there, the backward bounds at its end (and the stage's floor there), and the
/// backward pass's slope on it and whether that came from the sloped stage.
struct Segment {
    i: usize,
    x: f64,
    hi: f64,
    lo_next: f64,
    hi_next: f64,
    floor: f64,
    slope: f64,
    pinned: bool,
}

/// One forward step with linear s̈: the largest mean s̈ over all slopes, and its slope (where
/// the largest mean leaves the slope free, the backward pass's if it fits, else the one
/// nearest zero).
fn linear_step(
    stage: &mut Stage,
    between: &Between,
    at: &Segment,
) -> Result<(f64, f64), Infeasible> {
    let (i, x) = (at.i, at.x);
    let grid = stage.grid;
    let delta = grid[i + 1] - grid[i];
    if at.pinned && x >= at.hi * (1.0 - 1e-12) {
        // On the backward pass's deceleration: it reaches hi at i + 1, the most there is.
        return Ok(((at.hi_next - x) / (2.0 * delta), at.slope));
    }
    let backward = 0.5 * at.slope * delta;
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
    let (u_lo, u_hi) = (
        (at.lo_next - x) / (2.0 * delta),
        (at.hi_next - x) / (2.0 * delta),
    );
    let lines = stage.fill_forward(between, i, x);
    let (ui, k) = match x_upper(&lines, u_lo, u_hi) {
        Ok(ui) => with_slope(&lines, ui),
        Err(e) => {
            // Newton on the nearly vertical midpoint rows can lose its bracket: again from a
            // feasible mean s̈, the backward pass's stage's (a sloped one, or the constant-s̈
            // one), which holds from any ṡ² up to hi.
            let lines = stage.fill(
                i,
                i + 1,
                at.floor,
                at.hi_next,
                at.pinned.then_some((at.slope, between)),
            );
            let (held, _) = step(&lines, x, delta, at.lo_next, at.hi_next, None).map_err(|_| e)?;
            let lines = stage.fill_forward(between, i, x);
            match x_upper(&lines, held, u_hi) {
                Ok(ui) => with_slope(&lines, ui),
                Err(_) => (held, if at.pinned { at.slope } else { 0.0 }),
            }
        }
    };
    // A jump of s̈ spread over the segment (a switch inside it) leaves the rows between grid
    // points by O(Δ) (the products a(s) s̈(s)): there s̈ is held constant.
    if k != 0.0 && leaves_rows_inside(stage, between, i, x, ui, k) {
        if let Ok((held, _)) = step(
            &stage.fill(i, i + 1, at.floor, at.hi_next, None),
            x,
            delta,
            at.lo_next,
            at.hi_next,
            None,
        ) {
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

/// One forward step from `ṡ² = x` over a window of length `delta` with one `s̈`, whose rows
/// (`rows`) include `lo ≤ x_next ≤ hi`: the largest `s̈` and the `ṡ²` it reaches, or the row
/// that makes the stage infeasible. `known`: the bounds on `s̈` at `x`, if an LP noted them.
fn step(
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

/// Points where the profile touches the maximum velocity curve that the rows with `a ≠ 0` set
/// (touching a pure `ṡ²` bound, such as a velocity limit, is not a switch point).
fn classify_switch_points(
    table: &RowTable,
    compiled: &StageLines,
    grid: &[f64],
    x: &[f64],
    mvc: &[f64],
    discontinuities: &[usize],
) -> Vec<SwitchPoint> {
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
        // A curve set by a bound on ṡ² alone (a velocity limit) is touched, not switched at.
        let direct = || {
            rows.iter().any(|r| {
                crate::feasible::bounds_x_only(r)
                    && r.b > 0.0
                    && (r.b * mvc[k] + r.c).abs() <= 1e-9 * r.c.abs().max(1e-12)
            })
        };
        let kind = if discontinuities
            .iter()
            .any(|&d| (start.saturating_sub(1)..=i + 1).contains(&d))
        {
            Some(SwitchKind::Discontinuous)
        } else if direct() {
            None
        } else {
            let b = u_bounds(&compiled.point(k), mvc[k]);
            let small = |r: Option<usize>| {
                r.is_some_and(|r| {
                    let row = &rows[r];
                    row.a.abs() <= 1e-3 * (row.b.abs() * mvc[k] + row.c.abs())
                })
            };
            Some(if small(b.lo_row) || small(b.hi_row) {
                SwitchKind::Singular
            } else {
                SwitchKind::Tangent
            })
        };
        if let Some(kind) = kind {
            out.push(SwitchPoint {
                index: k,
                s: grid[k],
                sd: x[k].sqrt(),
                kind,
            });
        }
        i += 1;
    }
    out
}
