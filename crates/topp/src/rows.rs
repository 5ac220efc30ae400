//! The row table: every family's rows at every grid point, contiguous per point.

use crate::constraints::ConstraintFamily;
use crate::feasible::{Row, XBounds};
use crate::path::SampledPath;
use crate::spare;

/// Where a table's points are, and so which families' rows it holds.
#[derive(Clone, Copy, PartialEq)]
enum At {
    /// The grid points: every family.
    Grid,
    /// The segments' middles: the families that ask for them
    /// ([`ConstraintFamily::on_segment_midpoints`]).
    Middles,
    /// Other points between grid points: the families that evaluate any point they are
    /// handed ([`ConstraintFamily::evaluates_anywhere`]).
    Between,
}

impl At {
    fn holds(self, family: &dyn ConstraintFamily) -> bool {
        match self {
            At::Grid => true,
            At::Middles => family.on_segment_midpoints(),
            At::Between => family.evaluates_anywhere(),
        }
    }
}

/// The rows of the `families` that hold rows `at` these points, in the `order` given (`m` per
/// point in all), at every point of `path`, point-major, written in place in a table reused
/// from the spares (the families write every row); the rows of the families whose rows bound
/// `ṡ²` alone folded per point; and whether those may all be finite. At the points `knots`
/// marks (empty: none), the families not held at knots ([`ConstraintFamily::held_at_knots`])
/// have inactive rows.
fn fill(
    path: &SampledPath,
    families: &mut [Box<dyn ConstraintFamily>],
    order: &[usize],
    m: usize,
    at: At,
    knots: &[bool],
) -> (Vec<Row>, Vec<XBounds>, bool) {
    let on_grid = at == At::Grid;
    let n = path.s.len();
    let mut rows = spare::reused(n * m, Row::default());
    let mut folded = spare::take(n);
    let mut finite = true;
    let mut offset = 0;
    for &k in order {
        let f = &mut families[k];
        if !at.holds(f.as_ref()) {
            continue;
        }
        if f.rows_bound_x_only() {
            if folded.is_empty() {
                folded.resize(n, XBounds::ALL);
            }
            finite &= f.x_only_rows_along(path, on_grid, &mut rows, m, offset, &mut folded);
        } else if knots.contains(&true) && !f.held_at_knots() {
            let k = f.rows_per_point();
            for (j, point_rows) in rows.chunks_exact_mut(m).enumerate() {
                let out = &mut point_rows[offset..offset + k];
                if knots[j] {
                    out.fill(Row::new(0.0, 0.0, -1.0));
                } else {
                    let mut point = path.point(j);
                    point.index = None;
                    f.rows(&point, out);
                }
            }
        } else {
            f.rows_along(path, on_grid, &mut rows, m, offset);
        }
        offset += f.rows_per_point();
    }
    (rows, folded, finite)
}

/// The index of the first row with a non-finite entry. Every row is first summed as
/// `0 (a + b + c)` (0 if its entries are finite, NaN if not, or if their sum overflows) in
/// independent sums, which vectorise; only a NaN sum searches.
fn first_non_finite(rows: &[Row]) -> Option<usize> {
    let mut sums = [0.0f64; 4];
    let mut fours = rows.chunks_exact(4);
    for four in &mut fours {
        for (sum, r) in sums.iter_mut().zip(four) {
            *sum += 0.0 * (r.a + r.b + r.c);
        }
    }
    for r in fours.remainder() {
        sums[0] += 0.0 * (r.a + r.b + r.c);
    }
    if sums.iter().sum::<f64>() == 0.0 {
        return None;
    }
    rows.iter()
        .position(|r| !(r.a.is_finite() && r.b.is_finite() && r.c.is_finite()))
}

/// Whether segment `i` is clear of the jumps of the rows (`breaks`: grid indices where the rows
/// may jump; the segments on both sides of one are not).
pub fn segment_is_smooth(i: usize, breaks: &[usize]) -> bool {
    !breaks.iter().any(|&d| d == i || d == i + 1)
}

