//! Retiming benches: a seeded random 7-DoF path (5 waypoints), velocity + acceleration limits
//! at N = 100, 1000, 10000 (rows, then solve; with constant and with linear s̈ per segment),
//! and Panda's torque limits at N = 1000.
//! `cargo bench --bench retiming`.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::sync::Arc;
use topp::{
    BoundaryCondition, JointAcceleration, JointVelocity, Method, Retimer, Scheme, SplinePath,
};

mod robots;

fn waypoints(dof: usize, seed: u64) -> Vec<f64> {
    let mut state = seed;
    (0..5 * dof)
        .map(|_| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.0
        })
        .collect()
}

fn problem(n: usize) -> Retimer {
    let ss = [0.0, 0.25, 0.5, 0.75, 1.0];
    let path =
        Arc::new(SplinePath::new(&ss, &waypoints(7, 1), 7, &BoundaryCondition::NotAKnot).unwrap());
    let names: Vec<String> = (0..7).map(|j| format!("q{j}")).collect();
    let mut r = Retimer::uniform(path, n).unwrap();
    r.add(Box::new(
        JointVelocity::new(
            vec![2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61],
            names.clone(),
        )
        .unwrap(),
    ))
    .unwrap();
    r.add(Box::new(
        JointAcceleration::new(vec![15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0], names).unwrap(),
    ))
    .unwrap();
    r
}

fn retiming(c: &mut Criterion) {
    for n in [100, 1000, 10000] {
        let mut r = problem(n);
        c.bench_function(&format!("vel+acc/N={n}/rows"), |b| {
            b.iter(|| black_box(r.rows()))
        });
        c.bench_function(&format!("vel+acc/N={n}/rows+solve"), |b| {
            b.iter(|| black_box(r.solve(0.0, 0.0, Method::Mvc).unwrap().duration()))
        });
        c.bench_function(&format!("vel+acc/N={n}/rows+solve (ra)"), |b| {
            b.iter(|| black_box(r.solve(0.0, 0.0, Method::Reachability).unwrap().duration()))
        });
        r.set_scheme(Scheme::LinearSdd);
        c.bench_function(&format!("vel+acc/N={n}/rows+solve (linear s̈)"), |b| {
            b.iter(|| black_box(r.solve(0.0, 0.0, Method::Mvc).unwrap().duration()))
        });
    }
    for (name, model) in robots::bench_models() {
        if model.is_floating() {
            continue;
        }
        let model = Arc::new(model);
        let nv = model.nv();
        let mid: Vec<f64> = (0..nv)
            .map(|j| 0.5 * (model.lower_position_limit()[j] + model.upper_position_limit()[j]))
            .collect();
        let wp: Vec<f64> = waypoints(nv, 2)
            .iter()
            .enumerate()
            .map(|(k, w)| mid[k % nv] + 0.2 * w)
            .collect();
        let path = Arc::new(
            SplinePath::new(
                &[0.0, 0.25, 0.5, 0.75, 1.0],
                &wp,
                nv,
                &BoundaryCondition::NotAKnot,
            )
            .unwrap(),
        );
        let mut r = Retimer::uniform(path, 1000).unwrap();
        r.add(Box::new(
            JointVelocity::new(
                model.velocity_limit().as_slice().to_vec(),
                model.joint_names().iter().map(|s| s.to_string()).collect(),
            )
            .unwrap(),
        ))
        .unwrap();
        r.add(Box::new(
            kinoretime::TorqueLimits::new(model.clone(), model.effort_limit().as_slice().to_vec())
                .unwrap(),
        ))
        .unwrap();
        c.bench_function(&format!("{name} vel+torque/N=1000/rows"), |b| {
            b.iter(|| black_box(r.rows()))
        });
        c.bench_function(&format!("{name} vel+torque/N=1000/rows+solve"), |b| {
            b.iter(|| black_box(r.solve(0.0, 0.0, Method::Mvc).unwrap().duration()))
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = retiming
}
criterion_main!(benches);
