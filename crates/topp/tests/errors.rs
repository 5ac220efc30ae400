//! Infeasible problems end in an error that names `s`, the grid index and the row.

use std::sync::Arc;
use topp::{
    BoundaryCondition, FixedVelocity, JointAcceleration, JointVelocity, Method, RetimeError,
    Retimer, SplinePath,
};

fn retimer(n: usize) -> Retimer {
    let path = Arc::new(
        SplinePath::new(
            &[0.0, 1.0, 2.0],
            &[0.0, 0.5, 2.0],
            1,
            &BoundaryCondition::NotAKnot,
        )
        .unwrap(),
    );
    let mut r = Retimer::uniform(path, n).unwrap();
    r.add(Box::new(
        JointVelocity::new(vec![1.0], vec!["elbow".into()]).unwrap(),
    ))
    .unwrap();
    r.add(Box::new(
        JointAcceleration::new(vec![2.0], vec!["elbow".into()]).unwrap(),
    ))
    .unwrap();
    r
}

#[test]
fn forced_velocity_above_the_limit_names_the_velocity_row() {
    let mut r = retimer(200);
    r.add(Box::new(FixedVelocity::new(vec![(1.2, 1.5, 5.0)]).unwrap()))
        .unwrap();
    for method in [Method::Mvc, Method::Reachability] {
        match r.solve(0.0, 0.0, method) {
            Err(RetimeError::Infeasible {
                s,
                index,
                constraint,
                ..
            }) => {
                assert!((1.2..=1.5).contains(&s), "{s}");
                assert_eq!(r.grid()[index], s);
                assert!(
                    constraint.contains("velocity[elbow]") || constraint.contains("fixed_velocity"),
                    "{constraint}"
                );
            }
            other => panic!("{method:?}: expected infeasible, got {other:?}"),
        }
    }
}

#[test]
fn boundary_velocity_out_of_reach() {
    let mut r = retimer(200);
    let err = r.solve(0.0, 50.0, Method::Mvc).unwrap_err();
    assert!(
        matches!(&err, RetimeError::Infeasible { index: 200, detail, .. }
            if detail.contains("ṡ(end)")),
        "{err}"
    );
    let err = r.solve(-1.0, 0.0, Method::Mvc).unwrap_err();
    assert!(matches!(err, RetimeError::Input(_)));
}

#[test]
fn both_solvers_agree_and_nonzero_boundary_velocities_work() {
    let mut r = retimer(1000);
    let a = r.solve(0.3, 0.5, Method::Mvc).unwrap();
    let b = r.solve(0.3, 0.5, Method::Reachability).unwrap();
    assert!((a.duration() - b.duration()).abs() < 1e-9 * a.duration());
    assert!((a.sd[0] - 0.3).abs() < 1e-12 && (a.sd[1000] - 0.5).abs() < 1e-12);
    // Exact at the grid points; between them the velocity bound (linear in ṡ², quadratic in
    // q_s) can be exceeded at second order in the grid step: 2.9e-6 here.
    for report in r.verify(&a, 1e-3).unwrap() {
        assert!(
            matches!(report.check, topp::Check::Ratio(x) if x <= 1.0 + 1e-5),
            "{report:?}"
        );
    }
    // Sampling composes the path exactly: the last sample is the path's end.
    let times = a.sample_times(0.01).unwrap();
    let (q, qd, _) = a.sample(r.path().as_ref(), &times);
    assert!((q[q.len() - 1] - 2.0).abs() < 1e-12);
    let (mut q0, mut qs0, mut qss0) = ([0.0], [0.0], [0.0]);
    r.path().eval(0.0, &mut q0, &mut qs0, &mut qss0);
    assert!((qd[0] - 0.3 * qs0[0]).abs() < 1e-12);
    assert!((a.time_at(2.0) - a.duration()).abs() < 1e-12);
}

/// Two rows per point, the second with a bad entry (`a`, `b` or `c`: `bad`) at grid point `at`
/// (a family whose model fails there); or, with `middle`, at the middle of segment `at`. With
/// `x_only`, rows that bound `ṡ²` alone (`a = 0`), declared so.
struct Broken {
    at: usize,
    entry: usize,
    bad: f64,
    middle: bool,
    x_only: bool,
}

