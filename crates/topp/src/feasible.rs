//! Feasible sets of a row set `a u + b x + c ≤ 0` in `(u, x) = (s̈, ṡ²)`: the interval of `u` at
//! a fixed `x`, and the interval of `x` for which some `u` exists (a two-variable LP solved
//! exactly by Newton's method on a convex piecewise-linear function). The LPs take the rows
//! compiled once ([`Lines`]): each row with `a ≠ 0` solved for `u`, the others folded into
//! bounds on `x`.

/// One canonical row `a u + b x + c ≤ 0`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Row {
    pub a: f64,
    pub b: f64,
    pub c: f64,
}

impl Row {
    pub fn new(a: f64, b: f64, c: f64) -> Row {
        Row { a, b, c }
    }

    /// The row for the next grid point, seen from segment `(u, x)` with `x' = x + 2 Δ u`.
    #[inline]
    pub fn shifted(&self, delta: f64) -> Row {
        Row {
            a: self.a + 2.0 * delta * self.b,
            b: self.b,
            c: self.c,
        }
    }

    #[inline]
    pub fn value(&self, u: f64, x: f64) -> f64 {
        self.a * u + self.b * x + self.c
    }
}

/// True if the row bounds `x` alone: `a = 0`, or `a` negligible against `b` and `c`
/// (`|a| ≤ 1e-12 (|b| + |c|)`, where the term `a u` is below round-off for any sensible `u`;
/// a joint whose `q_s` crosses zero at a grid point gives such rows).
#[inline]
pub fn bounds_x_only(r: &Row) -> bool {
    x_only_magnitude(r).0
}

/// [`bounds_x_only`], and `|a| + |b| + |c|` from the same absolute values (finite if the row
/// is, unless it overflows).
#[inline(always)]
pub(crate) fn x_only_magnitude(r: &Row) -> (bool, f64) {
    let (a, bc) = (r.a.abs(), r.b.abs() + r.c.abs());
    (a <= 1e-12 * bc, a + bc)
}

/// Upper bound on `ṡ²` where no constraint gives one (`ṡ` up to 10⁶ per unit of `s`).
pub const X_CAP: f64 = 1e12;

/// A row with `a ≠ 0` solved for `u`: `u = slope x + intercept`, from row `row` of its set.
#[derive(Clone, Copy, Debug, Default)]
pub struct Line {
    pub slope: f64,
    pub intercept: f64,
    pub row: u32,
}

impl Line {
    /// Row `r` (number `row` of its set, `a ≠ 0`) solved for `u`.
    #[inline]
    pub fn of(r: &Row, row: usize) -> Line {
        let inverse = -1.0 / r.a;
        Line {
            slope: r.b * inverse,
            intercept: r.c * inverse,
            row: row as u32,
        }
    }

    #[inline]
    fn at(&self, x: f64) -> f64 {
        self.slope * x + self.intercept
    }
}

/// Marks "no row" in [`XBounds`].
const NO_ROW: u32 = u32::MAX;

/// The rows of a set that bound `x` alone ([`bounds_x_only`]), folded into the interval
/// `lo ≤ x ≤ hi`, with the rows that set its ends and the first row that no `x` satisfies
/// (`a = b = 0 < c`).
#[derive(Clone, Copy, Debug)]
pub struct XBounds {
    pub lo: f64,
    pub hi: f64,
    lo_row: u32,
    hi_row: u32,
    fails: u32,
}

impl Default for XBounds {
    fn default() -> XBounds {
        XBounds::ALL
    }
}

fn row_of(k: u32) -> Option<usize> {
    (k != NO_ROW).then_some(k as usize)
}

impl XBounds {
    /// No bound.
    pub const ALL: XBounds = XBounds {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
        lo_row: NO_ROW,
        hi_row: NO_ROW,
        fails: NO_ROW,
    };

    /// Adds the `x`-only row `r`, number `row` of its set.
    #[inline]
    pub fn add(&mut self, r: &Row, row: usize) {
        if r.b > 0.0 {
            let bound = -r.c / r.b;
            if bound < self.hi {
                (self.hi, self.hi_row) = (bound, row as u32);
            }
        } else if r.b < 0.0 {
            let bound = -r.c / r.b;
            if bound > self.lo {
                (self.lo, self.lo_row) = (bound, row as u32);
            }
        } else if r.c > 1e-12 * r.c.abs().max(1.0) && self.fails == NO_ROW {
            self.fails = row as u32;
        }
    }

