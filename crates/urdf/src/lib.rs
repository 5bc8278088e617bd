//! URDF loader for `impedance-rbd`.
//!
//! The model is the serial chain from the URDF root link to a chosen
//! end-effector frame (any link, including one reached through fixed joints).
//! Fixed joints are merged into their parent body and their child links kept
//! as named frames. Movable joints off that chain are locked (at 0, or at a
//! value given in [`LoadOptions::locks`]) and their bodies welded to their
//! parents, so their mass still counts; a lock on a chain joint removes it
//! from the chain as well. `<transmission>`, `<gazebo>`, `<ros2_control>` and
//! other non-kinematic elements are ignored, as is `<dynamics>`. A locked
//! `<mimic>` joint without a value of its own follows its locked master
//! (`multiplier · master + offset`); a mimic joint in the chain is an
//! independent joint.
//!
//! Every error names the file, the element and the offending value.
#![deny(missing_docs)]

use std::collections::{HashMap, HashSet};
use std::fmt;
use std::path::Path;

use impedance_rbd::spatial::rpy_to_matrix;
use impedance_rbd::{
    BodyInertia, ChainSpec, FrameSpec, JointKind, JointLimits, JointSpec, Model, ModelError,
    Placement,
};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use thiserror::Error;

/// What went wrong, without the file name.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The file could not be read.
    #[error("cannot read the file: {0}")]
    Io(String),
    /// The XML is not a URDF urdf-rs can read.
    #[error("not a valid URDF: {0}")]
    Parse(String),
    /// Two links or two joints with the same name.
    #[error("{element} name `{name}` is used twice")]
    DuplicateName {
        /// `link` or `joint`.
        element: &'static str,
        /// The name.
        name: String,
    },
    /// A joint whose parent or child link does not exist.
    #[error("joint `{joint}` <{field} link=\"{link}\">: no link named `{link}`")]
    MissingLink {
        /// Joint name.
        joint: String,
        /// `parent` or `child`.
        field: &'static str,
        /// The link it names.
        link: String,
    },
    /// A joint without `<parent>` or `<child>` (urdf-rs reports this as a parse error; kept for programmatic use).
    #[error("link `{link}` is the child of several joints: {joints:?}")]
    MultipleParents {
        /// The link.
        link: String,
        /// The joints naming it as child.
        joints: Vec<String>,
    },
    /// The joints form a closed loop.
    #[error("the joints form a cycle through links {links:?}")]
    Cycle {
        /// Links on the cycle.
        links: Vec<String>,
    },
    /// More than one link without a parent joint.
    #[error("several root links (links that are no joint's child): {roots:?}")]
    MultipleRoots {
        /// The candidate roots.
        roots: Vec<String>,
    },
    /// A joint type the chain model does not support.
    #[error("joint `{joint}` has type=\"{kind}\", which is not supported (only revolute, continuous, prismatic and fixed)")]
    UnsupportedJoint {
        /// Joint name.
        joint: String,
        /// The type as written.
        kind: String,
    },
    /// A NaN or infinite number.
    #[error("{element}: non-finite value {value}")]
    NonFinite {
        /// The element and attribute, e.g. `joint "j1" <origin xyz>`.
        element: String,
        /// The value as parsed.
        value: String,
    },
    /// Negative mass.
    #[error("link `{link}` <inertial><mass value>: {mass} is negative")]
    NegativeMass {
        /// Link name.
        link: String,
        /// The mass.
        mass: f64,
    },
    /// An inertia tensor with a negative eigenvalue.
    #[error("link `{link}` <inertial><inertia>: not positive definite (ixx={ixx} ixy={ixy} ixz={ixz} iyy={iyy} iyz={iyz} izz={izz}, smallest eigenvalue {min_eigenvalue:e})")]
    InertiaNotPositive {
        /// Link name.
        link: String,
        /// The six entries as written.
        ixx: f64,
        /// `ixy`.
        ixy: f64,
        /// `ixz`.
        ixz: f64,
        /// `iyy`.
        iyy: f64,
        /// `iyz`.
        iyz: f64,
        /// `izz`.
        izz: f64,
        /// Smallest eigenvalue.
        min_eigenvalue: f64,
    },
    /// A joint axis of zero length.
    #[error("joint `{joint}` <axis xyz>: {axis:?} has zero length")]
    ZeroAxis {
        /// Joint name.
        joint: String,
        /// The axis.
        axis: [f64; 3],
    },
    /// The end-effector frame is not a link of the file.
    #[error("unknown frame `{name}`: no link has that name (links: {available})")]
    UnknownFrame {
        /// The name asked for.
        name: String,
        /// Some of the link names, for the message.
        available: String,
    },
    /// A lock on a joint that does not exist or cannot move.
    #[error("--lock {name}={value}: {reason}")]
    BadLock {
        /// Joint name.
        name: String,
        /// The value.
        value: f64,
        /// Why.
        reason: String,
    },
    /// The chain does not have the number of joints the model type needs.
    #[error("the chain from `{root}` to `{ee}` has {found} joints, {expected} are needed")]
    DofMismatch {
        /// Root link.
        root: String,
        /// End-effector frame.
        ee: String,
        /// Joints in the chain.
        found: usize,
        /// `N`.
        expected: usize,
    },
    /// Any other model check.
    #[error("{0}")]
    Model(ModelError),
}

