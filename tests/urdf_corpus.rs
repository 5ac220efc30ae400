//! The corpus of broken and unusual URDFs in `tests/urdf/`: each gives the documented error
//! (naming the element) or the documented behaviour.

use rbd::{model_from_urdf_file, MimicPolicy, ModelError, UrdfOptions};
use std::path::PathBuf;

fn corpus(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/urdf")
        .join(name)
}

fn load(name: &str) -> Result<rbd::Model, ModelError> {
    model_from_urdf_file(corpus(name), UrdfOptions::default())
}

#[test]
fn each_broken_urdf_gives_its_error() {
    use ModelError as E;
    type Expected = fn(&ModelError) -> bool;
    let cases: Vec<(&str, Expected)> = vec![
        (
            "malformed_xml.urdf",
            |e| matches!(e, E::Parse(m) if m.contains("XML")),
        ),
        ("not_xml.urdf", |e| matches!(e, E::Parse(_))),
        ("no_links.urdf", |e| matches!(e, E::Empty | E::Parse(_))),
        ("dangling_child.urdf", |e| {
            matches!(e, E::DanglingLink { joint, role: "child", link }
                    if joint == "j1" && link == "forearm")
        }),
        (
            "duplicate_link.urdf",
            |e| matches!(e, E::Duplicate { kind: "link", name } if name == "base"),
        ),
        (
            "duplicate_joint.urdf",
            |e| matches!(e, E::Duplicate { kind: "joint", name } if name == "j"),
        ),
        ("cycle.urdf", |e| matches!(e, E::Cycle(_))),
        (
            "two_parents.urdf",
            |e| matches!(e, E::SeveralParents { link, .. } if link == "a"),
        ),
        ("several_roots.urdf", |e| {
            matches!(e, E::SeveralRoots(names)
                    if names.contains("base") && names.contains("other"))
        }),
        ("nan_origin.urdf", |e| {
            matches!(e, E::NonFinite { element, field: "origin xyz", .. }
                    if element == "joint 'elbow'")
        }),
        (
            "infinite_mass.urdf",
            |e| matches!(e, E::NonFinite { element, field: "mass", .. } if element == "link 'arm'"),
        ),
        (
            "negative_mass.urdf",
            |e| matches!(e, E::NegativeMass { link, mass } if link == "arm" && *mass == -2.0),
        ),
        ("inertia_triangle.urdf", |e| {
            matches!(e, E::NonPhysicalInertia { link, reason }
                    if link == "arm" && reason.contains("triangle"))
        }),
        ("inertia_negative.urdf", |e| {
            matches!(e, E::NonPhysicalInertia { link, reason }
                    if link == "arm" && reason.contains("negative"))
        }),
        (
            "zero_axis.urdf",
            |e| matches!(e, E::ZeroAxis { joint } if joint == "wrist"),
        ),
        (
            "inverted_limits.urdf",
            |e| matches!(e, E::InvertedLimits { joint, .. } if joint == "knee"),
        ),
        ("planar_joint.urdf", |e| {
            matches!(e, E::UnsupportedJoint { joint, kind }
                    if joint == "slide" && kind == "planar")
        }),
        ("mimic_unknown_master.urdf", |e| {
            matches!(e, E::UnknownMimicMaster { joint, master }
                    if joint == "j2" && master == "ghost")
        }),
    ];
    for (file, expected) in cases {
        match load(file) {
            Ok(_) => panic!("{file}: loaded, expected an error"),
            Err(e) => assert!(expected(&e), "{file}: unexpected error {e:?}"),
        }
    }
}

#[test]
fn missing_file_names_the_path() {
    let err = load("does_not_exist.urdf").unwrap_err();
    assert!(
        matches!(&err, ModelError::Io { path, .. } if path.ends_with("does_not_exist.urdf")),
        "{err:?}"
    );
}

#[test]
fn mimic_joints_follow_the_policy() {
    let model = load("mimic.urdf").unwrap();
    let j2 = &model.joints()[model.joint_id("j2").unwrap()];
    let mimic = j2.mimic.as_ref().unwrap();
    assert_eq!(
        (mimic.master.as_str(), mimic.multiplier, mimic.offset),
        ("j1", -2.0, 0.1)
    );
    assert_eq!(
        model.nv(),
        2,
        "an independent mimic joint keeps its own degree of freedom"
    );
    let strict = UrdfOptions {
        mimic: MimicPolicy::Error,
        ..Default::default()
    };
    let err = model_from_urdf_file(corpus("mimic.urdf"), strict).unwrap_err();
    assert!(
        matches!(&err, ModelError::Mimic { joint, master } if joint == "j2" && master == "j1"),
        "{err:?}"
    );
}

#[test]
fn nonphysical_inertia_can_be_accepted_as_given() {
    let lenient = UrdfOptions {
        allow_nonphysical_inertia: true,
        ..Default::default()
    };
    let model = model_from_urdf_file(corpus("inertia_triangle.urdf"), lenient).unwrap();
    assert_eq!(model.total_mass(), 1.0);
}

#[test]
fn loose_urdf_loads_with_the_documented_defaults() {
    let model = load("loose_but_valid.urdf").unwrap();
    assert_eq!(model.nq(), 2);
    // Revolute joint without <limit>: no position limit, no velocity or effort limit.
    assert_eq!(model.lower_position_limit()[0], f64::NEG_INFINITY);
    assert_eq!(model.upper_position_limit()[0], f64::INFINITY);
    assert_eq!(model.velocity_limit()[0], f64::INFINITY);
    assert_eq!(model.effort_limit()[0], f64::INFINITY);
    // Continuous joint: unbounded position, its own velocity and effort limits.
    assert_eq!(model.lower_position_limit()[1], f64::NEG_INFINITY);
    assert_eq!(
        (model.velocity_limit()[1], model.effort_limit()[1]),
        (4.0, 3.0)
    );
    assert!(model.joints()[2].continuous);
    // The axis "0 2 0" is normalised.
    assert_eq!(
        model.joints()[1].kind,
        rbd::JointKind::Revolute {
            axis: nalgebra::Vector3::y()
        }
    );
    // Base without <inertial> is massless (and fixed to the universe); the fixed tool link
    // is kept as a frame on the wheel joint.
    assert_eq!(model.total_mass(), 2.5);
    let names: Vec<&str> = model.frames().iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["base", "arm", "wheel", "tool"]);
    let tool = &model.frames()[3];
    assert_eq!(tool.joint, 2);
    assert_eq!(
        tool.placement.translation,
        nalgebra::Vector3::new(0.1, 0.0, 0.0)
    );
}

#[test]
fn garbage_strings_never_panic() {
    let inputs = [
        "",
        "<",
        "<robot>",
        "<robot name='x'><link name='a'/><joint name='j' type='revolute'/></robot>",
        "<robot name='x'><link name='a'><inertial><mass value='abc'/></inertial></link></robot>",
        "<robot name='x'><link/></robot>",
        "<robot name='x'><link name='a'/></robot><robot name='y'/>",
        "<?xml version='1.0'?><robot name='x'><link name='a'/></robot>",
    ];
    for xml in inputs {
        let result =
            std::panic::catch_unwind(|| rbd::model_from_urdf_str(xml, UrdfOptions::default()));
        assert!(result.is_ok(), "panicked on {xml:?}");
    }
}
