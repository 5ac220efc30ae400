//! `path_inverse_dynamics`'s single recursion against its definition by three RNEA calls:
//! `G = ID(q, 0, 0)`, `A = ID(q, 0, q_s) − G`, `B = ID(q, q_s, q_ss) − G`.

use rbd::{Data, Model, UrdfOptions};

fn kino4(floating_base: bool) -> Model {
    rbd::model_from_urdf_file(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../python/kinoretime/data/kino4.urdf"
        ),
        UrdfOptions {
            floating_base,
            ..UrdfOptions::default()
        },
    )
    .unwrap()
}

/// Deterministic values in [−2, 2].
fn values(n: usize, seed: u64) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let x = (seed * 7919 + k as u64 * 104_729) % 10_007;
            4.0 * x as f64 / 10_007.0 - 2.0
        })
        .collect()
}

/// kino4 with a fixed and a free-flyer base, 20 seeded states each: `check(model, data,
/// plain, seed, q, x, y)` with a configuration `q`, two velocity-sized vectors and two
/// workspaces kept across the states (stale contents must not matter).
fn each_state(mut check: impl FnMut(&Model, &mut Data, &mut Data, u64, &[f64], &[f64], &[f64])) {
    for floating_base in [false, true] {
        let model = kino4(floating_base);
        let nv = model.nv();
        let (mut data, mut plain) = (Data::new(&model), Data::new(&model));
        for seed in 0..20 {
            let q = rbd::random_configuration(&model, seed);
            let (x, y) = (values(nv, seed), values(nv, seed + 100));
            check(&model, &mut data, &mut plain, seed, q.as_slice(), &x, &y);
        }
    }
}

#[test]
fn one_recursion_equals_three_rnea_calls() {
    each_state(|model, data, plain, seed, q, qs, qss| {
        let nv = model.nv();
        let (mut a, mut b, mut g) = (vec![0.0; nv], vec![0.0; nv], vec![0.0; nv]);
        rbd::path_inverse_dynamics(model, data, q, qs, qss, [&mut a, &mut b, &mut g]).unwrap();
        let zeros = vec![0.0; nv];
        let g0 = rbd::rnea(model, plain, q, &zeros, &zeros).unwrap().clone();
        let a0 = rbd::rnea(model, plain, q, &zeros, qs).unwrap() - &g0;
        let b0 = rbd::rnea(model, plain, q, qs, qss).unwrap() - &g0;
        for (ours, theirs) in [(&a, &a0), (&b, &b0), (&g, &g0)] {
            let scale = theirs.amax().max(1.0);
            let worst = ours
                .iter()
                .zip(theirs.iter())
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            assert!(worst <= 1e-12 * scale, "seed {seed}: {worst:e} of {scale}");
        }
        // What the contact rows read after it: the joint placements.
        for (x, y) in data.li_mi.iter().zip(&plain.li_mi) {
            assert_eq!(x.translation, y.translation);
        }
    });
}

#[test]
fn jacobians_from_the_placements_of_the_dynamics_are_the_same_bits() {
    each_state(|model, data, plain, seed, q, v, a| {
        let nv = model.nv();
        let expected = rbd::compute_joint_jacobians(model, plain, q)
            .unwrap()
            .clone();
        rbd::rnea(model, data, q, v, a).unwrap();
        let after_rnea = rbd::joint_jacobians_from_local_placements(model, data);
        assert_eq!(after_rnea, &expected, "seed {seed}");
        let (mut ca, mut cb, mut cg) = (vec![0.0; nv], vec![0.0; nv], vec![0.0; nv]);
        rbd::path_inverse_dynamics(model, data, q, v, a, [&mut ca, &mut cb, &mut cg]).unwrap();
        let after_path = rbd::joint_jacobians_from_local_placements(model, data);
        assert_eq!(after_path, &expected, "seed {seed}");
    });
}

#[test]
fn point_jacobian_rows_are_the_point_jacobian() {
    each_state(|model, data, _, seed, q, _, _| {
        let nv = model.nv();
        rbd::compute_joint_jacobians(model, data, q).unwrap();
        let point = nalgebra::Vector3::new(0.03, -0.02, 0.05);
        let frames = model.frames().len();
        for frame in [frames / 3, frames - 1] {
            let world = rbd::frame_placement(model, data, frame).act_point(&point);
            let mut rows = vec![f64::NAN; 3 * nv];
            rbd::point_jacobian_rows(model, data, frame, &world, &mut rows);
            let expected = rbd::point_jacobian(model, data, frame, &point);
            for r in 0..3 {
                for k in 0..nv {
                    assert_eq!(rows[r * nv + k], expected[(r, k)], "seed {seed}");
                }
            }
        }
    });
}
