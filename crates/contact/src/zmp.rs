//! ZMP rows: the zero-moment point of the contact wrench inside a convex polygon.
//!
//! With the robot-side contact wrench `(F, N)` at the world origin and the floor at height
//! `z0`, the ZMP is `p_x = −(N_y − z0 F_x) / F_z`, `p_y = (N_x + z0 F_y) / F_z`. An edge
//! `n · p ≤ d` times `F_z > 0` is linear in the wrench, and the wrench is affine in `(s̈, ṡ²)`:
//! one canonical row per edge, plus `F_z ≥ ε`. Exact mode takes the wrench from the base rows
//! of inverse dynamics (angular momentum included); paper mode from link centres of mass as
//! point masses, `Σ m_i (r̈_i − g)` and `Σ m_i r_i × (r̈_i − g)` (Caron et al., Section 2, with
//! its printed slips corrected: the ZMP map includes the rotation `x = −τ_y / f_z`,
//! `y = τ_x / f_z`, and the moment uses `m_i r_i`).

use crate::dynamics::Evaluator;
use crate::error::ContactError;
use crate::polygon::{Halfplane, Polygon};
use crate::schedule::{intervals_at, ContactSchedule};
use nalgebra::Vector3;
use rbd::Model;
use std::sync::Arc;
use topp::{Check, ConstraintFamily, Path, PathPoint, Row, SampledPath};

/// Which wrench the rows use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// The exact wrench from inverse dynamics (default).
    #[default]
    Exact,
    /// The paper's: link centres of mass as point masses, angular momentum neglected.
    Paper,
}

/// Where the ZMP must stay.
#[derive(Clone, Debug, PartialEq)]
pub enum ZmpRegion {
    /// Contiguous intervals `(s_start, s_end, polygon)`.
    Polygons(Vec<(f64, f64, Polygon)>),
    /// The paper's disc of `radius` around the reference centre of mass's ground projection,
    /// as an inscribed regular polygon of `edges` sides that moves with `s`.
    Disc { radius: f64, edges: usize },
    /// The support polygon of the contacts active at `s`: the convex hull of their points
    /// (world `xy`); at a support switch, both phases' polygons.
    Support(Arc<ContactSchedule>),
}

impl ZmpRegion {
    pub fn validate(&self) -> Result<(), ContactError> {
        match self {
            ZmpRegion::Polygons(list) => {
                if list.is_empty() {
                    return Err(ContactError::Input(
                        "ZMP polygons: the list is empty".into(),
                    ));
                }
                for (k, w) in list.windows(2).enumerate() {
                    if (w[0].1 - w[1].0).abs() > 1e-9 * (1.0 + w[0].1.abs()) || w[0].0 >= w[0].1 {
                        return Err(ContactError::Input(format!(
                            "ZMP polygons: interval {k} and {} must be in order and contiguous",
                            k + 1
                        )));
                    }
                }
                Ok(())
            }
            ZmpRegion::Disc { radius, edges } => {
                if !(radius.is_finite() && *radius > 0.0) || *edges < 3 {
                    return Err(ContactError::Input(format!(
                        "ZMP disc needs radius > 0 and at least 3 edges, got {radius} and {edges}"
                    )));
                }
                Ok(())
            }
            ZmpRegion::Support(schedule) => schedule.require_floor("the ZMP support polygon"),
        }
    }

    fn max_edges(&self) -> usize {
        match self {
            ZmpRegion::Polygons(list) => list.iter().map(|p| p.2.edges.len()).max().unwrap_or(0),
            ZmpRegion::Disc { edges, .. } => *edges,
            ZmpRegion::Support(schedule) => schedule.max_points(),
        }
    }

    /// Contact points an evaluator needs room for to compute the polygons.
    pub fn max_points(&self) -> usize {
        match self {
            ZmpRegion::Support(schedule) => schedule.max_points(),
            _ => 0,
        }
    }

    /// Where the polygon jumps.
    pub fn boundaries(&self) -> Vec<f64> {
        match self {
            ZmpRegion::Polygons(list) => list
                .windows(2)
                .filter(|w| w[0].2 != w[1].2)
                .map(|w| w[0].1)
                .collect(),
            ZmpRegion::Disc { .. } => Vec::new(),
            ZmpRegion::Support(schedule) => schedule.switches(),
        }
    }

