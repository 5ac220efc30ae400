//! Constraint families: objects that turn a path point into canonical rows
//! `a s̈ + b ṡ² + c ≤ 0`, and that check a retimed state against their limits.

use crate::error::RetimeError;
use crate::feasible::{Row, XBounds};
use crate::path::{PathPoint, Reads, SampledPath};

/// How a family judges a retimed state `(s, ṡ, s̈)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Check {
    /// Worst `|quantity| / limit` (≤ 1 is within the limits).
    Ratio(f64),
    /// Worst row value `a s̈ + b ṡ² + c` (≤ 0 is feasible); for rows known only on the grid.
    Residual(f64),
    /// The family cannot judge this state (e.g. grid-only rows off the grid).
    Unavailable,
}

/// A family of constraints along a path. Rows are produced per path point; `index` in the
/// point is the grid index (families given as arrays on the grid need it).
pub trait ConstraintFamily: Send {
    /// A copy of the family as it stands, its rows included, for [`crate::Retimer::try_clone`];
    /// `None` (the default) for a family that cannot be copied.
    fn boxed_clone(&self) -> Option<Box<dyn ConstraintFamily>> {
        None
    }
    /// The family name, as errors and verification reports print it (e.g. `"torque"`).
    fn name(&self) -> &str;
    /// Number of rows per path point.
    fn rows_per_point(&self) -> usize;
    /// A label for row `k`, naming the joint or contact it comes from.
    fn row_label(&self, k: usize) -> String;
    /// The rows at `point` into `out` (length `rows_per_point`), every one of them: `out` may
    /// hold rows of an earlier solve.
    fn rows(&mut self, point: &PathPoint, out: &mut [Row]);
    /// [`ConstraintFamily::rows`] at every point of `path`: point `i`'s into
    /// `out[i * stride + offset..][..rows_per_point]` (`out` holds `stride` rows per point).
    /// `on_grid`: the points are the grid points, with their indices; otherwise points between
    /// them (segment middles, knots), without. The default goes point by point; a family may
    /// do all at once.
    fn rows_along(
        &mut self,
        path: &SampledPath,
        on_grid: bool,
        out: &mut [Row],
        stride: usize,
        offset: usize,
    ) {
        let k = self.rows_per_point();
        if k == 0 {
            return;
        }
        for (i, point_rows) in out.chunks_exact_mut(stride).enumerate() {
            let mut point = path.point(i);
            if !on_grid {
                point.index = None;
            }
            self.rows(&point, &mut point_rows[offset..offset + k]);
        }
    }
    /// Judges the retimed state `ṡ = sd`, `s̈ = sdd` at `point`.
    fn check(&mut self, point: &PathPoint, sd: f64, sdd: f64) -> Check;
    /// What the rows read of their points besides `q_s`: the path sampled for the rows
    /// evaluates nothing else that no family reads (`q` and `q_ss` are empty then). The
    /// default reads everything; [`ConstraintFamily::check`] is always given everything.
    fn reads(&self) -> Reads {
        Reads::ALL
    }
    /// Whether the solver should also hold these rows at the middle of every segment (cheap
    /// rows whose limit would otherwise be overshot between grid points at second order).
    fn on_segment_midpoints(&self) -> bool {
        false
    }
    /// The grid the rows were computed on or given for, for a family that holds rows made
    /// before the solve (user arrays, contact and ZMP rows); `None` (the default) for a family
    /// that evaluates whatever point it is handed. [`crate::Retimer::add`] refuses a family
    /// whose grid is not the retimer's.
    fn grid(&self) -> Option<&[f64]> {
        None
    }
    /// Whether the family evaluates its rows, and checks them, at any point it is handed, off
    /// the grid too: then the solver holds them at a path's knots inside segments and checks
    /// them there and between grid points ([`crate::Retimer::set_hold_between`]). By default,
    /// the families without rows made on a grid ([`ConstraintFamily::grid`]).
    fn evaluates_anywhere(&self) -> bool {
        self.grid().is_none()
    }
    /// Whether the solver holds the rows at a path's knots inside segments (where `q_ss` has a
    /// kink) in every solve: by default the families that evaluate anywhere. A family whose
    /// rows cost much per point (the exact contact polygons) is held there only with the
    /// limits held between grid points ([`crate::Retimer::set_hold_between`], jerk limits).
    fn held_at_knots(&self) -> bool {
        self.evaluates_anywhere()
    }
    /// For a family whose [`ConstraintFamily::check`] gives a [`Check::Residual`] and that
    /// evaluates anywhere: how far above zero its residual may be at a point checked between
    /// grid points before the solver holds its rows there too, in the residual's units
    /// ([`crate::Retimer::set_hold_between`]). `None` (the default): residuals are not checked
    /// between grid points.
    fn residual_slack(&self) -> Option<f64> {
        None
    }
    /// Path parameters where the rows jump (contact switches); the solver treats them as
    /// discontinuities. Each must be a grid point.
    fn discontinuities(&self) -> Vec<f64> {
        Vec::new()
    }
    /// Whether row `k` of one point continues row `k` of the next (a smooth function of `s`
    /// between discontinuities). False for rows that are recomputed as a new set at every point
    /// (polygon edges): the solver then does not look for dynamic singularities in them.
    fn rows_continuous(&self) -> bool {
        true
    }
    /// Whether every row has `a = 0` exactly, bounding `ṡ²` alone (velocity limits, fixed
    /// velocities): the solver then files them as such without testing them, from
    /// [`ConstraintFamily::x_only_rows_along`].
    fn rows_bound_x_only(&self) -> bool {
        false
    }
    /// For a family whose rows bound `ṡ²` alone: [`ConstraintFamily::rows_along`], and each
    /// point's rows folded into `bounds[i]` (numbered from `offset`, the family's first row
    /// within a point) as [`XBounds::add`] folds them one by one, in order; `false` if some
    /// row may not be finite (the sum of the magnitudes of the rows' entries is not). The
    /// default writes the rows, then folds them; a family overrides it only for speed, and
    /// is tested against the default (as [`JointVelocity`] is).
    fn x_only_rows_along(
        &mut self,
        path: &SampledPath,
        on_grid: bool,
        out: &mut [Row],
        stride: usize,
        offset: usize,
        bounds: &mut [XBounds],
    ) -> bool {
        self.rows_along(path, on_grid, out, stride, offset);
        let k = self.rows_per_point();
        let mut size = 0.0;
        for (point_rows, bounds) in out.chunks_exact(stride.max(1)).zip(bounds) {
            for (row, r) in (offset..).zip(&point_rows[offset..offset + k]) {
                debug_assert!(
                    r.a == 0.0 || !r.a.is_finite(),
                    "a row said to bound ṡ² alone has a = {}",
                    r.a
                );
                size += r.b.abs() + r.c.abs();
                bounds.add(r, row);
            }
        }
        size < f64::INFINITY
    }
}

