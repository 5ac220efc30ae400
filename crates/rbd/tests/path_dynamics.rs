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

#[test]
fn one_recursion_equals_three_rnea_calls() {
    for floating_base in [false, true] {
        let model = kino4(floating_base);
        let nv = model.nv();
        let (mut data, mut plain) = (Data::new(&model), Data::new(&model));
        for seed in 0..20 {
            let q = rbd::random_configuration(&model, seed);
            let (qs, qss) = (values(nv, seed), values(nv, seed + 100));
            let (mut a, mut b, mut g) = (vec![0.0; nv], vec![0.0; nv], vec![0.0; nv]);
            rbd::path_inverse_dynamics(
                &model,
                &mut data,
                q.as_slice(),
                &qs,
                &qss,
                [&mut a, &mut b, &mut g],
            )
            .unwrap();
            let zeros = vec![0.0; nv];
            let g0 = rbd::rnea(&model, &mut plain, q.as_slice(), &zeros, &zeros)
                .unwrap()
                .clone();
            let a0 = rbd::rnea(&model, &mut plain, q.as_slice(), &zeros, &qs).unwrap() - &g0;
            let b0 = rbd::rnea(&model, &mut plain, q.as_slice(), &qs, &qss).unwrap() - &g0;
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
        }
    }
}

#[test]
fn jacobians_from_the_placements_of_the_dynamics_are_the_same_bits() {
    for floating_base in [false, true] {
        let model = kino4(floating_base);
        let nv = model.nv();
        let (mut data, mut plain) = (Data::new(&model), Data::new(&model));
        for seed in 0..20 {
            let q = rbd::random_configuration(&model, seed);
            let (v, a) = (values(nv, seed), values(nv, seed + 100));
            let expected = rbd::compute_joint_jacobians(&model, &mut plain, q.as_slice())
                .unwrap()
                .clone();
            rbd::rnea(&model, &mut data, q.as_slice(), &v, &a).unwrap();
            assert_eq!(
                rbd::joint_jacobians_from_local_placements(&model, &mut data),
                &expected
            );
            let (mut ca, mut cb, mut cg) = (vec![0.0; nv], vec![0.0; nv], vec![0.0; nv]);
            let coefficients = [&mut ca[..], &mut cb[..], &mut cg[..]];
            rbd::path_inverse_dynamics(&model, &mut data, q.as_slice(), &v, &a, coefficients)
                .unwrap();
            assert_eq!(
                rbd::joint_jacobians_from_local_placements(&model, &mut data),
                &expected
            );
        }
    }
}
