//! The solver against the plain reference of `tests/common` on 1000 random row tables:
//! uniform and uneven grids, velocity-like rows (bounds on `ṡ²` alone) and general rows whose
//! `s̈` coefficient keeps its sign along the path (so no dynamic singularity is handled
//! differently), rest-to-rest and with non-zero end velocities, feasible and not. And the
//! reference's profile against the optimum of the same discretisation by a convex solver
//! (Clarabel): the greedy forward pass is that optimum unless a stage's top is steep.

mod common;

use common::{Greedy, Rng};
use std::sync::Arc;
use topp::{BoundaryCondition, GridRows, Method, RetimeError, Retimer, Row, SplinePath};

/// A random smooth function of `s ∈ [0, 1]` with values in about `[-1, 1]`.
struct Smooth([(f64, f64, f64); 3]);

impl Smooth {
    fn new(rng: &mut Rng) -> Smooth {
        Smooth(std::array::from_fn(|_| {
            (
                rng.uniform(0.0, 0.5),
                rng.uniform(0.3, 3.0),
                rng.uniform(0.0, 6.3),
            )
        }))
    }
    fn at(&self, s: f64) -> f64 {
        self.0
            .iter()
            .map(|&(c, f, p)| c * (std::f64::consts::TAU * f * s + p).sin())
            .sum()
    }
}

/// One random problem: the grid, each point's rows and the end values of `ṡ²`.
struct Problem {
    grid: Vec<f64>,
    rows: Vec<Vec<Row>>,
    x_start: f64,
    x_end: f64,
}

fn problem(seed: u64) -> Problem {
    let mut rng = Rng(seed);
    let n = rng.below(8, 80);
    let grid: Vec<f64> = if rng.uniform(0.0, 1.0) < 0.5 {
        (0..=n).map(|i| i as f64 / n as f64).collect()
    } else {
        let steps: Vec<f64> = (0..n).map(|_| rng.uniform(0.3, 1.7)).collect();
        let total: f64 = steps.iter().sum();
        let mut grid = vec![0.0];
        for step in &steps {
            grid.push(grid.last().unwrap() + step / total);
        }
        *grid.last_mut().unwrap() = 1.0;
        grid
    };
    // Row k is (a, b, c) as functions of s.
    type RowFn = Box<dyn Fn(f64) -> Row>;
    let mut kinds: Vec<RowFn> = Vec::new();
    for _ in 0..rng.below(1, 3) {
        let (shape, v) = (Smooth::new(&mut rng), rng.uniform(0.5, 3.0));
        kinds.push(Box::new(move |s| {
            Row::new(0.0, (0.3 + shape.at(s)).powi(2), -v * v)
        }));
    }
    for _ in 0..rng.below(1, 6) {
        let sign = if rng.uniform(0.0, 1.0) < 0.5 {
            -1.0
        } else {
            1.0
        };
        let (fa, fb, fc) = (
            Smooth::new(&mut rng),
            Smooth::new(&mut rng),
            Smooth::new(&mut rng),
        );
        let (scale_b, scale_c) = (rng.uniform(0.0, 3.0), rng.uniform(0.5, 5.0));
        kinds.push(Box::new(move |s| {
            Row::new(
                sign * (0.2 + fa.at(s).abs()),
                scale_b * fb.at(s),
                -scale_c * (0.1 + fc.at(s).abs()),
            )
        }));
    }
    let rows = grid
        .iter()
        .map(|&s| kinds.iter().map(|k| k(s)).collect())
        .collect();
    let mut end = || {
        if rng.uniform(0.0, 1.0) < 0.7 {
            0.0
        } else {
            rng.uniform(0.0, 0.6)
        }
    };
    let (x_start, x_end) = (end(), end());
    Problem {
        grid,
        rows,
        x_start,
        x_end,
    }
}

/// The crate's solver on the problem's rows (as one user family on the grid); `optimal`:
/// [`Retimer::set_optimal`].
fn fast(p: &Problem, method: Method, optimal: bool) -> Result<topp::Timing, RetimeError> {
    let path = SplinePath::new(&[0.0, 1.0], &[0.0, 1.0], 1, &BoundaryCondition::NotAKnot);
    let mut retimer = Retimer::new(Arc::new(path.unwrap()), p.grid.clone()).unwrap();
    let flat = |f: fn(&Row) -> f64| p.rows.iter().flatten().map(f).collect::<Vec<f64>>();
    let (a, b, c) = (flat(|r| r.a), flat(|r| r.b), flat(|r| r.c));
    let family = GridRows::new("random".into(), &p.grid, a, b, c).unwrap();
    retimer.add(Box::new(family)).unwrap();
    retimer.set_optimal(optimal);
    retimer.solve(p.x_start.sqrt(), p.x_end.sqrt(), method)
}

/// Clarabel's accuracy on the durations of these tables (measured: within 6e-9 of a feasible
/// greedy profile that is the optimum; its primal residual stalls near 1e-8).
const CLARABEL: f64 = 1e-7;

/// Relative slack of the solver's rows (the feasibility tolerance of its LPs and round-off).
const ROWS: f64 = 1e-9;

/// Whether the profile `x` (`ṡ²` on the grid) stops at a point inside the path (within 1e-12
/// of its largest value).
fn stops_inside(x: &[f64]) -> bool {
    let top = x.iter().copied().fold(0.0, f64::max);
    x[1..x.len() - 1].iter().any(|&v| v <= 1e-12 * top)
}

