//! The row table compiled once for the solvers' single-segment stages: every grid point's rows,
//! and every segment's rows of its end point and middle seen from its start
//! (`x_{i+1} = x_i + 2 Δ_i u`, `x_mid = x_i + Δ_i u`), solved for `s̈` ([`Lines`]). A solve
//! runs several LPs per grid point, each going over its rows a few times; compiled once, they
//! go over fewer lines (the rows that bound `ṡ²` alone fold into one interval per point) and
//! neither copy, sort nor divide.

use crate::feasible::{self, x_only_magnitude, Line, Lines, Row, XBounds};
use crate::rows::RowTable;
use crate::spare;

/// One compiled row set: lines `lower.0..lower.1` of the lower table bound `u` from below,
/// `upper.0..upper.1` of the upper table from above.
#[derive(Clone, Copy, Debug)]
struct Span {
    lower: (u32, u32),
    upper: (u32, u32),
}

/// The rows of segment `i` other than point `i`'s: those of point `i + 1` and of the middle
/// with `a ≠ 0` as lines in the segment's `(u, x_i)`, then on either side the line of a bound
/// on `ṡ²` at the end (`x_i + 2 Δ u`, written by [`StageLines::stage`]) and that of the
/// middle's rows with `a = 0`, which bound `ṡ²` there (`x_i + Δ u`), if they do (point
/// `i + 1`'s bound it at the end: its own bounds).
#[derive(Clone, Copy, Debug)]
struct SegmentRows {
    /// The segment's lines; once filed, the stage's (point `i`'s, then the segment's).
    lines: Span,
    /// The line of the bound on `ṡ²` at the end, lower and upper: the first after the rows'.
    ends: (u32, u32),
    /// The stage's bounds on `x_i` alone: point `i`'s, end and middle rows whose `a` cancels
    /// once shifted, and the first of point `i + 1`'s and the middle's rows that nothing
    /// satisfies.
    x: XBounds,
    /// `−1 / 2Δ`, the slope of the lines of the end's bounds on `ṡ²`, and `2Δ`.
    end_slope: f64,
    twice_delta: f64,
    /// Point `i + 1`'s own lower and upper bounds on `ṡ²`, with their rows in the stage's
    /// numbering (the end's bounds' rows where there are none).
    next_lo: (f64, u32),
    next_hi: (f64, u32),
    /// The `lo ≤ x_{i+1} ≤ hi` (their bits) whose lines the room at `ends` holds, if any: the
    /// forward pass asks for the stage that the backward pass left.
    written: Option<(u64, u64)>,
}

/// Every point's and every segment's rows, compiled (see the module doc). Row numbers follow
/// the solver's stage numbering: point `i`'s rows `0..m`, point `i + 1`'s `m..2m`, the
/// middle's `2m..2m + m_mid`, then `ṡ²` at `i + 1` above its bound, and below, then the rows
/// of the points inside the segment ([`RowTable::inside_of`]), point by point.
pub struct StageLines {
    lower: Vec<Line>,
    upper: Vec<Line>,
    points: Vec<(Span, XBounds)>,
    /// Per point, the rows it files as lower lines and as upper ones, as bits (exact where a
    /// point has at most 64 rows; see [`StageLines::same_signs_as_next`]).
    filed_rows: Vec<[u64; 2]>,
    segments: Vec<SegmentRows>,
    m: usize,
    /// The row number of the bound on `ṡ²` at a stage's end from above (`+ 1`: from below).
    beyond: u32,
    /// No row's magnitude, nor their sum, overflowed (see [`StageLines::maybe_finite`]).
    finite: bool,
}

impl Drop for StageLines {
    fn drop(&mut self) {
        spare::keep(std::mem::take(&mut self.lower));
        spare::keep(std::mem::take(&mut self.upper));
        spare::keep(std::mem::take(&mut self.points));
        spare::keep(std::mem::take(&mut self.filed_rows));
        spare::keep(std::mem::take(&mut self.segments));
    }
}

