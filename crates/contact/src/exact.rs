//! Exact contact stability: the set of `(s̈, ṡ²)` for which some contact force satisfies the
//! base equations, friction, `f_min` and the torque limits is the projection of a polytope in
//! `(s̈, ṡ², f)` onto a plane — a convex polygon per path point.
//!
//! It is traced by the parametric simplex ([`Simplex::rotate`]): from the LP's optimum in one
//! direction of the plane, the objective direction turns counter-clockwise, and each time the
//! optimal basis changes the simplex pivots once, to the next vertex of the polygon. One turn
//! gives every vertex, exact to round-off, for one LP and one pivot per vertex. Bretl and
//! Lall's iterative projection (support points in a few directions, then one LP per edge of
//! the current inner polygon, until no edge moves out by more than [`TOL`] of the extent) is
//! kept as the fallback for numerical trouble, and as the reference the walk is tested
//! against.

use crate::base::BaseSolution;
use crate::dynamics::Evaluator;
use crate::lp::{DenseProblem, Outcome};
use crate::simplex::{push_bounds, Simplex, Status, TorqueRows, Turn};
use crate::system::{Actuation, PhaseSystem};
use topp::Row;

/// Caps of the projection: `|s̈| ≤ U_CAP`, `ṡ² ≤ X_CAP` (a 100-fold speed-up of the reference).
pub const U_CAP: f64 = 1e4;
pub const X_CAP: f64 = 1e4;
/// Bound on each nullspace coordinate of the forces, times the robot's weight.
const Z_CAP: f64 = 100.0;
/// Largest number of polygon edges: a longer walk drops the vertices that cost the least
/// area (an inner approximation), and the refinement stops there.
pub const MAX_EDGES: usize = 48;
/// The refinement stops when no edge moves out by more than `TOL` times the polygon's extent.
pub const TOL: f64 = 1e-5;
/// The walk merges vertices closer than `MERGE` times the extent to a neighbour or to the
/// line through their neighbours (the simplex's tightening of right sides, and round-off).
const MERGE: f64 = 1e-10;
/// The direction the walk starts from, in radians (not a cap's normal).
const START: f64 = 1.9;
/// The walk's step past a tie of multipliers, in radians.
const NUDGE: f64 = 1e-9;

/// Why the polygon is empty.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Empty {
    /// No force at any `(s̈, ṡ²)`.
    Infeasible,
    /// The contact points cannot carry an arbitrary base wrench (fewer than three, or all on
    /// one line): the base equations have no solution for most `(s̈, ṡ²)`.
    Unsupported,
    /// The LP failed numerically.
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
    /// `J_aᵀ N`, row-major `limited x free`.
    torque_nullspace: Vec<f64>,
    /// The fallback for LPs the simplex fails on numerically.
    clarabel: Option<DenseProblem>,
    /// The walk's objective `(cos θ, sin θ, 0, …)`.
    objective: Vec<f64>,
    /// The walk's vertices in the full space `w`, row-major, and the ones the polygon kept.
    lifted: Vec<f64>,
    kept: Vec<usize>,
    /// The torque rows, left out of a warm start where the last polygon's vertices came
    /// nowhere near them.
    torque: TorqueRows,
    /// Start the next polygon's walk from the last one's basis (consecutive path points).
    pub warm: bool,
    /// The basis the last walk since a cold start had past each cap's normal (`θ` = 0, π/2,
    /// π, 3π/2), tried first when this one's walk reaches it (see [`Projector::walk`]).
    crossings: [Vec<usize>; 4],
    /// LPs solved so far, walks run again with torque rows put back, and how many polygons
    /// fell back on the refinement.
    pub lps: usize,
    pub rewalks: usize,
    pub fallbacks: usize,
    /// Walks re-solved along a polygon edge (see [`Projector::walk`]).
    edges: usize,
}

impl Projector {
    /// The polygon's counter-clockwise vertices `(s̈, ṡ²)` for the system `sys` and the
    /// coefficients in `eval`; `weight` (N) scales the force bounds. Traced by the walk;
    /// by the refinement if the walk runs into numerical trouble (counted in `fallbacks`).
    pub fn polygon(
        &mut self,
        eval: &Evaluator,
        sys: &PhaseSystem,
        act: &Actuation,
        weight: f64,
    ) -> Result<Vec<[f64; 2]>, Empty> {
        self.load(eval, sys, act, weight)?;
        self.trace(&act.tau_max)
    }

