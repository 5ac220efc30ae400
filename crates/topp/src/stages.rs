//! The row table compiled once for the solvers' single-segment stages: every grid point's rows,
//! and every segment's rows of its end point and middle seen from its start
//! (`x_{i+1} = x_i + 2 Δ_i u`, `x_mid = x_i + Δ_i u`), solved for `s̈` ([`Lines`]). A solve
//! runs several LPs per grid point, each going over its rows a few times; compiled once, they
//! go over fewer lines (the rows that bound `ṡ²` alone fold into one interval per point) and
//! neither copy, sort nor divide.

use crate::feasible::{bounds_x_only, Line, Lines, XBounds};
use crate::rows::RowTable;
use crate::spare;

/// One compiled row set: lines `start..split` bound `u` from below, `split..end` from above.
#[derive(Clone, Copy, Debug)]
struct Span {
    start: u32,
    split: u32,
    end: u32,
}

/// The rows of segment `i` other than point `i`'s: those of point `i + 1` and of the middle
/// with `a ≠ 0` as lines in the segment's `(u, x_i)`, and the middle's with `a = 0`, which
/// bound `ṡ²` there (point `i + 1`'s bound it at the end: its own bounds).
#[derive(Clone, Copy, Debug)]
struct SegmentRows {
    lines: Span,
    /// Bounds on `x_i` alone (end and middle rows whose `a` cancels once shifted, and rows
    /// that nothing satisfies).
    x: XBounds,
    mid: XBounds,
}

/// Every point's and every segment's rows, compiled (see the module doc). Row numbers follow
/// the solver's stage numbering: point `i`'s rows `0..m`, point `i + 1`'s `m..2m`, the
/// middle's `2m..2m + m_mid`, then `ṡ²` at `i + 1` above its bound, and below.
pub struct StageLines {
    lines: Vec<Line>,
    points: Vec<(Span, XBounds)>,
    segments: Vec<SegmentRows>,
    delta: Vec<f64>,
    m: usize,
    m_mid: usize,
}

impl Drop for StageLines {
    fn drop(&mut self) {
        spare::keep(std::mem::take(&mut self.lines));
        spare::keep(std::mem::take(&mut self.points));
        spare::keep(std::mem::take(&mut self.segments));
        spare::keep(std::mem::take(&mut self.delta));
    }
}

impl StageLines {
    pub fn new(table: &RowTable, grid: &[f64]) -> StageLines {
        let (m, m_mid) = (table.m, table.m_mid);
        let n = grid.len() - 1;
        let mut lines = spare::take((n + 1) * m + n * (m + m_mid));
        let mut points = spare::take(n + 1);
        let mut upper = Vec::with_capacity(m + m_mid);
        for i in 0..=n {
            let mut x = XBounds::ALL;
            let mut filing = Filing::new(&mut lines, &mut upper);
            for (k, r) in table.at(i).iter().enumerate() {
                if bounds_x_only(r) {
                    x.add(r, k);
                } else {
                    filing.push(Line::of(r, k), r.a < 0.0);
                }
            }
            points.push((filing.span(), x));
        }
        let mut delta = spare::take(n);
        delta.extend(grid.windows(2).map(|w| w[1] - w[0]));
        let mut segments = spare::take(n);
        for (i, &d) in delta.iter().enumerate() {
            // Point i + 1's rows with a = 0 bound ṡ² there (its own bounds, `points[i + 1]`),
            // the middle's bound it there; a shifted row whose a cancels bounds x_i alone, and
            // a row that nothing satisfies fails the stage.
            let mut mid = XBounds::ALL;
            for (k, r) in table.mid_at(i).iter().enumerate() {
                if bounds_x_only(r) {
                    mid.add(r, 2 * m + k);
                }
            }
            let mut x = XBounds::failing(&[&points[i + 1].1.numbered_from(m), &mid]);
            let mut filing = Filing::new(&mut lines, &mut upper);
            for (rows, first, shift) in [(table.at(i + 1), m, d), (table.mid_at(i), 2 * m, 0.5 * d)] {
                for (k, r) in rows.iter().enumerate() {
                    if bounds_x_only(r) {
                        continue;
                    }
                    let r = r.shifted(shift);
                    if bounds_x_only(&r) {
                        x.add(&r, first + k);
                    } else {
                        filing.push(Line::of(&r, first + k), r.a < 0.0);
                    }
                }
            }
            segments.push(SegmentRows { lines: filing.span(), x, mid });
        }
        StageLines { lines, points, segments, delta, m, m_mid }
    }