impl StageLines {
    pub fn new(table: &RowTable, grid: &[f64]) -> StageLines {
        let (m, m_mid) = (table.m, table.m_mid);
        let n = grid.len() - 1;
        // Room for every line on either side: no set outgrows it.
        let room = (n + 1) * m + n * (m + m_mid + 2) + table.inside_rows();
        let (mut lower, mut upper) = (
            spare::reused(room, Line::default()),
            spare::reused(room, Line::default()),
        );
        let mut points = spare::take(n + 1);
        let mut filed_rows = spare::take(n + 1);
        let mut segments = spare::take(n);
        let mut filed = Sides::new(&mut lower, &mut upper);
        // Every point's lines are held apart, then appended: point i + 1's while segment i's
        // are filed after point i's, so that a stage's lines on either side are one slice.
        let (mut next_lower, mut next_upper) = (vec![Line::default(); m], vec![Line::default(); m]);
        // The rows that bound ṡ² alone by their family's word come first, folded.
        let (mut x, mut size) = (table.x_only_bounds(0), 0.0);
        let mut first = Sides::new(&mut next_lower, &mut next_upper);
        // As point i + 1's rows in `segment`, spelt out there too: that loop also files the
        // segment's lines in the same branch (through a shared helper it ran 2 % more
        // instructions a call).
        for (k, r) in (table.x_only..).zip(&table.at(0)[table.x_only..]) {
            let (x_only, magnitude) = x_only_magnitude(r);
            size += magnitude;
            if x_only {
                x.add(r, k);
            } else {
                first.line(r, k);
            }
        }
        let mut finite = size < f64::INFINITY && table.x_only_finite;
        let beyond = (2 * m + m_mid) as u32;
        filed_rows.push(filed.append(&first));
        points.push((filed.span((0, 0)), x));
        let mut delta: Vec<f64> = spare::take(n);
        delta.extend(grid.windows(2).map(|w| w[1] - w[0]));
        for (i, &d) in delta.iter().enumerate() {
            let mut next = Sides::new(&mut next_lower, &mut next_upper);
            let (mut segment, next_x, rows_finite) =
                Self::segment(table, i, d, &mut filed, &mut next);
            finite &= rows_finite;
            // A row of point i + 1 that nothing satisfies fails the stage, before the segment's.
            let (point, point_x) = points[i];
            let next_rows = next_x.numbered_from(m);
            segment.x = point_x.and(&XBounds::failing(&[&next_rows]).and(&segment.x));
            let row = |r: Option<usize>, otherwise: u32| r.map_or(otherwise, |k| k as u32);
            segment.next_lo = (next_rows.lo, row(next_rows.lo_row(), beyond + 1));
            segment.next_hi = (next_rows.hi, row(next_rows.hi_row(), beyond));
            // Segment i's lines follow point i's in both tables.
            debug_assert!(
                point.lower.1 == segment.lines.lower.0 && point.upper.1 == segment.lines.upper.0
            );
            segment.lines = Span {
                lower: (point.lower.0, segment.lines.lower.1),
                upper: (point.upper.0, segment.lines.upper.1),
            };
            segments.push(segment);
            let start = filed.len;
            filed_rows.push(filed.append(&next));
            points.push((filed.span(start), next_x));
        }
        spare::keep(delta);
        // The tables keep their room (and their length) past the lines filed: the spares hand
        // them back to the next compile as they are.
        StageLines {
            lower,
            upper,
            points,
            filed_rows,
            segments,
            m,
            beyond,
            finite,
        }
    }

    /// Whether every row of the table is finite; if not, some row may not be (a sum of
    /// magnitudes overflowed, or one entry is not finite).
    pub fn maybe_finite(&self) -> bool {
        self.finite
    }

    /// Whether points `i` and `i + 1` file the same rows as lower lines (`a < 0`), and the same
    /// as upper ones (`a > 0`): then no row's `a` changes sign between them, beyond `x`-only
    /// rows ([`feasible::bounds_x_only`]) that stay so. Up to 64 rows a point, from the rows' bits
    /// noted as the lines are filed; past that, row by row.
    pub fn same_signs_as_next(&self, i: usize) -> bool {
        if self.m <= 64 {
            return self.filed_rows[i] == self.filed_rows[i + 1];
        }
        let (here, next) = (self.points[i].0, self.points[i + 1].0);
        let same = |lines: &[Line], (a, a_end): (u32, u32), (b, b_end): (u32, u32)| {
            a_end - a == b_end - b
                && lines[a as usize..a_end as usize]
                    .iter()
                    .zip(&lines[b as usize..])
                    .all(|(a, b)| a.row == b.row)
        };
        same(&self.lower, here.lower, next.lower) && same(&self.upper, here.upper, next.upper)
    }

