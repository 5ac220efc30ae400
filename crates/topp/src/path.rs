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
    /// slices row-major (`ss.len()` rows of nq, nv, nv). `q` or `qss` may be empty: then they
    /// are not wanted (a path may skip them).
    fn eval_many(&self, ss: &[f64], q: &mut [f64], qs: &mut [f64], qss: &mut [f64]) {
        let (nq, nv) = (self.nq(), self.nv());
        let (mut q_unwanted, mut qss_unwanted) = (vec![0.0; nq], vec![0.0; nv]);
        for (i, &s) in ss.iter().enumerate() {
            let q = if q.is_empty() {
                &mut q_unwanted[..]
            } else {
                &mut q[i * nq..(i + 1) * nq]
            };
            let qss = if qss.is_empty() {
                &mut qss_unwanted[..]
            } else {
                &mut qss[i * nv..(i + 1) * nv]
            };
            self.eval(s, q, &mut qs[i * nv..(i + 1) * nv], qss);
        }
    }
    /// `q_sss(s)` into `qsss` (length nv), as the limit from the side of `toward` where the
    /// third derivative jumps (a cubic spline's at its knots); `false` if the path has no
    /// third derivative (the default), which joint jerk limits need.
    fn third(&self, s: f64, toward: f64, qsss: &mut [f64]) -> bool {
        let _ = (s, toward, qsss);
        false
    }
    /// The `s` strictly inside `(from, to)` where `q_sss` may jump (a cubic spline's interior
    /// knots), ascending, appended to `out`; none by default.
    fn third_jumps(&self, from: f64, to: f64, out: &mut Vec<f64>) {
        let _ = (from, to, out);
    }
}

/// The parts of a path point that a family's rows read besides `q_s` (which a sampled path
/// always holds): a path sampled for rows that read neither holds neither.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Reads {
    pub q: bool,
    pub qss: bool,
}

impl Reads {
    /// `q`, `q_s` and `q_ss`.
    pub const ALL: Reads = Reads { q: true, qss: true };
    /// `q_s` alone.
    pub const QS: Reads = Reads {
        q: false,
        qss: false,
    };

    /// What either reads.
    pub fn or(self, other: Reads) -> Reads {
        Reads {
            q: self.q || other.q,
            qss: self.qss || other.qss,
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
    pub fn new(
        ss: &[f64],
        waypoints: &[f64],
        dof: usize,
        bc: &BoundaryCondition,
    ) -> Result<SplinePath, PathError> {
        Ok(SplinePath {
            spline: CubicSpline::new(ss, waypoints, dof, bc)?,
        })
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
    fn third(&self, s: f64, toward: f64, qsss: &mut [f64]) -> bool {
        self.spline.third(s, toward, qsss);
        true
    }
    fn third_jumps(&self, from: f64, to: f64, out: &mut Vec<f64>) {
        out.extend(self.spline.knots().iter().filter(|&&k| from < k && k < to));
    }
}

/// A path evaluated at one point, as constraint families see it.
#[derive(Clone, Copy, Debug)]
pub struct PathPoint<'a> {
    /// Grid index, or `None` off the grid (verification between grid points).
    pub index: Option<usize>,
    pub s: f64,
    /// Empty if no family at this point reads it ([`Reads`]).
    pub q: &'a [f64],
    pub qs: &'a [f64],
    /// Empty if no family at this point reads it ([`Reads`]).
    pub qss: &'a [f64],
}

/// A path sampled on a grid: `q`, `q_s`, `q_ss` at every grid point, row-major (`q` and `q_ss`
/// empty where not read, see [`SampledPath::reading`]).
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
    /// `path` at every point of `grid`, in full.
    pub fn new(path: &dyn Path, grid: &[f64]) -> SampledPath {
        SampledPath::reading(path, grid, Reads::ALL)
    }

    /// `path` at every point of `grid`: `q_s`, and what `reads` asks for.
    pub fn reading(path: &dyn Path, grid: &[f64], reads: Reads) -> SampledPath {
        let (nq, nv, n) = (path.nq(), path.nv(), grid.len());
        let mut s = spare::take(n);
        s.extend_from_slice(grid);
        // Written in full by `eval_many`.
        let q = if reads.q {
            spare::reused(n * nq, 0.0)
        } else {
            Vec::new()
        };
        let qss = if reads.qss {
            spare::reused(n * nv, 0.0)
        } else {
            Vec::new()
        };
        let mut out = SampledPath {
            nq,
            nv,
            s,
            q,
            qs: spare::reused(n * nv, 0.0),
            qss,
        };
        path.eval_many(grid, &mut out.q, &mut out.qs, &mut out.qss);
        out
    }

    pub fn point(&self, i: usize) -> PathPoint<'_> {
        PathPoint {
            index: Some(i),
            s: self.s[i],
            q: row(&self.q, i, self.nq),
            qs: row(&self.qs, i, self.nv),
            qss: row(&self.qss, i, self.nv),
        }
    }
}

/// Row `i` of `values` (rows of `width`), or nothing if `values` is empty (not read).
fn row(values: &[f64], i: usize, width: usize) -> &[f64] {
    if values.is_empty() {
        &[]
    } else {
        &values[i * width..(i + 1) * width]
    }
}

/// A grid on `[s_start, s_end]`: `n` uniform segments.
pub fn uniform_grid(path: &dyn Path, n: usize) -> Result<Vec<f64>, PathError> {
    if n == 0 {
        return Err(PathError::Shape("a grid needs at least one segment".into()));
    }
    let (a, b) = (path.s_start(), path.s_end());
    Ok((0..=n)
        .map(|i| {
            if i == n {
                b
            } else {
                a + (b - a) * i as f64 / n as f64
            }
        })
        .collect())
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
        return Err(PathError::NotIncreasing {
            index: i + 1,
            previous: grid[i],
            value: grid[i + 1],
        });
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
