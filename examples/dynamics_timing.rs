//! The Rust half of `benches/pinocchio/run.sh`: the same algorithms, models and timing loop
//! as `benches/pinocchio/bench.cpp` (median of 15 batches of 20000 calls after a warm-up),
//! printing "<robot>/<algorithm> <ns per call>".
//!
//! `cargo run --release --example dynamics_timing -- ROBOTS_DIR`

use std::hint::black_box;
use std::time::Instant;

fn time_ns(mut f: impl FnMut()) -> f64 {
    for _ in 0..2000 {
        f();
    }
    let reps = 20000;
    let mut batches: Vec<f64> = (0..15)
        .map(|_| {
            let t0 = Instant::now();
            for _ in 0..reps {
                f();
            }
            t0.elapsed().as_nanos() as f64 / reps as f64
        })
        .collect();
    batches.sort_by(f64::total_cmp);
    batches[batches.len() / 2]
}

fn main() {
    let Some(dir) = std::env::args().nth(1) else {
        eprintln!("usage: dynamics_timing ROBOTS_DIR");
        std::process::exit(2);
    };
    for (name, rel, floating_base) in [
        ("talos", "talos_data/robots/talos_reduced.urdf", true),
        ("panda", "panda_description/urdf/panda.urdf", false),
    ] {
        let options = rbd::UrdfOptions {
            floating_base,
            ..Default::default()
        };
        let model = match rbd::model_from_urdf_file(format!("{dir}/{rel}"), options) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        };
        let mut d = rbd::Data::new(&model);
        let q = rbd::random_configuration(&model, 7);
        let q = q.as_slice();
        let v: Vec<f64> = (0..model.nv())
            .map(|i| ((i * 37 % 11) as f64 - 5.0) * 0.1)
            .collect();
        let a: Vec<f64> = (0..model.nv())
            .map(|i| ((i * 17 % 13) as f64 - 6.0) * 0.1)
            .collect();
        let last = model.frames().len() - 1;
        let m = &model;
        println!(
            "{name}/fk {:.1}",
            time_ns(|| rbd::forward_kinematics(m, &mut d, black_box(q)).unwrap())
        );
        println!(
            "{name}/rnea {:.1}",
            time_ns(|| {
                black_box(rbd::rnea(m, &mut d, black_box(q), &v, &a).unwrap());
            })
        );
        println!(
            "{name}/crba {:.1}",
            time_ns(|| {
                black_box(rbd::crba(m, &mut d, black_box(q)).unwrap());
            })
        );
        println!(
            "{name}/joint_jacobians {:.1}",
            time_ns(|| {
                black_box(rbd::compute_joint_jacobians(m, &mut d, black_box(q)).unwrap());
            })
        );
        rbd::compute_joint_jacobians(m, &mut d, q).unwrap();
        println!(
            "{name}/frame_jacobian {:.1}",
            time_ns(|| {
                black_box(rbd::frame_jacobian(
                    m,
                    &mut d,
                    black_box(last),
                    rbd::Reference::WorldAligned,
                ));
            })
        );
        println!(
            "{name}/com_jacobian {:.1}",
            time_ns(|| {
                black_box(rbd::com_jacobian(m, &mut d, black_box(q)).unwrap());
            })
        );
    }
}
