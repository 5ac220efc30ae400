//! The retiming problem: a path, a grid, constraint families; solve, sample, verify.

use crate::constraints::{Check, ConstraintFamily, FixedVelocity};
use crate::error::RetimeError;
use crate::feasible::Row;
use crate::path::{check_grid, uniform_grid, Path, PathPoint, Reads, SampledPath};
use crate::rows::{PointRows, RowTable};
use crate::solve::{solve, Method, Scheme};
use crate::third::{Inside, InsidePoint, JerkLimits, ThirdDerivatives};
use crate::trajectory::{PathState, Timing};
use std::sync::Arc;

/// A jerk-limited solve, or one asked to hold its limits between grid points, is repeated,
/// with rows added where its result exceeds a limit by more than `INSIDE_SLACK` of it (a
/// residual by more than its family's [`ConstraintFamily::residual_slack`]) between the places
/// the rows hold it, at most `INSIDE_ROUNDS` times; the limits are checked at
/// `INSIDE_CHECKS - 1` points inside each segment, the jerks at `JERK_CHECKS - 1`. A segment
/// given rows at its checked points is checked at twice as many the next time (the new ones
/// between them), up to `2^INSIDE_LEVELS` times as many: on a coarse grid the limits can peak
/// between the points held.
const INSIDE_SLACK: f64 = 8e-4;
const INSIDE_ROUNDS: usize = 8;
const INSIDE_CHECKS: usize = 8;
const INSIDE_LEVELS: u32 = 5;
/// Each row's peak between the checks is sought where the families' ratios at the checks come
/// within `PEAK_BAND` of a limit and vary by more than `PEAK_VARIATION` of it along the segment
/// (a coarse segment: on a fine one the rows barely change from check to check, and the checks
/// bound them).
const PEAK_BAND: f64 = 0.1;
const PEAK_VARIATION: f64 = 0.01;
/// The checks next to a segment's ends, in its checks' spacing.
const EDGE: f64 = 0.125;
/// The jerk varies along a segment faster than the second-order limits: on kino4's P2 with
/// `|q⃛| ≤ 500` it rose from its limit at a grid point to 1.0045 times it at 1/16 of the
/// segment, and was back under it at 1/8 (within 6.8e-4 at 1 kHz with sixteenths). Between
/// the sixteenths the peak of the parabola through the largest and its neighbours is held
/// too where it exceeds the limit ([`parabola_peak`]): G1's P2 with `|q⃛| ≤ 100` peaked at
/// 1.00102 between two of them, each below 1.0008 (1.0004 with the peak held).
const JERK_CHECKS: usize = 2 * INSIDE_CHECKS;

/// The highest vertex `(x, value)` of the parabolas through each local maximum of `values` (at
/// `x = 0, 1, …`) and its two neighbours, on each piece between the function's jumps (at
/// `jumps`, in `x`), where concave. Where a maximum is at a piece's end, next to a jump or at
/// an end of `values` (a grid point), the parabola is the one through the piece's last three
/// points, and its vertex must lie between them and the jump or the end (a peak just before or
/// after a knot of the path, or next to a grid point). `None` if no piece has one.
fn parabola_peak(values: &[f64], jumps: &[f64]) -> Option<(f64, f64)> {
    let len = values.len();
    let jump_between = |a: usize| {
        jumps
            .iter()
            .copied()
            .find(|&x| x > a as f64 && x < (a + 1) as f64)
    };
    let mut best: Option<(f64, f64)> = None;
    let mut start = 0;
    while start < len {
        let mut end = start + 1;
        while end < len && jump_between(end - 1).is_none() {
            end += 1;
        }
        // The piece is start..end; the jumps or the ends of `values` around it.
        let before = match start {
            0 => Some(0.0),
            _ => jump_between(start - 1),
        };
        let after = match end {
            e if e == len => Some((len - 1) as f64),
            _ => jump_between(end - 1),
        };
        let piece = start..end;
        start = end;
        if piece.len() < 3 {
            continue;
        }
        let local_max = |k: usize| {
            (k == piece.start || values[k] >= values[k - 1])
                && (k + 1 == piece.end || values[k] >= values[k + 1])
        };
        for k in piece.clone().filter(|&k| local_max(k)) {
            let c = k.clamp(piece.start + 1, piece.end - 2);
            let (lo, hi) = match (k == piece.start, k + 1 == piece.end) {
                (true, _) => match before {
                    Some(x) => (x, (c + 1) as f64),
                    None => continue,
                },
                (_, true) => match after {
                    Some(x) => ((c - 1) as f64, x),
                    None => continue,
                },
                _ => ((c - 1) as f64, (c + 1) as f64),
            };
            let (left, mid, right) = (values[c - 1], values[c], values[c + 1]);
            let curvature = left - 2.0 * mid + right;
            if curvature >= 0.0 || curvature.is_nan() {
                continue;
            }
            let offset = 0.5 * (left - right) / curvature;
            let (x, value) = (c as f64 + offset, mid - 0.25 * (left - right) * offset);
            if (lo..=hi).contains(&x) && best.is_none_or(|b| value > b.1) {
                best = Some((x, value));
            }
        }
    }
    best
}