    /// Segment `i` (length `d`), its lines filed after those in `filed`; point `i + 1`'s own
    /// lines, from the same pass over its rows, into `next`, and its bounds (returned); and
    /// whether point `i + 1`'s and the middle's rows may all be finite: the sum of their
    /// magnitudes is (see [`StageLines::maybe_finite`]).
    fn segment(
        table: &RowTable,
        i: usize,
        d: f64,
        filed: &mut Sides,
        next: &mut Sides,
    ) -> (SegmentRows, XBounds, bool) {
        let (m, m_mid) = (table.m, table.m_mid);
        // Point i + 1's rows with a = 0 bound ṡ² there (its own bounds, which the stage takes
        // from the point), the middle's bound it there; a shifted row whose a cancels bounds
        // x_i alone, and a row that nothing satisfies fails the stage.
        let start = filed.len;
        let (mut x, mut next_x) = (XBounds::ALL, table.x_only_bounds(i + 1));
        let mut size = 0.0;
        for (k, r) in (table.x_only..).zip(&table.at(i + 1)[table.x_only..]) {
            let (x_only, magnitude) = x_only_magnitude(r);
            size += magnitude;
            if x_only {
                next_x.add(r, k);
            } else {
                next.line(r, k);
                filed.file(&r.shifted(d), m + k, &mut x);
            }
        }
        let mut mid = table.mid_x_only_bounds(i).numbered_from(2 * m);
        for (k, r) in (2 * m + table.mid_x_only..).zip(&table.mid_at(i)[table.mid_x_only..]) {
            let (x_only, magnitude) = x_only_magnitude(r);
            size += magnitude;
            if x_only {
                mid.add(r, k);
            } else {
                filed.file(&r.shifted(0.5 * d), k, &mut x);
            }
        }
        let mut x = XBounds::failing(&[&mid]).and(&x);
        // The rows at points inside the segment, numbered after the end's bounds on ṡ².
        let beyond = (2 * m + m_mid) as u32;
        let mut number = beyond as usize + 2;
        for (offset, rows) in table.inside_of(i) {
            for r in rows {
                size += r.a.abs() + r.b.abs() + r.c.abs();
                filed.file(&r.shifted(offset), number, &mut x);
                number += 1;
            }
        }
        // Room for the end's bounds on ṡ², then ṡ² at the middle, x + Δ u, within the
        // middle's bounds.
        let ends = (filed.len.0 as u32, filed.len.1 as u32);
        filed.put(true, Line::default());
        filed.put(false, Line::default());
        let row = |r: Option<usize>| r.map_or(beyond, |k| k as u32);
        for (lower, bound, r) in [(true, mid.lo, mid.lo_row()), (false, mid.hi, mid.hi_row())] {
            if bound.is_finite() {
                filed.put(
                    lower,
                    Line {
                        slope: -1.0 / d,
                        intercept: bound / d,
                        row: row(r),
                    },
                );
            }
        }
        // Set by the caller, which has point i's span and bounds (finished here, the segment's
        // loops ran 1.2 % more instructions a call).
        let none = (f64::NAN, u32::MAX);
        let written = None;
        (
            SegmentRows {
                lines: filed.span(start),
                ends,
                x,
                end_slope: -0.5 / d,
                twice_delta: 2.0 * d,
                next_lo: none,
                next_hi: none,
                written,
            },
            next_x,
            size < f64::INFINITY,
        )
    }

    fn slices(&self, span: Span) -> (&[Line], &[Line]) {
        (
            &self.lower[span.lower.0 as usize..span.lower.1 as usize],
            &self.upper[span.upper.0 as usize..span.upper.1 as usize],
        )
    }