#[test]
fn solver_matches_the_reference_on_random_row_tables() {
    let (mut solved, mut infeasible, mut worst_duration, mut worst_x) = (0, 0, 0.0f64, 0.0f64);
    let (mut with_stops, mut worst_with_stops) = (0, 0.0f64);
    let (mut steep, mut worst_gap, mut worst_greedy_gap, mut worst_optimum) = (0, 0.0, 0.0, 0.0);
    let mut rests = 0;
    for seed in 0..1000u64 {
        let p = problem(seed);
        let greedy = common::solve(&p.rows, &p.grid, p.x_start, p.x_end);
        let optimum = greedy.as_ref().ok().map(|_| {
            common::optimum(&p.rows, &p.grid, p.x_start, p.x_end)
                .unwrap_or_else(|| panic!("seed {seed}: Clarabel did not solve"))
        });
        if let (Ok(g), Some(optimum)) = (&greedy, optimum) {
            // The independent optimum is never slower than the greedy profile, and the same
            // where the greedy pass met no steep top (see `common::Greedy::steep`).
            let gap = common::duration(&p.grid, &g.x) / optimum - 1.0;
            assert!(
                gap >= -CLARABEL,
                "seed {seed}: greedy {gap:.1e} below the optimum"
            );
            if g.steep == 0 {
                worst_gap = f64::max(worst_gap, gap);
                assert!(
                    gap <= CLARABEL,
                    "seed {seed}: greedy {gap:.1e} above the optimum"
                );
            } else {
                steep += 1;
                if gap.is_finite() {
                    worst_greedy_gap = f64::max(worst_greedy_gap, gap);
                } else {
                    rests += 1;
                }
            }
        }
        let runs = [Method::Mvc, Method::Reachability].map(|m| [(m, false), (m, true)]);
        for (method, optimal) in runs.into_iter().flatten() {
            let ours = fast(&p, method, optimal);
            // The program runs only where asked for or where the greedy profile stops.
            let program = greedy
                .as_ref()
                .is_ok_and(|g| g.steep > 0 && (optimal || stops_inside(&g.x)));
            if let Ok(timing) = &ours {
                let violation = common::violation(&p.rows, &p.grid, &timing.profile.x);
                assert!(
                    violation <= ROWS,
                    "seed {seed} {method:?}: a row violated by {violation:.1e}"
                );
            }
            if let (Ok(timing), Ok(g)) = (&ours, &greedy) {
                assert_eq!(
                    timing.profile.steep,
                    g.steep > 0,
                    "seed {seed} {method:?} {optimal}"
                );
                assert!(
                    program || !timing.profile.optimum,
                    "seed {seed} {method:?} {optimal}"
                );
                if !optimal && program {
                    assert!(
                        timing.profile.optimum,
                        "seed {seed} {method:?}: still greedy"
                    );
                }
            }
            match (ours, &greedy) {
                // Asked for, or where the greedy profile stops inside the path after a steep
                // top: the solver's own cone program and the follow of its profile.
                (Ok(timing), Ok(_)) if program => {
                    let optimum = optimum.unwrap();
                    let error = timing.duration() / optimum - 1.0;
                    worst_optimum = f64::max(worst_optimum, error.abs());
                    assert!(
                        error.abs() <= CLARABEL,
                        "seed {seed} {method:?}: {} s against the optimum {optimum} s",
                        timing.duration()
                    );
                    solved += 1;
                }
                (Ok(timing), Ok(Greedy { x, .. })) => {
                    // Without steep tops, or not asked for the optimum: the greedy profile.
                    let expected = common::duration(&p.grid, x);
                    let error = (timing.duration() / expected - 1.0).abs();
                    let top = x.iter().copied().fold(0.0, f64::max);
                    // At a stop inside the path (ṡ² = 0 on the grid) a round-off of 1e-16 in
                    // ṡ² is 1e-8 in ṡ, and the time of the segments next to it moves by that.
                    let stops = stops_inside(x);
                    if stops {
                        with_stops += 1;
                        worst_with_stops = worst_with_stops.max(error);
                    } else {
                        worst_duration = worst_duration.max(error);
                    }
                    assert!(
                        error <= if stops { 1e-7 } else { 1e-12 },
                        "seed {seed} {method:?}: {} s against {expected} s",
                        timing.duration()
                    );
                    for (i, (ours, theirs)) in timing.profile.x.iter().zip(x).enumerate() {
                        let gap = (ours - theirs).abs() / top;
                        worst_x = worst_x.max(gap);
                        assert!(
                            gap <= 1e-10,
                            "seed {seed} {method:?} point {i}: {ours} {theirs}"
                        );
                    }
                    solved += 1;
                }
                (Err(RetimeError::Infeasible { .. }), Err(_)) => infeasible += 1,
                (ours, theirs) => panic!(
                    "seed {seed} {method:?} optimal {optimal}: ours {:?}, reference {theirs:?}",
                    ours.map(|t| t.duration())
                ),
            }
        }
    }
    eprintln!(
        "{solved} solves agreed (worst duration error {worst_duration:.1e}; {with_stops} with a \
         stop inside the path, worst {worst_with_stops:.1e}; worst ṡ² error {worst_x:.1e} of the \
         largest), {infeasible} infeasible in both. Against Clarabel's optimum: the reference \
         within {worst_gap:.1e} where it met no steep top; {steep} tables with one, where it is \
         slower by up to {:.1} % or at rest on a whole segment ({rests}), and the solver within \
         {worst_optimum:.1e}",
        100.0 * worst_greedy_gap
    );
    // Both outcomes are exercised.
    assert!(
        solved >= 2000 && infeasible >= 100 && steep >= 5,
        "{solved} solved, {infeasible} infeasible, {steep} steep"
    );
}
