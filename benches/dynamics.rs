//! Dynamics benches on TALOS (free-flyer, nv = 38) and Panda (nv = 9): forward kinematics,
//! RNEA, the path coefficients of the torque rows, CRBA, joint and frame Jacobians,
//! centre-of-mass Jacobian. One seeded random state each; on Panda also the path coefficients
//! at `rbd::LANES` points a call.
//! `cargo bench --bench dynamics`; compare with Pinocchio through `benches/pinocchio/run.sh`.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

mod robots;

fn dynamics(c: &mut Criterion) {
    for (name, model) in robots::bench_models() {
        let mut data = rbd::Data::new(&model);
        let q = rbd::random_configuration(&model, 7);
        let v: Vec<f64> = (0..model.nv())
            .map(|i| ((i * 37 % 11) as f64 - 5.0) * 0.1)
            .collect();
        let a: Vec<f64> = (0..model.nv())
            .map(|i| ((i * 17 % 13) as f64 - 6.0) * 0.1)
            .collect();
        let q = q.as_slice();
        let last_frame = model.frames().len() - 1;
        c.bench_function(&format!("{name}/fk"), |b| {
            b.iter(|| rbd::forward_kinematics(&model, &mut data, black_box(q)).unwrap())
        });
        c.bench_function(&format!("{name}/rnea"), |b| {
            b.iter(|| {
                rbd::rnea(
                    &model,
                    &mut data,
                    black_box(q),
                    black_box(&v),
                    black_box(&a),
                )
                .unwrap();
            })
        });
        // The torque rows' coefficients A, B, G at one path point (q_s = v, q_ss = a).
        let (mut ca, mut cb, mut cg) = (vec![0.0; v.len()], vec![0.0; v.len()], vec![0.0; v.len()]);
        c.bench_function(&format!("{name}/path_inverse_dynamics"), |b| {
            b.iter(|| {
                rbd::path_inverse_dynamics(
                    &model,
                    &mut data,
                    black_box(q),
                    black_box(&v),
                    black_box(&a),
                    [&mut ca, &mut cb, &mut cg],
                )
                .unwrap();
            })
        });
        // The same at LANES points a call (fixed-base models only): time a call / LANES for
        // the time a point.
        if let Some(mut work) = rbd::PathLanes::new(&model) {
            let lanes = rbd::LANES;
            let (q4, v4, a4) = (q.repeat(lanes), v.repeat(lanes), a.repeat(lanes));
            let mut out = vec![0.0; lanes * 3 * v.len()];
            c.bench_function(&format!("{name}/path_inverse_dynamics_lanes"), |b| {
                b.iter(|| {
                    rbd::path_inverse_dynamics_lanes(
                        &model,
                        &mut work,
                        black_box(&q4),
                        black_box(&v4),
                        black_box(&a4),
                        &mut out,
                    )
                    .unwrap();
                })
            });
        }
        c.bench_function(&format!("{name}/crba"), |b| {
            b.iter(|| {
                rbd::crba(&model, &mut data, black_box(q)).unwrap();
            })
        });
        c.bench_function(&format!("{name}/joint_jacobians"), |b| {
            b.iter(|| {
                rbd::compute_joint_jacobians(&model, &mut data, black_box(q)).unwrap();
            })
        });
        c.bench_function(&format!("{name}/frame_jacobian"), |b| {
            rbd::compute_joint_jacobians(&model, &mut data, q).unwrap();
            b.iter(|| {
                rbd::frame_jacobian(
                    &model,
                    &mut data,
                    black_box(last_frame),
                    rbd::Reference::WorldAligned,
                );
            })
        });
        c.bench_function(&format!("{name}/com_jacobian"), |b| {
            b.iter(|| {
                rbd::com_jacobian(&model, &mut data, black_box(q)).unwrap();
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = dynamics
}
criterion_main!(benches);