    fn slices(&self, span: Span) -> (&[Line], &[Line]) {
        (&self.lines[span.start as usize..span.split as usize], &self.lines[span.split as usize..span.end as usize])
    }

    /// Point `i`'s rows.
    pub fn point(&self, i: usize) -> Lines<'_> {
        let (span, x) = self.points[i];
        let (lower, upper) = self.slices(span);
        Lines { lower: [lower, &[], &[]], upper: [upper, &[], &[]], x }
    }

    /// The stage of segment `i` with constant `s̈`, in `(u, x_i)`: point `i`'s rows, those of
    /// point `i + 1` and of the middle, and `lo ≤ x_{i+1} ≤ hi`. `ends` holds the lines of the
    /// `ṡ²` bounds at the end and the middle (lower ones, upper ones).
    pub fn stage<'a>(&'a self, i: usize, lo: f64, hi: f64, ends: &'a mut [[Line; 2]; 2]) -> Lines<'a> {
        let (point, x) = self.points[i];
        let segment = &self.segments[i];
        let next = &self.points[i + 1].1.numbered_from(self.m);
        let ((p_lower, p_upper), (s_lower, s_upper)) = (self.slices(point), self.slices(segment.lines));
        let d = self.delta[i];
        let beyond = (2 * self.m + self.m_mid) as u32;
        // ṡ² at the end: x + 2 Δ u within [lo, hi] and the end's own bounds; at the middle,
        // x + Δ u within the middle's.
        let (top, top_row) = if next.hi < hi { (next.hi, next.hi_row()) } else { (hi, None) };
        let (bottom, bottom_row) = if next.lo > lo { (next.lo, next.lo_row()) } else { (lo, None) };
        let row = |r: Option<usize>, otherwise: u32| r.map_or(otherwise, |k| k as u32);
        let [lower, upper] = ends;
        lower[0] = Line { slope: -0.5 / d, intercept: bottom / (2.0 * d), row: row(bottom_row, beyond + 1) };
        upper[0] = Line { slope: -0.5 / d, intercept: top / (2.0 * d), row: row(top_row, beyond) };
        let (mut n_lower, mut n_upper) = (1, 1);
        if segment.mid.lo > f64::NEG_INFINITY {
            lower[1] = Line { slope: -1.0 / d, intercept: segment.mid.lo / d, row: row(segment.mid.lo_row(), beyond) };
            n_lower = 2;
        }
        if segment.mid.hi < f64::INFINITY {
            upper[1] = Line { slope: -1.0 / d, intercept: segment.mid.hi / d, row: row(segment.mid.hi_row(), beyond) };
            n_upper = 2;
        }
        Lines { lower: [p_lower, s_lower, &lower[..n_lower]], upper: [p_upper, s_upper, &upper[..n_upper]], x: x.and(&segment.x) }
    }
}

/// One set's lines being filed at the end of the table: the lower ones there as they come,
/// the upper ones after them once all are in (kept aside meanwhile).
struct Filing<'a> {
    lines: &'a mut Vec<Line>,
    upper: &'a mut Vec<Line>,
    start: usize,
}

