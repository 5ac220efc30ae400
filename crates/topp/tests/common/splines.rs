//! Seeded splines and retimers on them with joint velocity and acceleration limits.
#![allow(dead_code)]

use std::sync::Arc;
use topp::{BoundaryCondition, JointAcceleration, JointVelocity, Retimer, SplinePath};

/// A retimer on `path` with N = 1000 and joint velocity and acceleration limits.
pub fn retimer(path: Arc<SplinePath>, v: f64, a: f64) -> Retimer {
    retimer_on(path, v, a, 1000)
}

/// [`retimer`] with `segments` uniform segments.
pub fn retimer_on(path: Arc<SplinePath>, v: f64, a: f64, segments: usize) -> Retimer {
    let dof = topp::Path::nv(path.as_ref());
    let names: Vec<String> = (0..dof).map(|j| format!("q{j}")).collect();
    let mut retimer = Retimer::uniform(path, segments).unwrap();
    let velocity = JointVelocity::new(vec![v; dof], names.clone()).unwrap();
    let acceleration = JointAcceleration::new(vec![a; dof], names).unwrap();
    retimer.add(Box::new(velocity)).unwrap();
    retimer.add(Box::new(acceleration)).unwrap();
    retimer
}

/// Five seeded waypoints of `dof` joints in ±2 rad at s = 0, 0.25, …, 1.
pub fn spline(dof: usize, seed: u64) -> Arc<SplinePath> {
    let mut state = seed;
    let mut uniform = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.0
    };
    let waypoints: Vec<f64> = (0..5 * dof).map(|_| uniform()).collect();
    let ss = [0.0, 0.25, 0.5, 0.75, 1.0];
    Arc::new(SplinePath::new(&ss, &waypoints, dof, &BoundaryCondition::NotAKnot).unwrap())
}