    /// Both sets of bounds at once.
    #[inline]
    pub fn and(self, other: &XBounds) -> XBounds {
        let mut out = self;
        if other.hi < out.hi {
            (out.hi, out.hi_row) = (other.hi, other.hi_row);
        }
        if other.lo > out.lo {
            (out.lo, out.lo_row) = (other.lo, other.lo_row);
        }
        if out.fails == NO_ROW {
            out.fails = other.fails;
        }
        out
    }

    pub fn lo_row(&self) -> Option<usize> {
        row_of(self.lo_row)
    }

    pub fn hi_row(&self) -> Option<usize> {
        row_of(self.hi_row)
    }

    /// The first row that no `x` satisfies.
    pub fn fails(&self) -> Option<usize> {
        row_of(self.fails)
    }

    /// The same bounds with their rows numbered from `first` on.
    pub fn numbered_from(&self, first: usize) -> XBounds {
        let shift = |k: u32| {
            if k == NO_ROW {
                NO_ROW
            } else {
                k + first as u32
            }
        };
        XBounds {
            lo_row: shift(self.lo_row),
            hi_row: shift(self.hi_row),
            fails: shift(self.fails),
            ..*self
        }
    }

    /// No bound, but the first of `sets`' rows that nothing satisfies.
    pub fn failing(sets: &[&XBounds]) -> XBounds {
        XBounds {
            fails: sets
                .iter()
                .map(|b| b.fails)
                .find(|&k| k != NO_ROW)
                .unwrap_or(NO_ROW),
            ..XBounds::ALL
        }
    }
}

/// A row set compiled for the LPs: the lower bounds on `u` (rows with `a < 0`: `u ≥ line`),
/// the upper ones (`a > 0`: `u ≤ line`), and the `x`-only rows.
/// No division is left for the LPs to do.
#[derive(Clone, Copy, Debug)]
pub struct Lines<'a> {
    pub lower: &'a [Line],
    pub upper: &'a [Line],
    pub x: XBounds,
}

/// Compiled lines of one row set, owned (see [`Lines`]).
#[derive(Clone, Debug, Default)]
pub struct LineBuffer {
    pub lower: Vec<Line>,
    pub upper: Vec<Line>,
    pub x: XBounds,
}

impl LineBuffer {
    /// `rows` compiled, numbered from 0 in their order.
    pub fn of(rows: &[Row]) -> LineBuffer {
        let mut out = LineBuffer::default();
        out.compile(rows);
        out
    }

    /// Replaces the content with `rows` compiled.
    pub fn compile(&mut self, rows: &[Row]) {
        self.lower.clear();
        self.upper.clear();
        self.x = XBounds::ALL;
        let (lower, upper) = (&mut self.lower, &mut self.upper);
        for (k, r) in rows.iter().enumerate() {
            file(r, k, &mut self.x, |is_lower, line| {
                if is_lower {
                    lower.push(line)
                } else {
                    upper.push(line)
                }
            });
        }
    }

    /// The lines, as the LPs take them.
    pub fn lines(&self) -> Lines<'_> {
        Lines {
            lower: &self.lower,
            upper: &self.upper,
            x: self.x,
        }
    }
}

/// Files row `r` (number `row`) into the `x` bounds if it bounds `x` alone, else hands it to
/// `put` as a line, lower (`a < 0`, `true`) or upper.
#[inline(always)]
pub(crate) fn file(r: &Row, row: usize, x: &mut XBounds, put: impl FnOnce(bool, Line)) {
    if bounds_x_only(r) {
        x.add(r, row);
    } else {
        put(r.a < 0.0, Line::of(r, row));
    }
}

/// The `u` interval allowed by `rows` at a fixed `x`, with the rows that bound it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UBounds {
    pub lo: f64,
    pub hi: f64,
    pub lo_row: Option<usize>,
    pub hi_row: Option<usize>,
    /// The `x`-only row that `x` violates, and by how much (in `ṡ²`).
    pub x_violation: Option<(usize, f64)>,
}