impl<'a> Filing<'a> {
    fn new(lines: &'a mut Vec<Line>, upper: &'a mut Vec<Line>) -> Filing<'a> {
        upper.clear();
        let start = lines.len();
        Filing { lines, upper, start }
    }

    #[inline]
    fn push(&mut self, line: Line, lower: bool) {
        if lower {
            self.lines.push(line);
        } else {
            self.upper.push(line);
        }
    }

    /// The set's span, once its upper lines are in place.
    fn span(self) -> Span {
        let lower_end = self.lines.len();
        self.lines.extend_from_slice(self.upper);
        Span { start: self.start as u32, split: lower_end as u32, end: self.lines.len() as u32 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::feasible::{u_bounds, x_interval, LineBuffer, Row};

    /// The stage as the solver assembled it before: point `i`'s rows, point `i + 1`'s and the
    /// middle's shifted, and the bounds on `ṡ²` at `i + 1`, compiled as they come.
    fn assembled(table: &RowTable, d: f64, i: usize, lo: f64, hi: f64) -> LineBuffer {
        let mut rows = table.at(i).to_vec();
        rows.extend(table.at(i + 1).iter().map(|r| r.shifted(d)));
        rows.extend(table.mid_at(i).iter().map(|r| r.shifted(0.5 * d)));
        rows.push(Row::new(2.0 * d, 1.0, -hi));
        rows.push(Row::new(-2.0 * d, -1.0, lo));
        LineBuffer::of(&rows)
    }

    #[test]
    fn compiled_stages_equal_the_assembled_rows() {
        // Seeded rows of every kind: torque-like (a, b, c of both signs), velocity-like caps
        // (a = 0, b > 0), ṡ² floors (a = 0, b < 0), an a that cancels once shifted, and
        // `a = b = 0` rows that hold or fail.
        let mut state = 7u64;
        let mut uniform = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let (points, m, m_mid, d) = (40, 7, 2, 0.05);
        let mut rows = Vec::new();
        for i in 0..points {
            rows.push(Row::new(1.0 + uniform().abs(), uniform(), -2.0 - uniform().abs()));
            rows.push(Row::new(-1.0 - uniform().abs(), uniform(), -2.0 - uniform().abs()));
            rows.push(Row::new(uniform(), uniform(), -1.0 - uniform().abs()));
            rows.push(Row::new(0.0, 0.5 + uniform().abs(), -3.0 - uniform()));
            rows.push(if i % 9 == 4 { Row::new(0.0, -1.0, 0.2 * uniform().abs()) } else { Row::new(0.0, 0.0, -1.0) });
            // a + 2 d b = 0 on the segment ending here.
            rows.push(Row::new(-2.0 * d * 1.5, 1.5, -2.0 - uniform().abs()));
            rows.push(if i == 23 { Row::new(0.0, 0.0, 0.5) } else { Row::new(0.0, 0.0, -0.5) });
        }
        let mid = (0..points - 1).flat_map(|_| [Row::new(0.0, 0.4 + uniform().abs(), -3.0), Row::new(uniform(), 0.3, -1.0)]).collect();
        let table = RowTable::of_rows(m, rows, m_mid, mid);
        let grid: Vec<f64> = (0..points).map(|i| i as f64 * d).collect();
        let compiled = StageLines::new(&table, &grid);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()));
        let mut checked = 0;
        for i in 0..points - 1 {
            for (lo, hi) in [(0.0, 1e3), (0.0, 0.8), (0.3, 0.3), (0.0, 0.0)] {
                let reference = assembled(&table, d, i, lo, hi);
                let mut ends = [[Line::default(); 2]; 2];
                let stage = compiled.stage(i, lo, hi, &mut ends);
                let (want, got) = (x_interval(&reference.lines(), 0.0, 1e3), x_interval(&stage, 0.0, 1e3));
                match (want, got) {
                    (Ok(want), Ok(got)) => {
                        assert!(close(want.0, got.0) && close(want.1, got.1), "segment {i} [{lo}, {hi}]: {want:?} vs {got:?}");
                        for x in [got.0, 0.5 * (got.0 + got.1), got.1, got.1 + 0.1] {
                            let (want, got) = (u_bounds(&reference.lines(), x), u_bounds(&stage, x));
                            assert!(close(want.lo, got.lo) && close(want.hi, got.hi), "segment {i} at {x}: {want:?} vs {got:?}");
                            assert_eq!(want.x_violation.is_some(), got.x_violation.is_some(), "segment {i} at {x}");
                        }
                        checked += 1;
                    }
                    (Err(_), Err(_)) => {}
                    _ => panic!("segment {i} [{lo}, {hi}]: {want:?} vs {got:?}"),
                }
            }
            let (want, got) = (x_interval(&LineBuffer::of(table.at(i)).lines(), 0.0, 1e3), x_interval(&compiled.point(i), 0.0, 1e3));
            assert_eq!(want.is_ok(), got.is_ok());
            if let (Ok(want), Ok(got)) = (want, got) {
                assert!(close(want.0, got.0) && close(want.1, got.1), "point {i}: {want:?} vs {got:?}");
            }
        }
        // Most stages are feasible; the failing row at point 23 fails the stages next to it.
        assert!(checked > 60, "{checked}");
        let mut ends = [[Line::default(); 2]; 2];
        assert_eq!(x_interval(&compiled.stage(22, 0.0, 1e3, &mut ends), 0.0, 1e3).unwrap_err().row, Some(m + 6));
        assert_eq!(x_interval(&compiled.point(23), 0.0, 1e3).unwrap_err().row, Some(6));
    }
}
