//! Second-order retimings between grid points: rows at a spline's knots inside segments, and
//! `Retimer::set_hold_between` on coarse grids, checked by sampling the output at 1 kHz.

mod common;

use common::splines::{retimer_on, spline};
use topp::{Check, Method, RetimeError, Retimer, Scheme, Timing};

/// The worst ratio to its limit of every family at 1 kHz.
fn worst(retimer: &mut Retimer, timing: &Timing) -> f64 {
    let reports = retimer.verify(timing, 0.001).unwrap();
    reports
        .iter()
        .fold(0.0, |worst, report| match report.check {
            Check::Ratio(ratio) => worst.max(ratio),
            _ => panic!("{report:?}"),
        })
}

/// With N = 777 or 999 the knots at s = 0.25, 0.5 and 0.75 are inside segments, where `q_ss`
/// kinks: at the knots themselves the speeds and accelerations are within their limits to
/// round-off with either scheme, and at 1 kHz within 1e-4 with a constant `s̈` (the
/// acceleration exceeded its limit by up to 0.29 % on these splines without the rows at the
/// knots) and 3.4e-4 with a linear one (between the points its rows hold).
#[test]
fn the_limits_hold_at_knots_inside_segments() {
    let schemes = [Scheme::ConstantSdd, Scheme::LinearSdd];
    for (seed, scheme) in (0..10).flat_map(|seed| schemes.map(|scheme| (seed, scheme))) {
        for segments in [777, 999] {
            let path = spline(6 + seed as usize % 2, seed);
            let knots = path.knots()[1..4].to_vec();
            let mut retimer = retimer_on(path.clone(), 3.0, 8.0, segments);
            retimer.set_scheme(scheme);
            let timing = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
            let times: Vec<f64> = knots.iter().map(|&s| timing.time_at(s)).collect();
            let (_, qd, qdd) = timing.sample(path.as_ref(), &times);
            let speed = qd.iter().fold(0.0f64, |a, v| a.max(v.abs() / 3.0));
            let acceleration = qdd.iter().fold(0.0f64, |a, v| a.max(v.abs() / 8.0));
            let what = format!("seed {seed}, {scheme:?}, N = {segments}");
            assert!(
                speed.max(acceleration) <= 1.0 + 1e-12,
                "{what}: {acceleration}"
            );
            let ratio = worst(&mut retimer, &timing);
            let within = if scheme == Scheme::ConstantSdd {
                1e-4
            } else {
                3.4e-4
            };
            assert!(ratio <= 1.0 + within, "{what}: {ratio}");
        }
    }
}

/// On 50 and 100 segments a constant `s̈` exceeds the limits between grid points (by up to
/// 0.79 % and 0.23 % on these splines); held between them, by at most 0.1 %. (The durations
/// move either way: these splines' profiles pass dynamic singularities, whose windows of one
/// `s̈` sit where the rows put them.) On 1000 segments nothing is exceeded: the same timing.
#[test]
fn held_between_grid_points_the_limits_hold_on_coarse_grids() {
    for segments in [50, 100, 1000] {
        let mut free_worst = 0.0f64;
        for seed in 0..10 {
            let mut retimer = retimer_on(spline(6 + seed as usize % 2, seed), 3.0, 8.0, segments);
            let free = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
            free_worst = free_worst.max(worst(&mut retimer, &free));
            retimer.set_hold_between(true);
            let held = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
            let what = format!("seed {seed}, N = {segments}");
            let ratio = worst(&mut retimer, &held);
            assert!(ratio <= 1.001, "{what}: {ratio}");
            if segments == 1000 {
                assert_eq!(held.duration(), free.duration(), "{what}");
            }
        }
        if segments < 1000 {
            assert!(free_worst > 1.002, "N = {segments}: {free_worst}");
        }
    }
}

#[test]
fn holding_between_grid_points_needs_a_constant_sdd() {
    let mut retimer = retimer_on(spline(6, 0), 3.0, 8.0, 100);
    retimer.set_scheme(Scheme::LinearSdd);
    retimer.set_hold_between(true);
    let refused = retimer.solve(0.0, 0.0, Method::Mvc);
    assert!(matches!(refused, Err(RetimeError::Input(m)) if m.contains("constant")));
    retimer.set_hold_between(false);
    assert!(retimer.solve(0.0, 0.0, Method::Mvc).is_ok());
}

/// A fixed-velocity window holds at the grid points in it, not at a knot inside the segment
/// across its edge: that segment's far end stays free (with the window's rows at the knot,
/// `ṡ` was pinned there too, which pinned the segment's `s̈` to zero and so its far end; on
/// kino4's demo that made P2's windows 10 % slower).
#[test]
fn a_window_is_not_held_at_a_knot_across_its_edge() {
    for seed in 0..4 {
        let mut retimer = retimer_on(spline(6, seed), 3.0, 8.0, 777);
        let grid = retimer.grid().to_vec();
        // The segment with the knot at s = 0.5, and a window from between its start and the
        // knot to 0.6, at a third of the free profile's speed there.
        let i = grid.partition_point(|&g| g <= 0.5) - 1;
        let free = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
        let v = free.profile.x[i + 1].sqrt() / 3.0;
        let edge = grid[i] + 0.5 * (0.5 - grid[i]);
        retimer.fix_velocity(edge, 0.6, v).unwrap();
        let timing = retimer.solve(0.0, 0.0, Method::Mvc).unwrap();
        let x = &timing.profile.x;
        let what = format!("seed {seed}");
        assert!(
            (x[i + 1] - v * v).abs() <= 1e-9 * v * v,
            "{what}: {}",
            x[i + 1]
        );
        assert!(x[i] > 1.1 * v * v, "{what}: {} against {}", x[i], v * v);
    }
}