impl UBounds {
    pub fn is_empty(&self) -> bool {
        self.x_violation.is_some() || self.lo > self.hi
    }
}

/// Bounds on `u` at `x`, with the rows that set them (the first lines to reach them).
pub fn u_bounds(lines: &Lines, x: f64) -> UBounds {
    let (lo, hi) = extremes(lines, x);
    UBounds {
        lo,
        hi,
        lo_row: first_at(lines.lower, x, lo).and_then(|line| row_of(line.row)),
        hi_row: first_at(lines.upper, x, hi).and_then(|line| row_of(line.row)),
        x_violation: x_violation(&lines.x, x),
    }
}

/// The bounds on `u` at `x` and the `x`-only row that `x` violates: [`u_bounds`] without the
/// rows that set the bounds (which take another pass).
#[inline]
pub fn u_range(lines: &Lines, x: f64) -> (f64, f64, Option<(usize, f64)>) {
    u_range_with(lines, x, extremes(lines, x))
}

/// [`u_range`] where the bounds on `u` at `x` are known (the `(α, β)` an LP noted there).
#[inline]
pub fn u_range_with(lines: &Lines, x: f64, (lo, hi): Extremes) -> (f64, f64, Option<(usize, f64)>) {
    (lo, hi, x_violation(&lines.x, x))
}

/// The `x`-only row that `x` violates beyond round-off (relative 1e-12 of the terms), and by
/// how much (in `ṡ²`).
#[inline]
fn x_violation(b: &XBounds, x: f64) -> Option<(usize, f64)> {
    if let Some(k) = b.fails() {
        Some((k, f64::INFINITY))
    } else if x - b.hi > 1e-12 * (x.abs() + b.hi.abs()) {
        b.hi_row().map(|k| (k, x - b.hi))
    } else if b.lo - x > 1e-12 * (x.abs() + b.lo.abs()) {
        b.lo_row().map(|k| (k, b.lo - x))
    } else {
        None
    }
}

/// Outcome of [`x_interval`] when no `x` is feasible: the row that fails.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Infeasible {
    pub row: Option<usize>,
}

/// `h(x) = α(x) − β(x)` at one `x`: the lower bound α (max of the lines of rows with `a < 0`)
/// minus the upper bound β (min of the lines of rows with `a > 0`), convex and piecewise
/// linear; with the active lines on each side of `x`.
struct Gap {
    h: f64,
    scale: f64,
    /// Active (α, β) lines that hold just left of `x`, and just right of it.
    left: Option<(Line, Line)>,
    right: Option<(Line, Line)>,
    lo_row: Option<usize>,
    hi_row: Option<usize>,
}

/// `(α, β)` at some `x`: the largest lower line there and the smallest upper one ([`extremes`]).
pub type Extremes = (f64, f64);