    /// The loaded LP's polygon. On a warm start the LP leaves out the torque rows no vertex
    /// of the last polygon came near; the walk's polygon then holds every row it kept, and
    /// where its vertices (their points in `w`) hold the rows left out too, it is the
    /// polygon of the whole LP: it contains that polygon (fewer rows) and lies in it (its
    /// vertices do). Rows a vertex violates are put back and the walk is run again.
    /// `tau_max` per limited joint (the torque rows' limits).
    fn trace(&mut self, tau_max: &[f64]) -> Result<Vec<[f64; 2]>, Empty> {
        if self.warm {
            self.torque.leave_out(&mut self.lp);
        } else {
            // A cold start does not take the crossings of polygons before it either, which
            // may be another block's: the rows must not depend on how blocks fall to threads.
            self.crossings.iter_mut().for_each(Vec::clear);
        }
        loop {
            match self.walk()? {
                Some(_) if self.revived(tau_max) => self.rewalks += 1,
                Some(vertices) => return Ok(vertices),
                None => {
                    (0..self.h.len()).for_each(|r| self.lp.set_live(r, true));
                    self.torque.forget();
                    self.fallbacks += 1;
                    return self.refine();
                }
            }
        }
    }

    /// Checks the walk's polygon (its vertices' points in `w`) against the torque rows left
    /// out of the LP ([`TorqueRows::check`]): true if any came back (walk again).
    fn revived(&mut self, tau_max: &[f64]) -> bool {
        let n = self.lp.w.len();
        self.torque.start();
        let mut revived = false;
        for &k in &self.kept {
            let w = &self.lifted[k * n..(k + 1) * n];
            revived |= self
                .torque
                .check(&mut self.lp, &self.g, &self.h, w, tau_max);
        }
        revived
    }