fn check_limits(name: &str, limits: &[f64], dof: usize) -> Result<(), RetimeError> {
    if limits.len() != dof {
        return Err(RetimeError::Input(format!(
            "{name} limits have {} values for {dof} degrees of freedom",
            limits.len()
        )));
    }
    if let Some(i) = limits.iter().position(|v| v.is_nan() || *v <= 0.0) {
        return Err(RetimeError::Input(format!(
            "{name} limit [{i}] = {} must be positive (inf for none)",
            limits[i]
        )));
    }
    Ok(())
}

/// `|q̇_j| ≤ v_max,j`: one row per joint, `q_s,j² ṡ² ≤ v_max,j²` (a bound on `ṡ²` alone).
#[derive(Clone)]
pub struct JointVelocity {
    vmax: Vec<f64>,
    names: Vec<String>,
    terms: Vec<VelocityTerm>,
}

/// What one joint's velocity row is made of.
#[derive(Clone, Copy)]
struct VelocityTerm {
    /// `−v_max²`, or `−1` for no limit.
    c: f64,
    /// Whether the joint has a limit: `b = q_s²` if so, else `b = 0` whatever `q_s` is.
    limited: bool,
    /// `1 / v_max²` (0 for no limit): of a point's rows, the one with the least bound is the
    /// one with the largest `q_s² / v_max²`.
    inverse_square: f64,
}