/// Rows of all families on a grid of `N + 1` points: `rows[i * m .. (i + 1) * m]` at point `i`;
/// and the rows of the families that ask for it at the middle of each segment:
/// `mid[i * m_mid .. (i + 1) * m_mid]` on segment `i`.
pub struct RowTable {
    pub m: usize,
    pub rows: Vec<Row>,
    pub m_mid: usize,
    pub mid: Vec<Row>,
    mid_labels: Vec<String>,
    /// For each family: its name and its first row within a point.
    pub families: Vec<(String, usize)>,
    labels: Vec<String>,
    /// Per row of a point: whether it is continuous in `s` ([`ConstraintFamily::rows_continuous`]).
    pub continuous: Vec<bool>,
    /// How many of a point's rows, and of a midpoint's, come first from families whose rows
    /// all bound `ṡ²` alone ([`ConstraintFamily::rows_bound_x_only`]).
    pub x_only: usize,
    pub mid_x_only: usize,
    /// Those rows folded, per point and per midpoint (empty if there are none), and whether
    /// they may all be finite (see [`ConstraintFamily::x_only_rows_along`]).
    x_only_bounds: Vec<XBounds>,
    mid_x_only_bounds: Vec<XBounds>,
    pub x_only_finite: bool,
    /// Rows at points strictly inside segments, if any ([`RowTable::set_inside`]).
    inside: Option<InsideRows>,
}

/// The rows of [`PointRows`] at points strictly inside grid segments, by segment: segment
/// `i`'s points are `starts[i]..starts[i + 1]`, point `j` at `offsets[j] = s_j − s_i` past the
/// segment's start.
struct InsideRows {
    starts: Vec<usize>,
    offsets: Vec<f64>,
    rows: PointRows,
}

/// The families' indices, those whose rows bound `ṡ²` alone first (a stable order).
fn x_only_first(families: &[Box<dyn ConstraintFamily>]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..families.len()).collect();
    order.sort_by_key(|&k| !families[k].rows_bound_x_only());
    order
}

/// How many rows a point `at` has of `families`, or of those whose rows bound `ṡ²` alone.
fn rows_of(families: &[Box<dyn ConstraintFamily>], at: At, x_only: bool) -> usize {
    families
        .iter()
        .filter(|f| at.holds(f.as_ref()) && (!x_only || f.rows_bound_x_only()))
        .map(|f| f.rows_per_point())
        .sum()
}

/// The families' rows at points between grid points that are not the segments' middles (a
/// path's knots inside segments, the places a jerk-limited solve adds), of the families that
/// evaluate any point
/// ([`ConstraintFamily::evaluates_anywhere`]): `m` per point, the `x_only` rows that bound `ṡ²`
/// alone first, as in [`RowTable`].
pub struct PointRows {
    pub m: usize,
    pub x_only: usize,
    rows: Vec<Row>,
    x_only_bounds: Vec<XBounds>,
    labels: Vec<String>,
}

impl PointRows {
    /// The rows at every point of `path`; at the points `knots` marks, those of the families
    /// held at knots only ([`ConstraintFamily::held_at_knots`]; the others' are inactive).
    pub fn build(
        path: &SampledPath,
        families: &mut [Box<dyn ConstraintFamily>],
        knots: &[bool],
    ) -> PointRows {
        let order = x_only_first(families);
        let m = rows_of(families, At::Between, false);
        let x_only = rows_of(families, At::Between, true);
        let (rows, x_only_bounds, _) = fill(path, families, &order, m, At::Between, knots);
        let labels = order
            .iter()
            .map(|&k| &families[k])
            .filter(|f| At::Between.holds(f.as_ref()))
            .flat_map(|f| (0..f.rows_per_point()).map(|k| f.row_label(k)))
            .collect();
        PointRows {
            m,
            x_only,
            rows,
            x_only_bounds,
            labels,
        }
    }

    /// How many points the rows are at.
    pub fn points(&self) -> usize {
        self.rows.len() / self.m.max(1)
    }

    /// The rows at point `j`, in `(s̈, ṡ²)` there.
    pub fn at(&self, j: usize) -> &[Row] {
        &self.rows[j * self.m..(j + 1) * self.m]
    }

    /// Point `j`'s rows that bound `ṡ²` alone, folded (the first [`PointRows::x_only`]).
    pub fn x_only_bounds(&self, j: usize) -> XBounds {
        self.x_only_bounds.get(j).copied().unwrap_or(XBounds::ALL)
    }
}

#[cfg(test)]
impl PointRows {
    /// Given rows, `m` per point, labelled `p0`, `p1`, …, none folded.
    pub(crate) fn of_rows(m: usize, rows: Vec<Row>) -> PointRows {
        PointRows {
            m,
            x_only: 0,
            rows,
            x_only_bounds: Vec::new(),
            labels: (0..m).map(|k| format!("p{k}")).collect(),
        }
    }
}

