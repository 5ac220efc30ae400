//! A solve reuses the buffers of earlier ones on its thread (the sampled path, the rows and
//! their lines) without clearing them: it must give the same answer whatever ran before.

use std::sync::Arc;
use topp::{
    BoundaryCondition, GridRows, JointAcceleration, JointVelocity, Method, Retimer, SplinePath,
};

/// A 2-DoF path with velocity and acceleration limits on `n` segments.
fn limited(n: usize) -> Retimer {
    let path = Arc::new(
        SplinePath::new(
            &[0.0, 0.5, 1.0],
            &[0.0, 1.0, 0.4, -0.3, 1.0, 0.2],
            2,
            &BoundaryCondition::NotAKnot,
        )
        .unwrap(),
    );
    let mut r = Retimer::uniform(path, n).unwrap();
    let names = vec!["a".to_string(), "b".to_string()];
    r.add(Box::new(
        JointVelocity::new(vec![1.5, 2.0], names.clone()).unwrap(),
    ))
    .unwrap();
    r.add(Box::new(
        JointAcceleration::new(vec![4.0, 3.0], names).unwrap(),
    ))
    .unwrap();
    r
}

/// A 1-DoF path with many user rows (a larger table per point) on `n` segments.
fn wide(n: usize) -> Retimer {
    let path = Arc::new(
        SplinePath::new(&[0.0, 1.0], &[0.0, 2.0], 1, &BoundaryCondition::NotAKnot).unwrap(),
    );
    let mut r = Retimer::uniform(path, n).unwrap();
    let (m, points) = (9, n + 1);
    let a = (0..points * m)
        .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    let b = (0..points * m).map(|k| 0.1 * (k % m) as f64).collect();
    let c = (0..points * m).map(|k| -3.0 - (k % 5) as f64).collect();
    r.add(Box::new(
        GridRows::new("user".into(), r.grid(), a, b, c).unwrap(),
    ))
    .unwrap();
    r
}

#[test]
fn a_solve_is_the_same_whatever_ran_before_on_its_thread() {
    for n in [50, 400] {
        let first = limited(n).solve(0.0, 0.0, Method::Mvc).unwrap();
        // Larger and smaller tables of other shapes in between, one of them infeasible.
        for k in [1000, 30, 2000] {
            wide(k).solve(0.0, 0.0, Method::Mvc).unwrap();
            limited(k).solve(0.0, 50.0, Method::Mvc).unwrap_err();
        }
        let again = limited(n).solve(0.0, 0.0, Method::Mvc).unwrap();
        assert_eq!(
            first.duration().to_bits(),
            again.duration().to_bits(),
            "N = {n}"
        );
        assert_eq!(first.sd, again.sd, "N = {n}");
        assert_eq!(first.profile.mvc, again.profile.mvc, "N = {n}");
    }
}

/// A family without [`topp::ConstraintFamily::boxed_clone`].
struct Unique;

impl topp::ConstraintFamily for Unique {
    fn name(&self) -> &str {
        "unique"
    }
    fn rows_per_point(&self) -> usize {
        1
    }
    fn row_label(&self, _: usize) -> String {
        "unique".into()
    }
    fn rows(&mut self, _: &topp::PathPoint, out: &mut [topp::Row]) {
        out[0] = topp::Row::new(1.0, 0.0, -10.0);
    }
    fn check(&mut self, _: &topp::PathPoint, _: f64, _: f64) -> topp::Check {
        topp::Check::Unavailable
    }
}

#[test]
fn a_copy_is_solved_and_changed_on_its_own() {
    let mut original = limited(300);
    let plain = original.solve(0.0, 0.0, Method::Mvc).unwrap();
    let mut copy = original.try_clone().unwrap();
    copy.fix_velocity(0.4, 0.6, 0.5).unwrap();
    let windowed = copy.solve(0.0, 0.0, Method::Mvc).unwrap();
    // The copy with its window is the problem built afresh with it ...
    let mut fresh = limited(300);
    fresh.fix_velocity(0.4, 0.6, 0.5).unwrap();
    let expected = fresh.solve(0.0, 0.0, Method::Mvc).unwrap();
    assert_eq!(windowed.sd, expected.sd);
    assert!(windowed.duration() > plain.duration());
    // ... and the original keeps its own.
    let again = original.solve(0.0, 0.0, Method::Mvc).unwrap();
    assert_eq!(again.sd, plain.sd);
    // A family that cannot be copied is named.
    original.add(Box::new(Unique)).unwrap();
    let err = original.try_clone().err().expect("Unique has no copy");
    assert!(
        err.to_string().contains("'unique' cannot be copied"),
        "{err}"
    );
}