impl VelocityTerm {
    #[inline(always)]
    fn row(&self, qs: f64) -> Row {
        Row::new(0.0, if self.limited { qs * qs } else { 0.0 }, self.c)
    }
}

impl JointVelocity {
    pub fn new(vmax: Vec<f64>, names: Vec<String>) -> Result<Self, RetimeError> {
        check_limits("velocity", &vmax, names.len())?;
        let terms = vmax
            .iter()
            .map(|&v| {
                if v.is_finite() {
                    VelocityTerm {
                        c: -v * v,
                        limited: true,
                        inverse_square: 1.0 / (v * v),
                    }
                } else {
                    VelocityTerm {
                        c: -1.0,
                        limited: false,
                        inverse_square: 0.0,
                    }
                }
            })
            .collect();
        Ok(JointVelocity { vmax, names, terms })
    }
}

impl ConstraintFamily for JointVelocity {
    fn boxed_clone(&self) -> Option<Box<dyn ConstraintFamily>> {
        Some(Box::new(self.clone()))
    }

    fn name(&self) -> &str {
        "velocity"
    }
    fn rows_per_point(&self) -> usize {
        self.vmax.len()
    }
    fn row_label(&self, k: usize) -> String {
        format!("velocity[{}]", self.names[k])
    }
    fn rows(&mut self, p: &PathPoint, out: &mut [Row]) {
        velocity_rows(&self.terms, p.qs, out);
    }
    fn rows_along(
        &mut self,
        path: &SampledPath,
        _on_grid: bool,
        out: &mut [Row],
        stride: usize,
        offset: usize,
    ) {
        let k = self.terms.len();
        for (point_rows, qs) in out
            .chunks_exact_mut(stride.max(1))
            .zip(path.qs.chunks_exact(path.nv.max(1)))
        {
            velocity_rows(&self.terms, qs, &mut point_rows[offset..offset + k]);
        }
    }
    fn check(&mut self, p: &PathPoint, sd: f64, _sdd: f64) -> Check {
        Check::Ratio(
            self.vmax
                .iter()
                .zip(p.qs)
                .map(|(v, qs)| (sd * qs).abs() / v)
                .fold(0.0, f64::max),
        )
    }
    fn reads(&self) -> Reads {
        Reads::QS
    }
    fn on_segment_midpoints(&self) -> bool {
        true
    }
    fn rows_bound_x_only(&self) -> bool {
        true
    }
    /// The rows, and per point only the row of the joint with the largest `q_s² / v_max²`
    /// folded: its bound `v_max² / q_s²` is the least, found with one division. (Where two
    /// joints' bounds are within a few units of round-off of each other, the one folded may
    /// be either.) Rows written and folded in one pass take 0.4 times the instructions of
    /// the default, 13 % of a whole 7-DoF velocity and acceleration call at N = 1000
    /// (callgrind; `docs/performance.md`).
    fn x_only_rows_along(
        &mut self,
        path: &SampledPath,
        _on_grid: bool,
        out: &mut [Row],
        stride: usize,
        offset: usize,
        bounds: &mut [XBounds],
    ) -> bool {
        let terms = &self.terms[..];
        let k = terms.len();
        // |c| of every row, summed once: the rows' magnitudes are finite if their b are.
        let mut size = terms.iter().map(|t| t.c.abs()).sum::<f64>();
        let points = out
            .chunks_exact_mut(stride.max(1))
            .zip(path.qs.chunks_exact(path.nv.max(1)))
            .zip(bounds);
        for ((point_rows, qs), bounds) in points {
            let (rows, qs) = (&mut point_rows[offset..offset + k], &qs[..k]);
            // The first joint whose q_s² / v_max² is the largest (a NaN one never is).
            let (mut largest, mut binding) = (-1.0, 0);
            for j in 0..k {
                let row = terms[j].row(qs[j]);
                rows[j] = row;
                size += row.b;
                let ratio = row.b * terms[j].inverse_square;
                if ratio > largest {
                    (largest, binding) = (ratio, j);
                }
            }
            if k > 0 {
                bounds.add(&rows[binding], offset + binding);
            }
        }
        size < f64::INFINITY
    }
}

