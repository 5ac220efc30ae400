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

/// A fixed-base model of revolute and prismatic joints, with unaligned axes and rotated joint
/// origins (the general paths of `local_placement`): a seven-joint arm.
fn arm() -> Model {
    let mut urdf = String::from(r#"<robot name="arm"><link name="l0"/>"#);
    let axes = [
        "0 0 1",
        "0 1 0",
        "0.6 0 0.8",
        "1 0 0",
        "0 0 1",
        "0 1 0",
        "0 0.8 0.6",
    ];
    for (k, axis) in axes.iter().enumerate() {
        let kind = if k == 3 { "prismatic" } else { "revolute" };
        urdf += &format!(
            r#"<link name="l{c}"><inertial><origin xyz="0.02 -0.01 0.1" rpy="0.1 0.2 0.3"/>
            <mass value="{m}"/><inertia ixx="0.03" ixy="0.001" ixz="-0.002" iyy="0.025"
            iyz="0.0015" izz="0.02"/></inertial></link>
            <joint name="j{c}" type="{kind}"><parent link="l{k}"/><child link="l{c}"/>
            <origin xyz="0.01 0.02 0.15" rpy="{r} 0 0.1"/><axis xyz="{axis}"/>
            <limit lower="-2" upper="2" effort="50" velocity="2"/></joint>"#,
            c = k + 1,
            m = 1.0 + 0.3 * k as f64,
            r = 0.2 * (k % 3) as f64,
        );
    }
    urdf += "</robot>";
    rbd::model_from_urdf_str(&urdf, UrdfOptions::default()).unwrap()
}

#[test]
fn lanes_equal_the_one_point_recursion() {
    for model in [arm(), kino4(false)] {
        let (nq, nv, lanes) = (model.nq(), model.nv(), rbd::LANES);
        let mut data = Data::new(&model);
        let mut work = rbd::PathLanes::new(&model).expect("revolute and prismatic joints");
        for seed in 0..20 {
            let (mut q, mut qs, mut qss) = (vec![], vec![], vec![]);
            for k in 0..lanes as u64 {
                q.extend_from_slice(rbd::random_configuration(&model, 10 * seed + k).as_slice());
                qs.extend(values(nv, 10 * seed + k));
                qss.extend(values(nv, 10 * seed + k + 500));
            }
            let mut out = vec![f64::NAN; lanes * 3 * nv];
            rbd::path_inverse_dynamics_lanes(&model, &mut work, &q, &qs, &qss, &mut out).unwrap();
            for k in 0..lanes {
                let mut abg = vec![0.0; 3 * nv];
                let (a, rest) = abg.split_at_mut(nv);
                let (b, g) = rest.split_at_mut(nv);
                let (qk, vk) = (&q[k * nq..(k + 1) * nq], k * nv..(k + 1) * nv);
                rbd::path_inverse_dynamics(
                    &model,
                    &mut data,
                    qk,
                    &qs[vk.clone()],
                    &qss[vk],
                    [a, b, g],
                )
                .unwrap();
                let ours = &out[k * 3 * nv..(k + 1) * 3 * nv];
                let scale = abg.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                for (x, y) in ours.iter().zip(&abg) {
                    assert!(
                        (x - y).abs() <= 1e-14 * scale,
                        "seed {seed}, point {k}: {x} {y}"
                    );
                }
            }
        }
    }
    // A free-flyer has no lanes; a wrong size and a bad configuration are errors.
    assert!(rbd::PathLanes::new(&kino4(true)).is_none());
    let model = arm();
    let mut work = rbd::PathLanes::new(&model).unwrap();
    let (nq, nv) = (model.nq(), model.nv());
    let mut out = vec![0.0; rbd::LANES * 3 * nv];
    let (q, v) = (vec![0.1; rbd::LANES * nq], vec![0.0; rbd::LANES * nv]);
    assert!(
        rbd::path_inverse_dynamics_lanes(&model, &mut work, &q[1..], &v, &v, &mut out).is_err()
    );
    let mut other = rbd::PathLanes::new(&kino4(false)).unwrap();
    assert!(rbd::path_inverse_dynamics_lanes(&model, &mut other, &q, &v, &v, &mut out).is_err());
    let mut bad = q.clone();
    bad[nq + 2] = f64::NAN;
    assert!(rbd::path_inverse_dynamics_lanes(&model, &mut work, &bad, &v, &v, &mut out).is_err());
}