/// Each row's ratio to its limit, `(a s̈ + b ṡ²) / −c` (rows with `c < 0`; the others left as
/// they are), of the `families` with `rows_of[f] > 0` rows at `point` in the state `st`, into
/// `out` in the families' and their rows' order; `rows` is work space.
fn row_ratios(
    families: &mut [Box<dyn ConstraintFamily>],
    rows_of: &[usize],
    point: &PathPoint,
    st: &PathState,
    rows: &mut [Row],
    out: &mut [f64],
) {
    let mut out = out.iter_mut();
    for (family, &m) in families.iter_mut().zip(rows_of).filter(|(_, &m)| m > 0) {
        family.rows(point, &mut rows[..m]);
        for (row, o) in rows[..m].iter().zip(&mut out) {
            if row.c < 0.0 {
                *o = (row.a * st.sdd + row.b * st.sd * st.sd) / -row.c;
            }
        }
    }
}

/// A retiming problem. Add constraint families, then [`Retimer::solve`].
pub struct Retimer {
    path: Arc<dyn Path>,
    grid: Vec<f64>,
    families: Vec<Box<dyn ConstraintFamily>>,
    /// Windows `(s_start, s_end, ṡ)` of forced velocity, and the family that holds them.
    windows: Vec<(f64, f64, f64)>,
    windows_family: Option<usize>,
    scheme: Scheme,
    hold_between: bool,
    optimal: bool,
    jerk: JerkLimits,
    revision: u64,
}

/// The worst check of one family over a sampled trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct FamilyReport {
    pub family: String,
    pub check: Check,
    /// Path parameter of the worst sample.
    pub s: f64,
}

impl Retimer {
    /// A problem on `path` with `grid` (strictly increasing, spanning the path).
    pub fn new(path: Arc<dyn Path>, grid: Vec<f64>) -> Result<Retimer, RetimeError> {
        check_grid(path.as_ref(), &grid).map_err(|e| RetimeError::Input(e.to_string()))?;
        Ok(Retimer {
            path,
            grid,
            families: Vec::new(),
            windows: Vec::new(),
            windows_family: None,
            scheme: Scheme::default(),
            hold_between: false,
            optimal: false,
            jerk: JerkLimits::default(),
            revision: 0,
        })
    }

    /// A problem on `path` with `n` uniform segments.
    pub fn uniform(path: Arc<dyn Path>, n: usize) -> Result<Retimer, RetimeError> {
        let grid = uniform_grid(path.as_ref(), n).map_err(|e| RetimeError::Input(e.to_string()))?;
        Retimer::new(path, grid)
    }