/// One point's velocity rows from `q_s` (see [`JointVelocity`]).
#[inline]
fn velocity_rows(terms: &[VelocityTerm], qs: &[f64], out: &mut [Row]) {
    for ((row, term), &qs) in out.iter_mut().zip(terms).zip(qs) {
        *row = term.row(qs);
    }
}

/// One point's acceleration rows from `q_s` and `q_ss` (see [`JointAcceleration`]).
#[inline]
fn acceleration_rows(terms: &[(f64, bool)], qs: &[f64], qss: &[f64], out: &mut [Row]) {
    for ((pair, &(c, limited)), (&qs, &qss)) in
        out.chunks_exact_mut(2).zip(terms).zip(qs.iter().zip(qss))
    {
        let (a, b) = if limited { (qs, qss) } else { (0.0, 0.0) };
        (pair[0], pair[1]) = (Row::new(a, b, c), Row::new(-a, -b, c));
    }
}

/// `|q̈_j| ≤ a_max,j` with `q̈ = q_s s̈ + q_ss ṡ²`: two rows per joint.
#[derive(Clone)]
pub struct JointAcceleration {
    amax: Vec<f64>,
    names: Vec<String>,
    /// Per joint, the rows' `c` and whether they have one (`−a_max`, or `−1` for no limit).
    terms: Vec<(f64, bool)>,
}

impl JointAcceleration {
    pub fn new(amax: Vec<f64>, names: Vec<String>) -> Result<Self, RetimeError> {
        check_limits("acceleration", &amax, names.len())?;
        let terms = amax
            .iter()
            .map(|&a| {
                if a.is_finite() {
                    (-a, true)
                } else {
                    (-1.0, false)
                }
            })
            .collect();
        Ok(JointAcceleration { amax, names, terms })
    }
}

impl ConstraintFamily for JointAcceleration {
    fn boxed_clone(&self) -> Option<Box<dyn ConstraintFamily>> {
        Some(Box::new(self.clone()))
    }

    fn name(&self) -> &str {
        "acceleration"
    }
    fn rows_per_point(&self) -> usize {
        2 * self.amax.len()
    }
    fn row_label(&self, k: usize) -> String {
        format!(
            "acceleration[{}]{}",
            self.names[k / 2],
            if k.is_multiple_of(2) {
                " (upper)"
            } else {
                " (lower)"
            }
        )
    }
    fn rows(&mut self, p: &PathPoint, out: &mut [Row]) {
        acceleration_rows(&self.terms, p.qs, p.qss, out);
    }
    fn rows_along(
        &mut self,
        path: &SampledPath,
        _on_grid: bool,
        out: &mut [Row],
        stride: usize,
        offset: usize,
    ) {
        let (k, nv) = (2 * self.terms.len(), path.nv.max(1));
        let derivatives = path.qs.chunks_exact(nv).zip(path.qss.chunks_exact(nv));
        for (point_rows, (qs, qss)) in out.chunks_exact_mut(stride.max(1)).zip(derivatives) {
            acceleration_rows(&self.terms, qs, qss, &mut point_rows[offset..offset + k]);
        }
    }
    fn check(&mut self, p: &PathPoint, sd: f64, sdd: f64) -> Check {
        let ratio = (0..self.amax.len())
            .map(|j| (p.qs[j] * sdd + p.qss[j] * sd * sd).abs() / self.amax[j])
            .fold(0.0, f64::max);
        Check::Ratio(ratio)
    }
    fn reads(&self) -> Reads {
        Reads {
            q: false,
            qss: true,
        }
    }
}

