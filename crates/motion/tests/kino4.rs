//! Whole-body IK and the stepping sequence on the bundled kino4 humanoid, checked with `rbd`'s
//! kinematics: the soles where the targets put them, the centre of mass on its target, joint
//! limits kept, the stance foot still, the phases contiguous.

use motion::{stepping_sequence, FootTask, Ik, IkError, IkTargets, SequenceSettings};
use nalgebra::{Matrix3, Vector3};
use rbd::{Model, SE3};
use std::sync::Arc;

fn kino4() -> Arc<Model> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../python/kinoretime/data/kino4.urdf"
    );
    let options = rbd::UrdfOptions {
        floating_base: true,
        ..Default::default()
    };
    Arc::new(rbd::model_from_urdf_file(path, options).unwrap())
}

/// The experiment's crouched start posture (hips, knees and ankles bent; arms out).
fn crouched(model: &Model) -> Vec<f64> {
    let mut q = rbd::neutral(model).as_slice().to_vec();
    let angles = [("HIP_P", -0.3), ("KNEE_P", 0.6), ("ANKLE_P", -0.3)];
    for side in ["L", "R"] {
        for (joint, angle) in angles {
            let id = model.joint_id(&format!("{side}_{joint}")).unwrap();
            q[model.joints()[id].idx_q] = angle;
        }
    }
    q
}

fn settings(model: &Model, moves: usize) -> SequenceSettings {
    SequenceSettings {
        left_foot: model.frame_id("L_sole_link").unwrap(),
        right_foot: model.frame_id("R_sole_link").unwrap(),
        sole_center: Vector3::new(0.03, 0.0, 0.0),
        sole_height: 0.0,
        stance_width: 0.18,
        com_inset: 0.02,
        com_height: 0.75,
        step_length: 0.15,
        step_height: 0.04,
        swing_exponent: Some(4),
        chunk: 2.0,
        dt: 0.1,
        moves,
    }
}

fn within_limits(model: &Model, q: &[f64]) -> bool {
    let (lo, hi) = (model.lower_position_limit(), model.upper_position_limit());
    (7..model.nq()).all(|i| q[i] >= lo[i] - 1e-12 && q[i] <= hi[i] + 1e-12)
}

#[test]
fn ik_puts_the_feet_and_the_centre_of_mass_on_their_targets() {
    let model = kino4();
    let mut data = rbd::Data::new(&model);
    let q0 = crouched(&model);
    let mut ik = Ik::new(model.clone(), q0.clone()).unwrap();
    let (left, right) = (
        model.frame_id("L_sole_link").unwrap(),
        model.frame_id("R_sole_link").unwrap(),
    );
    // Left foot flat at the origin, right foot forward and turned by 0.1 rad, the centre of
    // mass above a point between them.
    let turn = Matrix3::from(nalgebra::Rotation3::from_axis_angle(
        &Vector3::z_axis(),
        0.1,
    ));
    let targets = IkTargets {
        feet: vec![
            FootTask {
                frame: left,
                target: SE3::new(Matrix3::identity(), Vector3::new(0.0, 0.09, 0.0)),
            },
            FootTask {
                frame: right,
                target: SE3::new(turn, Vector3::new(0.05, -0.09, 0.0)),
            },
        ],
        com: Vector3::new(0.04, 0.02, 0.75),
        base_rotation: Matrix3::identity(),
    };
    let mut q = q0;
    let report = ik.solve(&mut q, &targets).unwrap();
    assert!(
        report.foot_error <= 1e-10 && report.com_error <= 1e-7,
        "{report:?}"
    );
    // Checked with rbd's own kinematics, not the solver's report.
    rbd::forward_kinematics(&model, &mut data, &q).unwrap();
    for task in &targets.feet {
        let placed = rbd::frame_placement(&model, &data, task.frame);
        assert!((placed.translation - task.target.translation).norm() <= 1e-10);
        assert!((placed.rotation - task.target.rotation).norm() <= 1e-10);
    }
    let com = rbd::center_of_mass(&model, &mut data, &q, None, None).unwrap();
    assert!((com - targets.com).norm() <= 1e-7, "{com}");
    assert!(within_limits(&model, &q));
    let quaternion = Vector3::new(q[3], q[4], q[5]).norm_squared() + q[6] * q[6];
    assert!((quaternion - 1.0).abs() <= 1e-12);
}

