//! URDF to [`Model`]: urdf-rs reads the XML, this adapter validates it and builds the tree.
//!
//! What the adapter decides where URDF is loose (documented behaviour, tested):
//! - a link without `<inertial>` is massless; a zero-mass link with zero inertia is fine;
//! - a revolute or prismatic joint without `<limit>`, or with `lower = upper = 0`, has no
//!   position limits; a velocity or effort limit of 0 (or missing) means "not given" and reads
//!   as `+inf`; `continuous` joints have no position limits;
//! - joint axes are normalised (a zero axis is an error); a missing axis is `(1, 0, 0)`;
//! - mesh file names (`package://`) are ignored: geometry is not part of the dynamics;
//! - mimic joints follow [`MimicPolicy`].

use crate::error::ModelError;
use crate::joint::{Joint, JointKind, Mimic};
use crate::model::{Frame, Model};
use crate::spatial::{rpy_matrix, Inertia, SE3};
use nalgebra::{DVector, Matrix3, SymmetricEigen, Vector3};
use std::collections::{BTreeMap, HashMap, HashSet};

/// What to do with URDF `<mimic>` joints.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MimicPolicy {
    /// Load a mimic joint as an ordinary independent joint (Pinocchio's default); the relation
    /// is kept in [`Joint::mimic`] but not enforced.
    #[default]
    Independent,
    /// Refuse the URDF with [`ModelError::Mimic`].
    Error,
}

/// Options of the URDF adapter.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UrdfOptions {
    /// Attach the root link through a free-flyer joint named `root_joint` (Pinocchio's
    /// `JointModelFreeFlyer`); otherwise the root link is fixed to the universe.
    pub floating_base: bool,
    pub mimic: MimicPolicy,
    /// Accept rotational inertias that are not physical (negative principal moments or a
    /// broken triangle inequality) as given, as Pinocchio does. Off by default: such a URDF is
    /// refused with [`ModelError::NonPhysicalInertia`]. Some published models need it
    /// (TIAGo's and PR2's antenna and sensor links).
    pub allow_nonphysical_inertia: bool,
}

/// Reads and validates a URDF file.
pub fn model_from_urdf_file(
    path: impl AsRef<std::path::Path>,
    options: UrdfOptions,
) -> Result<Model, ModelError> {
    let path = path.as_ref();
    let xml = std::fs::read_to_string(path).map_err(|e| ModelError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    model_from_urdf_str(&xml, options)
}

/// Reads and validates a URDF document given as a string.
pub fn model_from_urdf_str(xml: &str, options: UrdfOptions) -> Result<Model, ModelError> {
    let stripped = strip_geometry(xml)?;
    let robot =
        urdf_rs::read_from_string(&stripped).map_err(|e| ModelError::Parse(e.to_string()))?;
    Builder::new(&robot, options)?.build()
}

/// Removes `<visual>`, `<collision>` and `<material>` elements: they do not enter the dynamics
/// and real-world URDFs are loose about them (a `<texture/>` with no file name, for one), which
/// would otherwise fail the whole file. Also catches malformed XML, with its byte position.
fn strip_geometry(xml: &str) -> Result<String, ModelError> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut writer = quick_xml::Writer::new(Vec::with_capacity(xml.len()));
    let skipped = |name: &[u8]| matches!(name, b"visual" | b"collision" | b"material");
    let mut depth = 0usize;
    let mut open = Vec::new();
    loop {
        let event = reader.read_event().map_err(|e| {
            ModelError::Parse(format!(
                "XML error at byte {}: {e}",
                reader.error_position()
            ))
        })?;
        match &event {
            Event::Eof => break,
            Event::Start(e) => {
                open.push(e.name().as_ref().to_vec());
                if depth > 0 || skipped(e.name().as_ref()) {
                    depth += 1;
                    continue;
                }
            }
            Event::End(e) => {
                if open.pop().as_deref() != Some(e.name().as_ref()) {
                    return Err(ModelError::Parse(format!(
                        "XML error at byte {}: unexpected closing tag",
                        reader.buffer_position()
                    )));
                }
                if depth > 0 {
                    depth -= 1;
                    continue;
                }
            }
            Event::Empty(e) if depth > 0 || skipped(e.name().as_ref()) => continue,
            _ if depth > 0 => continue,
            _ => {}
        }
        writer
            .write_event(event)
            .map_err(|e| ModelError::Parse(e.to_string()))?;
    }
    if let Some(tag) = open.last() {
        return Err(ModelError::Parse(format!(
            "XML error: element <{}> is not closed",
            String::from_utf8_lossy(tag)
        )));
    }
    String::from_utf8(writer.into_inner()).map_err(|e| ModelError::Parse(e.to_string()))
}