/// User rows given as arrays on the grid: `a, b, c` of shape `(N + 1, m)`, row-major.
#[derive(Clone)]
pub struct GridRows {
    name: String,
    grid: Vec<f64>,
    m: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
}

impl GridRows {
    /// The rows at the points of `grid` (the retimer's: [`crate::Retimer::add`] refuses any
    /// other).
    pub fn new(
        name: String,
        grid: &[f64],
        a: Vec<f64>,
        b: Vec<f64>,
        c: Vec<f64>,
    ) -> Result<Self, RetimeError> {
        let points = grid.len();
        if points == 0
            || !a.len().is_multiple_of(points)
            || a.len() != b.len()
            || a.len() != c.len()
        {
            return Err(RetimeError::Input(format!(
                "rows '{name}': a, b, c must all have shape (N + 1, m) with N + 1 \
                = {points} grid points"
            )));
        }
        if let Some(i) = a.iter().chain(&b).chain(&c).position(|v| !v.is_finite()) {
            return Err(RetimeError::Input(format!(
                "rows '{name}': entry {i} of a, b, c (concatenated) is not finite"
            )));
        }
        Ok(GridRows {
            m: a.len() / points,
            grid: grid.to_vec(),
            name,
            a,
            b,
            c,
        })
    }
}

impl ConstraintFamily for GridRows {
    fn boxed_clone(&self) -> Option<Box<dyn ConstraintFamily>> {
        Some(Box::new(self.clone()))
    }

    fn name(&self) -> &str {
        &self.name
    }
    fn grid(&self) -> Option<&[f64]> {
        Some(&self.grid)
    }
    fn rows_per_point(&self) -> usize {
        self.m
    }
    fn row_label(&self, k: usize) -> String {
        format!("{}[{k}]", self.name)
    }
    fn rows(&mut self, p: &PathPoint, out: &mut [Row]) {
        let i = p.index.expect("grid rows are evaluated on the grid");
        for (k, row) in out.iter_mut().enumerate() {
            let at = i * self.m + k;
            *row = Row::new(self.a[at], self.b[at], self.c[at]);
        }
    }
    fn check(&mut self, p: &PathPoint, sd: f64, sdd: f64) -> Check {
        let Some(i) = p.index else {
            return Check::Unavailable;
        };
        let x = sd * sd;
        Check::Residual(
            (0..self.m)
                .map(|k| {
                    self.a[i * self.m + k] * sdd
                        + self.b[i * self.m + k] * x
                        + self.c[i * self.m + k]
                })
                .fold(f64::NEG_INFINITY, f64::max),
        )
    }
    fn reads(&self) -> Reads {
        Reads::QS
    }
}

/// `ṡ` forced to a value on windows of `s` (the paper disables retiming around support
/// switches): two rows `ṡ² ≤ v²`, `ṡ² ≥ v²` inside a window, none outside.
#[derive(Clone)]
pub struct FixedVelocity {
    windows: Vec<(f64, f64, f64)>,
    /// Each window from its first grid point to its last ([`FixedVelocity::on_grid`]), where
    /// it holds and is checked; the windows themselves without a grid.
    held: Vec<(f64, f64, f64)>,
}

impl FixedVelocity {
    pub fn new(windows: Vec<(f64, f64, f64)>) -> Result<Self, RetimeError> {
        for &(a, b, v) in &windows {
            if !(a.is_finite() && b.is_finite() && v.is_finite()) || a > b || v < 0.0 {
                return Err(RetimeError::Input(format!(
                    "fixed-velocity window ({a}, {b}, ṡ = {v}) needs s_start ≤ s_end and ṡ ≥ 0"
                )));
            }
        }
        let held = windows.clone();
        Ok(FixedVelocity { windows, held })
    }

