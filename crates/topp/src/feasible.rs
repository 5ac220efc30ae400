//! Feasible sets of a row set `a u + b x + c ≤ 0` in `(u, x) = (s̈, ṡ²)`: the interval of `u` at
//! a fixed `x`, and the interval of `x` for which some `u` exists (a two-variable LP solved
//! exactly by Newton's method on a convex piecewise-linear function).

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
        Row { a: self.a + 2.0 * delta * self.b, b: self.b, c: self.c }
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
    r.a.abs() <= 1e-12 * (r.b.abs() + r.c.abs())
}

/// Upper bound on `ṡ²` where no constraint gives one (`ṡ` up to 10⁶ per unit of `s`).
pub const X_CAP: f64 = 1e12;

/// The `u` interval allowed by `rows` at a fixed `x`, with the rows that bound it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UBounds {
    pub lo: f64,
    pub hi: f64,
    pub lo_row: Option<usize>,
    pub hi_row: Option<usize>,
    /// The row with `a = 0` that `x` violates the most, and by how much.
    pub x_violation: Option<(usize, f64)>,
}

impl UBounds {
    pub fn is_empty(&self) -> bool {
        self.x_violation.is_some() || self.lo > self.hi
    }
}

/// Bounds on `u` at `x`.
#[inline]
pub fn u_bounds(rows: &[Row], x: f64) -> UBounds {
    let mut out = UBounds { lo: f64::NEG_INFINITY, hi: f64::INFINITY, lo_row: None, hi_row: None, x_violation: None };
    for (k, r) in rows.iter().enumerate() {
        let rest = r.b * x + r.c;
        if bounds_x_only(r) {
            if rest > tolerance(r, x) && out.x_violation.is_none_or(|(_, v)| rest > v) {
                out.x_violation = Some((k, rest));
            }
        } else if r.a > 0.0 {
            let u = -rest / r.a;
            if u < out.hi {
                out.hi = u;
                out.hi_row = Some(k);
            }
        } else {
            let u = -rest / r.a;
            if u > out.lo {
                out.lo = u;
                out.lo_row = Some(k);
            }
        }
    }
    out
}

/// Round-off allowance of a row at `x` (relative 1e-12 of its terms).
#[inline]
fn tolerance(r: &Row, x: f64) -> f64 {
    1e-12 * (r.b.abs() * x.abs() + r.c.abs())
}

/// Outcome of [`x_interval`] when no `x` is feasible: the row that fails.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Infeasible {
    pub row: Option<usize>,
}