fn finite(element: &str, field: &'static str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ModelError::NonFinite {
            element: element.to_string(),
            field,
            value,
        })
    }
}

fn pose(element: &str, p: &urdf_rs::Pose) -> Result<SE3, ModelError> {
    for &v in p.xyz.0.iter() {
        finite(element, "origin xyz", v)?;
    }
    for &v in p.rpy.0.iter() {
        finite(element, "origin rpy", v)?;
    }
    Ok(SE3::new(
        rpy_matrix(p.rpy.0[0], p.rpy.0[1], p.rpy.0[2]),
        Vector3::new(p.xyz.0[0], p.xyz.0[1], p.xyz.0[2]),
    ))
}

fn link_inertia(link: &urdf_rs::Link, check: bool) -> Result<Inertia, ModelError> {
    let element = format!("link '{}'", link.name);
    let inertial = &link.inertial;
    let mass = finite(&element, "mass", inertial.mass.value)?;
    if mass < 0.0 {
        return Err(ModelError::NegativeMass {
            link: link.name.clone(),
            mass,
        });
    }
    let i = &inertial.inertia;
    let fields = [
        ("inertia ixx", i.ixx),
        ("inertia ixy", i.ixy),
        ("inertia ixz", i.ixz),
        ("inertia iyy", i.iyy),
        ("inertia iyz", i.iyz),
        ("inertia izz", i.izz),
    ];
    for (field, v) in fields {
        finite(&element, field, v)?;
    }
    let ic = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    if check {
        check_physical(&link.name, &ic)?;
    }
    let frame = pose(&element, &inertial.origin)?;
    let ic_link = frame.rotation * ic * frame.rotation.transpose();
    Ok(Inertia::from_com(mass, frame.translation, ic_link))
}

/// A rotational inertia is physical when its principal moments are non-negative and obey the
/// triangle inequality (each at most the sum of the other two), up to round-off: a relative
/// 1e-9 plus 1e-15 kg·m² absolute (real URDFs carry entries such as `ixz="1.35525e-20"`).
fn check_physical(link: &str, ic: &Matrix3<f64>) -> Result<(), ModelError> {
    let tol = 1e-9 * ic.abs().max() + 1e-15;
    let eig = SymmetricEigen::new(*ic).eigenvalues;
    let err = |reason: String| ModelError::NonPhysicalInertia {
        link: link.to_string(),
        reason,
    };
    if let Some(&m) = eig.iter().find(|&&m| m < -tol) {
        return Err(err(format!("principal moment {m:.3e} is negative")));
    }
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    if a + b < c - tol || a + c < b - tol || b + c < a - tol {
        return Err(err(format!(
            "principal moments ({a:.3e}, {b:.3e}, {c:.3e}) violate the triangle inequality"
        )));
    }
    Ok(())
}

struct Builder<'a> {
    robot: &'a urdf_rs::Robot,
    options: UrdfOptions,
    link_index: HashMap<&'a str, usize>,
    /// Child joints of each link, in byte order of the joint names.
    children: Vec<Vec<usize>>,
    root: usize,
    joints: Vec<Joint>,
    inertias: Vec<Inertia>,
    frames: Vec<Frame>,
    limits: [Vec<f64>; 4],
}