    /// Point `i`'s rows.
    pub fn point(&self, i: usize) -> Lines<'_> {
        let (span, x) = self.points[i];
        let (lower, upper) = self.slices(span);
        Lines { lower, upper, x }
    }

    /// Point `i`'s bounds on `ṡ²` from its rows that bound it alone.
    pub fn point_x(&self, i: usize) -> XBounds {
        self.points[i].1
    }

    /// The stage of segment `i` with constant `s̈`, in `(u, x_i)`: point `i`'s rows, those of
    /// point `i + 1` and of the middle, and `lo ≤ x_{i+1} ≤ hi` (whose lines are written
    /// in the segment's room for them).
    #[inline(always)]
    pub fn stage(&mut self, i: usize, lo: f64, hi: f64) -> Lines<'_> {
        let segment = &mut self.segments[i];
        let asked = Some((lo.to_bits(), hi.to_bits()));
        if segment.written != asked {
            // ṡ² at the end: x + 2 Δ u within [lo, hi] and the end's own bounds.
            let (top, top_row) = if segment.next_hi.0 < hi {
                segment.next_hi
            } else {
                (hi, self.beyond)
            };
            let (bottom, bottom_row) = if segment.next_lo.0 > lo {
                segment.next_lo
            } else {
                (lo, self.beyond + 1)
            };
            let (slope, twice, ends) = (segment.end_slope, segment.twice_delta, segment.ends);
            segment.written = asked;
            self.lower[ends.0 as usize] = Line {
                slope,
                intercept: bottom / twice,
                row: bottom_row,
            };
            self.upper[ends.1 as usize] = Line {
                slope,
                intercept: top / twice,
                row: top_row,
            };
        }
        let (span, x) = (self.segments[i].lines, self.segments[i].x);
        let (lower, upper) = self.slices(span);
        Lines { lower, upper, x }
    }
}

/// Lines being filed into a lower and an upper table, sized beforehand for all of them, and
/// how many each holds.
struct Sides<'a> {
    lower: &'a mut [Line],
    upper: &'a mut [Line],
    len: (usize, usize),
}