/// A line `u = slope x + intercept`: one row solved for `u`.
#[derive(Clone, Copy, Debug)]
struct Line {
    slope: f64,
    intercept: f64,
    row: usize,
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

fn gap(rows: &[Row], x: f64) -> Gap {
    let (mut alpha, mut beta) = (f64::NEG_INFINITY, f64::INFINITY);
    let none = Line { slope: 0.0, intercept: 0.0, row: usize::MAX };
    let (mut al, mut ar, mut bl, mut br) = (none, none, none, none);
    for (k, r) in rows.iter().enumerate() {
        if bounds_x_only(r) {
            continue;
        }
        let line = Line { slope: -r.b / r.a, intercept: -r.c / r.a, row: k };
        let u = line.slope * x + line.intercept;
        let tie = 1e-13 * (1.0 + u.abs());
        if r.a < 0.0 {
            // α is a max of lines: left of x the smallest active slope holds, right the largest.
            if u > alpha + tie {
                alpha = u;
                (al, ar) = (line, line);
            } else if u >= alpha - tie {
                if line.slope < al.slope {
                    al = line;
                }
                if line.slope > ar.slope {
                    ar = line;
                }
            }
        } else if u < beta - tie {
            beta = u;
            (bl, br) = (line, line);
        } else if u <= beta + tie {
            // β is a min of lines: left of x the largest active slope holds, right the smallest.
            if line.slope > bl.slope {
                bl = line;
            }
            if line.slope < br.slope {
                br = line;
            }
        }
    }
    let both = alpha.is_finite() && beta.is_finite();
    // Round-off scales with the terms of the active lines, not only their values (a steep
    // line's value at x cancels a large slope · x against a large intercept).
    let terms = if both { al.intercept.abs() + bl.intercept.abs() } else { 0.0 };
    Gap {
        h: alpha - beta,
        scale: 1.0 + alpha.abs().min(1e300) + beta.abs().min(1e300) + terms.min(1e300),
        left: both.then_some((al, bl)),
        right: both.then_some((ar, br)),
        lo_row: alpha.is_finite().then_some(al.row),
        hi_row: beta.is_finite().then_some(bl.row),
    }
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
pub fn x_interval(rows: &[Row], x_min: f64, x_max: f64) -> Result<(f64, f64), Infeasible> {
    let (lo, top) = x_bounds_and_top(rows, x_min, x_max)?;
    let bottom = newton(rows, lo, top, false)?;
    Ok((bottom, top))
}

/// The largest feasible `x` within `[x_min, x_max]` (the upper end of [`x_interval`], at about
/// half its cost).
pub fn x_upper(rows: &[Row], x_min: f64, x_max: f64) -> Result<f64, Infeasible> {
    x_bounds_and_top(rows, x_min, x_max).map(|(_, top)| top)
}

/// The direct bounds' lower end, and the largest feasible `x`.
fn x_bounds_and_top(rows: &[Row], x_min: f64, x_max: f64) -> Result<(f64, f64), Infeasible> {
    let (mut lo, mut hi) = (x_min, x_max.min(X_CAP));
    let (mut lo_row, mut hi_row) = (None, None);
    for (k, r) in rows.iter().enumerate() {
        if !bounds_x_only(r) {
            continue;
        }
        if r.b > 0.0 {
            let bound = -r.c / r.b;
            if bound < hi {
                hi = bound;
                hi_row = Some(k);
            }
        } else if r.b < 0.0 {
            let bound = -r.c / r.b;
            if bound > lo {
                lo = bound;
                lo_row = Some(k);
            }
        } else if r.c > 1e-12 * r.c.abs().max(1.0) {
            return Err(Infeasible { row: Some(k) });
        }
    }
    if lo > hi {
        // Allow round-off between two bounds that meet (a fixed ṡ window).
        if lo - hi <= 1e-12 * lo.abs().max(1.0) {
            hi = lo;
        } else {
            return Err(Infeasible { row: hi_row.or(lo_row) });
        }
    }
    Ok((lo, newton(rows, hi, lo, true)?))
}

/// The boundary between a feasible `inside` and an infeasible `outside` (either order on the
/// line), to the last bit.
fn bisect(rows: &[Row], mut inside: f64, mut outside: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (inside + outside);
        if mid == inside || mid == outside {
            break;
        }
        let g = gap(rows, mid);
        if g.h <= 1e-12 * g.scale {
            inside = mid;
        } else {
            outside = mid;
        }
    }
    inside
}

/// From `start`, moves towards `limit` (left if `leftwards`) until the gap closes.
fn newton(rows: &[Row], start: f64, limit: f64, leftwards: bool) -> Result<f64, Infeasible> {
    let mut x = start;
    let mut previous = start;
    for _ in 0..200 {
        let g = gap(rows, x);
        if g.h <= 1e-12 * g.scale {
            // In exact arithmetic a step lands on the boundary or outside; landing well inside
            // means round-off overshot it (near-vertical lines): bisect back to it.
            if x != previous && g.h < -1e-9 * g.scale {
                return Ok(bisect(rows, x, previous));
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
                let at_limit = gap(rows, limit);
                if at_limit.h > 1e-12 * at_limit.scale {
                    return Err(Infeasible { row: g.hi_row.or(g.lo_row) });
                }
                return Ok(bisect(rows, limit, x));
            }
        }
    }
    let g = gap(rows, x);
    if g.h <= 1e-9 * g.scale {
        Ok(x)
    } else {
        Err(Infeasible { row: g.hi_row.or(g.lo_row) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn double_integrator_rows() {
        // |u| ≤ 1, x ≤ 4, plus a row coupling them: u + 0.5 x ≤ 1.5.
        let rows = [Row::new(1.0, 0.0, -1.0), Row::new(-1.0, 0.0, -1.0), Row::new(0.0, 1.0, -4.0), Row::new(1.0, 0.5, -1.5)];
        // The coupling row gives u ≤ 1.5 − 0.5 x; with u ≥ −1: x ≤ 5, capped by 4.
        assert_eq!(x_interval(&rows, 0.0, f64::INFINITY).unwrap(), (0.0, 4.0));
        let b = u_bounds(&rows, 3.0);
        assert_eq!((b.lo, b.hi), (-1.0, 0.0));
        let rows = [Row::new(1.0, 1.0, -2.0), Row::new(-1.0, 1.0, -2.0)];
        // u ≤ 2 − x and u ≥ x − 2: feasible while x ≤ 2.
        let (lo, hi) = x_interval(&rows, 0.0, f64::INFINITY).unwrap();
        assert_eq!(lo, 0.0);
        assert!((hi - 2.0).abs() < 1e-15);
    }

    #[test]
    fn lower_bound_and_infeasible() {
        // u ≥ 3 − x (a < 0) and u ≤ x − 1 (a > 0): need 3 − x ≤ x − 1, x ≥ 2.
        let rows = [Row::new(-1.0, -1.0, 3.0), Row::new(1.0, -1.0, 1.0)];
        let (lo, hi) = x_interval(&rows, 0.0, 10.0).unwrap();
        assert!((lo - 2.0).abs() < 1e-14 && hi == 10.0);
        assert!(x_interval(&rows, 0.0, 1.5).is_err());
        // c > 0 with a = b = 0.
        assert_eq!(x_interval(&[Row::new(0.0, 0.0, 1.0)], 0.0, 1.0), Err(Infeasible { row: Some(0) }));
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
        let (_, hi) = x_interval(&rows, 0.0, f64::INFINITY).unwrap();
        assert!((hi - 0.14446732683446542).abs() < 1e-12, "{hi}");
        assert!(!u_bounds(&rows, hi).is_empty() || (u_bounds(&rows, hi).lo - u_bounds(&rows, hi).hi).abs() < 1e-6);
        assert!(u_bounds(&rows, hi * (1.0 + 1e-9)).is_empty());
    }

    #[test]
    fn steep_lines_are_judged_by_their_terms() {
        // A linear-s̈ backward step: the midpoint rows (4, 5) are nearly vertical lines in
        // (slope, s̈), whose value at the answer cancels a slope · x of about 4350 against the
        // intercept, off by 1.2e-12. The gap's round-off allowance once ignored those terms and
        // Newton stalled there (infeasible at the limit, so reported infeasible).
        let rows = [
            Row::new(1.9169999999999998, 1.9149999999999991, -2.174667061930535),
            Row::new(-1.9169999999999998, -1.9149999999999991, -1.8253329380694654),
            Row::new(-1.9180000000000001, 1.9180000000000001, -2.174667061930535),
            Row::new(1.9180000000000001, -1.9180000000000001, -1.8253329380694654),
            Row::new(0.000500000000000167, 1.9164999999999999, -2.174667061930535),
            Row::new(-0.000500000000000167, -1.9164999999999999, -1.8253329380694654),
            Row::new(0.001000000000000334, -0.000500000000000167, -0.0873335309652673),
            Row::new(-0.001000000000000334, -0.000500000000000167, -0.0873335309652673),
        ];
        // The answer, from the lines of rows 2 and 4: v − 1.13383 = −3833 v + 4349.33.
        let top = x_upper(&rows, -87.33353096523814, 1e15).unwrap();
        assert!((top - 1.1347073406412336).abs() < 1e-12, "{top}");
    }

    #[test]
    fn many_pieces_converge_on_the_exact_breakpoint() {
        // u ≤ 1 − k x / 10 for k = 1..10 and u ≥ −1: x ≤ 20 / k for every k → x ≤ 2.
        let mut rows: Vec<Row> = (1..=10).map(|k| Row::new(1.0, k as f64 / 10.0, -1.0)).collect();
        rows.push(Row::new(-1.0, 0.0, -1.0));
        let (_, hi) = x_interval(&rows, 0.0, f64::INFINITY).unwrap();
        assert!((hi - 2.0).abs() < 1e-14, "{hi}");
    }
}