impl<'a> Builder<'a> {
    fn new(robot: &'a urdf_rs::Robot, options: UrdfOptions) -> Result<Self, ModelError> {
        if robot.links.is_empty() {
            return Err(ModelError::Empty);
        }
        let mut link_index = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if link_index.insert(l.name.as_str(), i).is_some() {
                return Err(ModelError::Duplicate {
                    kind: "link",
                    name: l.name.clone(),
                });
            }
        }
        let mut joint_names = HashSet::new();
        for j in &robot.joints {
            if !joint_names.insert(j.name.as_str()) {
                return Err(ModelError::Duplicate {
                    kind: "joint",
                    name: j.name.clone(),
                });
            }
        }
        // Parent/child relations, with joints ordered by name as urdfdom does.
        let by_name: BTreeMap<&str, usize> = robot
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.name.as_str(), i))
            .collect();
        let mut children = vec![Vec::new(); robot.links.len()];
        let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
        for (&name, &ji) in &by_name {
            let j = &robot.joints[ji];
            let lookup = |role: &'static str, link: &str| {
                link_index
                    .get(link)
                    .copied()
                    .ok_or_else(|| ModelError::DanglingLink {
                        joint: name.to_string(),
                        role,
                        link: link.to_string(),
                    })
            };
            let parent = lookup("parent", &j.parent.link)?;
            let child = lookup("child", &j.child.link)?;
            if let Some(first) = parent_joint[child] {
                return Err(ModelError::SeveralParents {
                    link: j.child.link.clone(),
                    first: robot.joints[first].name.clone(),
                    second: name.to_string(),
                });
            }
            parent_joint[child] = Some(ji);
            children[parent].push(ji);
        }
        let roots: Vec<usize> = (0..robot.links.len())
            .filter(|&l| parent_joint[l].is_none())
            .collect();
        let root = match roots.as_slice() {
            [r] => *r,
            [] => return Err(ModelError::Cycle(robot.links[0].name.clone())),
            many => {
                let names: Vec<&str> = many.iter().map(|&l| robot.links[l].name.as_str()).collect();
                return Err(ModelError::SeveralRoots(names.join(", ")));
            }
        };
        Ok(Builder {
            robot,
            options,
            link_index,
            children,
            root,
            joints: Vec::new(),
            inertias: Vec::new(),
            frames: Vec::new(),
            limits: Default::default(),
        })
    }

    fn push_joint(&mut self, joint: Joint, limits: [&[f64]; 4]) -> usize {
        self.joints.push(joint);
        self.inertias.push(Inertia::zero());
        for (dst, src) in self.limits.iter_mut().zip(limits) {
            dst.extend_from_slice(src);
        }
        self.joints.len() - 1
    }

    fn build(mut self) -> Result<Model, ModelError> {
        let universe = Joint::new(
            "universe".into(),
            JointKind::Universe,
            0,
            SE3::identity(),
            0,
            0,
        );
        self.push_joint(universe, [&[], &[], &[], &[]]);
        let root_joint = if self.options.floating_base {
            let inf = f64::INFINITY;
            let ff = Joint::new(
                "root_joint".into(),
                JointKind::FreeFlyer,
                0,
                SE3::identity(),
                0,
                0,
            );
            let lower = [-inf, -inf, -inf, -1.0, -1.0, -1.0, -1.0];
            let upper = [inf, inf, inf, 1.0, 1.0, 1.0, 1.0];
            self.push_joint(ff, [&lower, &upper, &[inf; 6], &[inf; 6]])
        } else {
            0
        };
        let mut visited = vec![false; self.robot.links.len()];
        self.visit(self.root, root_joint, SE3::identity(), &mut visited)?;
        if let Some(l) = visited.iter().position(|v| !v) {
            return Err(ModelError::Cycle(self.robot.links[l].name.clone()));
        }
        self.check_mimic()?;
        let [lower, upper, velocity, effort] = self.limits;
        Ok(Model::assemble(
            self.robot.name.clone(),
            self.joints,
            self.inertias,
            self.frames,
            [
                DVector::from_vec(lower),
                DVector::from_vec(upper),
                DVector::from_vec(velocity),
                DVector::from_vec(effort),
            ],
        ))
    }

    /// Adds link `link` on joint `joint` at placement `placement` (link frame in joint frame),
    /// then its subtree depth-first.
    fn visit(
        &mut self,
        link: usize,
        joint: usize,
        placement: SE3,
        visited: &mut [bool],
    ) -> Result<(), ModelError> {
        visited[link] = true;
        let l = &self.robot.links[link];
        let inertia =
            link_inertia(l, !self.options.allow_nonphysical_inertia)?.transformed(&placement);
        self.inertias[joint] = self.inertias[joint].add(&inertia);
        self.frames.push(Frame {
            name: l.name.clone(),
            joint,
            placement,
        });
        for ji in self.children[link].clone() {
            let j = &self.robot.joints[ji];
            let child = self.link_index[j.child.link.as_str()];
            if visited[child] {
                return Err(ModelError::Cycle(j.child.link.clone()));
            }
            let origin = placement.compose(&pose(&format!("joint '{}'", j.name), &j.origin)?);
            match self.moving_joint(j)? {
                None => self.visit(child, joint, origin, visited)?,
                Some((kind, limits)) => {
                    let (idx_q, idx_v) = (self.limits[0].len(), self.limits[2].len());
                    let mimic = j.mimic.as_ref().map(|m| Mimic {
                        master: m.joint.clone(),
                        multiplier: m.multiplier.unwrap_or(1.0),
                        offset: m.offset.unwrap_or(0.0),
                    });
                    let mut new = Joint::new(j.name.clone(), kind, joint, origin, idx_q, idx_v);
                    new.continuous = j.joint_type == urdf_rs::JointType::Continuous;
                    new.mimic = mimic;
                    let ls = limits.map(|x| [x]);
                    let id = self.push_joint(new, [&ls[0], &ls[1], &ls[2], &ls[3]]);
                    self.visit(child, id, SE3::identity(), visited)?;
                }
            }
        }
        Ok(())
    }

    /// The joint kind and `[lower, upper, velocity, effort]` limits, or `None` for a fixed joint.
    fn moving_joint(
        &self,
        j: &urdf_rs::Joint,
    ) -> Result<Option<(JointKind, [f64; 4])>, ModelError> {
        use urdf_rs::JointType as T;
        let element = format!("joint '{}'", j.name);
        let axis = || -> Result<Vector3<f64>, ModelError> {
            let a = j.axis.xyz.0;
            for v in a {
                finite(&element, "axis", v)?;
            }
            let a = Vector3::new(a[0], a[1], a[2]);
            let n = a.norm();
            if n < 1e-12 {
                return Err(ModelError::ZeroAxis {
                    joint: j.name.clone(),
                });
            }
            Ok(a / n)
        };
        let kind = match j.joint_type {
            T::Fixed => return Ok(None),
            T::Revolute | T::Continuous => JointKind::Revolute { axis: axis()? },
            T::Prismatic => JointKind::Prismatic { axis: axis()? },
            T::Floating | T::Planar | T::Spherical => {
                return Err(ModelError::UnsupportedJoint {
                    joint: j.name.clone(),
                    kind: format!("{:?}", j.joint_type).to_lowercase(),
                })
            }
        };
        let lim = &j.limit;
        for (field, v) in [
            ("limit lower", lim.lower),
            ("limit upper", lim.upper),
            ("limit velocity", lim.velocity),
            ("limit effort", lim.effort),
        ] {
            if v.is_nan() {
                return Err(ModelError::NonFinite {
                    element: element.clone(),
                    field,
                    value: v,
                });
            }
        }
        let inf = f64::INFINITY;
        let not_given = |v: f64| if v == 0.0 { inf } else { v.abs() };
        let (lower, upper) =
            if j.joint_type == T::Continuous || (lim.lower == 0.0 && lim.upper == 0.0) {
                (-inf, inf)
            } else if lim.lower > lim.upper {
                return Err(ModelError::InvertedLimits {
                    joint: j.name.clone(),
                    lower: lim.lower,
                    upper: lim.upper,
                });
            } else {
                (lim.lower, lim.upper)
            };
        Ok(Some((
            kind,
            [lower, upper, not_given(lim.velocity), not_given(lim.effort)],
        )))
    }

    fn check_mimic(&self) -> Result<(), ModelError> {
        for j in &self.robot.joints {
            if let Some(m) = &j.mimic {
                if !self.robot.joints.iter().any(|o| o.name == m.joint) {
                    return Err(ModelError::UnknownMimicMaster {
                        joint: j.name.clone(),
                        master: m.joint.clone(),
                    });
                }
                if self.options.mimic == MimicPolicy::Error
                    && j.joint_type != urdf_rs::JointType::Fixed
                {
                    return Err(ModelError::Mimic {
                        joint: j.name.clone(),
                        master: m.joint.clone(),
                    });
                }
            }
        }
        Ok(())
    }
}
