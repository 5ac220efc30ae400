//! Whole-body IK and the stepping sequence on the bundled kino4 humanoid, checked with `rbd`'s
//! kinematics: the soles where the targets put them, the centre of mass on its target, joint
//! limits kept, the stance foot still, the phases contiguous.

use motion::{
    stepping_sequence, walk, Foot, FootTask, Foothold, HandSupport, Ik, IkError, IkTargets,
    SequenceSettings, Walk,
};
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
        points: Vec::new(),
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

/// Two steps up 10 cm (the right foot, then the left), the left hand on a wall (normal −y)
/// during the first, two-second moves.
fn stairs_walk(model: &Model) -> Walk {
    let floor = |x: f64, y: f64, z: f64| SE3::new(Matrix3::identity(), Vector3::new(x, y, z));
    let ik = motion::IkSettings {
        max_posture_step: 0.02,
        ..Default::default()
    };
    Walk {
        left_foot: model.frame_id("L_sole_link").unwrap(),
        right_foot: model.frame_id("R_sole_link").unwrap(),
        sole_center: Vector3::new(-0.02, 0.0, 0.0),
        sole_height: 0.0,
        start: [floor(0.0, 0.09, 0.0), floor(0.0, -0.09, 0.0)],
        footholds: vec![
            Foothold {
                foot: Foot::Right,
                surface: floor(0.25, -0.09, 0.1),
            },
            Foothold {
                foot: Foot::Left,
                surface: floor(0.25, 0.09, 0.1),
            },
        ],
        hands: vec![HandSupport {
            frame: model.frame_id("L_hand_link").unwrap(),
            point: Vector3::new(0.0, 0.0, -0.06),
            target: Vector3::new(0.25, 0.40, 1.0),
            normal: Vector3::new(0.0, -1.0, 0.0),
            steps: (0, 1),
        }],
        com_inset: 0.02,
        com_height: 0.72,
        step_height: 0.03,
        swing_exponent: Some(4),
        hand_clearance: 0.05,
        chunk: 2.0,
        dt: 0.1,
        moves: None,
        ik,
    }
}

#[test]
fn a_walk_up_steps_holds_its_footholds_and_the_hand_exactly() {
    let model = kino4();
    let mut data = rbd::Data::new(&model);
    let w = stairs_walk(&model);
    let m = walk(model.clone(), &crouched(&model), &w).unwrap();
    let nq = model.nq();
    // Reach, (shift, lift, carry, lower) twice with a release between, the final shift.
    assert_eq!(m.t.len(), 11 * 20 + 1);
    assert!(m.foot_error <= 1e-10 && m.com_error <= 1e-7, "{m:?}");
    let hand = w.hands[0].frame;
    let phases: Vec<Vec<usize>> = m.phases.iter().map(|p| p.2.clone()).collect();
    assert_eq!(
        phases,
        vec![
            vec![0, 1],
            vec![0, 1, 2],
            vec![0, 2],
            vec![0, 1],
            vec![1],
            vec![0, 1]
        ]
    );
    let in_phase = |t: f64, contact: usize| {
        m.phases
            .iter()
            .any(|(a, b, c)| c.contains(&contact) && *a + 1e-9 < t && t < *b - 1e-9)
    };
    let arm: Vec<usize> = [
        "SHOULDER_P",
        "SHOULDER_R",
        "SHOULDER_Y",
        "ELBOW_P",
        "WRIST_Y",
    ]
    .iter()
    .map(|j| model.joints()[model.joint_id(&format!("L_{j}")).unwrap()].idx_q)
    .collect();
    let mut released: Option<Vec<f64>> = None;
    for (k, &t) in m.t.iter().enumerate() {
        let q = &m.q[k * nq..(k + 1) * nq];
        assert!(within_limits(&model, q), "t = {t}");
        rbd::forward_kinematics(&model, &mut data, q).unwrap();
        // A sole in contact is flat on its surface: the start one or its foothold.
        for (contact, frame) in [(0, w.left_foot), (1, w.right_foot)] {
            if !in_phase(t, contact) {
                continue;
            }
            let placed = rbd::frame_placement(&model, &data, frame);
            let surfaces = [&w.start[contact], &w.footholds[1 - contact].surface];
            assert!(
                surfaces
                    .iter()
                    .any(|s| (placed.translation - s.translation).norm() <= 1e-9
                        && (placed.rotation - s.rotation).norm() <= 1e-9),
                "t = {t}: sole {contact} off its surface at {}",
                placed.translation
            );
        }
        // The hand's point on the wall while it bears on it.
        let placed = rbd::frame_placement(&model, &data, hand);
        let point = placed.translation + placed.rotation * w.hands[0].point;
        if in_phase(t, 2) {
            assert!(
                (point - w.hands[0].target).norm() <= 1e-9,
                "t = {t}: {point}"
            );
        }
        // After the release move the arm keeps its angles.
        if t >= 6.0 * w.chunk + 1e-9 {
            let angles: Vec<f64> = arm.iter().map(|&i| q[i]).collect();
            match &released {
                None => released = Some(angles),
                Some(first) => assert_eq!(first, &angles, "t = {t}"),
            }
        }
        let com = rbd::center_of_mass(&model, &mut data, q, None, None).unwrap();
        assert!((com - Vector3::from(m.com[k])).norm() <= 1e-7, "t = {t}");
    }
    // The right foot's swing clears the step: 3 cm above it at its top.
    let top = (0..m.t.len())
        .map(|k| {
            rbd::forward_kinematics(&model, &mut data, &m.q[k * nq..(k + 1) * nq]).unwrap();
            rbd::frame_placement(&model, &data, w.right_foot)
                .translation
                .z
        })
        .fold(0.0, f64::max);
    assert!((top - 0.13).abs() <= 1e-9, "{top}");
}

#[test]
fn bad_walks_are_refused() {
    let model = kino4();
    let q0 = crouched(&model);
    let refused = |w: &Walk, needle: &str| {
        let e = walk(model.clone(), &q0, w).unwrap_err();
        assert!(
            matches!(&e, IkError::Input(m) if m.contains(needle)),
            "{e} (wanted '{needle}')"
        );
    };
    let mut w = stairs_walk(&model);
    w.hands[0].steps = (1, 1);
    refused(&w, "hand support 0: steps = (1, 1)");
    let mut w = stairs_walk(&model);
    w.hands[0].normal = Vector3::new(0.0, -2.0, 0.0);
    refused(&w, "normal a unit vector");
    let mut w = stairs_walk(&model);
    w.footholds[1].surface.rotation[(0, 0)] = 2.0;
    refused(
        &w,
        "foothold 1: the pose must be finite with a rotation matrix",
    );
    let mut w = stairs_walk(&model);
    w.footholds.clear();
    refused(&w, "at least one foothold");
    let mut w = stairs_walk(&model);
    w.hands[0].frame = w.left_foot;
    refused(&w, "is not a hand");
    let mut w = stairs_walk(&model);
    w.moves = Some(12);
    refused(&w, "moves = 12 must be between 1 and 11");
    let mut w = stairs_walk(&model);
    w.ik.max_posture_step = 0.0;
    refused(&w, "max_posture_step = 0");
    // Out of reach: the wall a metre away.
    let mut w = stairs_walk(&model);
    w.hands[0].target.y = 1.4;
    let e = walk(model.clone(), &q0, &w).unwrap_err();
    assert!(
        matches!(&e, IkError::NotConverged(m) if m.starts_with("at t = ")),
        "{e}"
    );
}