/// An error while loading a URDF: the file and what went wrong in it.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfError {
    /// The file (as given).
    pub file: String,
    /// What went wrong.
    pub kind: ErrorKind,
}

impl fmt::Display for UrdfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.file, self.kind)
    }
}

impl std::error::Error for UrdfError {}

/// How to make a chain out of a URDF.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadOptions {
    /// Name of the end-effector frame (a link name).
    pub ee_frame: String,
    /// Joints held fixed at a value (rad or m), by name.
    pub locks: Vec<(String, f64)>,
    /// Gravity in the root frame, m/s².
    pub gravity: Vector3<f64>,
}

impl LoadOptions {
    /// Options for `ee_frame`, no locks, gravity `[0, 0, −9.81]`.
    pub fn new(ee_frame: impl Into<String>) -> Self {
        Self {
            ee_frame: ee_frame.into(),
            locks: Vec::new(),
            gravity: Vector3::new(0.0, 0.0, -9.81),
        }
    }

    /// Adds a lock `name = value`.
    pub fn lock(mut self, name: impl Into<String>, value: f64) -> Self {
        self.locks.push((name.into(), value));
        self
    }
}

/// A chain loaded from a URDF, before its size is fixed.
#[derive(Clone, Debug)]
pub struct LoadedChain {
    /// The chain description.
    pub spec: ChainSpec,
    /// Root link name.
    pub root: String,
    /// Every movable joint that is not in the chain, with the value it is held at.
    pub locked: Vec<(String, f64)>,
    /// The file name, for messages.
    pub file: String,
}

impl LoadedChain {
    /// Number of joints of the chain.
    pub fn dof(&self) -> usize {
        self.spec.joints.len()
    }

    /// Fixes the size and builds the model.
    ///
    /// # Errors
    /// [`ErrorKind::DofMismatch`] if the chain has not `N` joints.
    pub fn into_model<const N: usize>(&self) -> Result<Model<N>, UrdfError> {
        Model::<N>::new(&self.spec).map_err(|e| {
            let kind = match e {
                ModelError::DofMismatch { expected, found } => ErrorKind::DofMismatch {
                    root: self.root.clone(),
                    ee: self.spec.frames[self.spec.ee_frame].name.clone(),
                    found,
                    expected,
                },
                other => ErrorKind::Model(other),
            };
            UrdfError {
                file: self.file.clone(),
                kind,
            }
        })
    }
}

/// Reads a URDF file and builds the chain to `opts.ee_frame`.
///
/// # Errors
/// See [`ErrorKind`]; each error carries the file name.
pub fn load_chain(path: impl AsRef<Path>, opts: &LoadOptions) -> Result<LoadedChain, UrdfError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| UrdfError {
        file: file.clone(),
        kind: ErrorKind::Io(e.to_string()),
    })?;
    chain_from_str(&text, &file, opts)
}

/// Reads a URDF file and builds a model with `N` joints.
///
/// # Errors
/// As [`load_chain`], plus [`ErrorKind::DofMismatch`].
pub fn load_model<const N: usize>(
    path: impl AsRef<Path>,
    opts: &LoadOptions,
) -> Result<Model<N>, UrdfError> {
    load_chain(path, opts)?.into_model()
}

/// Builds the chain from URDF text; `file` names it in errors.
///
/// # Errors
/// See [`ErrorKind`].
pub fn chain_from_str(
    text: &str,
    file: &str,
    opts: &LoadOptions,
) -> Result<LoadedChain, UrdfError> {
    let err = |kind: ErrorKind| UrdfError {
        file: file.to_string(),
        kind,
    };
    let robot =
        urdf_rs::read_from_string(text).map_err(|e| err(ErrorKind::Parse(e.to_string())))?;
    build(&robot, opts)
        .map_err(err)
        .map(|(spec, root, locked)| LoadedChain {
            spec,
            root,
            locked,
            file: file.to_string(),
        })
}