    /// The polygons that hold at `s` (two at a boundary) for the configuration `q` there (the
    /// disc follows its centre of mass, the support polygon its contact points). `eval` needs
    /// room for [`ZmpRegion::max_points`] contact points.
    pub fn polygons_at(
        &self,
        s: f64,
        eval: &mut Evaluator,
        q: &[f64],
        bodies: &mut Vec<(f64, Vector3<f64>, Vector3<f64>)>,
    ) -> Result<Vec<Polygon>, ContactError> {
        let bad = |e: rbd::InputError| ContactError::Input(e.to_string());
        let tol = 1e-9 * (1.0 + s.abs());
        match self {
            ZmpRegion::Polygons(list) => {
                let (l, r) = intervals_at(list.iter().map(|p| p.1), list.len(), s, tol);
                Ok(if l == r {
                    vec![list[l].2.clone()]
                } else {
                    vec![list[l].2.clone(), list[r].2.clone()]
                })
            }
            ZmpRegion::Disc { radius, edges } => {
                let zeros = vec![0.0; eval.model().nv()];
                let com = eval.link_coms(q, &zeros, &zeros, bodies).map_err(bad)?;
                Ok(vec![Polygon::regular([com.x, com.y], *radius, *edges)])
            }
            ZmpRegion::Support(schedule) => support_polygons(schedule, s, eval, q)?
                .into_iter()
                .collect(),
        }
    }

    /// The least signed distance of the point `p` (world `xy`) to the polygons that hold at
    /// `s` ([`ZmpRegion::polygons_at`]). A phase whose contact points lie on one line has no
    /// support polygon and no point strictly inside it: `−∞`.
    pub fn signed_distance_at(
        &self,
        p: [f64; 2],
        s: f64,
        eval: &mut Evaluator,
        q: &[f64],
        bodies: &mut Vec<(f64, Vector3<f64>, Vector3<f64>)>,
    ) -> Result<f64, ContactError> {
        let distances: Vec<f64> = match self {
            ZmpRegion::Support(schedule) => support_polygons(schedule, s, eval, q)?
                .iter()
                .map(|poly| {
                    poly.as_ref()
                        .map_or(f64::NEG_INFINITY, |poly| poly.signed_distance(p))
                })
                .collect(),
            _ => (self.polygons_at(s, eval, q, bodies)?.iter())
                .map(|poly| poly.signed_distance(p))
                .collect(),
        };
        Ok(distances.into_iter().fold(f64::INFINITY, f64::min))
    }
}

/// The support polygons of the phases at `s` (two at a switch) for the configuration `q`:
/// each the convex hull of its contact points ([`support_polygon`], an error where they lie on
/// one line).
fn support_polygons(
    schedule: &ContactSchedule,
    s: f64,
    eval: &mut Evaluator,
    q: &[f64],
) -> Result<Vec<Result<Polygon, ContactError>>, ContactError> {
    let (l, r) = schedule.phases_at(s, 1e-9 * (1.0 + s.abs()));
    let phases = if l == r { vec![l] } else { vec![l, r] };
    let mut out = Vec::with_capacity(phases.len());
    for phase in phases {
        let contacts = schedule.phases()[phase].contacts.clone();
        eval.contact_jacobian(q, schedule, &contacts)
            .map_err(|e| ContactError::Input(e.to_string()))?;
        out.push(support_polygon(&eval.points));
    }
    Ok(out)
}

/// The convex hull of contact points' world `xy`: a phase's support polygon.
pub fn support_polygon(points: &[Vector3<f64>]) -> Result<Polygon, ContactError> {
    let xy: Vec<[f64; 2]> = points.iter().map(|p| [p.x, p.y]).collect();
    Polygon::convex_hull(&xy)
}

/// The ZMP of wrench `w = [F; N]` (world, at the origin) on the floor at height `z0`; `None`
/// unless `F_z > 0`.
pub fn zmp_of(w: &[f64; 6], z0: f64) -> Option<[f64; 2]> {
    (w[2] > 0.0).then(|| [-(w[4] - z0 * w[0]) / w[2], (w[3] + z0 * w[1]) / w[2]])
}

/// The linear functional `ℓ(w) = F_z (n · p − d)` of an edge, with `p` the ZMP of `w`.
fn edge_functional(h: &Halfplane, z0: f64) -> [f64; 6] {
    let [nx, ny] = h.normal;
    [nx * z0, ny * z0, -h.offset, ny, -nx, 0.0]
}

