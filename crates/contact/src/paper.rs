//! The paper's contact-stability rows (Caron et al., Section 3): an affine model of the
//! contact forces, `f(s̈, ṡ²) = ṡ² F1 + (1 − ṡ²) F0 + s̈ Fm`, which satisfies the base equations
//! for every `(s̈, ṡ²)` because each of F1, F0, Fm does for its own right side; friction and
//! torque limits of that model are then canonical rows. Each force is a particular
//! (minimum-norm) solution plus a nullspace component chosen by a minimum-norm QP (an
//! active-set solve, `crate::minnorm`, with Clarabel as its fallback) so that friction and
//! `f_min` hold at sample points.

use crate::base::BaseSolution;
use crate::dynamics::Evaluator;
use crate::lp::{DenseProblem, Outcome};
use crate::minnorm::{MinNorm, Solve};
use crate::system::{Actuation, PhaseSystem};
use topp::Row;

/// Where the force model must satisfy friction and `f_min`, in `(ṡ², s̈)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Samples {
    /// The paper's three points `(1, 0)`, `(2, 0)`, `(1, 1)`.
    #[default]
    Paper,
    /// Those and `(0, 0)` (static) and `(1, −1)` (decelerating): without them a row tight at
    /// `(1, 0)` that grows with `s̈` can forbid all deceleration.
    Extended,
}

/// How far inside friction and `f_min` the force model is placed at its sample points, relative
/// to the largest force component. The least-norm force lies on the rows that bind it, so
/// without a margin a row that binds at two samples can come out tight at rest to round-off
/// (`+1e-14`), which reads as infeasible at rest.
const MARGIN: f64 = 1e-9;

/// The affine force model of one phase at one point (stacked world forces, `3k`).
#[derive(Clone, Debug, Default)]
pub struct ForceModel {
    pub f1: Vec<f64>,
    pub f0: Vec<f64>,
    pub fm: Vec<f64>,
    /// Whether the sample points had to be drawn at random (a QP at the chosen samples was
    /// infeasible).
    pub sampled: bool,
}

impl ForceModel {
    /// The force at `(s̈, ṡ²) = (u, x)`.
    pub fn at(&self, u: f64, x: f64, out: &mut Vec<f64>) {
        out.clear();
        out.extend(
            (0..self.f1.len()).map(|i| x * self.f1[i] + (1.0 - x) * self.f0[i] + u * self.fm[i]),
        );
    }
}

/// Per-thread workspace of the force-model QPs: the active-set solve, and Clarabel problems
/// (one per shape) as its fallback.
#[derive(Default)]
pub struct PaperSolver {
    qp: MinNorm,
    problems: Vec<((usize, usize), DenseProblem)>,
    base: BaseSolution,
    tn: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    values: Vec<f64>,
    /// QPs solved, and sample points whose minimum-norm force was feasible without one.
    pub qps: usize,
    pub skipped: usize,
    /// QPs the active-set solve gave up on, solved by Clarabel.
    pub fallbacks: usize,
}

/// A deterministic generator (SplitMix64) for the random sample points.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Why a point has no force model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoForceModel {
    /// The contact points cannot carry an arbitrary base wrench (fewer than three, or all on
    /// one line).
    Unsupported,
    /// No force distribution meets friction and `f_min` at the samples, nor at random points.
    Infeasible,
}

impl PaperSolver {
    /// The force model at the point in `eval` for the system `sys`.
    pub fn force_model(
        &mut self,
        eval: &Evaluator,
        sys: &PhaseSystem,
        samples: Samples,
        seed: u64,
    ) -> Result<ForceModel, NoForceModel> {
        if !self.factor(sys) {
            return Err(NoForceModel::Unsupported);
        }
        self.model(eval, sys, samples, seed)
            .ok_or(NoForceModel::Infeasible)
    }

