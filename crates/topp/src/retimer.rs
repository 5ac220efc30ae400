//! The retiming problem: a path, a grid, constraint families; solve, sample, verify.

use crate::constraints::{Check, ConstraintFamily, FixedVelocity};
use crate::error::RetimeError;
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
/// `INSIDE_CHECKS - 1` points inside each segment, the jerks at `JERK_CHECKS - 1`.
const INSIDE_SLACK: f64 = 8e-4;
const INSIDE_ROUNDS: usize = 4;
const INSIDE_CHECKS: usize = 8;
/// The jerk varies along a segment faster than the second-order limits: on kino4's P2 with
/// `|q⃛| ≤ 500` it rose from its limit at a grid point to 1.0045 times it at 1/16 of the
/// segment, and was back under it at 1/8 (within 6.8e-4 at 1 kHz with sixteenths). Between
/// the sixteenths the peak of the parabola through the largest and its neighbours is held
/// too where it exceeds the limit ([`parabola_peak`]): G1's P2 with `|q⃛| ≤ 100` peaked at
/// 1.00102 between two of them, each below 1.0008 (1.0004 with the peak held).
const JERK_CHECKS: usize = 2 * INSIDE_CHECKS;

/// The highest vertex `(x, value)` of the parabolas through the largest of `values` (at
/// `x = 0, 1, …`) on each piece between the function's jumps (at `jumps`, in `x`) and its two
/// neighbours on the piece, where concave and the largest is not at an end of `values`. Where
/// the largest is at a piece's end next to a jump, the parabola is the one through the piece's
/// last three points, and its vertex must lie between them and the jump (a peak just before or
/// after a knot of the path). `None` if no piece has one.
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
        // The piece is start..end; the jumps around it, if any.
        let (before, after) = (
            start.checked_sub(1).and_then(jump_between),
            jump_between(end - 1),
        );
        let k = (start..end).max_by(|&a, &b| values[a].total_cmp(&values[b]));
        let piece_start = start;
        start = end;
        let Some(k) = k.filter(|&k| end - piece_start >= 3 && k != 0 && k != len - 1) else {
            continue;
        };
        let c = k.clamp(piece_start + 1, end - 2);
        let (lo, hi) = match (k == piece_start, k == end - 1) {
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
    best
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
    /// checked at eighths of every segment and solved again, with rows there, where it exceeds
    /// a limit (`docs/method.md` §7), and every such family is held at the path's knots inside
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
        loop {
            let timing = match &jerk {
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
                    )?
                }
                None => {
                    if !points.is_empty() {
                        let rows = self.point_rows(&points, &knots);
                        table.set_inside(&self.grid, &points, rows);
                    }
                    let profile = solve(
                        &table,
                        &self.grid,
                        [x_start, x_end],
                        method,
                        (self.scheme, self.optimal),
                        &discontinuities,
                    )?;
                    Timing::new(profile)?
                }
            };
            if !checks || round == INSIDE_ROUNDS {
                return Ok(timing);
            }
            // A segment checked again, its points held, exceeds a limit only between them.
            let checked = self.excess_inside(&timing);
            let knots_before = knots.len();
            knots.retain(|s| checked.binary_search_by(|p| p.1.total_cmp(s)).is_err());
            let new: Vec<(usize, f64)> = checked
                .into_iter()
                .filter(|&(_, s)| points.binary_search_by(|p| p.1.total_cmp(&s)).is_err())
                .collect();
            if new.is_empty() && knots.len() == knots_before {
                return Ok(timing);
            }
            points.extend(new);
            points.sort_by(|a, b| a.1.total_cmp(&b.1));
            round += 1;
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

    /// The segments where `timing` exceeds a limit by more than [`INSIDE_SLACK`] of it at one
    /// of the points `1/INSIDE_CHECKS, 2/INSIDE_CHECKS, …` of their length (the families that
    /// evaluate any point), or of `1/JERK_CHECKS, …` with jerk limits (the joint and path
    /// jerks there, or the peak between them): all those points of each, as `(segment, s)`,
    /// ascending, and the jerk's peak where it exceeds the limit.
    fn excess_inside(&mut self, timing: &Timing) -> Vec<(usize, f64)> {
        let checked = |family: &&mut Box<dyn ConstraintFamily>| family.evaluates_anywhere();
        // The path is evaluated only for what reads it.
        let evaluate = self.jerk.joint.is_some() || self.families.iter_mut().any(|f| checked(&f));
        if !evaluate && self.jerk.path.is_none() {
            return Vec::new();
        }
        let path = self.path.as_ref();
        let (nq, nv) = (path.nq(), path.nv());
        let steps = if self.jerk.is_set() {
            JERK_CHECKS
        } else {
            INSIDE_CHECKS
        };
        let per = steps - 1;
        // The families are checked at every `stride`-th point.
        let stride = steps / INSIDE_CHECKS;
        let (mut ss, mut q, mut qs, mut qss) = (
            vec![0.0; per],
            vec![0.0; per * nq],
            vec![0.0; per * nv],
            vec![0.0; per * nv],
        );
        let mut work = vec![0.0; 2 * nv];
        let (mut end_q, mut end_qs, mut end_qss) = (vec![0.0; nq], vec![0.0; nv], vec![0.0; nv]);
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
        // The jerk ratios along a segment: at its start (from inside it), at each checked
        // point, at its end.
        let mut jerks = vec![0.0; per + 2];
        // The path's knots inside segments, where the jerk jumps; a segment's, at their place
        // among its checks.
        let inside = if self.jerk.is_set() {
            self.knots_inside()
        } else {
            Vec::new()
        };
        let mut knots = Vec::new();
        let mut out = Vec::new();
        for (i, w) in self.grid.windows(2).enumerate() {
            for (k, s) in ss.iter_mut().enumerate() {
                *s = w[0] + (w[1] - w[0]) * (k + 1) as f64 / steps as f64;
            }
            if evaluate {
                path.eval_many(&ss, &mut q, &mut qs, &mut qss);
            }
            if self.jerk.is_set() {
                for (end, s, toward) in [(0, w[0], w[1]), (per + 1, w[1], w[0])] {
                    if self.jerk.joint.is_some() {
                        path.eval(s, &mut end_q, &mut end_qs, &mut end_qss);
                    }
                    let st = timing.state_in(i, s);
                    jerks[end] = jerk_ratio(&st, s, toward, &end_qs, &end_qss, &mut work);
                }
            }
            let mut exceeds = false;
            for (k, &s) in ss.iter().enumerate() {
                let point = PathPoint {
                    index: None,
                    s,
                    q: &q[k * nq..(k + 1) * nq],
                    qs: &qs[k * nv..(k + 1) * nv],
                    qss: &qss[k * nv..(k + 1) * nv],
                };
                let st = timing.state_in(i, s);
                let mut ratio = jerk_ratio(&st, s, w[1], point.qs, point.qss, &mut work);
                jerks[k + 1] = ratio;
                let families = if (k + 1) % stride == 0 {
                    &mut self.families[..]
                } else {
                    &mut []
                };
                for family in families.iter_mut().filter(checked) {
                    let slack = family.residual_slack();
                    match family.check(&point, st.sd, st.sdd) {
                        Check::Ratio(r) => ratio = ratio.max(r),
                        Check::Residual(r) => exceeds |= slack.is_some_and(|t| r > t),
                        Check::Unavailable => {}
                    }
                }
                exceeds |= ratio > 1.0 + INSIDE_SLACK;
            }
            // The jerk's peak between its checks, from the parabola through the largest and
            // its neighbours: held there too where it exceeds the limit.
            let mut peak = None;
            if self.jerk.is_set() {
                knots.clear();
                let first = inside.partition_point(|&(segment, _)| segment < i);
                knots.extend(
                    inside[first..]
                        .iter()
                        .take_while(|&&(segment, _)| segment == i)
                        .map(|&(_, s)| (s - w[0]) / (w[1] - w[0]) * steps as f64),
                );
                peak = parabola_peak(&jerks, &knots).filter(|p| p.1 > 1.0 + INSIDE_SLACK);
            }
            if exceeds || peak.is_some() {
                out.extend(ss.iter().map(|&s| (i, s)));
            }
            if let Some((at, _)) = peak {
                out.push((i, w[0] + (w[1] - w[0]) * at / steps as f64));
            }
        }
        out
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
        // Not where convex, nor at an end.
        assert!(parabola_peak(&values.iter().map(|v| -v).collect::<Vec<_>>(), &[]).is_none());
        assert!(parabola_peak(&[0.0, 1.0, 2.0, 3.0], &[]).is_none());
        assert!(parabola_peak(&[1.0, 2.0], &[]).is_none());
    }
}