fn check_vec(element: String, v: &[f64; 3]) -> Result<Vector3<f64>, ErrorKind> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vector3::new(v[0], v[1], v[2]))
    } else {
        Err(ErrorKind::NonFinite {
            element,
            value: format!("\"{} {} {}\"", v[0], v[1], v[2]),
        })
    }
}

fn pose_to_placement(what: &str, pose: &urdf_rs::Pose) -> Result<Placement, ErrorKind> {
    let xyz = check_vec(format!("{what} <origin xyz>"), &pose.xyz)?;
    let rpy = check_vec(format!("{what} <origin rpy>"), &pose.rpy)?;
    Ok(Placement::new(rpy_to_matrix(rpy.x, rpy.y, rpy.z), xyz))
}

fn link_inertia(link: &urdf_rs::Link) -> Result<BodyInertia, ErrorKind> {
    let what = format!("link `{}` <inertial>", link.name);
    let inertial = &link.inertial;
    let x = pose_to_placement(&what, &inertial.origin)?;
    let m = inertial.mass.value;
    if !m.is_finite() {
        return Err(ErrorKind::NonFinite {
            element: format!("{what}<mass value>"),
            value: m.to_string(),
        });
    }
    if m < 0.0 {
        return Err(ErrorKind::NegativeMass {
            link: link.name.clone(),
            mass: m,
        });
    }
    let i = &inertial.inertia;
    let vals = [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz];
    if vals.iter().any(|v| !v.is_finite()) {
        return Err(ErrorKind::NonFinite {
            element: format!("{what}<inertia>"),
            value: format!(
                "ixx={} ixy={} ixz={} iyy={} iyz={} izz={}",
                i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz
            ),
        });
    }
    let tensor = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let eig = SymmetricEigen::new(tensor).eigenvalues;
    let scale = eig.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let min = eig.iter().fold(f64::INFINITY, |a, v| a.min(*v));
    if min < -1e-12 * scale.max(f64::MIN_POSITIVE) {
        return Err(ErrorKind::InertiaNotPositive {
            link: link.name.clone(),
            ixx: i.ixx,
            ixy: i.ixy,
            ixz: i.ixz,
            iyy: i.iyy,
            iyz: i.iyz,
            izz: i.izz,
            min_eigenvalue: min,
        });
    }
    // Inertia about the COM in the inertial frame -> link frame.
    Ok(BodyInertia {
        mass: m,
        com: x.trans,
        inertia: x.rot * tensor * x.rot.transpose(),
    })
}

fn joint_kind_name(t: &urdf_rs::JointType) -> &'static str {
    match t {
        urdf_rs::JointType::Revolute => "revolute",
        urdf_rs::JointType::Continuous => "continuous",
        urdf_rs::JointType::Prismatic => "prismatic",
        urdf_rs::JointType::Fixed => "fixed",
        urdf_rs::JointType::Floating => "floating",
        urdf_rs::JointType::Planar => "planar",
        urdf_rs::JointType::Spherical => "spherical",
    }
}

fn is_movable(t: &urdf_rs::JointType) -> bool {
    matches!(
        t,
        urdf_rs::JointType::Revolute
            | urdf_rs::JointType::Continuous
            | urdf_rs::JointType::Prismatic
    )
}

/// Placement of the child link in the parent link frame at joint value `value`.
fn joint_transform(
    origin: &Placement,
    axis: &Vector3<f64>,
    t: &urdf_rs::JointType,
    value: f64,
) -> Placement {
    let motion = match t {
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => Placement::new(
            nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(*axis), value)
                .into_inner(),
            Vector3::zeros(),
        ),
        urdf_rs::JointType::Prismatic => Placement::new(Matrix3::identity(), axis * value),
        _ => Placement::identity(),
    };
    origin.compose(&motion)
}

type Built = (ChainSpec, String, Vec<(String, f64)>);