/// The ZMP rows along a path, computed on the grid when built.
#[derive(Clone)]
pub struct ZmpRows {
    model: Arc<Model>,
    region: ZmpRegion,
    mode: Mode,
    floor: f64,
    half: usize,
    rows: Vec<Row>,
    /// The grid the rows were computed on.
    grid: Vec<f64>,
    eval: Evaluator,
    bodies: Vec<(f64, Vector3<f64>, Vector3<f64>)>,
}

/// Normal-force floor of the `F_z > 0` row, relative to the robot's weight.
const FZ_FLOOR: f64 = 1e-6;
/// How far outside its region (m) the ZMP may be at a point checked between grid points
/// before the rows are held there too ([`topp::Retimer::set_hold_between`]).
pub const ZMP_SLACK: f64 = 1e-5;

impl ZmpRows {
    /// ZMP rows of `model` along `path` at `grid`, the floor at height `floor`.
    pub fn new(
        model: Arc<Model>,
        region: ZmpRegion,
        mode: Mode,
        floor: f64,
        path: &dyn Path,
        grid: &[f64],
    ) -> Result<ZmpRows, ContactError> {
        if !model.is_floating() {
            return Err(ContactError::Input(
                "ZMP rows need a floating-base robot (load it with floating_base=True)".into(),
            ));
        }
        if path.nq() != model.nq() || path.nv() != model.nv() {
            return Err(ContactError::Input(format!(
                "the path has nq = {}, nv = {}; the robot {} and {}",
                path.nq(),
                path.nv(),
                model.nq(),
                model.nv()
            )));
        }
        region.validate()?;
        let half = region.max_edges() + 1;
        let eval = Evaluator::new(model.clone(), region.max_points());
        let mut zmp = ZmpRows {
            model,
            region,
            mode,
            floor,
            half,
            rows: Vec::new(),
            grid: grid.to_vec(),
            eval,
            bodies: Vec::new(),
        };
        let sampled = SampledPath::new(path, grid);
        let mut rows = vec![Row::new(0.0, 0.0, -1.0); grid.len() * 2 * half];
        for (i, out) in rows.chunks_mut(2 * half).enumerate() {
            let p = sampled.point(i);
            zmp.point_rows(&p, out)?;
        }
        zmp.rows = rows;
        Ok(zmp)
    }

    /// The wrench coefficients `(W_A, W_B, W_G)` at a path point, in the family's mode.
    pub fn wrench(
        &mut self,
        q: &[f64],
        qs: &[f64],
        qss: &[f64],
    ) -> Result<[[f64; 6]; 3], ContactError> {
        let bad = |e: rbd::InputError| ContactError::Input(e.to_string());
        match self.mode {
            Mode::Exact => {
                self.eval.evaluate(q, qs, qss).map_err(bad)?;
                Ok(self.eval.wrench)
            }
            Mode::Paper => {
                let g = *self.model.gravity();
                let mut w = [[0.0; 6]; 3];
                let zeros = vec![0.0; self.model.nv()];
                self.eval
                    .link_coms(q, &zeros, qs, &mut self.bodies)
                    .map_err(bad)?;
                accumulate(&self.bodies, |_, acc| *acc, &mut w[0]);
                accumulate(&self.bodies, |_, _| -g, &mut w[2]);
                self.eval
                    .link_coms(q, qs, qss, &mut self.bodies)
                    .map_err(bad)?;
                accumulate(&self.bodies, |_, acc| *acc, &mut w[1]);
                Ok(w)
            }
        }
    }

    /// The contact wrench of the state `(q, v, a)` in the family's mode.
    pub fn state_wrench(
        &mut self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
    ) -> Result<[f64; 6], ContactError> {
        let bad = |e: rbd::InputError| ContactError::Input(e.to_string());
        match self.mode {
            Mode::Exact => {
                self.eval.inverse_dynamics(q, v, a).map_err(bad)?;
                Ok(self.eval.wrench[2])
            }
            Mode::Paper => {
                let g = *self.model.gravity();
                self.eval
                    .link_coms(q, v, a, &mut self.bodies)
                    .map_err(bad)?;
                let mut w = [0.0; 6];
                accumulate(&self.bodies, |_, acc| acc - g, &mut w);
                Ok(w)
            }
        }
    }