/// The larger of two values, `b` if they do not compare (a NaN line never wins).
#[inline(always)]
fn max(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// The smaller of two values, `b` if they do not compare.
#[inline(always)]
fn min(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// The largest lower line and the smallest upper one at `x` (α and β, infinite where a side
/// has none), in four independent running extremes (the lines' order does not change them;
/// one running extreme would make every line wait for the one before).
#[inline]
pub fn extremes(lines: &Lines, x: f64) -> Extremes {
    (
        extreme(lines.lower, x, f64::NEG_INFINITY, max),
        extreme(lines.upper, x, f64::INFINITY, min),
    )
}

/// The slope `dβ/dx` just left of `x` of the largest `u`, β, at `x`: the largest slope among
/// the upper lines within round-off of β there (−∞ without upper lines).
pub fn upper_slope_left(lines: &Lines, x: f64) -> f64 {
    let beta = extreme(lines.upper, x, f64::INFINITY, min);
    let tie = 1e-13 * (1.0 + beta.abs());
    lines
        .upper
        .iter()
        .filter(|l| l.at(x) <= beta + tie)
        .map(|l| l.slope)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The extreme (`pick` of two) of `set`'s lines at `x`, `none` if there are none, in four
/// independent chains.
#[inline(always)]
fn extreme(set: &[Line], x: f64, none: f64, pick: impl Fn(f64, f64) -> f64) -> f64 {
    let mut chains = [none; 4];
    let mut fours = set.chunks_exact(4);
    for four in &mut fours {
        for (chain, line) in chains.iter_mut().zip(four) {
            *chain = pick(line.at(x), *chain);
        }
    }
    for (chain, line) in chains.iter_mut().zip(fours.remainder()) {
        *chain = pick(line.at(x), *chain);
    }
    pick(pick(chains[0], chains[1]), pick(chains[2], chains[3]))
}

/// The first of `set`'s lines whose value at `x` is `value`: the first to reach an extreme of
/// [`extremes`] (none for an infinite one).
fn first_at(set: &[Line], x: f64, value: f64) -> Option<&Line> {
    if !value.is_finite() {
        return None;
    }
    set.iter().find(|line| line.at(x) == value)
}

/// The round-off scale of the gap `α − β` from the values alone (without the active lines'
/// terms, which [`gap`] adds: a gap closed on this scale is closed on that one).
#[inline]
fn value_scale(alpha: f64, beta: f64) -> f64 {
    1.0 + alpha.abs().min(1e300) + beta.abs().min(1e300)
}

fn gap(lines: &Lines, x: f64) -> Gap {
    gap_from(lines, x, extremes(lines, x))
}

/// [`gap`] from the extremes `(α, β)` at `x`.
fn gap_from(lines: &Lines, x: f64, (alpha, beta): Extremes) -> Gap {
    let (a_line, b_line) = (
        first_at(lines.lower, x, alpha),
        first_at(lines.upper, x, beta),
    );
    // Round-off scales with the terms of the active lines, not only their values (a steep
    // line's value at x cancels a large slope · x against a large intercept).
    let terms = match (a_line, b_line) {
        (Some(a), Some(b)) => a.intercept.abs() + b.intercept.abs(),
        _ => 0.0,
    };
    let mut gap = Gap {
        h: alpha - beta,
        scale: value_scale(alpha, beta) + terms.min(1e300),
        left: None,
        right: None,
        lo_row: a_line.and_then(|line| row_of(line.row)),
        hi_row: b_line.and_then(|line| row_of(line.row)),
    };
    if a_line.is_some() && b_line.is_some() && gap.h > 1e-12 * gap.scale {
        let ((al, ar), (bl, br)) = active_lines(lines, x, alpha, beta);
        (gap.left, gap.right) = (Some((al, bl)), Some((ar, br)));
        (gap.lo_row, gap.hi_row) = (row_of(al.row), row_of(bl.row));
    }
    gap
}

/// The lines within round-off of `alpha` (lower) and of `beta` (upper) at `x` that hold just
/// left of `x` and just right of it: `((α left, α right), (β left, β right))`.
fn active_lines(lines: &Lines, x: f64, alpha: f64, beta: f64) -> ((Line, Line), (Line, Line)) {
    let none = Line {
        slope: 0.0,
        intercept: 0.0,
        row: NO_ROW,
    };
    let (mut al, mut ar, mut bl, mut br) = (none, none, none, none);
    let tie = |u: f64| 1e-13 * (1.0 + u.abs());
    // α is a max of lines: left of x the smallest active slope holds, right the largest.
    for line in lines.lower.iter().filter(|l| l.at(x) >= alpha - tie(alpha)) {
        if al.row == NO_ROW || line.slope < al.slope {
            al = *line;
        }
        if ar.row == NO_ROW || line.slope > ar.slope {
            ar = *line;
        }
    }
    // β is a min of lines: left of x the largest active slope holds, right the smallest.
    for line in lines.upper.iter().filter(|l| l.at(x) <= beta + tie(beta)) {
        if bl.row == NO_ROW || line.slope > bl.slope {
            bl = *line;
        }
        if br.row == NO_ROW || line.slope < br.slope {
            br = *line;
        }
    }
    ((al, ar), (bl, br))
}

/// The `x` where the lines of `alpha` and `beta` meet, from their coefficients (no
/// cancellation against a far starting point).
fn meet(alpha: Line, beta: Line) -> f64 {
    (beta.intercept - alpha.intercept) / (alpha.slope - beta.slope)
}

/// The interval `[x_lo, x_hi]` within `[x_min, x_max]` of the `x` for which some `u`
/// satisfies every row. Rows with `a = 0` bound `x` directly; the others through
/// `α(x) ≤ β(x)`. Exact up to round-off: Newton's method on the convex gap `α − β` moves from
/// line intersection to line intersection and stops after finitely many steps.
pub fn x_interval(lines: &Lines, x_min: f64, x_max: f64) -> Result<(f64, f64), Infeasible> {
    x_interval_noting(lines, x_min, x_max).map(|(interval, _)| interval)
}

/// The largest feasible `x` within `[x_min, x_max]` (the upper end of [`x_interval`], at about
/// half its cost).
pub fn x_upper(lines: &Lines, x_min: f64, x_max: f64) -> Result<f64, Infeasible> {
    x_upper_noting(lines, x_min, x_max).map(|(top, _)| top)
}

/// [`x_upper`], and `(α, β)` at the top if the search ended where it started (most do), for
/// a later LP at the same `x`.
#[inline(always)]
pub fn x_upper_noting(
    lines: &Lines,
    x_min: f64,
    x_max: f64,
) -> Result<(f64, Option<Extremes>), Infeasible> {
    x_bounds_and_top(lines, x_min, x_max).map(|(_, top, at_top)| (top, at_top))
}

/// [`x_interval`], with the top's `(α, β)` as in [`x_upper_noting`].
#[inline(always)]
pub fn x_interval_noting(
    lines: &Lines,
    x_min: f64,
    x_max: f64,
) -> Result<((f64, f64), Option<Extremes>), Infeasible> {
    let (lo, top, at_top) = x_bounds_and_top(lines, x_min, x_max)?;
    let bottom = newton(lines, lo, top, false, extremes(lines, lo))?.0;
    Ok(((bottom, top), at_top))
}

/// The direct bounds' lower end, the largest feasible `x`, and `(α, β)` there if the search
/// ended at its start.
#[inline(always)]
fn x_bounds_and_top(
    lines: &Lines,
    x_min: f64,
    x_max: f64,
) -> Result<(f64, f64, Option<Extremes>), Infeasible> {
    let (lo, hi) = direct_bounds(&lines.x, x_min, x_max)?;
    let (top, at_top) = newton(lines, hi, lo, true, extremes(lines, hi))?;
    Ok((lo, top, at_top))
}

/// `[x_min, x_max]` (and `x ≤` [`X_CAP`]) within the bounds on `x` alone.
fn direct_bounds(b: &XBounds, x_min: f64, x_max: f64) -> Result<(f64, f64), Infeasible> {
    if let Some(k) = b.fails() {
        return Err(Infeasible { row: Some(k) });
    }
    let (mut lo, mut hi) = (x_min, x_max.min(X_CAP));
    let (mut lo_row, mut hi_row) = (None, None);
    if b.hi < hi {
        (hi, hi_row) = (b.hi, b.hi_row());
    }
    if b.lo > lo {
        (lo, lo_row) = (b.lo, b.lo_row());
    }
    if lo > hi {
        // Allow round-off between two bounds that meet (a fixed ṡ window).
        if lo - hi <= 1e-12 * lo.abs().max(1.0) {
            hi = lo;
        } else {
            return Err(Infeasible {
                row: hi_row.or(lo_row),
            });
        }
    }
    Ok((lo, hi))
}

/// The boundary between a feasible `inside` and an infeasible `outside` (either order on the
/// line), to the last bit.
fn bisect(lines: &Lines, mut inside: f64, mut outside: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (inside + outside);
        if mid == inside || mid == outside {
            break;
        }
        let g = gap(lines, mid);
        if g.h <= 1e-12 * g.scale {
            inside = mid;
        } else {
            outside = mid;
        }
    }
    inside
}

/// From `start`, moves towards `limit` (left if `leftwards`) until the gap closes; `(α, β)`
/// are the extremes at `start`, returned with the result if it is `start`.
#[inline(always)]
fn newton(
    lines: &Lines,
    start: f64,
    limit: f64,
    leftwards: bool,
    (alpha, beta): Extremes,
) -> Result<(f64, Option<Extremes>), Infeasible> {
    // Most solves end where they start: decided on the extremes alone when the gap is closed
    // even without the active lines' terms in its round-off scale (see `gap`).
    if alpha - beta <= 1e-12 * value_scale(alpha, beta) {
        return Ok((start, Some((alpha, beta))));
    }
    walk(lines, start, limit, leftwards, (alpha, beta)).map(|x| (x, None))
}

/// [`newton`] from a `start` where the gap is open (`(α, β)` there).
#[inline(never)]
fn walk(
    lines: &Lines,
    start: f64,
    limit: f64,
    leftwards: bool,
    at_start: Extremes,
) -> Result<f64, Infeasible> {
    let mut x = start;
    let mut previous = start;
    for k in 0..200 {
        let at_x = if k == 0 { at_start } else { extremes(lines, x) };
        // Closed on the scale of the values alone, and not by much: closed and not overshot
        // on the larger scale of `gap` too, which is not needed then.
        let (h, scale) = (at_x.0 - at_x.1, value_scale(at_x.0, at_x.1));
        if k > 0 && h <= 1e-12 * scale && h >= -1e-9 * scale {
            return Ok(x);
        }
        let g = gap_from(lines, x, at_x);
        if g.h <= 1e-12 * g.scale {
            // In exact arithmetic a step lands on the boundary or outside; landing well inside
            // means round-off overshot it (near-vertical lines): bisect back to it.
            if x != previous && g.h < -1e-9 * g.scale {
                return Ok(bisect(lines, x, previous));
            }
            return Ok(x);
        }
        previous = x;
        let side = if leftwards { g.left } else { g.right };
        let next = side.map(|(a, b)| meet(a, b));
        let ok = next.is_some_and(|n| n.is_finite() && if leftwards { n < x } else { n > x });
        match next {
            Some(n) if ok && (if leftwards { n >= limit } else { n <= limit }) => x = n,
            _ => {
                // Newton left the bracket (round-off on near-vertical lines). If the limit is
                // feasible the boundary lies between it and x: bisect on the exact test.
                let at_limit = gap(lines, limit);
                if at_limit.h > 1e-12 * at_limit.scale {
                    return Err(Infeasible {
                        row: g.hi_row.or(g.lo_row),
                    });
                }
                return Ok(bisect(lines, limit, x));
            }
        }
    }
    let g = gap(lines, x);
    if g.h <= 1e-9 * g.scale {
        Ok(x)
    } else {
        Err(Infeasible {
            row: g.hi_row.or(g.lo_row),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn of(rows: &[Row]) -> LineBuffer {
        LineBuffer::of(rows)
    }

    #[test]
    fn double_integrator_rows() {
        // |u| ≤ 1, x ≤ 4, plus a row coupling them: u + 0.5 x ≤ 1.5.
        let rows = [
            Row::new(1.0, 0.0, -1.0),
            Row::new(-1.0, 0.0, -1.0),
            Row::new(0.0, 1.0, -4.0),
            Row::new(1.0, 0.5, -1.5),
        ];
        // The coupling row gives u ≤ 1.5 − 0.5 x; with u ≥ −1: x ≤ 5, capped by 4.
        assert_eq!(
            x_interval(&of(&rows).lines(), 0.0, f64::INFINITY).unwrap(),
            (0.0, 4.0)
        );
        let b = u_bounds(&of(&rows).lines(), 3.0);
        assert_eq!((b.lo, b.hi), (-1.0, 0.0));
        let rows = [Row::new(1.0, 1.0, -2.0), Row::new(-1.0, 1.0, -2.0)];
        // u ≤ 2 − x and u ≥ x − 2: feasible while x ≤ 2.
        let (lo, hi) = x_interval(&of(&rows).lines(), 0.0, f64::INFINITY).unwrap();
        assert_eq!(lo, 0.0);
        assert!((hi - 2.0).abs() < 1e-15);
    }

    #[test]
    fn lower_bound_and_infeasible() {
        // u ≥ 3 − x (a < 0) and u ≤ x − 1 (a > 0): need 3 − x ≤ x − 1, x ≥ 2.
        let rows = [Row::new(-1.0, -1.0, 3.0), Row::new(1.0, -1.0, 1.0)];
        let (lo, hi) = x_interval(&of(&rows).lines(), 0.0, 10.0).unwrap();
        assert!((lo - 2.0).abs() < 1e-14 && hi == 10.0);
        assert!(x_interval(&of(&rows).lines(), 0.0, 1.5).is_err());
        // c > 0 with a = b = 0.
        assert_eq!(
            x_interval(&of(&[Row::new(0.0, 0.0, 1.0)]).lines(), 0.0, 1.0),
            Err(Infeasible { row: Some(0) })
        );
    }

    #[test]
    fn near_vertical_rows_do_not_derail_newton() {
        // A joint whose q_s nearly vanishes (a = ±1.7e-4): its rows confine u to a band of
        // slope 6e5 in x; with other joints bounding u, x ≤ 15 / 103.83. Once returned 0.
        let rows = [
            Row::new(0.0, 17.859650799591083, -4.730624999999999),
            Row::new(4.22606800697659, 61.94892023000704, -7.5),
            Row::new(-4.22606800697659, -61.94892023000704, -7.5),
            Row::new(0.0001707978085363493, -103.8292999729522, -15.0),
            Row::new(-0.0001707978085363493, 103.8292999729522, -15.0),
            Row::new(-3.640221024286428, 14.132805608536438, -20.0),
            Row::new(3.640221024286428, -14.132805608536438, -20.0),
        ];
        let (_, hi) = x_interval(&of(&rows).lines(), 0.0, f64::INFINITY).unwrap();
        assert!((hi - 0.14446732683446542).abs() < 1e-12, "{hi}");
        let at = u_bounds(&of(&rows).lines(), hi);
        assert!(!at.is_empty() || (at.lo - at.hi).abs() < 1e-6);
        assert!(u_bounds(&of(&rows).lines(), hi * (1.0 + 1e-9)).is_empty());
    }

    #[test]
    fn steep_lines_are_judged_by_their_terms() {
        // A linear-s̈ backward step: the midpoint rows (4, 5) are nearly vertical lines in
        // (slope, s̈), whose value at the answer cancels a slope · x of about 4350 against the
        // intercept, off by 1.2e-12. The gap's round-off allowance once ignored those terms and
        // Newton stalled there (infeasible at the limit, so reported infeasible).
        let rows = [
            Row::new(1.9169999999999998, 1.9149999999999991, -2.174667061930535),
            Row::new(
                -1.9169999999999998,
                -1.9149999999999991,
                -1.8253329380694654,
            ),
            Row::new(-1.9180000000000001, 1.9180000000000001, -2.174667061930535),
            Row::new(1.9180000000000001, -1.9180000000000001, -1.8253329380694654),
            Row::new(0.000500000000000167, 1.9164999999999999, -2.174667061930535),
            Row::new(
                -0.000500000000000167,
                -1.9164999999999999,
                -1.8253329380694654,
            ),
            Row::new(
                0.001000000000000334,
                -0.000500000000000167,
                -0.0873335309652673,
            ),
            Row::new(
                -0.001000000000000334,
                -0.000500000000000167,
                -0.0873335309652673,
            ),
        ];
        // The answer, from the lines of rows 2 and 4: v − 1.13383 = −3833 v + 4349.33.
        let top = x_upper(&of(&rows).lines(), -87.33353096523814, 1e15).unwrap();
        assert!((top - 1.1347073406412336).abs() < 1e-12, "{top}");
    }

    #[test]
    fn many_pieces_converge_on_the_exact_breakpoint() {
        // u ≤ 1 − k x / 10 for k = 1..10 and u ≥ −1: x ≤ 20 / k for every k → x ≤ 2.
        let mut rows: Vec<Row> = (1..=10)
            .map(|k| Row::new(1.0, k as f64 / 10.0, -1.0))
            .collect();
        rows.push(Row::new(-1.0, 0.0, -1.0));
        let (_, hi) = x_interval(&of(&rows).lines(), 0.0, f64::INFINITY).unwrap();
        assert!((hi - 2.0).abs() < 1e-14, "{hi}");
    }
}
