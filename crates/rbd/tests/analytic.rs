//! Small hand-written URDFs with closed-form answers.

use nalgebra::{DMatrix, DVector, Vector3};
use rbd::{Data, Model, UrdfOptions};

const G: f64 = 9.81;

fn point_mass_link(name: &str, mass: f64, com: [f64; 3]) -> String {
    format!(
        r#"<link name="{name}"><inertial><origin xyz="{} {} {}"/><mass value="{mass}"/>
           <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>"#,
        com[0], com[1], com[2]
    )
}

/// Two point masses on rods of lengths l1, l2 hanging along -z, hinges about y.
fn double_pendulum(m1: f64, m2: f64, l1: f64, l2: f64) -> Model {
    let xml = format!(
        r#"<robot name="double_pendulum"><link name="base"/>{}{}
        <joint name="shoulder" type="continuous"><parent link="base"/><child link="upper"/>
        <axis xyz="0 1 0"/></joint>
        <joint name="elbow" type="continuous"><origin xyz="0 0 {}"/><parent link="upper"/>
        <child link="lower"/><axis xyz="0 1 0"/></joint>
        </robot>"#,
        point_mass_link("upper", m1, [0.0, 0.0, -l1]),
        point_mass_link("lower", m2, [0.0, 0.0, -l2]),
        -l1
    );
    rbd::model_from_urdf_str(&xml, UrdfOptions::default()).unwrap()
}

