//! Humanoid rows: G1 29-DoF (free-flyer, two feet of four points) on the paper's 53.1 s
//! stepping motion, 1000 grid points — contact stability in paper mode (Clarabel QPs) and in
//! exact mode (the admissible polygon; also with the 1000 segment middles), exact ZMP rows, and
//! the exact verification of one retimed state. `cargo bench --bench humanoid`.

use contact::{
    Contact, ContactSchedule, ContactStability, Mode, Phase, StabilityOptions, ZmpRegion, ZmpRows,
};
use criterion::{criterion_group, criterion_main, Criterion};
use kinoretime::FloatingPath;
use nalgebra::Vector3;
use std::hint::black_box;
use std::sync::Arc;
use topp::Path;

mod robots;

struct Problem {
    model: Arc<rbd::Model>,
    schedule: Arc<ContactSchedule>,
    path: FloatingPath,
    grid: Vec<f64>,
    tau: Vec<f64>,
}

fn g1() -> Option<Problem> {
    let dir = robots::robots_dir()?;
    let options = rbd::UrdfOptions {
        floating_base: true,
        ..Default::default()
    };
    let model = Arc::new(
        rbd::model_from_urdf_file(
            dir.join("g1_description/urdf/g1_29dof_rev_1_0.urdf"),
            options,
        )
        .ok()?,
    );
    let mut q0 = rbd::neutral(&model).as_slice().to_vec();
    for (joint, angle) in [("hip_pitch", -0.3), ("knee", 0.6), ("ankle_pitch", -0.3)] {
        for side in ["left", "right"] {
            let j = model.joint_id(&format!("{side}_{joint}_joint"))?;
            q0[model.joints()[j].idx_q] = angle;
        }
    }
    let (left, right) = (
        model.frame_id("left_ankle_roll_link")?,
        model.frame_id("right_ankle_roll_link")?,
    );
    let settings = motion::SequenceSettings {
        left_foot: left,
        right_foot: right,
        sole_center: Vector3::new(0.035, 0.0, -0.03),
        sole_height: 0.03,
        stance_width: 0.16,
        com_inset: 0.015,
        com_height: 0.64,
        step_length: 0.15,
        step_height: 0.04,
        swing_exponent: Some(4),
        chunk: 5.9,
        dt: 0.1,
        moves: 9,
    };
    let m = motion::stepping_sequence(model.clone(), &q0, &settings).ok()?;
    let path = FloatingPath::from_samples(&m.t, &m.q, model.nq()).ok()?;
    let corners = [
        [-0.05, 0.025, -0.03],
        [-0.05, -0.025, -0.03],
        [0.12, 0.03, -0.03],
        [0.12, -0.03, -0.03],
    ]
    .map(Vector3::from)
    .to_vec();
    let contacts = vec![
        Contact::new(&model, "left_ankle_roll_link", corners.clone(), 0.8, 10.0).ok()?,
        Contact::new(&model, "right_ankle_roll_link", corners, 0.8, 10.0).ok()?,
    ];
    let phases = m
        .phases
        .iter()
        .map(|(a, b, c)| Phase {
            s_start: *a,
            s_end: *b,
            contacts: c.clone(),
        })
        .collect();
    let schedule = Arc::new(ContactSchedule::new(contacts, phases).ok()?);
    let mut grid: Vec<f64> = (0..=1000)
        .map(|i| path.s_end() * i as f64 / 1000.0)
        .collect();
    grid.extend(schedule.switches());
    grid.sort_by(f64::total_cmp);
    grid.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    let tau = model.effort_limit().as_slice().to_vec();
    Some(Problem {
        model,
        schedule,
        path,
        grid,
        tau,
    })
}

fn bench(c: &mut Criterion) {
    let Some(p) = g1() else {
        eprintln!("G1 not found: pip install example-robot-data, or set KINORETIME_ROBOTS");
        return;
    };
    let mut group = c.benchmark_group("humanoid_g1_n1000");
    group.sample_size(10);
    // Paper mode at the grid points (as the paper); exact mode at the grid points, and with
    // the segment middles too (its default).
    for (name, mode, midpoints) in [
        ("paper", Mode::Paper, false),
        ("exact", Mode::Exact, false),
        ("exact_with_midpoints", Mode::Exact, true),
    ] {
        let options = StabilityOptions {
            mode,
            midpoints,
            ..Default::default()
        };
        group.bench_function(format!("contact_stability_{name}"), |b| {
            b.iter(|| {
                black_box(
                    ContactStability::new(
                        p.model.clone(),
                        p.schedule.clone(),
                        &p.tau,
                        &p.path,
                        &p.grid,
                        options,
                    )
                    .unwrap(),
                )
            })
        });
        let serial = StabilityOptions {
            mode,
            midpoints,
            threads: 1,
            ..Default::default()
        };
        group.bench_function(format!("contact_stability_{name}_1_thread"), |b| {
            b.iter(|| {
                black_box(
                    ContactStability::new(
                        p.model.clone(),
                        p.schedule.clone(),
                        &p.tau,
                        &p.path,
                        &p.grid,
                        serial,
                    )
                    .unwrap(),
                )
            })
        });
    }
    group.bench_function("zmp_disc_exact", |b| {
        b.iter(|| {
            black_box(
                ZmpRows::new(
                    p.model.clone(),
                    ZmpRegion::Disc {
                        radius: 0.05,
                        edges: 16,
                    },
                    Mode::Exact,
                    0.0,
                    &p.path,
                    &p.grid,
                )
                .unwrap(),
            )
        })
    });
    group.finish();
    let mut verifier = contact::Verifier::new(p.model.clone(), p.schedule.clone(), &p.tau).unwrap();
    let nv = p.model.nv();
    let (mut q, mut qs, mut qss) = (vec![0.0; p.model.nq()], vec![0.0; nv], vec![0.0; nv]);
    p.path.eval(10.0, &mut q, &mut qs, &mut qss);
    c.bench_function("verify_one_state_g1_single_support", |b| {
        b.iter(|| black_box(verifier.margin(&q, &qs, &qss, 10.0).unwrap()))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