    /// A copy of the problem: the same path, grid, families (their rows as they stand) and
    /// windows, to be changed and solved on its own. An error names a family that cannot be
    /// copied ([`ConstraintFamily::boxed_clone`]).
    pub fn try_clone(&self) -> Result<Retimer, RetimeError> {
        let families = self
            .families
            .iter()
            .map(|f| {
                f.boxed_clone().ok_or_else(|| {
                    RetimeError::Input(format!("the family '{}' cannot be copied", f.name()))
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(Retimer {
            path: self.path.clone(),
            grid: self.grid.clone(),
            families,
            windows: self.windows.clone(),
            windows_family: self.windows_family,
            scheme: self.scheme,
            hold_between: self.hold_between,
            optimal: self.optimal,
            jerk: self.jerk.clone(),
            revision: self.revision,
        })
    }

    pub fn grid(&self) -> &[f64] {
        &self.grid
    }

    pub fn path(&self) -> &Arc<dyn Path> {
        &self.path
    }

    /// How `s̈` varies on a segment ([`Scheme::ConstantSdd`] unless set).
    pub fn set_scheme(&mut self, scheme: Scheme) {
        self.scheme = scheme;
    }

    /// Whether a second-order solve holds the limits of the families that evaluate any point
    /// between grid points too (off unless set; always on with jerk limits): its result is
    /// checked at eighths of every segment and next to its ends, and solved again, with rows
    /// there, where it exceeds a limit, such a segment checked at twice as many points the next
    /// time (`docs/method.md` §7); and every such family is held at the path's knots inside
    /// segments ([`ConstraintFamily::held_at_knots`]). With a constant `s̈` only:
    /// [`Retimer::solve`] refuses it with [`Scheme::LinearSdd`].
    pub fn set_hold_between(&mut self, on: bool) {
        self.hold_between = on;
    }

    /// Whether a solve with a constant `s̈` finds the exact optimum of its discretisation
    /// where the greedy forward pass may miss it (off unless set): where a stage's top is
    /// steep ([`crate::Profile::steep`]), a convex program on the grid's `ṡ²`, whose profile a
    /// forward pass then follows within every stage's bounds (`docs/method.md` §7). Shorter
    /// there (up to 35 % on 20 segments, 0.15 % on 100), at the cost of the program (1.2–1.6
    /// times the solve on a humanoid at N = 1000, about 20 times on a manipulator's). Where the
    /// program fails, the solve returns [`RetimeError::Solver`]. Without it, the program is
    /// solved only where the greedy profile stops inside the path after a steep top (the
    /// stairs scene's P2 at six points; a profile at rest on a whole segment too), and the
    /// greedy profile stands where it fails. [`Retimer::solve`] refuses it with
    /// [`Scheme::LinearSdd`].
    pub fn set_optimal(&mut self, on: bool) {
        self.optimal = on;
    }

    /// Limits every joint's jerk `|q⃛_j| ≤ jmax[j]` (units of `q` per s³, one per DoF of the
    /// velocity, in its order; `f64::INFINITY` leaves a DoF free, such as a floating base's):
    /// the solve becomes third order (`docs/method.md` §10). Needs a path with a third
    /// derivative.
    pub fn set_joint_jerk_limits(&mut self, jmax: Vec<f64>) -> Result<(), RetimeError> {
        if jmax.len() != self.path.nv() {
            return Err(RetimeError::Input(format!(
                "joint jerk limits: {} values for {} joints",
                jmax.len(),
                self.path.nv()
            )));
        }
        if let Some(j) = jmax.iter().position(|v| v.is_nan() || *v <= 0.0) {
            return Err(RetimeError::Input(format!(
                "joint jerk limit {j} must be positive, got {}",
                jmax[j]
            )));
        }
        if jmax.iter().all(|v| v.is_infinite()) {
            return Err(RetimeError::Input(
                "joint jerk limits: every one is infinite (no limit)".into(),
            ));
        }
        let mut probe = vec![0.0; self.path.nv()];
        if !self
            .path
            .third(self.path.s_start(), self.path.s_end(), &mut probe)
        {
            return Err(RetimeError::Input(
                "joint jerk limits need a path with a third derivative (a spline)".into(),
            ));
        }
        self.jerk.joint = Some(jmax);
        self.revision += 1;
        Ok(())
    }

    /// Limits the path jerk `|s⃛| ≤ j` (units of `s` per s³): the solve becomes third order.
    pub fn set_path_jerk_limit(&mut self, j: f64) -> Result<(), RetimeError> {
        if !(j.is_finite() && j > 0.0) {
            return Err(RetimeError::Input(format!(
                "the path jerk limit must be positive and finite, got {j}"
            )));
        }
        self.jerk.path = Some(j);
        self.revision += 1;
        Ok(())
    }

    /// The jerk limits set, if any.
    pub fn jerk_limits(&self) -> &JerkLimits {
        &self.jerk
    }

    /// Adds a constraint family. Refused: a family whose name another one has (reports are
    /// by name), or whose rows were made on another grid ([`ConstraintFamily::grid`]).
    pub fn add(&mut self, family: Box<dyn ConstraintFamily>) -> Result<(), RetimeError> {
        let name = family.name();
        if self.families.iter().any(|f| f.name() == name) {
            return Err(RetimeError::Input(format!(
                "a constraint family named '{name}' is already added"
            )));
        }
        if let Some(grid) = family.grid() {
            if grid != self.grid.as_slice() {
                return Err(RetimeError::Input(format!(
                    "the rows of '{name}' were made on a grid of {} points that is not this \
                     retimer's ({} points): make them on retimer.grid()",
                    grid.len(),
                    self.grid.len()
                )));
            }
        }
        self.families.push(family);
        self.revision += 1;
        Ok(())
    }

    /// Counts the changes to the constraints (families added, windows fixed): a timing solved
    /// at one revision is verified against the constraints it was solved for only while the
    /// revision is unchanged.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Forces `ṡ = sd` on `[s_start, s_end]` (one [`FixedVelocity`] family holds all windows).
    pub fn fix_velocity(&mut self, s_start: f64, s_end: f64, sd: f64) -> Result<(), RetimeError> {
        let mut windows = self.windows.clone();
        windows.push((s_start, s_end, sd));
        let family = Box::new(FixedVelocity::new(windows.clone())?.on_grid(&self.grid));
        self.windows = windows;
        self.revision += 1;
        match self.windows_family {
            Some(k) => self.families[k] = family,
            None => {
                self.windows_family = Some(self.families.len());
                self.families.push(family);
            }
        }
        Ok(())
    }

    /// The row table of all families on the grid (the path sampled for what they read).
    pub fn rows(&mut self) -> RowTable {
        let reads = |on_midpoints: bool| {
            self.families
                .iter()
                .filter(|f| !on_midpoints || f.on_segment_midpoints())
                .fold(Reads::QS, |r, f| r.or(f.reads()))
        };
        let sampled = SampledPath::reading(self.path.as_ref(), &self.grid, reads(false));
        let middles: Vec<f64> = self.grid.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
        let midpoints = SampledPath::reading(self.path.as_ref(), &middles, reads(true));
        RowTable::build(&sampled, &midpoints, &mut self.families)
    }

    /// The time-optimal timing from `ṡ(start) = sd_start` to `ṡ(end) = sd_end`. With jerk
    /// limits it is third order (`crate::third`): its result is checked inside every segment
    /// and solved again, with rows where it exceeds a limit there (`docs/method.md` §10).
    /// Without, the rows of the families that evaluate any point hold at the path's knots
    /// inside segments too, and with a constant `s̈` between grid points, as with jerk limits,
    /// if [`Retimer::set_hold_between`] asks (§7).
    pub fn solve(
        &mut self,
        sd_start: f64,
        sd_end: f64,
        method: Method,
    ) -> Result<Timing, RetimeError> {
        for (name, v) in [("sd_start", sd_start), ("sd_end", sd_end)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(RetimeError::Input(format!(
                    "{name} must be finite and non-negative, got {v}"
                )));
            }
        }
        if self.hold_between && self.scheme != Scheme::ConstantSdd && !self.jerk.is_set() {
            return Err(RetimeError::Input(
                "limits are held between grid points with a constant s̈ per segment only".into(),
            ));
        }
        if self.optimal && self.scheme != Scheme::ConstantSdd && !self.jerk.is_set() {
            return Err(RetimeError::Input(
                "the optimum is solved for with a constant s̈ per segment only".into(),
            ));
        }
        // Where the rows jump (support switches): grid points, so that the state there meets
        // the rows of both sides.
        let mut discontinuities = Vec::new();
        for family in &self.families {
            for s in family.discontinuities() {
                let tolerance = 1e-9 * (1.0 + s.abs());
                let at = self.grid.partition_point(|&g| g < s - tolerance);
                match self.grid.get(at) {
                    Some(&g) if (g - s).abs() <= tolerance => discontinuities.push(at),
                    _ => {
                        return Err(RetimeError::Input(format!(
                            "'{}' switches at s = {s}, which is not a grid point: put its \
                             switches on the grid",
                            family.name()
                        )))
                    }
                }
            }
        }
        let table = self.rows();
        let (x_start, x_end) = (sd_start * sd_start, sd_end * sd_end);
        // Third order: the second-order optimum, where the jerk rows are first linearised, and
        // the path data the jerk rows read.
        let jerk = if self.jerk.is_set() {
            // Every jerk-limited timing crawls through a stop of the second-order profile inside
            // the path (`docs/method.md` §10): where a greedy one stops after a steep top, this
            // is the optimum, which may not (§7).
            let second = solve(
                &table,
                &self.grid,
                [x_start, x_end],
                method,
                (Scheme::ConstantSdd, self.optimal),
                &discontinuities,
            )?;
            let sampled = SampledPath::new(self.path.as_ref(), &self.grid);
            let middles: Vec<f64> = self.grid.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
            let middles = SampledPath::new(self.path.as_ref(), &middles);
            let third = self.jerk.joint.is_some().then(|| self.third_derivatives());
            Some((second, sampled, middles, third))
        } else {
            None
        };
        // Rows at the knots inside segments. With jerk limits, or if asked, then where the
        // result exceeds a limit between the places its rows hold it (on a coarse grid, where
        // the path's derivatives vary much along a segment), rows at every checked point of the
        // segment, and the solve again (`docs/method.md` §7, §10).
        let checks = jerk.is_some() || self.hold_between;
        let mut table = table;
        let mut points = self.knots_inside();
        // The knots that only the families held at knots hold: all of them, unless the limits
        // are held between grid points (where every family holds them), and none a check asked
        // for.
        let mut knots: Vec<f64> = if checks {
            Vec::new()
        } else {
            points.iter().map(|p| p.1).collect()
        };
        let mut round = 0;
        // Per segment, how many times its checks have been doubled.
        let mut levels = vec![0u32; self.grid.len() - 1];
        // The result of the rounds so far whose largest ratio to a limit at the checks (a
        // family judged by a ratio, or a jerk) was the least, with that ratio: it stands should
        // a later round's solve fail.
        let mut least: Option<(Timing, f64)> = None;
        // Should a round's solve fail, it is solved again once on the points before it and, of
        // its new ones, those at the evenly spaced checks of the first level only (no peaks,
        // nor points by the ends or between those checks): fewer rows, where more can leave
        // the LPs unconverged on a crawling profile.
        let mut retry: Option<Vec<(usize, f64)>> = None;
        let base = self.first_level_checks();
        loop {
            let solved = match &jerk {
                Some((second, sampled, middles, third)) => {
                    let inside = Inside {
                        points: points
                            .iter()
                            .map(|&(i, s)| self.inside_point(i, s))
                            .collect(),
                        rows: self.point_rows(&points, &knots),
                    };
                    crate::third::solve(
                        &table,
                        &self.grid,
                        sampled,
                        middles,
                        third.as_ref(),
                        &inside,
                        &self.jerk,
                        x_start,
                        x_end,
                        second,
                    )
                }
                None => {
                    if !points.is_empty() {
                        let rows = self.point_rows(&points, &knots);
                        table.set_inside(&self.grid, &points, rows);
                    }
                    solve(
                        &table,
                        &self.grid,
                        [x_start, x_end],
                        method,
                        (self.scheme, self.optimal),
                        &discontinuities,
                    )
                    .and_then(Timing::new)
                }
            };
            let timing = match (solved, retry.take(), least.take()) {
                (Ok(timing), _, kept) => {
                    least = kept;
                    timing
                }
                (Err(_), Some(fewer), kept) => {
                    (points, least) = (fewer, kept);
                    continue;
                }
                (Err(_), None, Some((kept, _))) => return Ok(kept),
                (Err(e), None, None) => return Err(e),
            };
            if !checks || round == INSIDE_ROUNDS {
                return Ok(timing);
            }
            // A segment checked again, its points held, exceeds a limit only between them.
            let (checked, excess) = self.excess_inside(&timing, &mut levels);
            let knots_before = knots.len();
            knots.retain(|s| checked.binary_search_by(|p| p.1.total_cmp(s)).is_err());
            let new: Vec<(usize, f64)> = checked
                .into_iter()
                .filter(|&(_, s)| points.binary_search_by(|p| p.1.total_cmp(&s)).is_err())
                .collect();
            if new.is_empty() && knots.len() == knots_before {
                return Ok(timing);
            }
            if least.as_ref().is_none_or(|(_, e)| excess < *e) {
                least = Some((timing, excess));
            }
            let grid = &self.grid;
            let first_level = |&&(i, s): &&(usize, f64)| {
                let x = (s - grid[i]) / (grid[i + 1] - grid[i]) * base as f64;
                (x - x.round()).abs() < 1e-9
            };
            let mut fewer = points.clone();
            fewer.extend(new.iter().filter(first_level));
            fewer.sort_by(|a, b| a.1.total_cmp(&b.1));
            retry = (fewer.len() < points.len() + new.len()).then_some(fewer);
            points.extend(new);
            points.sort_by(|a, b| a.1.total_cmp(&b.1));
            round += 1;
        }
    }

    /// The parts of a segment checked at the first level ([`Retimer::excess_inside`]): the
    /// jerks' with jerk limits, the other families' without.
    fn first_level_checks(&self) -> usize {
        if self.jerk.is_set() {
            JERK_CHECKS
        } else {
            INSIDE_CHECKS
        }
    }

    /// The rows at `points` (`(segment, s)`, ascending) of the families that evaluate any
    /// point; at those in `knots` (ascending), of the families held at knots only.
    fn point_rows(&mut self, points: &[(usize, f64)], knots: &[f64]) -> PointRows {
        let s: Vec<f64> = points.iter().map(|&(_, s)| s).collect();
        let at_knot: Vec<bool> = s
            .iter()
            .map(|s| knots.binary_search_by(|k| k.total_cmp(s)).is_ok())
            .collect();
        let at = SampledPath::reading(self.path.as_ref(), &s, Reads::ALL);
        PointRows::build(&at, &mut self.families, &at_knot)
    }

    /// Where the path's `q_sss` may jump strictly inside a grid segment ([`Path::third_jumps`]
    /// off the grid points, where the segments' own rows hold each side): `(segment, s)`,
    /// ascending.
    fn knots_inside(&self) -> Vec<(usize, f64)> {
        let n = self.grid.len() - 1;
        let mut at = Vec::new();
        self.path.third_jumps(self.grid[0], self.grid[n], &mut at);
        at.into_iter()
            .map(|s| (self.grid.partition_point(|&g| g <= s) - 1, s))
            .filter(|&(segment, s)| s > self.grid[segment])
            .collect()
    }

    /// `q_sss` at both ends and the middle of every segment, from inside it.
    fn third_derivatives(&self) -> ThirdDerivatives {
        let n = self.grid.len() - 1;
        let nv = self.path.nv();
        let mut out = ThirdDerivatives {
            start: vec![0.0; n * nv],
            end: vec![0.0; n * nv],
            middle: vec![0.0; n * nv],
        };
        for (i, w) in self.grid.windows(2).enumerate() {
            let at = i * nv..(i + 1) * nv;
            self.path.third(w[0], w[1], &mut out.start[at.clone()]);
            self.path.third(w[1], w[0], &mut out.end[at.clone()]);
            self.path
                .third(0.5 * (w[0] + w[1]), w[1], &mut out.middle[at]);
        }
        out
    }

    /// The path at `s` inside `segment`, `q_sss` from both sides (zero on a path without it).
    fn inside_point(&self, segment: usize, s: f64) -> InsidePoint {
        let nv = self.path.nv();
        let mut point = InsidePoint {
            segment,
            s,
            qs: vec![0.0; nv],
            qss: vec![0.0; nv],
            below: vec![0.0; nv],
            above: vec![0.0; nv],
        };
        let mut q = vec![0.0; self.path.nq()];
        self.path.eval(s, &mut q, &mut point.qs, &mut point.qss);
        self.path.third(s, self.grid[segment], &mut point.below);
        self.path.third(s, self.grid[segment + 1], &mut point.above);
        point
    }

    /// The points of the segments where `timing` may exceed a limit between the places its rows
    /// hold it, as `(segment, s)`, ascending; `levels` holds each segment's level. A segment of
    /// level `l` is checked at `1/c, 2/c, …` of its length, `c = INSIDE_CHECKS · 2^l` (the
    /// families that evaluate any point), or `c = JERK_CHECKS · 2^l` with jerk limits (the
    /// joint and path jerks; the families at every other point), and an eighth of that spacing
    /// from each end. It is returned where one of those exceeds its limit by more than
    /// [`INSIDE_SLACK`], or the parabola through a local maximum and its neighbours does
    /// ([`parabola_peak`]: of the jerk, and of each family row's ratio to its limit): all its
    /// checked points and that peak, its level one up (at most [`INSIDE_LEVELS`]), so that the
    /// next check looks between the points held.
    fn excess_inside(&mut self, timing: &Timing, levels: &mut [u32]) -> (Vec<(usize, f64)>, f64) {
        let checked = |family: &&mut Box<dyn ConstraintFamily>| family.evaluates_anywhere();
        // The path is evaluated only for what reads it.
        let evaluate = self.jerk.joint.is_some() || self.families.iter_mut().any(|f| checked(&f));
        if !evaluate && self.jerk.path.is_none() {
            return (Vec::new(), 0.0);
        }
        let path = self.path.as_ref();
        let (nq, nv) = (path.nq(), path.nv());
        // The largest ratio to a limit at a check or a peak.
        let mut worst = 0.0f64;
        let jerk_set = self.jerk.is_set();
        let base = self.first_level_checks();
        // The families are checked at every `stride`-th point.
        let stride = base / INSIDE_CHECKS;
        let (mut ss, mut q, mut qs, mut qss) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut states = Vec::new();
        let mut work = vec![0.0; 2 * nv];
        // The worst jerk ratio at the state `st` at `s` (`q_sss` from `toward`'s side).
        let limits = &self.jerk;
        let jerk_ratio = |st: &PathState,
                          s: f64,
                          toward: f64,
                          qs: &[f64],
                          qss: &[f64],
                          work: &mut [f64]|
         -> f64 {
            let mut ratio = limits.path.map_or(0.0, |j| st.sddd.abs() / j);
            if let Some(jmax) = &limits.joint {
                let (qsss, jerk) = work.split_at_mut(nv);
                path.third(s, toward, qsss);
                crate::trajectory::jerk_of(st, qs, qss, qsss, jerk);
                for (v, limit) in jerk.iter().zip(jmax) {
                    ratio = ratio.max(v.abs() / limit);
                }
            }
            ratio
        };
        // The jerk ratio at each evenly spaced point, the segment's ends included.
        let mut jerks = Vec::new();
        // Each family row's ratio to its limit at the families' evenly spaced points, row by
        // row (their largest has kinks where it passes from one row to another, which a
        // parabola through it does not follow).
        let mut rows_of: Vec<usize> = vec![0; self.families.len()];
        let mut row_buf = Vec::new();
        // Whether each family is judged by a ratio (only those rows are followed: the others,
        // contact polygons among them, are residuals, and their rows cost much per point).
        let mut by_ratio = vec![false; self.families.len()];
        let (mut ratios, mut row_values) = (Vec::new(), Vec::new());
        // The path's knots inside segments, where the jerk jumps; a segment's, at their place
        // among its checks.
        let inside = self.knots_inside();
        let mut knots = Vec::new();
        let over = |p: &(f64, f64)| p.1 > 1.0 + INSIDE_SLACK;
        let mut out = Vec::new();
        for (i, w) in self.grid.windows(2).enumerate() {
            let steps = base << levels[i];
            // The checked points: `steps + 1` evenly spaced from end to end, then one an eighth
            // of their spacing from each end (a limit held at a grid point can peak just inside
            // the segment, closer to it than the first point).
            let at = |x: f64| w[0] + (w[1] - w[0]) * x / steps as f64;
            ss.clear();
            ss.extend((0..=steps).map(|k| at(k as f64)));
            ss.extend([at(EDGE), at(steps as f64 - EDGE)]);
            let checks = ss.len();
            q.resize(checks * nq, 0.0);
            qs.resize(checks * nv, 0.0);
            qss.resize(checks * nv, 0.0);
            if evaluate {
                path.eval_many(&ss, &mut q, &mut qs, &mut qss);
            }
            let point = |k: usize| PathPoint {
                index: None,
                s: ss[k],
                q: &q[k * nq..(k + 1) * nq],
                qs: &qs[k * nv..(k + 1) * nv],
                qss: &qss[k * nv..(k + 1) * nv],
            };
            states.clear();
            states.extend(ss.iter().map(|&s| timing.state_in(i, s)));
            jerks.clear();
            let (mut exceeds, mut largest, mut smallest) = (false, 0.0f64, f64::INFINITY);
            for (k, st) in states.iter().enumerate() {
                let p = point(k);
                let even = k <= steps;
                let mut ratio = 0.0f64;
                if jerk_set {
                    let toward = if k == steps { w[0] } else { w[1] };
                    ratio = jerk_ratio(st, p.s, toward, p.qs, p.qss, &mut work);
                    if even {
                        jerks.push(ratio);
                    }
                }
                // The families at the evenly spaced points inside and the two by the ends (at
                // the ends, grid points, their rows hold).
                let end = k == 0 || k == steps;
                if !even || (k % stride == 0 && !end) {
                    // The families' largest ratio here.
                    let mut here = f64::NEG_INFINITY;
                    let families = self.families.iter_mut().zip(&mut by_ratio);
                    for (family, by_ratio) in families.filter(|(f, _)| checked(f)) {
                        let slack = family.residual_slack();
                        match family.check(&p, st.sd, st.sdd) {
                            Check::Ratio(r) => {
                                (ratio, here) = (ratio.max(r), here.max(r));
                                *by_ratio = true;
                            }
                            Check::Residual(r) => exceeds |= slack.is_some_and(|t| r > t),
                            Check::Unavailable => {}
                        }
                    }
                    if here.is_finite() {
                        (largest, smallest) = (largest.max(here), smallest.min(here));
                    }
                }
                exceeds |= ratio > 1.0 + INSIDE_SLACK;
                worst = worst.max(ratio);
            }
            knots.clear();
            let first = inside.partition_point(|&(segment, _)| segment < i);
            knots.extend(
                inside[first..]
                    .iter()
                    .take_while(|&&(segment, _)| segment == i)
                    .map(|&(_, s)| (s - w[0]) / (w[1] - w[0]) * steps as f64),
            );
            let jerk_peak = parabola_peak(&jerks, &knots).filter(over);
            // The rows' peaks, on a coarse segment near a limit (PEAK_BAND, PEAK_VARIATION).
            // The rows do not jump at the knots (their `q_ss` kinks there).
            let mut row_peak: Option<(f64, f64)> = None;
            if largest > 1.0 - PEAK_BAND && largest - smallest > PEAK_VARIATION {
                for ((m, family), &ratio) in rows_of.iter_mut().zip(&self.families).zip(&by_ratio) {
                    *m = if ratio { family.rows_per_point() } else { 0 };
                }
                row_buf.resize(rows_of.iter().copied().max().unwrap_or(0), Row::default());
                // Point by point, then each row's values gathered.
                let rows = rows_of.iter().sum::<usize>();
                ratios.clear();
                for k in (0..=steps).step_by(stride) {
                    let from = ratios.len();
                    ratios.resize(from + rows, f64::NEG_INFINITY);
                    let (p, st) = (point(k), &states[k]);
                    let here = &mut ratios[from..];
                    row_ratios(&mut self.families, &rows_of, &p, st, &mut row_buf, here);
                }
                for r in 0..rows {
                    row_values.clear();
                    row_values.extend(ratios.iter().skip(r).step_by(rows));
                    // A vertex lies at most half the values' range above their largest.
                    let (lo, hi) = row_values
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                            (lo.min(v), hi.max(v))
                        });
                    if !(lo.is_finite() && hi + 0.5 * (hi - lo) > 1.0 + INSIDE_SLACK) {
                        continue;
                    }
                    let peak = parabola_peak(&row_values, &[]).filter(over);
                    if let Some((x, v)) = peak.filter(|p| row_peak.is_none_or(|b| p.1 > b.1)) {
                        row_peak = Some((x * stride as f64, v));
                    }
                }
            }
            for (_, v) in jerk_peak.iter().chain(&row_peak) {
                worst = worst.max(*v);
            }
            let peaks = jerk_peak.into_iter().chain(row_peak);
            let mut peaks = peaks.peekable();
            if exceeds || peaks.peek().is_some() {
                // The points inside (not the ends, whose rows hold already).
                let inside_points = ss[1..steps].iter().chain(&ss[steps + 1..]);
                out.extend(inside_points.map(|&s| (i, s)));
                levels[i] = (levels[i] + 1).min(INSIDE_LEVELS);
            }
            out.extend(peaks.map(|(x, _)| (i, at(x))));
        }
        out.sort_by(|a, b| a.1.total_cmp(&b.1));
        (out, worst)
    }

    /// Re-evaluates every family on the trajectory sampled every `dt` and at every grid point,
    /// and returns each family's worst check.
    pub fn verify(&mut self, timing: &Timing, dt: f64) -> Result<Vec<FamilyReport>, RetimeError> {
        let mut times = timing.sample_times(dt)?;
        times.extend_from_slice(&timing.t);
        let (nq, nv) = (self.path.nq(), self.path.nv());
        let (mut q, mut qs, mut qss) = (vec![0.0; nq], vec![0.0; nv], vec![0.0; nv]);
        let mut reports: Vec<FamilyReport> = self
            .families
            .iter()
            .map(|f| FamilyReport {
                family: f.name().to_string(),
                check: Check::Unavailable,
                s: 0.0,
            })
            .collect();
        let on_grid = times.len() - timing.t.len();
        for (k, &t) in times.iter().enumerate() {
            let (index, st) = if k >= on_grid {
                // Grid points: the exact stored state (and the incoming segment's s̈ too).
                let i = k - on_grid;
                let segments = timing.profile.u.len();
                let u = if i < segments {
                    timing.profile.sdd_start(i)
                } else {
                    timing.profile.sdd_end(i - 1)
                };
                (
                    Some(i),
                    crate::trajectory::PathState {
                        s: self.grid[i],
                        sd: timing.sd[i],
                        sdd: u,
                        sddd: 0.0,
                    },
                )
            } else {
                (None, timing.state_at(t))
            };
            self.path.eval(st.s, &mut q, &mut qs, &mut qss);
            let point = PathPoint {
                index,
                s: st.s,
                q: &q,
                qs: &qs,
                qss: &qss,
            };
            let incoming = index
                .filter(|&i| i > 0 && i < timing.profile.u.len())
                .map(|i| timing.profile.sdd_end(i - 1));
            for (f, report) in self.families.iter_mut().zip(reports.iter_mut()) {
                let mut merge = |check: Check| {
                    if worse(check, report.check) {
                        report.check = check;
                        report.s = st.s;
                    }
                };
                merge(f.check(&point, st.sd, st.sdd));
                if let Some(u) = incoming {
                    merge(f.check(&point, st.sd, u));
                }
            }
        }
        if self.jerk.is_set() {
            reports.extend(self.verify_jerk(timing, &times[..on_grid]));
        }
        Ok(reports)
    }

    /// The worst joint jerk ratio `max |q⃛_j| / jmax_j` ("jerk") and path jerk ratio
    /// `|s⃛| / j` ("path jerk") at `times` and at every grid point with both segments' `s⃛`.
    fn verify_jerk(&self, timing: &Timing, times: &[f64]) -> Vec<FamilyReport> {
        let path = self.path.as_ref();
        let nv = path.nv();
        let mut work = [
            vec![0.0; path.nq()],
            vec![0.0; nv],
            vec![0.0; nv],
            vec![0.0; nv],
        ];
        let mut jerk = vec![0.0; nv];
        let (mut joint, mut joint_s) = (0.0f64, 0.0);
        let (mut along, mut along_s) = (0.0f64, 0.0);
        let mut check = |st: &crate::trajectory::PathState, toward: f64| {
            if let Some(j) = self.jerk.path {
                if st.sddd.abs() / j > along {
                    along = st.sddd.abs() / j;
                    along_s = st.s;
                }
            }
            if let Some(jmax) = &self.jerk.joint {
                if crate::trajectory::joint_jerk(path, st, toward, &mut work, &mut jerk) {
                    for (v, limit) in jerk.iter().zip(jmax) {
                        if v.abs() / limit > joint {
                            joint = v.abs() / limit;
                            joint_s = st.s;
                        }
                    }
                }
            }
        };
        let (start, end) = (path.s_start(), path.s_end());
        for &t in times {
            let st = timing.state_at(t);
            check(&st, if st.s < end { end } else { start });
        }
        let n = self.grid.len() - 1;
        for i in 0..n {
            // Segment i at both its ends, with its own s⃛ and q_sss from inside it.
            let (first, last) = timing.sddd_at_ends(i);
            let p = &timing.profile;
            let (a, b) = (self.grid[i], self.grid[i + 1]);
            let at = |s, sd, sdd, sddd| crate::trajectory::PathState { s, sd, sdd, sddd };
            check(&at(a, timing.sd[i], p.sdd_start(i), first), b);
            check(&at(b, timing.sd[i + 1], p.sdd_end(i), last), a);
        }
        let mut out = Vec::new();
        if self.jerk.joint.is_some() {
            out.push(FamilyReport {
                family: "jerk".into(),
                check: Check::Ratio(joint),
                s: joint_s,
            });
        }
        if self.jerk.path.is_some() {
            out.push(FamilyReport {
                family: "path jerk".into(),
                check: Check::Ratio(along),
                s: along_s,
            });
        }
        out
    }
}

fn worse(a: Check, b: Check) -> bool {
    match (a, b) {
        (Check::Unavailable, _) => false,
        (_, Check::Unavailable) => true,
        (Check::Ratio(x), Check::Ratio(y)) | (Check::Residual(x), Check::Residual(y)) => x > y,
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::parabola_peak;

    #[test]
    fn the_peak_of_a_parabola_is_found_between_samples() {
        // 1 − (x − 2.3)² at x = 0 … 4: the peak at 2.3, of value 1.
        let values: Vec<f64> = (0..5).map(|x| 1.0 - (x as f64 - 2.3).powi(2)).collect();
        let (x, value) = parabola_peak(&values, &[]).unwrap();
        assert!((x - 2.3).abs() < 1e-12 && (value - 1.0).abs() < 1e-12);
        // Across a jump at 2.9, from the three points before it (the peak lies before the
        // jump); not where the jump comes first (at 2.1: the points after it are two).
        let (x, value) = parabola_peak(&values, &[2.9]).unwrap();
        assert!((x - 2.3).abs() < 1e-12 && (value - 1.0).abs() < 1e-12);
        assert!(parabola_peak(&values, &[2.1]).is_none());
        // The same from the right: 1 − (x − 1.7)² with a jump at 1.1, from the points after it.
        let mirrored: Vec<f64> = (0..5).map(|x| 1.0 - (x as f64 - 1.7).powi(2)).collect();
        let (x, _) = parabola_peak(&mirrored, &[1.1]).unwrap();
        assert!((x - 1.7).abs() < 1e-12);
        // Two pieces: the higher vertex.
        let two: Vec<f64> = (0..9)
            .map(|x| {
                let x = x as f64;
                if x < 4.5 {
                    0.5 - (x - 2.2).powi(2)
                } else {
                    1.0 - (x - 6.4).powi(2)
                }
            })
            .collect();
        let (x, value) = parabola_peak(&two, &[4.5]).unwrap();
        assert!((x - 6.4).abs() < 1e-12 && (value - 1.0).abs() < 1e-12);
        // Largest at an end of the samples, as at a grid point: from the last three, the peak
        // between the last two.
        let end: Vec<f64> = (0..5).map(|x| 1.0 - (x as f64 - 3.6).powi(2)).collect();
        let (x, value) = parabola_peak(&end, &[]).unwrap();
        assert!((x - 3.6).abs() < 1e-12 && (value - 1.0).abs() < 1e-12);
        let start: Vec<f64> = end.iter().rev().copied().collect();
        let (x, _) = parabola_peak(&start, &[]).unwrap();
        assert!((x - 0.4).abs() < 1e-12);
        // A local maximum below the largest sample: the vertex of the parabola through 0.9,
        // 0.91 and 0.2, at x = 3 − 0.35 / 0.72 (the largest, at the end, is convex there).
        let (x, value) = parabola_peak(&[0.0, 0.5, 0.9, 0.91, 0.2, 0.3, 0.95], &[]).unwrap();
        assert!((x - (3.0 - 0.35 / 0.72)).abs() < 1e-12);
        assert!((value - (0.91 + 0.7 * 0.35 / (4.0 * 0.72))).abs() < 1e-12);
        // Not where convex, nor beyond the samples.
        assert!(parabola_peak(&values.iter().map(|v| -v).collect::<Vec<_>>(), &[]).is_none());
        assert!(parabola_peak(&[0.0, 1.0, 2.0, 3.0], &[]).is_none());
        assert!(parabola_peak(&[1.0, 2.0], &[]).is_none());
    }
}
