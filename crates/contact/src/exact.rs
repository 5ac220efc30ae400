//! Exact contact stability: the set of `(s̈, ṡ²)` for which some contact force satisfies the
//! base equations, friction, `f_min` and the torque limits is the projection of a polytope in
//! `(s̈, ṡ², f)` onto a plane — a convex polygon per path point. It is computed by Bretl and
//! Lall's iterative projection: support points in a few directions, then one LP per edge
//! of the current inner polygon in the edge's outward normal, until no edge moves out by
//! more than [`TOL`] of the polygon's extent. The result is an inner approximation (each vertex
//! is an LP solution, so feasible), exact up to that tolerance.

use crate::base::BaseSolution;
use crate::dynamics::Evaluator;
use crate::lp::{DenseProblem, Outcome};
use crate::simplex::{push_bounds, Simplex, Status};
use crate::system::{Actuation, PhaseSystem};
use topp::Row;

/// Caps of the projection: `|s̈| ≤ U_CAP`, `ṡ² ≤ X_CAP` (a 100-fold speed-up of the reference).
pub const U_CAP: f64 = 1e4;
pub const X_CAP: f64 = 1e4;
/// Bound on each nullspace coordinate of the forces, times the robot's weight.
const Z_CAP: f64 = 100.0;
/// Largest number of polygon edges (refinement stops there, still an inner approximation).
pub const MAX_EDGES: usize = 48;
/// Refinement stops when no edge moves out by more than `TOL` times the polygon's extent.
pub const TOL: f64 = 1e-5;

/// Why the polygon is empty.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Empty {
    /// No force at any `(s̈, ṡ²)`.
    Infeasible,
    /// The base equations cannot be carried (fewer than three contact points) or the LP
    /// failed numerically.
    Failed,
}

/// Per-thread workspace of the projection.
#[derive(Default)]
pub struct Projector {
    base: BaseSolution,
    lp: Simplex,
    g: Vec<f64>,
    h: Vec<f64>,
    bounds: Vec<(usize, usize)>,
    scratch: [Vec<f64>; 4],
    column: Vec<f64>,
    /// The fallback for LPs the simplex fails on numerically.
    clarabel: Option<DenseProblem>,
    /// LPs solved so far, and how many needed a cold restart (or Clarabel).
    pub lps: usize,
    pub fallbacks: usize,
}