#[test]
fn double_pendulum_matches_lagrange() {
    let (m1, m2, l1, l2) = (1.3, 0.7, 0.9, 0.6);
    let model = double_pendulum(m1, m2, l1, l2);
    let mut data = Data::new(&model);
    for (q1, q2, v1, v2, a1, a2) in [
        (0.3f64, -0.8f64, 1.1, -0.4, 0.5, 2.0),
        (-2.0, 1.4, -0.3, 0.9, -1.0, 0.2),
    ] {
        let (c2, s2) = (f64::cos(q2), f64::sin(q2));
        let m11 = (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2.0 * m2 * l1 * l2 * c2;
        let m12 = m2 * l2 * l2 + m2 * l1 * l2 * c2;
        let m22 = m2 * l2 * l2;
        let mass = DMatrix::from_row_slice(2, 2, &[m11, m12, m12, m22]);
        let h = m2 * l1 * l2 * s2;
        let coriolis = DVector::from_vec(vec![-h * (2.0 * v1 * v2 + v2 * v2), h * v1 * v1]);
        let gravity = DVector::from_vec(vec![
            (m1 + m2) * G * l1 * q1.sin() + m2 * G * l2 * (q1 + q2).sin(),
            m2 * G * l2 * (q1 + q2).sin(),
        ]);
        let (q, v, a) = ([q1, q2], [v1, v2], [a1, a2]);
        let expected = &mass * DVector::from_column_slice(&a) + &coriolis + &gravity;
        let tau = rbd::rnea(&model, &mut data, &q, &v, &a).unwrap().clone();
        assert!((tau - expected).norm() < 1e-12);
        assert!((rbd::crba(&model, &mut data, &q).unwrap() - &mass).norm() < 1e-12);
        assert!((rbd::gravity(&model, &mut data, &q).unwrap() - &gravity).norm() < 1e-12);
        let nle = rbd::nonlinear_effects(&model, &mut data, &q, &v)
            .unwrap()
            .clone();
        assert!((nle - (&coriolis + &gravity)).norm() < 1e-12);
        // Centre of mass of the two point masses.
        let p1 = Vector3::new(-l1 * q1.sin(), 0.0, -l1 * q1.cos());
        let p2 = p1 + Vector3::new(-l2 * (q1 + q2).sin(), 0.0, -l2 * (q1 + q2).cos());
        let com = rbd::center_of_mass(&model, &mut data, &q, None, None).unwrap();
        assert!((com - (p1 * m1 + p2 * m2) / (m1 + m2)).norm() < 1e-14);
        assert!((data.link_com[2] - p2).norm() < 1e-14);
    }
}

#[test]
fn prismatic_joints_carry_mass_and_gravity() {
    let xml = format!(
        r#"<robot name="lift"><link name="base"/>{}{}
        <joint name="slide_x" type="prismatic"><parent link="base"/><child link="cart"/>
        <axis xyz="1 0 0"/>
          <limit lower="-1" upper="1" effort="100" velocity="1"/></joint>
        <joint name="lift_z" type="prismatic"><parent link="cart"/><child link="payload"/>
        <axis xyz="0 0 1"/>
          <limit lower="0" upper="1" effort="100" velocity="1"/></joint></robot>"#,
        point_mass_link("cart", 3.0, [0.0, 0.0, 0.0]),
        point_mass_link("payload", 2.0, [0.1, 0.0, 0.0])
    );
    let model = rbd::model_from_urdf_str(&xml, UrdfOptions::default()).unwrap();
    let mut data = Data::new(&model);
    let tau = rbd::rnea(&model, &mut data, &[0.2, 0.5], &[0.3, -0.1], &[1.5, -0.5]).unwrap();
    assert!((tau[0] - 5.0 * 1.5).abs() < 1e-12);
    assert!((tau[1] - 2.0 * (-0.5 + G)).abs() < 1e-12);
    let com = rbd::center_of_mass(&model, &mut data, &[0.2, 0.5], None, None).unwrap();
    assert!(
        (com - Vector3::new((3.0 * 0.2 + 2.0 * 0.3) / 5.0, 0.0, 2.0 * 0.5 / 5.0)).norm() < 1e-14
    );
}

#[test]
fn free_body_mass_matrix_is_its_spatial_inertia() {
    let xml = r#"<robot name="brick"><link name="body"><inertial><origin xyz="0.1 -0.2 0.05"/>
        <mass value="4"/>
        <inertia ixx="0.3" ixy="0.01" ixz="-0.02" iyy="0.25" iyz="0.03" izz="0.2"/></inertial>
        </link></robot>"#;
    let model = rbd::model_from_urdf_str(
        xml,
        UrdfOptions {
            floating_base: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!((model.nq(), model.nv()), (7, 6));
    let mut data = Data::new(&model);
    let q = rbd::random_configuration(&model, 3);
    let mass = rbd::crba(&model, &mut data, q.as_slice()).unwrap().clone();
    // M v is the body momentum I v in the base frame, for any v.
    let inertia = model.inertias()[1];
    for k in 0..6 {
        let mut v = nalgebra::Vector6::zeros();
        v[k] = 1.0;
        let momentum = inertia.apply(&rbd::Motion::from_vector(&v)).to_vector();
        assert!((mass.column(k) - momentum).norm() < 1e-13);
    }
    // At rest the base wrench holds the body against gravity: force m g up, at the centre of mass.
    let w = rbd::base_wrench(&model, &mut data, q.as_slice(), &[0.0; 6], &[0.0; 6]).unwrap();
    let com = rbd::center_of_mass(&model, &mut data, q.as_slice(), None, None).unwrap();
    let f = Vector3::new(0.0, 0.0, 4.0 * G);
    assert!((w.linear - f).norm() < 1e-12);
    assert!((w.angular - com.cross(&f)).norm() < 1e-12);
}

#[test]
fn fixed_joint_merges_like_a_single_body() {
    // One 2 kg body split into two 1 kg halves by a fixed joint equals the whole body.
    let whole = r#"<robot name="whole"><link name="base"/>
        <link name="arm"><inertial><origin xyz="0.5 0 0"/><mass value="2"/>
          <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.135" iyz="0" izz="0.135"/></inertial></link>
        <joint name="hinge" type="continuous"><parent link="base"/><child link="arm"/>
        <axis xyz="0 0 1"/></joint></robot>"#;
    let split = r#"<robot name="split"><link name="base"/>
        <link name="half1"><inertial><origin xyz="0.25 0 0"/><mass value="1"/>
          <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.005"/></inertial></link>
        <link name="half2"><inertial><origin xyz="0.25 0 0"/><mass value="1"/>
          <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.005"/></inertial></link>
        <joint name="hinge" type="continuous"><parent link="base"/><child link="half1"/>
        <axis xyz="0 0 1"/></joint>
        <joint name="weld" type="fixed"><origin xyz="0.5 0 0"/><parent link="half1"/>
        <child link="half2"/></joint></robot>"#;
    // Whole body about its centre: halves 0.005 each + parallel axis 2 * 1 * 0.25² = 0.125 (y, z).
    let a = rbd::model_from_urdf_str(whole, UrdfOptions::default()).unwrap();
    let b = rbd::model_from_urdf_str(split, UrdfOptions::default()).unwrap();
    assert_eq!(b.nv(), 1);
    assert_eq!(b.frames().len(), 3);
    let (ia, ib) = (a.inertias()[1], b.inertias()[1]);
    assert!((ia.mass - ib.mass).abs() < 1e-15);
    assert!((ia.lever - ib.lever).norm() < 1e-15);
    assert!((ia.rotational - ib.rotational).norm() < 1e-14);
}

#[test]
fn bad_state_is_an_error_not_a_panic() {
    let model = double_pendulum(1.0, 1.0, 1.0, 1.0);
    let mut data = Data::new(&model);
    assert!(matches!(
        rbd::rnea(&model, &mut data, &[0.0], &[0.0; 2], &[0.0; 2]),
        Err(rbd::InputError::Length { what: "q", .. })
    ));
    assert!(matches!(
        rbd::rnea(&model, &mut data, &[0.0, f64::NAN], &[0.0; 2], &[0.0; 2]),
        Err(rbd::InputError::NonFinite {
            what: "q",
            index: 1,
            ..
        })
    ));
    assert!(matches!(
        rbd::base_wrench(&model, &mut data, &[0.0; 2], &[0.0; 2], &[0.0; 2]),
        Err(rbd::InputError::NotFloating)
    ));
    let floating = rbd::model_from_urdf_str(
        "<robot name='b'><link name='a'/></robot>",
        UrdfOptions {
            floating_base: true,
            ..Default::default()
        },
    )
    .unwrap();
    let mut data = Data::new(&floating);
    let q = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0];
    assert!(matches!(
        rbd::crba(&floating, &mut data, &q),
        Err(rbd::InputError::Quaternion { .. })
    ));
}

/// CRBA against the columns of RNEA (`M e_k = ID(q, 0, e_k) − ID(q, 0, 0)`) on a floating tree
/// that takes every path of the CRBA: a free-flyer root, branches, coordinate and oblique
/// axes, origins with and without rotation, a prismatic joint, inertias off their origins.
#[test]
fn crba_equals_rnea_columns_on_a_branching_tree() {
    let link = |name: &str, mass: f64, com: &str| {
        format!(
            r#"<link name="{name}"><inertial><origin xyz="{com}" rpy="0.1 -0.2 0.3"/>
                <mass value="{mass}"/>
               <inertia ixx="0.03" ixy="0.001" ixz="-0.002" iyy="0.025" iyz="0.003" izz="0.02"/>
               </inertial></link>"#
        )
    };
    let joint = |name: &str, kind: &str, parent: &str, child: &str, origin: &str, axis: &str| {
        format!(
            r#"<joint name="{name}" type="{kind}"><origin {origin}/><parent link="{parent}"/>
                <child link="{child}"/>
               <axis xyz="{axis}"/><limit lower="-2" upper="2" effort="10" velocity="3"/></joint>"#
        )
    };
    let xml = format!(
        r#"<robot name="tree">{}{}{}{}{}{}{}{}{}{}{}</robot>"#,
        link("base", 5.0, "0.01 0.02 -0.03"),
        link("a1", 1.0, "0 0.1 0"),
        link("a2", 0.8, "0.05 0 0.1"),
        link("a3", 0.3, "0 0 0.05"),
        link("b1", 1.2, "0.1 0 0"),
        link("b2", 0.6, "0 -0.1 0.02"),
        joint(
            "ja1",
            "revolute",
            "base",
            "a1",
            r#"xyz="0.1 0.2 0""#,
            "0 0 1"
        ),
        joint(
            "ja2",
            "revolute",
            "a1",
            "a2",
            r#"xyz="0 0.3 0" rpy="0.4 0 -0.3""#,
            "1 0 0"
        ),
        joint(
            "ja3",
            "prismatic",
            "a2",
            "a3",
            r#"xyz="0 0 0.2""#,
            "0 0.6 0.8"
        ),
        joint(
            "jb1",
            "revolute",
            "base",
            "b1",
            r#"xyz="-0.1 0 0.1""#,
            "0 -1 0"
        ),
        joint(
            "jb2",
            "revolute",
            "b1",
            "b2",
            r#"xyz="0.2 0 0""#,
            "0.6 0 0.8"
        ),
    );
    for floating_base in [true, false] {
        let model = rbd::model_from_urdf_str(
            &xml,
            UrdfOptions {
                floating_base,
                ..Default::default()
            },
        )
        .unwrap();
        let mut data = Data::new(&model);
        for seed in 0..5 {
            let q = rbd::random_configuration(&model, seed);
            let q = q.as_slice();
            let mass = rbd::crba(&model, &mut data, q).unwrap().clone();
            assert_eq!(mass, mass.transpose());
            let zero = vec![0.0; model.nv()];
            let bias = rbd::rnea(&model, &mut data, q, &zero, &zero)
                .unwrap()
                .clone();
            for k in 0..model.nv() {
                let mut e = zero.clone();
                e[k] = 1.0;
                let column = rbd::rnea(&model, &mut data, q, &zero, &e).unwrap() - &bias;
                assert!(
                    (mass.column(k) - column).norm() < 1e-12 * mass.norm(),
                    "column {k}, floating {floating_base}"
                );
            }
        }
    }
}