    fn point_rows(&mut self, p: &PathPoint, out: &mut [Row]) -> Result<(), ContactError> {
        let w = self.wrench(p.q, p.qs, p.qss)?;
        let eps = FZ_FLOOR * self.model.total_mass() * self.model.gravity().norm();
        let polygons = self
            .region
            .polygons_at(p.s, &mut self.eval, p.q, &mut self.bodies)?;
        for (k, polygon) in polygons.iter().enumerate() {
            let rows = &mut out[k * self.half..(k + 1) * self.half];
            for (row, edge) in rows.iter_mut().zip(&polygon.edges) {
                let l = edge_functional(edge, self.floor);
                let dot = |c: &[f64; 6]| -> f64 { l.iter().zip(c).map(|(a, b)| a * b).sum() };
                *row = Row::new(dot(&w[0]), dot(&w[1]), dot(&w[2]));
            }
            rows[self.half - 1] = Row::new(-w[0][2], -w[1][2], -w[2][2] + eps);
        }
        Ok(())
    }
}

/// `w += Σ m_i [α_i; r_i × α_i]` with `α_i = f(r_i, r̈_i)`.
fn accumulate(
    bodies: &[(f64, Vector3<f64>, Vector3<f64>)],
    f: impl Fn(&Vector3<f64>, &Vector3<f64>) -> Vector3<f64>,
    w: &mut [f64; 6],
) {
    for (m, r, acc) in bodies {
        let alpha = f(r, acc) * *m;
        let moment = r.cross(&alpha);
        for d in 0..3 {
            w[d] += alpha[d];
            w[3 + d] += moment[d];
        }
    }
}

impl ConstraintFamily for ZmpRows {
    fn boxed_clone(&self) -> Option<Box<dyn ConstraintFamily>> {
        Some(Box::new(self.clone()))
    }

    fn name(&self) -> &str {
        "zmp"
    }
    fn grid(&self) -> Option<&[f64]> {
        Some(&self.grid)
    }
    fn rows_per_point(&self) -> usize {
        2 * self.half
    }
    fn row_label(&self, k: usize) -> String {
        let side = if k >= self.half {
            " (after the switch)"
        } else {
            ""
        };
        let k = k % self.half;
        if k == self.half - 1 {
            format!("zmp (normal force > 0){side}")
        } else {
            format!("zmp (polygon edge {k}){side}")
        }
    }
    fn rows(&mut self, p: &PathPoint, out: &mut [Row]) {
        match p.index {
            Some(i) => out.copy_from_slice(&self.rows[i * 2 * self.half..(i + 1) * 2 * self.half]),
            // Segment middles: computed on the spot (a failure leaves rows the solver reports).
            None => {
                out.fill(Row::new(0.0, 0.0, -1.0));
                if self.point_rows(p, out).is_err() {
                    out.fill(Row::new(0.0, 0.0, f64::NAN));
                }
            }
        }
    }
    /// Exact mode is held at segment middles too (near the path's stops the ZMP moves fast
    /// between grid points); paper mode, like the paper, at grid points only.
    fn on_segment_midpoints(&self) -> bool {
        self.mode == Mode::Exact
    }
    /// Exact mode computes its rows at any point (paper mode holds them at grid points only).
    fn evaluates_anywhere(&self) -> bool {
        self.mode == Mode::Exact
    }
    /// [`ZMP_SLACK`] (m).
    fn residual_slack(&self) -> Option<f64> {
        Some(ZMP_SLACK)
    }
    /// The ZMP's distance outside its polygon (m; ≤ 0 inside), in the family's mode.
    fn check(&mut self, p: &PathPoint, sd: f64, sdd: f64) -> Check {
        let (v, a) = crate::dynamics::retimed_state(p.qs, p.qss, sd, sdd);
        let Ok(w) = self.state_wrench(p.q, &v, &a) else {
            return Check::Residual(f64::NAN);
        };
        let Ok(polygons) = self
            .region
            .polygons_at(p.s, &mut self.eval, p.q, &mut self.bodies)
        else {
            return Check::Residual(f64::NAN);
        };
        match zmp_of(&w, self.floor) {
            Some(z) => Check::Residual(
                polygons
                    .iter()
                    .map(|poly| -poly.signed_distance(z))
                    .fold(f64::NEG_INFINITY, f64::max),
            ),
            None => Check::Residual(f64::INFINITY),
        }
    }
    fn discontinuities(&self) -> Vec<f64> {
        self.region.boundaries()
    }
}