    /// [`PaperSolver::force_model`] once the base equations are factored; `None` if no force
    /// distribution meets friction and `f_min` even at random sample points.
    fn model(
        &mut self,
        eval: &Evaluator,
        sys: &PhaseSystem,
        samples: Samples,
        seed: u64,
    ) -> Option<ForceModel> {
        let cols = 3 * sys.k;
        let wrench = |u: f64, x: f64| -> [f64; 6] {
            std::array::from_fn(|r| eval.a[r] * u + eval.b[r] * x + eval.g[r])
        };
        let zero = vec![0.0; cols];
        let f1 = self.solve(sys, &wrench(0.0, 1.0), &[(&zero, 1.0)]);
        let model = f1.and_then(|f1| match samples {
            Samples::Paper => {
                let f2 = self.solve(sys, &wrench(0.0, 2.0), &[(&zero, 1.0)])?;
                let f3 = self.solve(sys, &wrench(1.0, 1.0), &[(&zero, 1.0)])?;
                let f0 = (0..cols).map(|i| 2.0 * f1[i] - f2[i]).collect();
                let fm = (0..cols).map(|i| f3[i] - f1[i]).collect();
                Some(ForceModel {
                    f1,
                    f0,
                    fm,
                    sampled: false,
                })
            }
            Samples::Extended => {
                // F0 with T F0 ≤ t (static) and T (2 F1 − F0) ≤ t; Fm with T (F1 ± Fm) ≤ t.
                let twice: Vec<f64> = f1.iter().map(|v| 2.0 * v).collect();
                let f0 = self.solve(sys, &wrench(0.0, 0.0), &[(&zero, 1.0), (&twice, -1.0)])?;
                let a: [f64; 6] = std::array::from_fn(|r| eval.a[r]);
                let fm = self.solve(sys, &a, &[(&f1, 1.0), (&f1, -1.0)])?;
                Some(ForceModel {
                    f1,
                    f0,
                    fm,
                    sampled: false,
                })
            }
        });
        model.or_else(|| self.sampled_model(sys, &wrench, seed))
    }

    /// The paper's fallback: random points `(ṡ², s̈)` in `(0, 2) x [0, 1]` (the span of its own
    /// samples) until three with a feasible force, not on one line, are found; the affine
    /// model through their three forces.
    fn sampled_model(
        &mut self,
        sys: &PhaseSystem,
        wrench: &dyn Fn(f64, f64) -> [f64; 6],
        seed: u64,
    ) -> Option<ForceModel> {
        let cols = 3 * sys.k;
        let zero = vec![0.0; cols];
        let mut rng = Rng(seed);
        let mut found: Vec<(f64, f64, Vec<f64>)> = Vec::new();
        for _ in 0..64 {
            let (x, u) = (2.0 * rng.uniform(), rng.uniform());
            if found.len() == 1 && (found[0].0 - x).hypot(found[0].1 - u) < 0.05 {
                continue;
            }
            if found.len() == 2 {
                let area = (found[1].0 - found[0].0) * (u - found[0].1)
                    - (found[1].1 - found[0].1) * (x - found[0].0);
                if area.abs() < 0.02 {
                    continue;
                }
            }
            if let Some(f) = self.solve(sys, &wrench(u, x), &[(&zero, 1.0)]) {
                found.push((x, u, f));
                if found.len() == 3 {
                    break;
                }
            }
        }
        if found.len() < 3 {
            return None;
        }
        // f(u, x) = F0 + x D + u Fm through the three points: invert [1 x_k u_k].
        let m = nalgebra::Matrix3::from_fn(|r, c| [1.0, found[r].0, found[r].1][c]);
        let inv = m.try_inverse()?;
        let combine = |row: usize| -> Vec<f64> {
            (0..cols)
                .map(|i| (0..3).map(|k| inv[(row, k)] * found[k].2[i]).sum())
                .collect()
        };
        let (f0, d, fm) = (combine(0), combine(1), combine(2));
        let f1 = f0.iter().zip(&d).map(|(a, b)| a + b).collect();
        Some(ForceModel {
            f1,
            f0,
            fm,
            sampled: true,
        })
    }

    fn factor(&mut self, sys: &PhaseSystem) -> bool {
        self.base.factor(sys)
    }