impl Drop for PointRows {
    fn drop(&mut self) {
        spare::keep(std::mem::take(&mut self.rows));
        spare::keep(std::mem::take(&mut self.x_only_bounds));
    }
}

/// The buffers go back to the spares for the next table.
impl Drop for RowTable {
    fn drop(&mut self) {
        spare::keep(std::mem::take(&mut self.rows));
        spare::keep(std::mem::take(&mut self.mid));
        spare::keep(std::mem::take(&mut self.x_only_bounds));
        spare::keep(std::mem::take(&mut self.mid_x_only_bounds));
    }
}

impl RowTable {
    /// Evaluates every family at every grid point of `path`: the families whose rows bound `ṡ²`
    /// alone first, then the others, each in the order given.
    pub fn build(
        path: &SampledPath,
        midpoints: &SampledPath,
        families: &mut [Box<dyn ConstraintFamily>],
    ) -> RowTable {
        let order = x_only_first(families);
        let rows_of = |at, x_only| rows_of(families, at, x_only);
        let (m, m_mid, x_only, mid_x_only) = (
            rows_of(At::Grid, false),
            rows_of(At::Middles, false),
            rows_of(At::Grid, true),
            rows_of(At::Middles, true),
        );
        let mut names = Vec::with_capacity(families.len());
        let mut labels = Vec::with_capacity(m);
        let mut continuous = Vec::with_capacity(m);
        let mut mid_labels = Vec::with_capacity(m_mid);
        let mut start = 0;
        for f in order.iter().map(|&k| &families[k]) {
            names.push((f.name().to_string(), start));
            labels.extend((0..f.rows_per_point()).map(|k| f.row_label(k)));
            continuous.extend(std::iter::repeat_n(f.rows_continuous(), f.rows_per_point()));
            if f.on_segment_midpoints() {
                mid_labels.extend(
                    (0..f.rows_per_point())
                        .map(|k| format!("{} (between grid points)", f.row_label(k))),
                );
            }
            start += f.rows_per_point();
        }
        let (rows, x_only_bounds, finite) = fill(path, families, &order, m, At::Grid, &[]);
        let (mid, mid_x_only_bounds, mid_finite) =
            fill(midpoints, families, &order, m_mid, At::Middles, &[]);
        let x_only_finite = finite && mid_finite;
        RowTable {
            m,
            rows,
            m_mid,
            mid,
            mid_labels,
            families: names,
            labels,
            continuous,
            x_only,
            mid_x_only,
            x_only_bounds,
            mid_x_only_bounds,
            x_only_finite,
            inside: None,
        }
    }

    /// Holds `rows` (built at `points`, `(segment, s)` ascending in `s`, each strictly inside
    /// its segment of `grid`) in the second-order stages too, with the segment's `s̈` and `ṡ²`
    /// at each point: `ṡ² = x_i + 2 (s − s_i) u` with a constant `s̈` `u` (`docs/method.md`
    /// §7).
    pub fn set_inside(&mut self, grid: &[f64], points: &[(usize, f64)], rows: PointRows) {
        debug_assert_eq!(points.len(), rows.points());
        let n = grid.len() - 1;
        let mut starts = Vec::with_capacity(n + 1);
        let mut j = 0;
        for i in 0..=n {
            while j < points.len() && points[j].0 < i {
                j += 1;
            }
            starts.push(j);
        }
        let offsets = points.iter().map(|&(i, s)| s - grid[i]).collect();
        self.inside = Some(InsideRows {
            starts,
            offsets,
            rows,
        });
    }