    /// The windows on `grid`: each holds from its first grid point to its last (on every
    /// segment between two of them), not on the segments across its edges, where `ṡ` moves
    /// to or from the window's; there it is not checked either. A window without two grid
    /// points holds at its one point, or nowhere.
    pub fn on_grid(mut self, grid: &[f64]) -> Self {
        self.held = self
            .windows
            .iter()
            .filter_map(|&(a, b, v)| {
                let first = grid.partition_point(|&g| g < a);
                let last = grid.partition_point(|&g| g <= b);
                (first < last).then(|| (grid[first], grid[last - 1], v))
            })
            .collect();
        self
    }

    fn velocity_at(&self, s: f64) -> Option<f64> {
        self.windows
            .iter()
            .find(|w| w.0 <= s && s <= w.1)
            .map(|w| w.2)
    }
}

impl ConstraintFamily for FixedVelocity {
    fn boxed_clone(&self) -> Option<Box<dyn ConstraintFamily>> {
        Some(Box::new(self.clone()))
    }

    fn name(&self) -> &str {
        "fixed_velocity"
    }
    fn rows_per_point(&self) -> usize {
        2
    }
    fn row_label(&self, k: usize) -> String {
        format!(
            "fixed_velocity ({})",
            if k == 0 {
                "ṡ at most"
            } else {
                "ṡ at least"
            }
        )
    }
    fn rows(&mut self, p: &PathPoint, out: &mut [Row]) {
        match self.velocity_at(p.s) {
            Some(v) => {
                out[0] = Row::new(0.0, 1.0, -v * v);
                out[1] = Row::new(0.0, -1.0, v * v);
            }
            None => {
                out[0] = Row::new(0.0, 0.0, -1.0);
                out[1] = Row::new(0.0, 0.0, -1.0);
            }
        }
    }
    /// The rows change at the window edges.
    fn rows_continuous(&self) -> bool {
        false
    }
    fn rows_bound_x_only(&self) -> bool {
        true
    }
    /// A window holds at the grid points in it (and so on every segment between two of them),
    /// not at points inside the segments across its edges.
    fn evaluates_anywhere(&self) -> bool {
        false
    }
    fn check(&mut self, p: &PathPoint, sd: f64, _sdd: f64) -> Check {
        match self.held.iter().find(|w| w.0 <= p.s && p.s <= w.1) {
            Some(&(_, _, v)) if v > 0.0 => Check::Ratio(1.0 + (sd - v).abs() / v),
            _ => Check::Unavailable,
        }
    }
    fn reads(&self) -> Reads {
        Reads::QS
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::SplinePath;
    use crate::spline::BoundaryCondition;

    /// The rows of a family point by point, as the default [`ConstraintFamily::rows_along`]
    /// writes them, into a table of `stride` rows per point from `offset`.
    fn point_by_point(
        f: &mut dyn ConstraintFamily,
        path: &SampledPath,
        on_grid: bool,
        stride: usize,
        offset: usize,
    ) -> Vec<Row> {
        let mut out = vec![Row::new(7.0, 7.0, 7.0); path.s.len() * stride];
        for (i, rows) in out.chunks_exact_mut(stride).enumerate() {
            let mut point = path.point(i);
            if !on_grid {
                point.index = None;
            }
            f.rows(&point, &mut rows[offset..offset + f.rows_per_point()]);
        }
        out
    }

    #[test]
    fn velocity_and_acceleration_rows_along_a_path_equal_their_rows_point_by_point() {
        let waypoints = [0.0, 0.3, -1.0, 0.5, 0.2, 2.0, -0.4, 0.1, 1.5];
        let path = SplinePath::new(
            &[0.0, 0.4, 1.0],
            &waypoints,
            3,
            &BoundaryCondition::NotAKnot,
        )
        .unwrap();
        let sampled = SampledPath::new(&path, &[0.0, 0.1, 0.25, 0.5, 0.8, 1.0]);
        let names: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
        // The middle joint unlimited.
        let limits = vec![1.5, f64::INFINITY, 2.0];
        let families: Vec<Box<dyn ConstraintFamily>> = vec![
            Box::new(JointVelocity::new(limits.clone(), names.clone()).unwrap()),
            Box::new(JointAcceleration::new(limits, names).unwrap()),
        ];
        for mut f in families {
            let (stride, offset) = (f.rows_per_point() + 3, 2);
            for on_grid in [true, false] {
                let want = point_by_point(f.as_mut(), &sampled, on_grid, stride, offset);
                let mut got = vec![Row::new(7.0, 7.0, 7.0); want.len()];
                f.rows_along(&sampled, on_grid, &mut got, stride, offset);
                assert_eq!(got, want, "{} (on the grid: {on_grid})", f.name());
            }
        }
    }

    #[test]
    fn velocity_rows_fold_as_they_do_one_by_one() {
        // Seeded q_s of four joints (the third unlimited, the first and last with one limit),
        // with exact ties, zeros, a NaN and an infinity among them, folded into bounds that
        // an earlier family set at some points.
        let mut state = 3u64;
        let mut uniform = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
        };
        let points = 400;
        let mut qs: Vec<f64> = (0..4 * points).map(|_| uniform()).collect();
        for i in 0..points {
            match i % 7 {
                0 => qs[4 * i + 3] = qs[4 * i],
                1 => qs[4 * i + 3] = -qs[4 * i],
                2 => qs[4 * i..4 * i + 4].fill(0.0),
                3 => qs[4 * i + 1] = 0.0,
                _ => {}
            }
        }
        let names: Vec<String> = (0..4).map(|j| format!("q{j}")).collect();
        let mut family = JointVelocity::new(vec![1.5, 2.5, f64::INFINITY, 1.5], names).unwrap();
        let earlier = |i: usize| {
            let mut bounds = XBounds::ALL;
            if i.is_multiple_of(3) {
                bounds.add(&Row::new(0.0, 1.0, -0.4 - 0.01 * (i % 11) as f64), 0);
            }
            bounds
        };
        for bad in [None, Some(f64::NAN), Some(f64::INFINITY)] {
            let mut qs = qs.clone();
            if let Some(v) = bad {
                qs[4 * 123 + 1] = v;
            }
            let sampled = SampledPath {
                nq: 4,
                nv: 4,
                s: (0..points).map(|i| i as f64).collect(),
                q: Vec::new(),
                qs,
                qss: Vec::new(),
            };
            let (stride, offset) = (6, 1);
            let mut want_rows = vec![Row::new(7.0, 7.0, 7.0); points * stride];
            family.rows_along(&sampled, true, &mut want_rows, stride, offset);
            let mut got_rows = vec![Row::new(7.0, 7.0, 7.0); points * stride];
            let mut got: Vec<XBounds> = (0..points).map(earlier).collect();
            let finite =
                family.x_only_rows_along(&sampled, true, &mut got_rows, stride, offset, &mut got);
            let bits = |rows: &[Row]| {
                rows.iter()
                    .flat_map(|r| [r.a.to_bits(), r.b.to_bits(), r.c.to_bits()])
                    .collect::<Vec<_>>()
            };
            assert!(
                bits(&got_rows) == bits(&want_rows),
                "the rows differ ({bad:?})"
            );
            assert_eq!(finite, bad.is_none());
            for (i, got) in got.iter().enumerate() {
                let mut want = earlier(i);
                for (k, r) in want_rows[i * stride + offset..][..4].iter().enumerate() {
                    want.add(r, offset + k);
                }
                let same = |a: f64, b: f64| a == b || (a.is_nan() && b.is_nan());
                assert!(
                    same(got.hi, want.hi) && same(got.lo, want.lo),
                    "point {i}: {got:?} vs {want:?}"
                );
                assert_eq!(
                    (got.hi_row(), got.lo_row(), got.fails()),
                    (want.hi_row(), want.lo_row(), want.fails()),
                    "point {i}"
                );
            }
        }
    }
}