    /// Loads the LP in `w = (s̈, ṡ², z)`, with the forces `f = F_a s̈ + F_b ṡ² + F_g + N z`:
    /// the minimum-norm solutions of the base equations for `A_u`, `B_u`, `G_u` plus the
    /// nullspace.
    fn load(
        &mut self,
        eval: &Evaluator,
        sys: &PhaseSystem,
        act: &Actuation,
        weight: f64,
    ) -> Result<(), Empty> {
        if !self.base.factor(sys) {
            return Err(Empty::Unsupported);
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
        sys.friction_times(&self.base.nullspace, free, &mut g[2..], n);
        sys.friction_values(fg, tmp);
        h.extend(tmp.iter().map(|v| -v));
        // Torques: τ_l = (A_l − J_l F_a) s̈ + (B_l − J_l F_b) ṡ² − J_l N z + G_l − J_l F_g.
        let limited = act.limited.len();
        self.torque.rows = rows..rows + 2 * limited;
        self.base
            .times_nullspace(&sys.jat, limited, &mut self.torque_nullspace);
        for sign in [1.0, -1.0] {
            for (l, &v) in act.limited.iter().enumerate() {
                let start = g.len();
                g.resize(start + n, 0.0);
                g[start] = sign * (eval.a[v] - sys.torque_of(l, fa));
                g[start + 1] = sign * (eval.b[v] - sys.torque_of(l, fb));
                let jn = &self.torque_nullspace[l * free..(l + 1) * free];
                g[start + 2..start + n]
                    .iter_mut()
                    .zip(jn)
                    .for_each(|(g, t)| *g = -sign * t);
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
        Ok(())
    }

    /// The walk of the loaded LP's polygon; `None` on numerical trouble.
    fn walk(&mut self) -> Result<Option<Vec<[f64; 2]>>, Empty> {
        let n = self.lp.w.len();
        let c = &mut self.objective;
        c.clear();
        c.resize(n, 0.0);
        c[0] = START.cos();
        c[1] = START.sin();
        self.lps += 1;
        let status = if self.warm {
            self.lp.solve_warm(c, &self.bounds)
        } else {
            self.lp.solve(c, &self.bounds)
        };
        match status {
            Status::Optimal => {}
            Status::Infeasible => return Err(Empty::Infeasible),
            _ => return Ok(None),
        }
        let mut vertices: Vec<[f64; 2]> = Vec::with_capacity(MAX_EDGES + 1);
        let mut extent = 1e-9f64;
        self.lifted.clear();
        let mut push = |w: &[f64], lifted: &mut Vec<f64>| {
            let v = [w[0], w[1]];
            extent = extent.max(v[0].abs()).max(v[1].abs());
            // Most pivots move the forces only: the same projected vertex.
            if vertices.last().is_none_or(|&p| dist(p, v) > MERGE * extent) {
                vertices.push(v);
                lifted.extend_from_slice(w);
            }
        };
        push(&self.lp.w, &mut self.lifted);
        let mut theta = START;
        let turn = START + 2.0 * std::f64::consts::PI;
        // Each pivot leaves a basis for good: a turn takes at most one pivot per basis met.
        for _ in 0..20 * (self.h.len() + n) {
            let mut cap = None;
            let from = [self.lp.w[0], self.lp.w[1]];
            let past = match self.lp.rotate(theta, turn - theta) {
                // A pivot at the same angle as the last that moves the projected vertex: the
                // walk is crossing an edge of the polygon one lifted vertex at a time (the
                // forces change along it), and the primal simplex for the direction just past
                // it reaches the edge's far end in fewer pivots (1.3 % fewer instructions on
                // the stairs' rows; about even on the flat demo's and G1's).
                Turn::Pivot(phi) if phi == 0.0 && moved(from, &self.lp.w) => {
                    self.edges += 1;
                    true
                }
                Turn::Pivot(phi) => {
                    theta += phi;
                    // At a cap's normal the edge is a bound of `s̈` or `ṡ²`, and the pivots
                    // would follow every change of the forces along it (35 pivots a polygon
                    // on kino4's demo, 24 this way): the primal simplex crosses it instead.
                    let quarters = theta / std::f64::consts::FRAC_PI_2;
                    let at_cap = phi > 0.0 && (quarters - quarters.round()).abs() < 1e-12;
                    if at_cap {
                        cap = Some(quarters.round().rem_euclid(4.0) as usize);
                    }
                    at_cap
                }
                Turn::Beyond => {
                    // The last vertex, checked on every row afresh (the walk's checks use
                    // slacks kept along its moves, recomputed at each fresh inverse).
                    if !self.lp.feasible() {
                        return Ok(None);
                    }
                    self.kept = simplified(&mut vertices);
                    return Ok(Some(self.kept.iter().map(|&k| vertices[k]).collect()));
                }
                // Past a tie of multipliers.
                Turn::NotOptimal => true,
                Turn::Failed => return Ok(None),
            };
            if past {
                // The optimum a hair past the current direction.
                theta += NUDGE;
                self.objective[0] = theta.cos();
                self.objective[1] = theta.sin();
                self.lps += 1;
                // Past a cap, the last polygon's basis there is mostly still optimal, or a
                // pivot or two from it: one factorisation instead of the primal simplex's
                // pivots along the cap's edge from here (6 on G1's bottom edge, ṡ² = 0).
                let crossed = cap.is_some_and(|q| {
                    let known = !self.crossings[q].is_empty();
                    known && self.lp.try_basis(&self.crossings[q], &self.objective)
                });
                if !crossed && self.lp.resolve(&self.objective) != Status::Optimal {
                    return Ok(None);
                }
                if let Some(q) = cap {
                    self.crossings[q].clear();
                    self.crossings[q].extend_from_slice(self.lp.basis());
                }
            }
            push(&self.lp.w, &mut self.lifted);
        }
        Ok(None)
    }

    /// Bretl and Lall's iterative projection of the loaded LP.
    fn refine(&mut self) -> Result<Vec<[f64; 2]>, Empty> {
        let n = self.lp.w.len();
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

/// The walk's vertices to keep, by index: without repeated or collinear points, and at most
/// [`MAX_EDGES`] of them. The lowest ones are moved onto `ṡ² = 0` (up to the simplex's
/// tightening of right sides).
fn simplified(vertices: &mut [[f64; 2]]) -> Vec<usize> {
    let extent = vertices
        .iter()
        .flat_map(|v| v.iter())
        .fold(1e-9f64, |m, v| m.max(v.abs()));
    for v in vertices.iter_mut() {
        if v[1].abs() <= 1e-9 * extent {
            v[1] = 0.0;
        }
    }
    let mut kept: Vec<usize> = (0..vertices.len()).collect();
    // The area lost by dropping kept vertex k, and its distance to its neighbours' chord.
    let cost = |kept: &[usize], k: usize| {
        let len = kept.len();
        let at = |j: usize| vertices[kept[j % len]];
        let (p, v, q) = (at(k + len - 1), at(k), at(k + 1));
        let area = (q[0] - p[0]) * (v[1] - p[1]) - (q[1] - p[1]) * (v[0] - p[0]);
        let chord = dist(p, q);
        let height = if chord > 0.0 {
            area.abs() / chord
        } else {
            dist(p, v)
        };
        (area.abs(), height.min(dist(p, v)))
    };
    loop {
        let len = kept.len();
        if len < 3 {
            kept.dedup_by(|a, b| dist(vertices[*a], vertices[*b]) <= MERGE * extent);
            return kept;
        }
        let costs = (0..len).map(|k| (k, cost(&kept, k)));
        let (k, (_, height)) = costs
            .clone()
            .min_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
            .expect("three vertices");
        let k = if height <= MERGE * extent {
            k
        } else if len > MAX_EDGES {
            costs
                .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0))
                .expect("three")
                .0
        } else {
            return kept;
        };
        kept.remove(k);
    }
}

/// The outward normal of edge `p → q` of a counter-clockwise polygon (for a segment, seen as
/// a polygon of two vertices, its two edges get opposite normals).
fn outward_normal(p: [f64; 2], q: [f64; 2]) -> [f64; 2] {
    let (du, dx) = (q[0] - p[0], q[1] - p[1]);
    let len = du.hypot(dx);
    [dx / len, -du / len]
}

/// Is `w`'s projection more than [`MERGE`] times `1 + |s̈| + |ṡ²|` (at `from`) away from `from`?
fn moved(from: [f64; 2], w: &[f64]) -> bool {
    dist(from, [w[0], w[1]]) > MERGE * (1.0 + from[0].abs() + from[1].abs())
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
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A random polytope in `w = (s̈, ṡ², z₁, z₂, z₃)`: 30 rows through a box around a point
    /// inside, with the projection's caps.
    fn random_projector(rnd: &mut impl FnMut() -> f64) -> Projector {
        let n = 5;
        let mut p = Projector::default();
        let centre = [50.0 * rnd(), 60.0 + 40.0 * rnd(), rnd(), rnd(), rnd()];
        for _ in 0..30 {
            let row: Vec<f64> = (0..n)
                .map(|j| rnd() * if j < 2 { 0.02 } else { 1.0 })
                .collect();
            let at: f64 = row.iter().zip(&centre).map(|(a, b)| a * b).sum();
            p.g.extend_from_slice(&row);
            p.h.push(at + 0.5 + rnd().abs());
        }
        let bound = |j: usize| match j {
            0 => (U_CAP, U_CAP),
            1 => (X_CAP, 0.0),
            _ => (Z_CAP, Z_CAP),
        };
        push_bounds(&mut p.g, &mut p.h, n, bound, &mut p.bounds);
        p.lp.load(&p.g, &p.h, n);
        p
    }

    #[test]
    fn rows_left_out_give_the_same_polygon() {
        // The random LPs' first 20 rows as "torque rows" (10 limits of 1, both signs), all
        // left out of a warm start: the rows the walk's vertices violate come back, and the
        // polygon is that of every row.
        let mut rnd = crate::simplex::tests::uniform(11);
        let mut revived = 0;
        for _ in 0..40 {
            let mut p = random_projector(&mut rnd);
            let full = p.walk().unwrap().expect("no numerical trouble");
            p.torque.rows = 0..20;
            p.torque.start();
            p.warm = true;
            p.lp.forget();
            let rewalks = p.rewalks;
            let lazy = p.trace(&[1.0; 10]).unwrap();
            revived += (p.rewalks > rewalks) as usize;
            // The same vertices (a walk may start one vertex later: its first and last
            // vertices coincide, and either is dropped).
            assert_eq!(lazy.len(), full.len());
            let extent = full.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            for a in &lazy {
                let nearest = full
                    .iter()
                    .map(|b| dist(*a, *b))
                    .fold(f64::INFINITY, f64::min);
                assert!(nearest <= 1e-9 * extent, "{a:?}: {nearest}");
            }
        }
        assert!(revived >= 20, "rows came back in {revived} of 40 LPs");
    }

    #[test]
    fn a_cold_start_does_not_depend_on_the_polygons_before() {
        // Each random LP traced cold by a fresh projector, and cold by one that had just
        // traced a neighbour of it (right sides moved by 1e-4) warm, its crossings of the
        // caps kept: the same polygon, to the bit.
        let mut rnd = crate::simplex::tests::uniform(17);
        let mut crossed = 0;
        for _ in 0..40 {
            let mut fresh = random_projector(&mut rnd);
            let alone = fresh.trace(&[]).unwrap();
            let mut used = Projector::default();
            let n = fresh.lp.w.len();
            used.bounds.clone_from(&fresh.bounds);
            used.g.clone_from(&fresh.g);
            used.h = fresh.h.iter().map(|h| h + 1e-4 * rnd().abs()).collect();
            used.lp.load(&used.g, &used.h, n);
            used.trace(&[]).unwrap();
            used.warm = true;
            used.lp.load(&used.g, &used.h, n);
            used.trace(&[]).unwrap();
            crossed += used.crossings.iter().filter(|c| !c.is_empty()).count();
            used.h.clone_from(&fresh.h);
            used.lp.load(&used.g, &used.h, n);
            used.warm = false;
            assert_eq!(used.trace(&[]).unwrap(), alone);
        }
        assert!(crossed > 0, "no walk crossed a cap");
    }

    fn signed_distance(vertices: &[[f64; 2]], v: [f64; 2]) -> f64 {
        (0..vertices.len())
            .map(|k| {
                let (p, q) = (vertices[k], vertices[(k + 1) % vertices.len()]);
                let normal = outward_normal(p, q);
                dot(normal, p) - dot(normal, v)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The support values of `walk` against cold LPs' optima in 64 directions `(cos t, sin t)`
    /// and in `extra`, to 1e-9 of its extent.
    fn assert_support_values(p: &mut Projector, walk: &[[f64; 2]], extra: f64) {
        let extent = walk.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        let turn = (0..64).map(|k| 2.0 * std::f64::consts::PI * k as f64 / 64.0);
        for t in turn.chain([extra]) {
            let mut c = vec![0.0; p.lp.w.len()];
            c[0] = t.cos();
            c[1] = t.sin();
            assert_eq!(p.lp.solve(&c, &p.bounds), Status::Optimal);
            let lp = c[0] * p.lp.w[0] + c[1] * p.lp.w[1];
            let best = walk
                .iter()
                .map(|v| c[0] * v[0] + c[1] * v[1])
                .fold(f64::NEG_INFINITY, f64::max);
            assert!((lp - best).abs() <= 1e-9 * extent, "{t}: {lp} vs {best}");
        }
    }

    #[test]
    fn a_long_edge_is_crossed_by_a_re_solve() {
        // Cut by ṡ² + s̈ ≤ c, a row without forces: its edge of the polygon is the projection
        // of a face of the lifted polytope, which the parametric pivots would cross one vertex
        // at a time. The walk re-solves past it instead, and its polygon is still the
        // projection (support values of cold LPs, the edge's normal among them).
        let mut rnd = crate::simplex::tests::uniform(23);
        let mut edges = 0;
        for _ in 0..40 {
            let mut p = random_projector(&mut rnd);
            let n = p.lp.w.len();
            assert_eq!(
                p.lp.solve(&[1.0, 1.0, 0.0, 0.0, 0.0], &p.bounds),
                Status::Optimal
            );
            let c = 0.5 * (p.lp.w[0] + p.lp.w[1]) + 0.25 * (p.lp.w[0] + p.lp.w[1]).abs();
            p.g.extend_from_slice(&[1.0, 1.0, 0.0, 0.0, 0.0]);
            p.h.push(c);
            p.lp.load(&p.g, &p.h, n);
            let walk = p.walk().unwrap().expect("no numerical trouble");
            edges += p.edges;
            assert_support_values(&mut p, &walk, std::f64::consts::FRAC_PI_4);
        }
        assert!(edges >= 10, "{edges} re-solves along edges in 40 walks");
    }

    #[test]
    fn walk_is_the_exact_projection() {
        // Against support values of cold LPs in 64 directions, and against the refinement.
        let mut rnd = crate::simplex::tests::uniform(3);
        for _ in 0..40 {
            let mut p = random_projector(&mut rnd);
            let walk = p.walk().unwrap().expect("no numerical trouble");
            assert!(walk.len() >= 3);
            let refined = p.refine().unwrap();
            let extent = walk.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            assert_support_values(&mut p, &walk, 0.0);
            // The refinement is an inner approximation to TOL of the walk's polygon.
            for v in &refined {
                assert!(signed_distance(&walk, *v) >= -1e-9 * extent);
            }
            for v in &walk {
                assert!(signed_distance(&refined, *v) >= -TOL * extent);
            }
        }
    }
}