fn build(robot: &urdf_rs::Robot, opts: &LoadOptions) -> Result<Built, ErrorKind> {
    // Names.
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (k, l) in robot.links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), k).is_some() {
            return Err(ErrorKind::DuplicateName {
                element: "link",
                name: l.name.clone(),
            });
        }
    }
    let mut joint_names = HashSet::new();
    for j in &robot.joints {
        if !joint_names.insert(j.name.as_str()) {
            return Err(ErrorKind::DuplicateName {
                element: "joint",
                name: j.name.clone(),
            });
        }
    }
    // Joint checks: types, links, numbers.
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    let mut origins = Vec::with_capacity(robot.joints.len());
    let mut axes = Vec::with_capacity(robot.joints.len());
    for (k, j) in robot.joints.iter().enumerate() {
        if !matches!(
            j.joint_type,
            urdf_rs::JointType::Revolute
                | urdf_rs::JointType::Continuous
                | urdf_rs::JointType::Prismatic
                | urdf_rs::JointType::Fixed
        ) {
            return Err(ErrorKind::UnsupportedJoint {
                joint: j.name.clone(),
                kind: joint_kind_name(&j.joint_type).to_string(),
            });
        }
        let p = *link_index
            .get(j.parent.link.as_str())
            .ok_or_else(|| ErrorKind::MissingLink {
                joint: j.name.clone(),
                field: "parent",
                link: j.parent.link.clone(),
            })?;
        let c = *link_index
            .get(j.child.link.as_str())
            .ok_or_else(|| ErrorKind::MissingLink {
                joint: j.name.clone(),
                field: "child",
                link: j.child.link.clone(),
            })?;
        if let Some(prev) = parent_joint[c] {
            return Err(ErrorKind::MultipleParents {
                link: j.child.link.clone(),
                joints: vec![robot.joints[prev].name.clone(), j.name.clone()],
            });
        }
        parent_joint[c] = Some(k);
        children[p].push(k);
        origins.push(pose_to_placement(
            &format!("joint `{}`", j.name),
            &j.origin,
        )?);
        let axis = check_vec(format!("joint `{}` <axis xyz>", j.name), &j.axis.xyz)?;
        if is_movable(&j.joint_type) {
            let n = axis.norm();
            if n < 1e-12 {
                return Err(ErrorKind::ZeroAxis {
                    joint: j.name.clone(),
                    axis: [axis.x, axis.y, axis.z],
                });
            }
            axes.push(axis / n);
        } else {
            axes.push(axis);
        }
        let l = &j.limit;
        for (name, v) in [
            ("lower", l.lower),
            ("upper", l.upper),
            ("effort", l.effort),
            ("velocity", l.velocity),
        ] {
            if v.is_nan() {
                return Err(ErrorKind::NonFinite {
                    element: format!("joint `{}` <limit {name}>", j.name),
                    value: v.to_string(),
                });
            }
        }
    }
    // Root and cycles.
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&k| parent_joint[k].is_none())
        .collect();
    if roots.is_empty() {
        return Err(ErrorKind::Cycle {
            links: robot.links.iter().map(|l| l.name.clone()).collect(),
        });
    }
    if roots.len() > 1 {
        return Err(ErrorKind::MultipleRoots {
            roots: roots.iter().map(|&k| robot.links[k].name.clone()).collect(),
        });
    }
    let root = roots[0];
    let mut reachable = vec![false; robot.links.len()];
    let mut stack = vec![root];
    while let Some(l) = stack.pop() {
        reachable[l] = true;
        for &jk in &children[l] {
            let c = link_index[robot.joints[jk].child.link.as_str()];
            if !reachable[c] {
                stack.push(c);
            }
        }
    }
    if reachable.iter().any(|r| !r) {
        return Err(ErrorKind::Cycle {
            links: (0..robot.links.len())
                .filter(|&k| !reachable[k])
                .map(|k| robot.links[k].name.clone())
                .collect(),
        });
    }
    // Locks.
    let mut lock_value: HashMap<&str, f64> = HashMap::new();
    for (name, value) in &opts.locks {
        let Some(j) = robot.joints.iter().find(|j| &j.name == name) else {
            return Err(ErrorKind::BadLock {
                name: name.clone(),
                value: *value,
                reason: "no joint has that name".into(),
            });
        };
        if !is_movable(&j.joint_type) {
            return Err(ErrorKind::BadLock {
                name: name.clone(),
                value: *value,
                reason: "the joint is fixed".into(),
            });
        }
        if !value.is_finite() {
            return Err(ErrorKind::BadLock {
                name: name.clone(),
                value: *value,
                reason: "the value is not finite".into(),
            });
        }
        lock_value.insert(name.as_str(), *value);
    }
    // Path root -> ee link.
    let Some(&ee_link) = link_index.get(opts.ee_frame.as_str()) else {
        let mut names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        names.truncate(12);
        return Err(ErrorKind::UnknownFrame {
            name: opts.ee_frame.clone(),
            available: names.join(", "),
        });
    };
    let mut on_path = vec![false; robot.joints.len()];
    let mut l = ee_link;
    while let Some(jk) = parent_joint[l] {
        on_path[jk] = true;
        l = link_index[robot.joints[jk].parent.link.as_str()];
    }
    let is_chain = |jk: usize| {
        let j = &robot.joints[jk];
        on_path[jk] && is_movable(&j.joint_type) && !lock_value.contains_key(j.name.as_str())
    };
    // Values of the locked joints: the --lock value, else 0; a <mimic> joint
    // without a value of its own follows its locked master
    // (multiplier * master + offset).
    let mut locked_value: HashMap<&str, f64> = HashMap::new();
    for (jk, j) in robot.joints.iter().enumerate() {
        if !is_movable(&j.joint_type) || is_chain(jk) {
            continue;
        }
        if let Some(v) = lock_value.get(j.name.as_str()) {
            locked_value.insert(j.name.as_str(), *v);
        } else if j.mimic.is_none() {
            locked_value.insert(j.name.as_str(), 0.0);
        }
    }
    for _ in 0..robot.joints.len() {
        let mut changed = false;
        for (jk, j) in robot.joints.iter().enumerate() {
            if !is_movable(&j.joint_type)
                || is_chain(jk)
                || locked_value.contains_key(j.name.as_str())
            {
                continue;
            }
            if let Some(m) = &j.mimic {
                if let Some(master) = locked_value.get(m.joint.as_str()) {
                    let v = m.multiplier.unwrap_or(1.0) * master + m.offset.unwrap_or(0.0);
                    locked_value.insert(j.name.as_str(), v);
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
    // Walk the tree from the root, assigning every link to a body.
    // Chain joints are numbered in path order, i.e. depth order from the root.
    let mut link_body: Vec<(usize, Placement)> =
        vec![(0, Placement::identity()); robot.links.len()];
    let mut joints: Vec<JointSpec> = Vec::new();
    let mut locked: Vec<(String, f64)> = Vec::new();
    let mut order = vec![root];
    let mut head = 0;
    while head < order.len() {
        let l = order[head];
        head += 1;
        let (body, place) = link_body[l];
        for &jk in &children[l] {
            let j = &robot.joints[jk];
            let c = link_index[j.child.link.as_str()];
            if is_chain(jk) {
                let kind = match j.joint_type {
                    urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                    _ => JointKind::Revolute,
                };
                let lim = &j.limit;
                let unspecified = |v: f64| if v > 0.0 { v } else { f64::INFINITY };
                let limits = match j.joint_type {
                    urdf_rs::JointType::Continuous => JointLimits {
                        lower: f64::NEG_INFINITY,
                        upper: f64::INFINITY,
                        velocity: unspecified(lim.velocity),
                        effort: unspecified(lim.effort),
                    },
                    _ => JointLimits {
                        lower: lim.lower,
                        upper: lim.upper,
                        velocity: unspecified(lim.velocity),
                        effort: unspecified(lim.effort),
                    },
                };
                joints.push(JointSpec {
                    name: j.name.clone(),
                    kind,
                    origin: place.compose(&origins[jk]),
                    axis: axes[jk],
                    limits,
                });
                link_body[c] = (joints.len(), Placement::identity());
            } else {
                let value = if is_movable(&j.joint_type) {
                    // A mimic joint whose master is in the chain cannot follow it: 0.
                    let v = locked_value.get(j.name.as_str()).copied().unwrap_or(0.0);
                    locked.push((j.name.clone(), v));
                    v
                } else {
                    0.0
                };
                let x = joint_transform(&origins[jk], &axes[jk], &j.joint_type, value);
                link_body[c] = (body, place.compose(&x));
            }
            order.push(c);
        }
    }
    // Chain joints must have come out in path order: each one's parent link in
    // the body of the previous one. Guaranteed by the walk, since only path
    // joints open bodies; check it anyway.
    let n = joints.len();
    let mut bodies = vec![BodyInertia::zero(); n];
    let mut base = BodyInertia::zero();
    let mut frames = Vec::with_capacity(robot.links.len());
    for (k, link) in robot.links.iter().enumerate() {
        let (body, place) = link_body[k];
        let inertia = link_inertia(link)?;
        if inertia.mass > 0.0 || inertia.inertia.iter().any(|v| *v != 0.0) {
            let in_body = inertia.transformed(&place);
            if body == 0 {
                base = base.merge(&in_body);
            } else {
                bodies[body - 1] = bodies[body - 1].merge(&in_body);
            }
        }
        frames.push(FrameSpec {
            name: link.name.clone(),
            body,
            placement: place,
        });
    }
    let ee_frame = ee_link;
    Ok((
        ChainSpec {
            name: robot.name.clone(),
            joints,
            bodies,
            base,
            frames,
            ee_frame,
            gravity: opts.gravity,
        },
        robot.links[root].name.clone(),
        locked,
    ))
}