    /// The points inside segment `i` with rows ([`RowTable::set_inside`]): each one's distance
    /// from the segment's start and its rows, in `(s̈, ṡ²)` there.
    pub fn inside_of(&self, i: usize) -> impl Iterator<Item = (f64, &[Row])> + '_ {
        self.inside.iter().flat_map(move |inside| {
            (inside.starts[i]..inside.starts[i + 1]).map(|j| (inside.offsets[j], inside.rows.at(j)))
        })
    }

    /// Rows a point inside a segment has (0 without [`RowTable::set_inside`]).
    pub fn inside_m(&self) -> usize {
        self.inside.as_ref().map_or(0, |inside| inside.rows.m)
    }

    /// Rows at points inside segments, in all.
    pub fn inside_rows(&self) -> usize {
        self.inside
            .as_ref()
            .map_or(0, |inside| inside.rows.points() * inside.rows.m)
    }

    /// The label of row `k` of a point inside a segment (`k < inside_m()`).
    pub fn inside_label(&self, k: usize) -> String {
        let label = self
            .inside
            .as_ref()
            .and_then(|inside| inside.rows.labels.get(k));
        format!(
            "{} (between grid points)",
            label.map_or("a row", |l| l.as_str())
        )
    }

    /// Point `i`'s rows that bound `ṡ²` alone by their family's word, folded (the first
    /// [`RowTable::x_only`] rows).
    #[inline]
    pub fn x_only_bounds(&self, i: usize) -> XBounds {
        self.x_only_bounds.get(i).copied().unwrap_or(XBounds::ALL)
    }

    /// [`RowTable::x_only_bounds`] at the middle of segment `i`.
    #[inline]
    pub fn mid_x_only_bounds(&self, i: usize) -> XBounds {
        self.mid_x_only_bounds
            .get(i)
            .copied()
            .unwrap_or(XBounds::ALL)
    }

    /// The midpoint rows of segment `i`, in `(s̈, ṡ²)` at the segment's middle.
    #[inline]
    pub fn mid_at(&self, i: usize) -> &[Row] {
        &self.mid[i * self.m_mid..(i + 1) * self.m_mid]
    }

    /// The label of midpoint row `k`.
    pub fn mid_label(&self, k: usize) -> &str {
        &self.mid_labels[k]
    }

    /// The rows at grid point `i`.
    #[inline]
    pub fn at(&self, i: usize) -> &[Row] {
        &self.rows[i * self.m..(i + 1) * self.m]
    }

    /// The label of row `k` of a point (`"torque[left_knee] (upper)"`, …).
    pub fn label(&self, k: usize) -> &str {
        &self.labels[k]
    }

    /// The rows of every segment `i` at `s_i + θ Δ_i` (`N × m`, segment-major), interpolated by
    /// the Lagrange polynomial through grid points `i − 1 ..= i + 2` (shifted inwards at the
    /// ends of the grid and at the jumps of the rows; the spacing taken as uniform). Rows such
    /// as torques, whose coefficients have large second derivatives along a curved path, are
    /// off by `O(Δ²)` of those when interpolated linearly, enough to leave them between grid
    /// points. A row that is not continuous in `s`, and every row of a segment next to a jump
    /// (`breaks`: the grid indices where the rows may jump), becomes one that always holds.
    pub fn inside(&self, theta: f64, breaks: &[usize]) -> Vec<Row> {
        let m = self.m;
        let last = self.rows.len() / m.max(1) - 1;
        let mut out = Vec::with_capacity(last * m);
        for i in 0..last {
            if !segment_is_smooth(i, breaks) {
                out.extend(std::iter::repeat_n(Row::new(0.0, 0.0, -1.0), m));
                continue;
            }
            // The nodes on the segment's side of every jump.
            let lowest = breaks
                .iter()
                .filter(|&&d| d < i)
                .map(|&d| d + 1)
                .max()
                .unwrap_or(0);
            let highest = breaks
                .iter()
                .filter(|&&d| d > i + 1)
                .map(|&d| d - 1)
                .min()
                .unwrap_or(last);
            let nodes = (highest - lowest + 1).min(4);
            let first = i.saturating_sub(1).clamp(lowest, highest + 1 - nodes);
            let at = |n: usize| (first + n) as f64 - i as f64;
            let mut weights = [0.0; 4];
            for (k, w) in weights.iter_mut().enumerate().take(nodes) {
                *w = (0..nodes)
                    .filter(|&j| j != k)
                    .map(|j| (theta - at(j)) / (at(k) - at(j)))
                    .product();
            }
            // Fewer than four nodes have zero weights past the last (read at a valid point).
            let [p0, p1, p2, p3]: [&[Row]; 4] =
                std::array::from_fn(|n| self.at((first + n).min(last)));
            let [w0, w1, w2, w3] = weights;
            out.extend((0..m).map(|r| {
                if self.continuous[r] {
                    let (r0, r1, r2, r3) = (p0[r], p1[r], p2[r], p3[r]);
                    Row::new(
                        w0 * r0.a + w1 * r1.a + w2 * r2.a + w3 * r3.a,
                        w0 * r0.b + w1 * r1.b + w2 * r2.b + w3 * r3.b,
                        w0 * r0.c + w1 * r1.c + w2 * r2.c + w3 * r3.c,
                    )
                } else {
                    Row::new(0.0, 0.0, -1.0)
                }
            }));
        }
        out
    }

    /// A table of given rows, labelled `r0`, `r1`, …, all continuous.
    #[cfg(test)]
    pub(crate) fn of_rows(m: usize, rows: Vec<Row>, m_mid: usize, mid: Vec<Row>) -> RowTable {
        let labels = (0..m).map(|k| format!("r{k}")).collect();
        let mid_labels = (0..m_mid).map(|k| format!("mid{k}")).collect();
        let (x_only_bounds, mid_x_only_bounds) = (Vec::new(), Vec::new());
        RowTable {
            m,
            rows,
            m_mid,
            mid,
            mid_labels,
            families: Vec::new(),
            labels,
            continuous: vec![true; m],
            x_only: 0,
            mid_x_only: 0,
            x_only_bounds,
            mid_x_only_bounds,
            x_only_finite: true,
            inside: None,
        }
    }

    /// The first non-finite entry, as (grid index, row).
    pub fn first_non_finite(&self) -> Option<(usize, usize)> {
        let k = first_non_finite(&self.rows)?;
        Some((k / self.m.max(1), k % self.m.max(1)))
    }

    /// The first non-finite midpoint row, as (segment, midpoint row).
    pub fn first_non_finite_mid(&self) -> Option<(usize, usize)> {
        let k = first_non_finite(&self.mid)?;
        Some((k / self.m_mid.max(1), k % self.m_mid.max(1)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(points: usize, continuous: bool) -> RowTable {
        // One row per point: a = s³ − s, b = s², c = −1 on s = 0, 0.1, … (cubic in s).
        let rows = (0..points)
            .map(|i| i as f64 * 0.1)
            .map(|s| Row::new(s * s * s - s, s * s, -1.0))
            .collect();
        let mut table = RowTable::of_rows(1, rows, 0, Vec::new());
        table.continuous = vec![continuous];
        table
    }

    #[test]
    fn the_first_non_finite_row_is_found_wherever_it_is() {
        let rows: Vec<Row> = (0..23)
            .map(|k| Row::new(k as f64, -1e300, 1e-300))
            .collect();
        assert_eq!(first_non_finite(&rows), None);
        // Finite entries whose sum overflows are finite.
        assert_eq!(
            first_non_finite(&[Row::new(1.5e308, 1.5e308, 0.0); 9]),
            None
        );
        assert_eq!(first_non_finite(&[]), None);
        // Every position (inside the blocks of four and in the remainder), every entry, NaN and
        // both infinities; the first of two is the one reported.
        for k in 0..rows.len() {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                for entry in 0..3 {
                    let mut broken = rows.clone();
                    let r = &mut broken[k];
                    *[&mut r.a, &mut r.b, &mut r.c][entry] = bad;
                    assert_eq!(first_non_finite(&broken), Some(k), "{k} {entry} {bad}");
                    broken[22].c = f64::NAN;
                    assert_eq!(first_non_finite(&broken), Some(k));
                }
            }
        }
    }

    #[test]
    fn inside_is_exact_for_cubic_rows_and_stops_at_jumps() {
        let t = table(8, true);
        for theta in [0.25, 0.5, 0.75] {
            for (i, r) in t.inside(theta, &[]).iter().enumerate() {
                let s = (i as f64 + theta) * 0.1;
                assert!(
                    (r.a - (s * s * s - s)).abs() < 1e-15
                        && (r.b - s * s).abs() < 1e-15
                        && r.c == -1.0,
                    "{i} {theta}: {r:?}"
                );
            }
        }
        // A jump at point 4: segments 3 and 4 hold trivially; the others interpolate from their
        // own side only (segment 0 from points 0–3, still exact).
        let cut = t.inside(0.5, &[4]);
        assert_eq!(cut[3], Row::new(0.0, 0.0, -1.0));
        assert_eq!(cut[4], Row::new(0.0, 0.0, -1.0));
        let s = 0.05;
        assert!((cut[0].a - (s * s * s - s)).abs() < 1e-15, "{:?}", cut[0]);
        // Rows not continuous in s always hold inside.
        assert!(table(8, false)
            .inside(0.5, &[])
            .iter()
            .all(|r| *r == Row::new(0.0, 0.0, -1.0)));
    }
}