impl topp::ConstraintFamily for Broken {
    fn name(&self) -> &str {
        "broken"
    }
    fn rows_per_point(&self) -> usize {
        2
    }
    fn row_label(&self, k: usize) -> String {
        format!("broken[{k}]")
    }
    fn rows(&mut self, p: &topp::PathPoint, out: &mut [topp::Row]) {
        let mut entries = if self.x_only {
            [0.0, 1.0, -4.0]
        } else {
            [1.0, 0.0, -1.0]
        };
        out[0] = topp::Row::new(entries[0], entries[1], entries[2]);
        // Midpoints have no index: they are found by s, on the uniform grid of 100 segments
        // over s ∈ [0, 2].
        let here = if self.middle {
            p.index.is_none() && (p.s * 50.0 - 0.5 - self.at as f64).abs() < 1e-6
        } else {
            p.index == Some(self.at)
        };
        if here {
            entries[self.entry] = self.bad;
        }
        out[1] = topp::Row::new(entries[0], entries[1], entries[2]);
    }
    fn check(&mut self, _: &topp::PathPoint, _: f64, _: f64) -> topp::Check {
        topp::Check::Unavailable
    }
    fn on_segment_midpoints(&self) -> bool {
        self.middle
    }
    fn rows_bound_x_only(&self) -> bool {
        self.x_only
    }
}

#[test]
fn a_non_finite_row_is_named_where_it_is() {
    // Every entry, NaN and both infinities, at the first, an inner and the last grid point and
    // at a segment's middle.
    // Rows declared to bound ṡ² alone (filed without a test of their a) are checked too.
    for (at, middle) in [
        (37, false),
        (0, false),
        (100, false),
        (37, true),
        (0, true),
        (99, true),
    ] {
        for (entry, x_only) in [(0, false), (1, false), (2, false), (1, true), (2, true)] {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut r = retimer(100);
                r.add(Box::new(Broken {
                    at,
                    entry,
                    bad,
                    middle,
                    x_only,
                }))
                .unwrap();
                let case =
                    format!("entry {entry} = {bad} at {at} (middle: {middle}, x-only: {x_only})");
                match r.solve(0.0, 0.0, Method::Mvc) {
                    Err(RetimeError::Infeasible {
                        index,
                        constraint,
                        detail,
                        ..
                    }) => {
                        let label = if middle {
                            "broken[1] (between grid points)"
                        } else {
                            "broken[1]"
                        };
                        assert_eq!((index, constraint.as_str()), (at, label), "{case}");
                        assert!(detail.contains("not finite"), "{case}: {detail}");
                    }
                    other => panic!("{case}: expected a non-finite row, got {other:?}"),
                }
            }
        }
    }
}

#[test]
fn the_order_of_the_families_changes_nothing() {
    // The row table files the families whose rows bound ṡ² alone first: the same profile, bit
    // for bit, and the same row named when infeasible, whatever order they came in.
    let path = Arc::new(
        SplinePath::new(
            &[0.0, 1.0, 2.0],
            &[0.0, 0.5, 2.0],
            1,
            &BoundaryCondition::NotAKnot,
        )
        .unwrap(),
    );
    let velocity = || Box::new(JointVelocity::new(vec![1.0], vec!["elbow".into()]).unwrap());
    let acceleration =
        || Box::new(JointAcceleration::new(vec![2.0], vec!["elbow".into()]).unwrap());
    let forced = || Box::new(FixedVelocity::new(vec![(1.2, 1.5, 5.0)]).unwrap());
    let mut solved = Vec::new();
    for acceleration_first in [false, true] {
        let mut r = Retimer::uniform(path.clone(), 300).unwrap();
        if acceleration_first {
            r.add(acceleration()).unwrap();
            r.add(velocity()).unwrap();
        } else {
            r.add(velocity()).unwrap();
            r.add(acceleration()).unwrap();
        }
        let timing = r.solve(0.1, 0.2, Method::Mvc).unwrap();
        r.add(forced()).unwrap();
        let err = r.solve(0.0, 0.0, Method::Mvc).unwrap_err().to_string();
        solved.push((timing.sd.clone(), timing.profile.u.clone(), err));
    }
    assert_eq!(solved[0], solved[1]);
}

