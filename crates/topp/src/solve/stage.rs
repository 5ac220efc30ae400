//! Stage assembly: the rows of a stage as the passes ask for them, compiled into lines.
//!
//! A stage relates `ṡ²` at two grid points through the `s̈` between them (`docs/method.md` §7).
//! Single segments with constant `s̈`, most of a solve's stages, come from the table compiled
//! once ([`StageLines`], tested against the assembly here); windows and segments with a slope
//! of `s̈` are assembled here as rows and compiled in a scratch buffer.

use super::linear::Between;
use crate::feasible::{LineBuffer, Lines, Row};
use crate::rows::RowTable;
use crate::stages::StageLines;

/// The stages of one solve: the table, its grid, the compiled single-segment stages and the
/// scratch rows and lines of the others (allocated once per solve).
pub(super) struct Stage<'t> {
    pub table: &'t RowTable,
    pub grid: &'t [f64],
    pub compiled: &'t mut StageLines,
    rows: Vec<Row>,
    lines: LineBuffer,
}

impl<'t> Stage<'t> {
    /// Room for the rows of the widest stage between consecutive `nodes`.
    pub fn new(
        table: &'t RowTable,
        grid: &'t [f64],
        compiled: &'t mut StageLines,
        nodes: &[usize],
    ) -> Stage<'t> {
        let widest = nodes.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(1);
        let rows = Vec::with_capacity((widest + 2) * table.m + widest * table.m_mid + 3);
        Stage {
            table,
            grid,
            compiled,
            rows,
            lines: LineBuffer::default(),
        }
    }

    /// The stage from grid point `i0` to `i1` with one constant `s̈` `u`, in `(u, x_{i0})`:
    /// point `i0`'s rows, those of every point after it up to `i1` and of every middle on the
    /// way, shifted by their distance from `i0` (`x = x_{i0} + 2 (s − s_{i0}) u`), and
    /// `lo ≤ x_{i1} ≤ hi`. One segment (`i1 = i0 + 1`) or a singular window of several.
    #[inline(always)]
    pub fn fill(&mut self, i0: usize, i1: usize, lo: f64, hi: f64) -> Lines<'_> {
        if i1 == i0 + 1 {
            return self.compiled.stage(i0, lo, hi);
        }
        self.window(i0, i1, lo, hi)
    }

    /// [`Stage::fill`] for a window of several segments.
    #[inline(never)]
    fn window(&mut self, i0: usize, i1: usize, lo: f64, hi: f64) -> Lines<'_> {
        let (table, grid) = (self.table, self.grid);
        self.rows.clear();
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
        self.end_bounds(grid[i1] - grid[i0], lo, hi);
        // The rows at points inside the segments, after the end's bounds (as compiled).
        for k in i0..i1 {
            for (offset, rows) in table.inside_of(k) {
                let offset = offset + grid[k] - grid[i0];
                self.rows.extend(rows.iter().map(|r| r.shifted(offset)));
            }
        }
        self.compile()
    }

    /// The stage of segment `i` with `s̈` of the given slope (`ds̈/ds`), in `(u, x_i)` with `u`
    /// its mean: the rows take `s̈` and `ṡ²` where they sit (`u ∓ slope Δ / 2` at the ends,
    /// `ṡ²` below the chord by `slope Δ² / 4` at the middle), the rows interpolated to the
    /// middle hold there too, and `|slope| Δ² ≤ (x_i + x_{i+1}) / 2`
    /// (see [`Stage::forward`]); and `lo ≤ x_{i+1} ≤ hi`. Numbered as [`Stage::fill`]'s up to
    /// the rows inside the segment, which the interpolated ones and the slope's bound follow.
    #[inline(never)]
    pub fn sloped(
        &mut self,
        between: &Between,
        i: usize,
        slope: f64,
        lo: f64,
        hi: f64,
    ) -> Lines<'_> {
        let table = self.table;
        let delta = self.grid[i + 1] - self.grid[i];
        let h = 0.5 * slope * delta;
        let below_chord = -0.5 * h * delta;
        let mid = |r: &Row| Row::new(r.a + delta * r.b, r.b, r.c + r.b * below_chord);
        self.rows.clear();
        self.rows.extend(
            table
                .at(i)
                .iter()
                .map(|r| Row::new(r.a, r.b, r.c - r.a * h)),
        );
        self.rows.extend(
            table
                .at(i + 1)
                .iter()
                .map(|r| Row::new(r.a + 2.0 * delta * r.b, r.b, r.c + r.a * h)),
        );
        self.rows.extend(table.mid_at(i).iter().map(mid));
        self.end_bounds(delta, lo, hi);
        // At σ inside: s̈ = u − h + slope σ, ṡ² = x_i + 2 (u − h) σ + slope σ².
        for (sigma, rows) in table.inside_of(i) {
            let (sdd, sd2) = (slope * sigma - h, slope * sigma * sigma - 2.0 * h * sigma);
            self.rows.extend(
                rows.iter()
                    .map(|r| Row::new(r.a + 2.0 * sigma * r.b, r.b, r.c + r.a * sdd + r.b * sd2)),
            );
        }
        self.rows.extend(between.half(i).iter().map(mid));
        self.rows
            .push(Row::new(-delta, -1.0, slope.abs() * delta * delta));
        self.compile()
    }

    /// `lo ≤ x + 2 delta u ≤ hi`, after the rows assembled.
    fn end_bounds(&mut self, delta: f64, lo: f64, hi: f64) {
        self.rows.push(Row::new(2.0 * delta, 1.0, -hi));
        self.rows.push(Row::new(-2.0 * delta, -1.0, lo));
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
    /// the segment takes a finite time); and the rows of the points inside the segment, where
    /// they are, numbered as in [`Stage::fill`] (after the two bounds of the slope).
    pub fn forward(&mut self, between: &Between, i: usize, x: f64) -> Lines<'_> {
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
        self.rows.push(Row::new(2.0 * delta, -delta, -x));
        self.rows.push(Row::new(-2.0 * delta, -delta, -x));
        // At σ inside: s̈ = u + w (2σ/Δ − 1), ṡ² = x + 2 σ u + w (2σ²/Δ − 2σ).
        for (sigma, rows) in table.inside_of(i) {
            let (w_sdd, w_sd2) = half_change_at(sigma, delta);
            self.rows.extend(rows.iter().map(|r| {
                Row::new(
                    r.a * w_sdd + r.b * w_sd2,
                    r.a + 2.0 * sigma * r.b,
                    r.b * x + r.c,
                )
            }));
        }
        self.rows.extend(between.half(i).iter().map(mid));
        self.compile()
    }

    /// The rows of a backward step over segment `i` to `ṡ² = x_next` at its end, in `(w, v)`
    /// with `v = −u` (so that the largest `v` is the largest `ṡ²` at the start,
    /// `x_next + 2 Δ v`): the rows of [`Stage::forward`] seen from the other end.
    pub fn backward(&mut self, between: &Between, i: usize, x_next: f64) -> Lines<'_> {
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
        self.rows.push(Row::new(2.0 * delta, -delta, -x_next));
        self.rows.push(Row::new(-2.0 * delta, -delta, -x_next));
        // At σ inside: s̈ = −v + w (2σ/Δ − 1), ṡ² = x_{i+1} + 2 (Δ − σ) v + w (2σ²/Δ − 2σ).
        for (sigma, rows) in table.inside_of(i) {
            let (w_sdd, w_sd2) = half_change_at(sigma, delta);
            self.rows.extend(rows.iter().map(|r| {
                Row::new(
                    r.a * w_sdd + r.b * w_sd2,
                    2.0 * (delta - sigma) * r.b - r.a,
                    r.b * x_next + r.c,
                )
            }));
        }
        self.rows.extend(between.half(i).iter().map(mid));
        self.compile()
    }
}

/// What `w`, half the change of `s̈` across a segment of length `delta`, adds per unit to `s̈` and
/// to `ṡ²` at `σ` into it (`s̈ = u + w (2σ/Δ − 1)` about the mean `u`).
fn half_change_at(sigma: f64, delta: f64) -> (f64, f64) {
    (
        2.0 * sigma / delta - 1.0,
        2.0 * sigma * (sigma / delta - 1.0),
    )
}