#[test]
fn stepping_sequence_keeps_the_stance_foot_and_follows_its_targets() {
    let model = kino4();
    let mut data = rbd::Data::new(&model);
    let s = settings(&model, 4);
    let motion = stepping_sequence(model.clone(), &crouched(&model), &s).unwrap();
    let nq = model.nq();
    let samples = motion.t.len();
    assert_eq!(samples, (4.0 * s.chunk / s.dt).round() as usize + 1);
    assert!(
        motion.foot_error <= 1e-9 && motion.com_error <= 1e-7,
        "{motion:?}"
    );
    // Phases: contiguous, covering the motion; the left foot bears weight throughout the
    // first four moves (shift onto it, lift the right foot, move it ahead, put it down).
    assert_eq!(motion.phases.first().unwrap().0, 0.0);
    assert_eq!(motion.phases.last().unwrap().1, *motion.t.last().unwrap());
    for pair in motion.phases.windows(2) {
        assert_eq!(pair[0].1, pair[1].0);
    }
    assert!(motion
        .phases
        .iter()
        .all(|(_, _, contacts)| contacts.contains(&0)));
    assert!(motion
        .phases
        .iter()
        .any(|(_, _, contacts)| contacts == &vec![0]));
    let at = |k: usize| &motion.q[k * nq..(k + 1) * nq];
    rbd::forward_kinematics(&model, &mut data, at(0)).unwrap();
    let left0 = rbd::frame_placement(&model, &data, s.left_foot).translation;
    let mut lifted: f64 = 0.0;
    for k in 0..samples {
        let q = at(k);
        assert!(within_limits(&model, q), "sample {k}");
        rbd::forward_kinematics(&model, &mut data, q).unwrap();
        let left = rbd::frame_placement(&model, &data, s.left_foot).translation;
        assert!(
            (left - left0).norm() <= 1e-9,
            "sample {k}: the stance foot moved"
        );
        let right_z = rbd::frame_placement(&model, &data, s.right_foot)
            .translation
            .z;
        lifted = lifted.max(right_z);
        // The lift move (the second): the swing profile, zero vertical speed at lift-off.
        let tau = motion.t[k] / s.chunk - 1.0;
        if (0.0..=1.0).contains(&tau) {
            let n = 4.0;
            let height = s.step_height * (1.0 - (1.0 - tau).powf(n) * (1.0 + n * tau));
            assert!(
                (right_z - s.sole_height - height).abs() <= 1e-9,
                "t = {}: {right_z} against {height}",
                motion.t[k]
            );
        }
        let com = rbd::center_of_mass(&model, &mut data, q, None, None).unwrap();
        assert!(
            (com - Vector3::from(motion.com[k])).norm() <= 1e-7,
            "sample {k}"
        );
    }
    assert!((lifted - s.step_height).abs() <= 1e-9, "{lifted}");
    // The right foot ends a step length ahead, flat on the floor.
    let right = rbd::frame_placement(&model, &data, s.right_foot).translation;
    assert!((right.x - left0.x - s.step_length).abs() <= 1e-9 && right.z.abs() <= 1e-9);
}

#[test]
fn bad_sequence_settings_are_refused() {
    let model = kino4();
    let q0 = crouched(&model);
    let mut s = settings(&model, 3);
    s.dt = 0.3;
    let e = stepping_sequence(model.clone(), &q0, &s).unwrap_err();
    assert!(
        matches!(&e, IkError::Input(m) if m.contains("must divide")),
        "{e}"
    );
    let mut s = settings(&model, 3);
    s.swing_exponent = Some(1);
    let e = stepping_sequence(model.clone(), &q0, &s).unwrap_err();
    assert!(
        matches!(&e, IkError::Input(m) if m.contains("swing_exponent = 1")),
        "{e}"
    );
    let e = stepping_sequence(model.clone(), &q0, &settings(&model, 0)).unwrap_err();
    assert!(
        matches!(&e, IkError::Input(m) if m.contains("moves = 0")),
        "{e}"
    );
    let fixed = rbd::model_from_urdf_file(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../python/kinoretime/data/kino4.urdf"
        ),
        rbd::UrdfOptions::default(),
    )
    .unwrap();
    let q = rbd::neutral(&fixed).as_slice().to_vec();
    assert!(matches!(
        Ik::new(Arc::new(fixed), q),
        Err(IkError::Input(_))
    ));
}