impl Projector {
    /// The polygon's counter-clockwise vertices `(s̈, ṡ²)` for the system `sys` and the
    /// coefficients in `eval`; `weight` (N) scales the force bounds.
    ///
    /// The LP is in `w = (s̈, ṡ², z)` with the forces `f = F_a s̈ + F_b ṡ² + F_g + N z`, the
    /// minimum-norm solutions of the base equations for `A_u`, `B_u`, `G_u` plus the nullspace.
    pub fn polygon(
        &mut self,
        eval: &Evaluator,
        sys: &PhaseSystem,
        act: &Actuation,
        weight: f64,
    ) -> Result<Vec<[f64; 2]>, Empty> {
        if !self.base.factor(sys) {
            return Err(Empty::Failed);
        }
        let free = self.base.free;
        let n = 2 + free;
        let [fa, fb, fg, tmp] = &mut self.scratch;
        self.base.min_norm(&eval.a[..6], fa);
        self.base.min_norm(&eval.b[..6], fb);
        self.base.min_norm(&eval.g[..6], fg);
        let (g, h) = (&mut self.g, &mut self.h);
        g.clear();
        h.clear();
        // Friction: T F_a s̈ + T F_b ṡ² + T N z ≤ t − T F_g.
        let rows = 5 * sys.k;
        g.resize(rows * n, 0.0);
        sys.friction_product(fa, tmp);
        (0..rows).for_each(|r| g[r * n] = tmp[r]);
        sys.friction_product(fb, tmp);
        (0..rows).for_each(|r| g[r * n + 1] = tmp[r]);
        for j in 0..free {
            self.base.nullspace_column(j, &mut self.column);
            sys.friction_product(&self.column, tmp);
            (0..rows).for_each(|r| g[r * n + 2 + j] = tmp[r]);
        }
        sys.friction_values(fg, tmp);
        h.extend(tmp.iter().map(|v| -v));
        // Torques: τ_l = (A_l − J_l F_a) s̈ + (B_l − J_l F_b) ṡ² − J_l N z + G_l − J_l F_g.
        for sign in [1.0, -1.0] {
            for (l, &v) in act.limited.iter().enumerate() {
                let start = g.len();
                g.resize(start + n, 0.0);
                g[start] = sign * (eval.a[v] - sys.torque_of(l, fa));
                g[start + 1] = sign * (eval.b[v] - sys.torque_of(l, fb));
                for j in 0..free {
                    self.base.nullspace_column(j, &mut self.column);
                    g[start + 2 + j] = -sign * sys.torque_of(l, &self.column);
                }
                h.push(act.tau_max[l] - sign * (eval.g[v] - sys.torque_of(l, fg)));
            }
        }
        // Bounds of every variable (they also start the dual simplex).
        let bound = |j: usize| match j {
            0 => (U_CAP, U_CAP),
            1 => (X_CAP, 0.0),
            _ => (Z_CAP * weight, Z_CAP * weight),
        };
        push_bounds(g, h, n, bound, &mut self.bounds);
        self.lp.load(g, h, n);
        let mut c = vec![0.0; n];
        let mut first = true;
        let mut lps = 0;
        let mut support = |d: [f64; 2]| -> Result<[f64; 2], Empty> {
            c[0] = d[0];
            c[1] = d[1];
            lps += 1;
            let mut status = if first {
                self.lp.solve(&c, &self.bounds)
            } else {
                self.lp.resolve(&c)
            };
            first = false;
            if status == Status::Failed {
                // Numerical trouble on the warm path: start over, then fall back on Clarabel.
                self.fallbacks += 1;
                status = self.lp.solve(&c, &self.bounds);
                if status == Status::Failed {
                    let m = self.h.len();
                    let lp = self
                        .clarabel
                        .get_or_insert_with(|| DenseProblem::new(n, 0, m, None));
                    if lp.shape() != (n, 0, m) {
                        *lp = DenseProblem::new(n, 0, m, None);
                    }
                    let cost: Vec<f64> = c.iter().map(|v| -v).collect();
                    return match lp.solve(&cost, &self.g, &self.h) {
                        Outcome::Solved => Ok([lp.z[0], lp.z[1]]),
                        Outcome::Infeasible => Err(Empty::Infeasible),
                        _ => Err(Empty::Failed),
                    };
                }
            }
            match status {
                Status::Optimal => Ok([self.lp.w[0], self.lp.w[1]]),
                Status::Infeasible => Err(Empty::Infeasible),
                _ => Err(Empty::Failed),
            }
        };
        // Three support points 120° apart, counter-clockwise from "fastest".
        let mut vertices: Vec<[f64; 2]> = Vec::with_capacity(MAX_EDGES + 1);
        for k in 0..3 {
            let t = std::f64::consts::FRAC_PI_2 + 2.0 * std::f64::consts::PI * k as f64 / 3.0;
            let v = support([t.cos(), t.sin()])?;
            if vertices.iter().all(|w| dist(*w, v) > TOL * (1.0 + norm(v))) {
                vertices.push(v);
            }
        }
        let extent = vertices
            .iter()
            .flat_map(|v| v.iter())
            .fold(1e-9f64, |m, v| m.max(v.abs()));
        let mut done = vec![false; vertices.len()];
        let mut k = 0;
        while vertices.len() >= 2 && vertices.len() < MAX_EDGES && done.iter().any(|d| !d) {
            if done[k] {
                k = (k + 1) % vertices.len();
                continue;
            }
            let (p, q) = (vertices[k], vertices[(k + 1) % vertices.len()]);
            if on_cap(p, q) {
                // An edge on a cap is a bound of the LP: nothing lies beyond it.
                done[k] = true;
                k = (k + 1) % vertices.len();
                continue;
            }
            let normal = outward_normal(p, q);
            let w = support(normal)?;
            let gain = dot(normal, w) - dot(normal, p);
            if gain <= TOL * extent {
                done[k] = true;
                k = (k + 1) % vertices.len();
            } else {
                vertices.insert(k + 1, w);
                done.insert(k + 1, false);
            }
        }
        self.lps += lps;
        // The lowest vertices lie on `ṡ² ≥ 0`, up to the simplex's tightening of right sides.
        for v in vertices.iter_mut() {
            if v[1].abs() <= 1e-9 * extent {
                v[1] = 0.0;
            }
        }
        Ok(vertices)
    }
}

/// The outward normal of edge `p → q` of a counter-clockwise polygon (for a segment, seen as
/// a polygon of two vertices, its two edges get opposite normals).
fn outward_normal(p: [f64; 2], q: [f64; 2]) -> [f64; 2] {
    let (du, dx) = (q[0] - p[0], q[1] - p[1]);
    let len = du.hypot(dx);
    [dx / len, -du / len]
}

/// Do `p` and `q` both lie on the cap `ṡ² = X_CAP` or on one of `s̈ = ±U_CAP`?
fn on_cap(p: [f64; 2], q: [f64; 2]) -> bool {
    let at = |v: f64, cap: f64| v >= cap * (1.0 - 1e-12);
    (at(p[1], X_CAP) && at(q[1], X_CAP))
        || (at(p[0], U_CAP) && at(q[0], U_CAP))
        || (at(-p[0], U_CAP) && at(-q[0], U_CAP))
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn norm(a: [f64; 2]) -> f64 {
    a[0].hypot(a[1])
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The polygon's edges as canonical rows `n_u s̈ + n_x ṡ² − n · p ≤ 0` into `out` (padded
/// with always-true rows); a single vertex or a segment gives the rows of its bounding box.
pub fn polygon_rows(vertices: &[[f64; 2]], out: &mut [Row]) {
    out.fill(Row::new(0.0, 0.0, -1.0));
    if vertices.len() >= 3 {
        for (k, row) in out.iter_mut().enumerate().take(vertices.len()) {
            let (p, q) = (vertices[k], vertices[(k + 1) % vertices.len()]);
            let n = outward_normal(p, q);
            *row = Row::new(n[0], n[1], -dot(n, p));
        }
        return;
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for v in vertices {
        for d in 0..2 {
            lo[d] = lo[d].min(v[d]);
            hi[d] = hi[d].max(v[d]);
        }
    }
    out[0] = Row::new(1.0, 0.0, -hi[0]);
    out[1] = Row::new(-1.0, 0.0, lo[0]);
    out[2] = Row::new(0.0, 1.0, -hi[1]);
    out[3] = Row::new(0.0, -1.0, lo[1]);
}