impl<'a> Sides<'a> {
    fn new(lower: &'a mut [Line], upper: &'a mut [Line]) -> Sides<'a> {
        Sides {
            lower,
            upper,
            len: (0, 0),
        }
    }

    /// Files `line` as a lower one or an upper one.
    #[inline(always)]
    fn put(&mut self, lower: bool, line: Line) {
        if lower {
            self.lower[self.len.0] = line;
            self.len.0 += 1;
        } else {
            self.upper[self.len.1] = line;
            self.len.1 += 1;
        }
    }

    /// Files row `r` (number `row`, not `x`-only) as a lower line (`a < 0`) or an upper one.
    #[inline(always)]
    fn line(&mut self, r: &Row, row: usize) {
        self.put(r.a < 0.0, Line::of(r, row));
    }

    /// Files row `r` (number `row`): as a line, or into `x` if it bounds `x` alone.
    #[inline(always)]
    fn file(&mut self, r: &Row, row: usize, x: &mut XBounds) {
        feasible::file(r, row, x, |lower, line| self.put(lower, line));
    }

    /// Files the lines of `other` after these; the rows they come from, as bits.
    fn append(&mut self, other: &Sides) -> [u64; 2] {
        let (lower, upper) = other.len;
        let copy = |to: &mut [Line], from: &[Line]| {
            let mut bits = 0u64;
            for (to, from) in to.iter_mut().zip(from) {
                *to = *from;
                bits |= 1u64.wrapping_shl(from.row);
            }
            bits
        };
        let bits = [
            copy(
                &mut self.lower[self.len.0..self.len.0 + lower],
                &other.lower[..lower],
            ),
            copy(
                &mut self.upper[self.len.1..self.len.1 + upper],
                &other.upper[..upper],
            ),
        ];
        self.len = (self.len.0 + lower, self.len.1 + upper);
        bits
    }

    /// The span of the lines filed since the lengths were `start`.
    fn span(&self, start: (usize, usize)) -> Span {
        Span {
            lower: (start.0 as u32, self.len.0 as u32),
            upper: (start.1 as u32, self.len.1 as u32),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::feasible::{bounds_x_only, u_bounds, x_interval, LineBuffer};
    use crate::rows::PointRows;

    /// The stage as the solver assembled it before: point `i`'s rows, point `i + 1`'s and the
    /// middle's shifted, the bounds on `ṡ²` at `i + 1`, and the rows of the points inside the
    /// segment shifted, compiled as they come.
    fn assembled(table: &RowTable, d: f64, i: usize, lo: f64, hi: f64) -> LineBuffer {
        let mut rows = table.at(i).to_vec();
        rows.extend(table.at(i + 1).iter().map(|r| r.shifted(d)));
        rows.extend(table.mid_at(i).iter().map(|r| r.shifted(0.5 * d)));
        rows.push(Row::new(2.0 * d, 1.0, -hi));
        rows.push(Row::new(-2.0 * d, -1.0, lo));
        for (offset, inside) in table.inside_of(i) {
            rows.extend(inside.iter().map(|r| r.shifted(offset)));
        }
        LineBuffer::of(&rows)
    }

    #[test]
    fn points_file_alike_where_no_row_changes_sides_with_few_rows_and_many() {
        // Rows whose a changes sign (or becomes an x-only row) at chosen points, one of them
        // past the 64th row in the wide table.
        for (m, moving) in [(7, [1, 5]), (70, [3, 66])] {
            let points = 12;
            let class = |i: usize, k: usize| match (k == moving[0], k == moving[1]) {
                (true, _) => [1.0, -1.0, 0.0][(i / 3) % 3],
                (_, true) => [1.0, 1.0, -1.0, -1.0, 0.0, 1.0][i % 6],
                _ => [1.0, -1.0][k % 2],
            };
            let rows = (0..points)
                .flat_map(|i| (0..m).map(move |k| Row::new(class(i, k), 0.5, -1.0)))
                .collect();
            let table = RowTable::of_rows(m, rows, 0, Vec::new());
            let grid: Vec<f64> = (0..points).map(|i| i as f64 * 0.1).collect();
            let compiled = StageLines::new(&table, &grid);
            for i in 0..points - 1 {
                let same = (0..m).all(|k| class(i, k) == class(i + 1, k));
                assert_eq!(compiled.same_signs_as_next(i), same, "m = {m}, point {i}");
            }
        }
    }

    #[test]
    fn compiled_stages_equal_the_assembled_rows() {
        // Seeded rows of every kind: torque-like (a, b, c of both signs), velocity-like caps
        // (a = 0, b > 0), ṡ² floors (a = 0, b < 0), an a that cancels once shifted, and
        // `a = b = 0` rows that hold or fail.
        let mut state = 7u64;
        let mut uniform = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let (points, m, m_mid, d) = (40, 7, 2, 0.05);
        let mut rows = Vec::new();
        for i in 0..points {
            rows.push(Row::new(
                1.0 + uniform().abs(),
                uniform(),
                -2.0 - uniform().abs(),
            ));
            rows.push(Row::new(
                -1.0 - uniform().abs(),
                uniform(),
                -2.0 - uniform().abs(),
            ));
            rows.push(Row::new(uniform(), uniform(), -1.0 - uniform().abs()));
            rows.push(Row::new(0.0, 0.5 + uniform().abs(), -3.0 - uniform()));
            rows.push(if i % 9 == 4 {
                Row::new(0.0, -1.0, 0.2 * uniform().abs())
            } else {
                Row::new(0.0, 0.0, -1.0)
            });
            // a + 2 d b = 0 on the segment ending here.
            rows.push(Row::new(-2.0 * d * 1.5, 1.5, -2.0 - uniform().abs()));
            rows.push(if i == 23 {
                Row::new(0.0, 0.0, 0.5)
            } else {
                Row::new(0.0, 0.0, -0.5)
            });
        }
        let mid = (0..points - 1)
            .flat_map(|_| {
                [
                    Row::new(0.0, 0.4 + uniform().abs(), -3.0),
                    Row::new(uniform(), 0.3, -1.0),
                ]
            })
            .collect();
        let mut table = RowTable::of_rows(m, rows, m_mid, mid);
        let grid: Vec<f64> = (0..points).map(|i| i as f64 * d).collect();
        // Points inside segments 3 (two), 11 and 30, with rows of the kinds above: a speed cap
        // and a floor on ṡ² (lines once shifted), a row with a of either sign, and one whose a
        // cancels once shifted to its point.
        let inside: Vec<(usize, f64)> = [(3, 0.2), (3, 0.7), (11, 0.5), (30, 0.9)]
            .iter()
            .map(|&(i, theta)| (i, (i as f64 + theta) * d))
            .collect();
        let inside_rows = inside
            .iter()
            .flat_map(|&(i, s)| {
                let offset = s - grid[i];
                [
                    Row::new(0.0, 0.5 + uniform().abs(), -3.0),
                    Row::new(0.0, -1.0, 0.1 * uniform().abs()),
                    Row::new(uniform(), uniform(), -1.0 - uniform().abs()),
                    Row::new(-2.0 * offset * 2.0, 2.0, -2.5),
                ]
            })
            .collect();
        table.set_inside(&grid, &inside, PointRows::of_rows(4, inside_rows));
        assert_eq!(table.inside_of(3).count(), 2);
        assert_eq!(table.inside_of(4).count(), 0);
        let mut compiled = StageLines::new(&table, &grid);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()));
        let mut checked = 0;
        for i in 0..points - 1 {
            for (lo, hi) in [(0.0, 1e3), (0.0, 0.8), (0.3, 0.3), (0.0, 0.0)] {
                let reference = assembled(&table, d, i, lo, hi);
                let stage = compiled.stage(i, lo, hi);
                let (want, got) = (
                    x_interval(&reference.lines(), 0.0, 1e3),
                    x_interval(&stage, 0.0, 1e3),
                );
                match (want, got) {
                    (Ok(want), Ok(got)) => {
                        assert!(
                            close(want.0, got.0) && close(want.1, got.1),
                            "segment {i} [{lo}, {hi}]: {want:?} vs {got:?}"
                        );
                        for x in [got.0, 0.5 * (got.0 + got.1), got.1, got.1 + 0.1] {
                            let (want, got) =
                                (u_bounds(&reference.lines(), x), u_bounds(&stage, x));
                            assert!(
                                close(want.lo, got.lo) && close(want.hi, got.hi),
                                "segment {i} at {x}: {want:?} vs {got:?}"
                            );
                            assert_eq!(
                                want.x_violation.is_some(),
                                got.x_violation.is_some(),
                                "segment {i} at {x}"
                            );
                        }
                        checked += 1;
                    }
                    (Err(_), Err(_)) => {}
                    _ => panic!("segment {i} [{lo}, {hi}]: {want:?} vs {got:?}"),
                }
            }
            let (want, got) = (
                x_interval(&LineBuffer::of(table.at(i)).lines(), 0.0, 1e3),
                x_interval(&compiled.point(i), 0.0, 1e3),
            );
            assert_eq!(want.is_ok(), got.is_ok());
            if let (Ok(want), Ok(got)) = (want, got) {
                assert!(
                    close(want.0, got.0) && close(want.1, got.1),
                    "point {i}: {want:?} vs {got:?}"
                );
            }
        }
        // Points that file their rows alike are those whose rows' a (0 if x-only) keep their signs.
        let sign = |r: &Row| if bounds_x_only(r) { 0.0 } else { r.a.signum() };
        let mut differ = 0;
        for i in 0..points - 1 {
            let same = table
                .at(i)
                .iter()
                .zip(table.at(i + 1))
                .all(|(r, next)| sign(r) == sign(next));
            assert_eq!(compiled.same_signs_as_next(i), same, "point {i}");
            differ += usize::from(!same);
        }
        assert!(differ > 5 && differ < points - 5, "{differ}");
        // Most stages are feasible; the failing row at point 23 fails the stages next to it.
        assert!(checked > 60, "{checked}");
        assert_eq!(
            x_interval(&compiled.stage(22, 0.0, 1e3), 0.0, 1e3)
                .unwrap_err()
                .row,
            Some(m + 6)
        );
        assert_eq!(
            x_interval(&compiled.point(23), 0.0, 1e3).unwrap_err().row,
            Some(6)
        );
    }
}