    /// The least-norm `F = F_p + N z` with `J_Cuᵀ F = w` and friction at each `(c, σ)`:
    /// `T (c + σ F) ≤ t − δ`, with a margin `δ` of [`MARGIN`] times the largest component of
    /// `F_p`. `None` if infeasible.
    fn solve(
        &mut self,
        sys: &PhaseSystem,
        w: &[f64; 6],
        pairs: &[(&Vec<f64>, f64)],
    ) -> Option<Vec<f64>> {
        let cols = 3 * sys.k;
        let free = cols - 6;
        let mut fp = Vec::with_capacity(cols);
        self.base.min_norm(w, &mut fp);
        let margin = MARGIN * fp.iter().fold(0.0f64, |m, f| m.max(f.abs()));
        // Feasible already? (F_p is orthogonal to the nullspace, so it is the least-norm force.)
        let mut worst = f64::NEG_INFINITY;
        let mut at = Vec::with_capacity(cols);
        for (c, sigma) in pairs {
            at.clear();
            at.extend((0..cols).map(|i| c[i] + sigma * fp[i]));
            sys.friction_values(&at, &mut self.values);
            worst = self.values.iter().fold(worst, |m, v| m.max(*v));
        }
        if worst <= -margin {
            self.skipped += 1;
            return Some(fp);
        }
        if free == 0 {
            return None;
        }
        let m = 5 * sys.k;
        self.tn.clear();
        self.tn.resize(m * free, 0.0);
        sys.friction_times(&self.base.nullspace, free, &mut self.tn, free);
        self.a.clear();
        self.b.clear();
        for (c, sigma) in pairs {
            at.clear();
            at.extend((0..cols).map(|i| c[i] + sigma * fp[i]));
            sys.friction_values(&at, &mut self.values);
            self.a.extend(self.tn.iter().map(|v| sigma * v));
            self.b.extend(self.values.iter().map(|v| -v - margin));
        }
        self.qps += 1;
        let z = match self.qp.solve(free, &self.a, &self.b) {
            Solve::Solved => &self.qp.z,
            Solve::Infeasible => return None,
            Solve::Failed => {
                self.fallbacks += 1;
                let key = (sys.k, pairs.len());
                let index = match self.problems.iter().position(|(k, _)| *k == key) {
                    Some(i) => i,
                    None => {
                        let rows = m * pairs.len();
                        let problem = DenseProblem::new(free, 0, rows, Some(vec![1.0; free]));
                        self.problems.push((key, problem));
                        self.problems.len() - 1
                    }
                };
                let problem = &mut self.problems[index].1;
                if problem.solve(&vec![0.0; free], &self.a, &self.b) != Outcome::Solved {
                    return None;
                }
                &problem.z
            }
        };
        let mut f = Vec::with_capacity(cols);
        self.base.with_nullspace(&fp, z, &mut f);
        Some(f)
    }
}

/// The rows of a force model: friction `a = T Fm, b = T (F1 − F0), c = T F0 − t` (5 per point,
/// into `friction`), and torque `±(A_a − J_Caᵀ Fm, B_a − J_Caᵀ (F1 − F0), G_a − J_Caᵀ F0) − τ_max`
/// (upper then lower per limited joint, into `torque`).
pub fn model_rows(
    eval: &Evaluator,
    sys: &PhaseSystem,
    act: &Actuation,
    model: &ForceModel,
    friction: &mut [Row],
    torque: &mut [Row],
) {
    let cols = 3 * sys.k;
    let diff: Vec<f64> = (0..cols).map(|i| model.f1[i] - model.f0[i]).collect();
    let (mut ta, mut tb, mut tc) = (Vec::new(), Vec::new(), Vec::new());
    sys.friction_values(&model.fm, &mut ta);
    sys.friction_values(&diff, &mut tb);
    sys.friction_values(&model.f0, &mut tc);
    for i in 0..5 * sys.k {
        // friction_values adds f_min to the last row of each point: T x − t with t = −f_min.
        let fmin_row = i % 5 == 4;
        let (a, b) = if fmin_row {
            (ta[i] - sys.f_min[i / 5], tb[i] - sys.f_min[i / 5])
        } else {
            (ta[i], tb[i])
        };
        friction[i] = Row::new(a, b, tc[i]);
    }
    for (l, &v) in act.limited.iter().enumerate() {
        let jat = &sys.jat[l * cols..(l + 1) * cols];
        let proj = |f: &[f64]| -> f64 { jat.iter().zip(f).map(|(j, f)| j * f).sum() };
        let a = eval.a[v] - proj(&model.fm);
        let b = eval.b[v] - proj(&diff);
        let c = eval.g[v] - proj(&model.f0);
        let t = act.tau_max[l];
        torque[2 * l] = Row::new(a, b, c - t);
        torque[2 * l + 1] = Row::new(-a, -b, -c - t);
    }
}
