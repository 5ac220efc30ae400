//! The two-variable LPs of `topp::feasible` against the vertices of their polygons, enumerated
//! in `tests/common`: the interval of `ṡ²` on random row sets (bounded, empty, thin, with
//! rows that bound `ṡ²` alone), and the interval of `s̈` at a given `ṡ²`.

mod common;

use common::Rng;
use topp::feasible::{u_range, x_interval, x_upper, LineBuffer};
use topp::Row;

/// A random row set: rows through a random point `(u0, x0)` (so most sets are feasible),
/// pushed out or in by a random offset, and a velocity-like bound on `ṡ²`.
fn rows(rng: &mut Rng) -> Vec<Row> {
    let (u0, x0) = (rng.uniform(-3.0, 3.0), rng.uniform(0.0, 4.0));
    let mut rows: Vec<Row> = (0..rng.below(2, 12))
        .map(|_| {
            let angle = rng.uniform(0.0, std::f64::consts::TAU);
            let (a, b) = (angle.cos(), angle.sin());
            // Mostly slack at (u0, x0); a few tight or violated there.
            let offset = if rng.uniform(0.0, 1.0) < 0.85 {
                rng.uniform(0.0, 2.0)
            } else {
                rng.uniform(-0.3, 0.0)
            };
            Row::new(a, b, -(a * u0 + b * x0) - offset)
        })
        .collect();
    rows.push(Row::new(0.0, 1.0, -rng.uniform(0.5, 8.0)));
    if rng.uniform(0.0, 1.0) < 0.3 {
        rows.push(Row::new(0.0, -1.0, rng.uniform(0.0, 1.0)));
    }
    rows
}

#[test]
fn x_interval_matches_vertex_enumeration() {
    let (mut feasible, mut empty, mut worst) = (0, 0, 0.0f64);
    for seed in 0..20000u64 {
        let mut rng = Rng(seed);
        let rows = rows(&mut rng);
        let lines = LineBuffer::of(&rows);
        let ours = x_interval(&lines.lines(), 0.0, f64::INFINITY);
        match (ours, common::x_range(&rows)) {
            (Ok((lo, hi)), Some((r_lo, r_hi))) => {
                let scale = 1.0 + r_hi.abs();
                let error = (lo - r_lo).abs().max((hi - r_hi).abs()) / scale;
                worst = worst.max(error);
                assert!(
                    error <= 1e-12,
                    "seed {seed}: [{lo}, {hi}] against [{r_lo}, {r_hi}]"
                );
                let top = x_upper(&lines.lines(), 0.0, f64::INFINITY).unwrap();
                assert_eq!(top, hi, "seed {seed}");
                feasible += 1;
            }
            (Err(_), None) => empty += 1,
            (ours, theirs) => panic!("seed {seed}: ours {ours:?}, enumeration {theirs:?}"),
        }
    }
    eprintln!("{feasible} feasible sets (worst error {worst:.1e}), {empty} empty in both");
    assert!(
        feasible > 5000 && empty > 1000,
        "{feasible} feasible, {empty} empty"
    );
}

#[test]
fn u_range_is_the_interval_of_the_rows_at_that_x() {
    for seed in 0..5000u64 {
        let mut rng = Rng(seed);
        let rows = rows(&mut rng);
        let lines = LineBuffer::of(&rows);
        let x = rng.uniform(0.0, 5.0);
        let (lo, hi, x_violation) = u_range(&lines.lines(), x);
        let bound = |sign: f64| {
            rows.iter()
                .filter(|r| r.a * sign > 0.0)
                .map(|r| (-r.b * x - r.c) / r.a)
                .fold(sign * f64::INFINITY, |m: f64, v| {
                    if sign > 0.0 {
                        m.min(v)
                    } else {
                        m.max(v)
                    }
                })
        };
        let (r_lo, r_hi) = (bound(-1.0), bound(1.0));
        let close = |p: f64, q: f64| p == q || (p - q).abs() <= 1e-12 * (1.0 + q.abs());
        assert!(
            close(lo, r_lo) && close(hi, r_hi),
            "seed {seed}: [{lo}, {hi}] [{r_lo}, {r_hi}]"
        );
        let violated = rows.iter().any(|r| r.a == 0.0 && r.b * x + r.c > 0.0);
        assert_eq!(x_violation.is_some(), violated, "seed {seed} at x = {x}");
    }
}
