//! Geometric paths `q(s)` with exact first and second derivatives.

use crate::error::PathError;
use crate::spare;
use crate::spline::{BoundaryCondition, CubicSpline};

/// A path `q(s)` on `[s_start, s_end]`. `q` has `nq` coordinates; its derivatives `q_s` and
/// `q_ss` live in the tangent space (`nv` coordinates; `nv = nq` for a joint-space path).
pub trait Path: Send + Sync {
    fn nq(&self) -> usize;
    fn nv(&self) -> usize;
    fn s_start(&self) -> f64;
    fn s_end(&self) -> f64;
    /// `q(s)`, `q_s(s)`, `q_ss(s)` into the slices (lengths nq, nv, nv), every entry written.
    fn eval(&self, s: f64, q: &mut [f64], qs: &mut [f64], qss: &mut [f64]);
    /// [`Path::eval`] at every `s` of `ss` (ascending for speed, any order allowed), into the
    /// slices row-major (`ss.len()` rows of nq, nv, nv).
    fn eval_many(&self, ss: &[f64], q: &mut [f64], qs: &mut [f64], qss: &mut [f64]) {
        let (nq, nv) = (self.nq(), self.nv());
        for (i, &s) in ss.iter().enumerate() {
            self.eval(s, &mut q[i * nq..(i + 1) * nq], &mut qs[i * nv..(i + 1) * nv], &mut qss[i * nv..(i + 1) * nv]);
        }
    }
}

/// A joint-space cubic-spline path through waypoints.
#[derive(Clone, Debug)]
pub struct SplinePath {
    spline: CubicSpline,
}

impl SplinePath {
    /// The cubic spline through `(ss[i], waypoints[i])`; `waypoints` is row-major with `dof`
    /// values per row.
    pub fn new(ss: &[f64], waypoints: &[f64], dof: usize, bc: &BoundaryCondition) -> Result<SplinePath, PathError> {
        Ok(SplinePath { spline: CubicSpline::new(ss, waypoints, dof, bc)? })
    }

    /// The path of a time-sampled trajectory `(t_i, q_i)`: `s` is the original time, so the
    /// reference timing is `ṡ = 1`.
    pub fn from_samples(t: &[f64], q: &[f64], dof: usize) -> Result<SplinePath, PathError> {
        SplinePath::new(t, q, dof, &BoundaryCondition::NotAKnot)
    }

    pub fn knots(&self) -> &[f64] {
        self.spline.knots()
    }
}

impl Path for SplinePath {
    fn nq(&self) -> usize {
        self.spline.dim()
    }
    fn nv(&self) -> usize {
        self.spline.dim()
    }
    fn s_start(&self) -> f64 {
        self.spline.knots()[0]
    }
    fn s_end(&self) -> f64 {
        *self.spline.knots().last().expect("a spline has knots")
    }
    fn eval(&self, s: f64, q: &mut [f64], qs: &mut [f64], qss: &mut [f64]) {
        self.spline.eval(s, q, qs, qss);
    }
    fn eval_many(&self, ss: &[f64], q: &mut [f64], qs: &mut [f64], qss: &mut [f64]) {
        self.spline.eval_many(ss, q, qs, qss);
    }
}

/// A path evaluated at one point, as constraint families see it.
#[derive(Clone, Copy, Debug)]
pub struct PathPoint<'a> {
    /// Grid index, or `None` off the grid (verification between grid points).
    pub index: Option<usize>,
    pub s: f64,
    pub q: &'a [f64],
    pub qs: &'a [f64],
    pub qss: &'a [f64],
}

/// A path sampled on a grid: `q`, `q_s`, `q_ss` at every grid point, row-major.
#[derive(Clone, Debug)]
pub struct SampledPath {
    pub nq: usize,
    pub nv: usize,
    pub s: Vec<f64>,
    pub q: Vec<f64>,
    pub qs: Vec<f64>,
    pub qss: Vec<f64>,
}

impl Drop for SampledPath {
    fn drop(&mut self) {
        for buffer in [&mut self.s, &mut self.q, &mut self.qs, &mut self.qss] {
            spare::keep(std::mem::take(buffer));
        }
    }
}

impl SampledPath {
    pub fn new(path: &dyn Path, grid: &[f64]) -> SampledPath {
        let (nq, nv, n) = (path.nq(), path.nv(), grid.len());
        let mut s = spare::take(n);
        s.extend_from_slice(grid);
        // Written in full by `eval_many`.
        let (q, qs, qss) = (spare::reused(n * nq, 0.0), spare::reused(n * nv, 0.0), spare::reused(n * nv, 0.0));
        let mut out = SampledPath { nq, nv, s, q, qs, qss };
        path.eval_many(grid, &mut out.q, &mut out.qs, &mut out.qss);
        out
    }

    pub fn point(&self, i: usize) -> PathPoint<'_> {
        PathPoint {
            index: Some(i),
            s: self.s[i],
            q: &self.q[i * self.nq..(i + 1) * self.nq],
            qs: &self.qs[i * self.nv..(i + 1) * self.nv],
            qss: &self.qss[i * self.nv..(i + 1) * self.nv],
        }
    }
}

/// A grid on `[s_start, s_end]`: `n` uniform segments.
pub fn uniform_grid(path: &dyn Path, n: usize) -> Result<Vec<f64>, PathError> {
    if n == 0 {
        return Err(PathError::Shape("a grid needs at least one segment".into()));
    }
    let (a, b) = (path.s_start(), path.s_end());
    Ok((0..=n).map(|i| if i == n { b } else { a + (b - a) * i as f64 / n as f64 }).collect())
}

/// Checks a user grid: strictly increasing, from `s_start` to `s_end` (to 1e-12 relative).
pub fn check_grid(path: &dyn Path, grid: &[f64]) -> Result<(), PathError> {
    if grid.len() < 2 {
        return Err(PathError::TooFewPoints(grid.len()));
    }
    if let Some(i) = grid.iter().position(|x| !x.is_finite()) {
        return Err(PathError::NonFinite(format!("grid[{i}]")));
    }
    if let Some(i) = grid.windows(2).position(|w| w[1] <= w[0]) {
        return Err(PathError::NotIncreasing { index: i + 1, previous: grid[i], value: grid[i + 1] });
    }
    let (a, b) = (path.s_start(), path.s_end());
    let tol = 1e-12 * (b - a).abs().max(1.0);
    if (grid[0] - a).abs() > tol || (grid[grid.len() - 1] - b).abs() > tol {
        return Err(PathError::Shape(format!(
            "grid spans [{}, {}] but the path spans [{a}, {b}]",
            grid[0],
            grid[grid.len() - 1]
        )));
    }
    Ok(())
}
