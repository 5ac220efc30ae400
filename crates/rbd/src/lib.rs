//! Articulated rigid-body dynamics from URDF, in Pinocchio's conventions.
//!
//! Build a [`Model`] from a URDF ([`model_from_urdf_file`], [`model_from_urdf_str`]), make a
//! [`Data`] workspace per thread, and call the algorithms: they take `&Model`, `&mut Data` and
//! slices `q` (size nq), `v` and `a` (size nv), write into `data` and return references into
//! it. Nothing allocates inside an algorithm.
//!
//! Conventions: SI units; world gravity `(0, 0, -9.81)`; spatial vectors `[linear; angular]`;
//! a free-flyer root has `q = [x y z qx qy qz qw, joints...]` and `v = [linear; angular]` of
//! the base in the base frame, then joint rates; joints are ordered depth-first as in
//! Pinocchio; a continuous joint is one angle (Pinocchio stores `(cos, sin)`).
//!
//! ```
//! let urdf = r#"<robot name="pendulum">
//!   <link name="base"/>
//!   <link name="arm"><inertial><origin xyz="0 0 -1"/><mass value="2"/>
//!     <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
//!   <joint name="hinge" type="continuous"><parent link="base"/><child link="arm"/>
//!     <axis xyz="0 1 0"/></joint>
//! </robot>"#;
//! let model = rbd::model_from_urdf_str(urdf, Default::default()).unwrap();
//! let mut data = rbd::Data::new(&model);
//! let tau = rbd::rnea(&model, &mut data, &[0.5], &[0.0], &[0.0]).unwrap();
//! // Gravity torque of a 2 kg point mass 1 m below the hinge: m g l sin(q).
//! assert!((tau[0] - 2.0 * 9.81 * 0.5f64.sin()).abs() < 1e-12);
//! ```

mod check;
mod com;
mod configuration;
mod crba;
mod data;
mod error;
mod jacobian;
mod joint;
mod kinematics;
mod lanes;
mod model;
mod rnea;
mod spatial;
mod urdf;

pub use check::check_configuration;
pub use com::{center_of_mass, com_jacobian};
pub use configuration::{neutral, random_configuration};
pub use crba::crba;
pub use data::Data;
pub use error::{InputError, ModelError};
pub use jacobian::{
    compute_joint_jacobians, frame_jacobian, joint_jacobians_from_local_placements, point_jacobian,
    point_jacobian_rows,
};
pub use joint::{Joint, JointKind, Mimic};
pub use kinematics::{
    forward_kinematics, forward_kinematics_second_order, frame_classical_acceleration,
    frame_placement, frame_velocity, Reference,
};
pub use lanes::{path_inverse_dynamics_lanes, PathLanes, LANES};
pub use model::{Frame, Model};
pub use rnea::{base_wrench, gravity, nonlinear_effects, path_inverse_dynamics, rnea};
pub use spatial::{Force, Inertia, Motion, SE3};
pub use urdf::{model_from_urdf_file, model_from_urdf_str, MimicPolicy, UrdfOptions};