#[test]
fn of_several_points_that_fail_at_rest_the_first_is_named() {
    // A user row `c > 0` (no ṡ, s̈ satisfies it) at grid points 30 and 70: the solvers find
    // point 70 first going backwards, yet name point 30, the first along the path.
    let points = 101;
    let c: Vec<f64> = (0..points)
        .map(|i| if i == 30 || i == 70 { 0.5 } else { -1.0 })
        .collect();
    for method in [Method::Mvc, Method::Reachability] {
        for scheme in [topp::Scheme::ConstantSdd, topp::Scheme::LinearSdd] {
            let mut r = retimer(points - 1);
            r.set_scheme(scheme);
            let grid = r.grid().to_vec();
            r.add(Box::new(
                topp::GridRows::new(
                    "user".into(),
                    &grid,
                    vec![0.0; points],
                    vec![0.0; points],
                    c.clone(),
                )
                .unwrap(),
            ))
            .unwrap();
            match r.solve(0.0, 0.0, method) {
                Err(RetimeError::Infeasible {
                    index, constraint, ..
                }) => assert_eq!(
                    (index, constraint.as_str()),
                    (30, "user[0]"),
                    "{method:?} {scheme:?}"
                ),
                other => panic!("{method:?} {scheme:?}: expected infeasible, got {other:?}"),
            }
        }
    }
}

/// An end velocity within the end point's limits that the acceleration limit cannot reach
/// from rest: both methods say so (the curve method used to end on it by breaking the
/// acceleration limit on the last segment).
#[test]
fn end_velocity_out_of_acceleration_reach_is_infeasible_for_both_methods() {
    let path = SplinePath::new(&[0.0, 1.0], &[0.0, 1.0], 1, &BoundaryCondition::NotAKnot);
    let mut r = Retimer::uniform(Arc::new(path.unwrap()), 100).unwrap();
    r.add(Box::new(
        JointAcceleration::new(vec![1.0], vec!["elbow".into()]).unwrap(),
    ))
    .unwrap();
    r.add(Box::new(
        JointVelocity::new(vec![10.0], vec!["elbow".into()]).unwrap(),
    ))
    .unwrap();
    // From rest, ṡ² reaches at most 2 a s = 2 at s = 1: ṡ(end) = 1.5 is out of reach.
    assert!(r.solve(0.0, 1.4, Method::Mvc).is_ok());
    for method in [Method::Mvc, Method::Reachability] {
        match r.solve(0.0, 1.5, method) {
            Err(RetimeError::Infeasible { .. }) => {}
            other => panic!(
                "{method:?}: expected infeasible, got {:?}",
                other.map(|t| t.sd)
            ),
        }
    }
}

/// A family whose name is taken, or whose rows were made on another grid, is refused.
#[test]
fn families_with_a_taken_name_or_another_grid_are_refused() {
    let mut r = retimer(10);
    let again = JointVelocity::new(vec![2.0], vec!["elbow".into()]).unwrap();
    let e = r.add(Box::new(again)).unwrap_err();
    assert!(
        matches!(&e, RetimeError::Input(m) if m.contains("'velocity' is already")),
        "{e}"
    );
    let other: Vec<f64> = (0..=20).map(|i| i as f64 / 10.0).collect();
    let zeros = vec![0.0; other.len()];
    let rows = topp::GridRows::new("user".into(), &other, zeros.clone(), zeros.clone(), zeros);
    let e = r.add(Box::new(rows.unwrap())).unwrap_err();
    assert!(
        matches!(&e, RetimeError::Input(m) if m.contains("21 points")),
        "{e}"
    );
    let before = r.revision();
    r.fix_velocity(0.5, 0.6, 0.1).unwrap();
    assert!(r.revision() > before);
}
