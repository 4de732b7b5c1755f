//! The intermediate mechanism every format is read into: links with their mass, centre of
//! mass, inertia and pose at the description's zero configuration, joints with their freedoms
//! (axes in the world frame), limits and effort, couplings, and what the file actuates. All
//! positions and axes are in the description's world frame at its zero configuration.

use crate::error::Place;
use nalgebra::{Isometry3, Point3, Vector3};
use serde::Serialize;

/// The formats read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// ROS URDF.
    Urdf,
    /// ROS xacro (expanded to URDF).
    Xacro,
    /// Gazebo SDFormat.
    Sdf,
    /// MuJoCo MJCF.
    Mjcf,
}

impl Format {
    /// The format's name as the command line spells it.
    pub fn name(self) -> &'static str {
        match self {
            Format::Urdf => "urdf",
            Format::Xacro => "xacro",
            Format::Sdf => "sdf",
            Format::Mjcf => "mjcf",
        }
    }

    /// The format a file name and its root element suggest.
    pub fn guess(path: &str, text: &str) -> Option<Format> {
        let lower = path.to_ascii_lowercase();
        if lower.ends_with(".xacro") || text.contains("xmlns:xacro") {
            Some(Format::Xacro)
        } else if text.contains("<mujoco") {
            Some(Format::Mjcf)
        } else if text.contains("<sdf") {
            Some(Format::Sdf)
        } else if text.contains("<robot") {
            Some(Format::Urdf)
        } else {
            None
        }
    }
}

/// A collision (or, failing that, visual) shape that can make a link a wheel.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A cylinder: radius, and its axis in the world frame.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Axis direction (unit, world frame).
        axis: Vector3<f64>,
        /// Centre, world frame.
        center: Point3<f64>,
    },
    /// A sphere.
    Sphere {
        /// Radius, m.
        radius: f64,
        /// Centre, world frame.
        center: Point3<f64>,
    },
}

/// A rigid link of the description.
#[derive(Debug, Clone)]
pub struct Link {
    /// Its name.
    pub name: String,
    /// Mass in kg, when the file gives one.
    pub mass: Option<f64>,
    /// Centre of mass (world frame).
    pub com: Point3<f64>,
    /// Principal moments' worth of inertia, `[ixx, iyy, izz]` in the inertial frame, when given.
    pub inertia: Option<[f64; 3]>,
    /// The link frame in the world at the zero configuration.
    pub pose: Isometry3<f64>,
    /// Shapes that can make the link a wheel.
    pub shapes: Vec<Shape>,
    /// A body the file marks as massless (MuJoCo `gravcomp="1"` stand-ins).
    pub massless: bool,
    /// A wheel whose tread slides freely along its axle (an MJCF slide joint between the wheel
    /// and its contact geometry): its contact carries no lateral force.
    pub lateral_free: bool,
    /// Where it is defined.
    pub place: Place,
}

/// The freedoms of a joint.
#[derive(Debug, Clone, PartialEq)]
pub enum Freedom {
    /// No freedom.
    Fixed,
    /// Rotations about these axes (world frame, unit), one to three hinges.
    Hinges(Vec<Vector3<f64>>),
    /// A translation along an axis.
    Slide(Vector3<f64>),
    /// A rotation and a translation along one axis.
    Cylindrical(Vector3<f64>),
    /// A ball (three rotations), with an optional slide.
    Ball(Option<Vector3<f64>>),
    /// Motion in a plane with this normal (two translations and the rotation about it).
    Planar(Vector3<f64>),
    /// Six freedoms: a free-floating link.
    Free,
}

/// What the file says drives a joint.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Drive {
    /// A velocity or effort interface, a motor actuator, a drive plugin.
    Velocity,
    /// A position interface or position servo (holds the joint).
    Position,
    /// Actuated, interface unknown.
    Actuated,
}

/// A joint between two links.
#[derive(Debug, Clone)]
pub struct Joint {
    /// Its name.
    pub name: String,
    /// The type as the file writes it (`continuous`, `hinge`, `revolute2`, ...).
    pub file_type: String,
    /// The parent link.
    pub parent: String,
    /// The child link.
    pub child: String,
    /// The joint origin (world frame).
    pub origin: Point3<f64>,
    /// Its freedoms.
    pub freedom: Freedom,
    /// The axis the file gives (world frame): the hinge a fixed joint turns about when
    /// `--passive` frees it.
    pub axis: Option<Vector3<f64>>,
    /// Lower and upper limits, when given and finite.
    pub limits: Option<(f64, f64)>,
    /// Effort limit, when given.
    pub effort: Option<f64>,
    /// A spring: stiffness and the angle of zero torque.
    pub spring: Option<(f64, f64)>,
    /// True for a joint that closes a loop in the file (an SDF joint between two links that
    /// already have a path, an MJCF equality).
    pub closes_loop: bool,
    /// What the file says drives it.
    pub drive: Option<Drive>,
    /// Where it is defined.
    pub place: Place,
}

/// A coupling of two joints (`q_follower = multiplier * q_leader + offset`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Coupling {
    /// The joint that follows.
    pub follower: String,
    /// The joint it follows.
    pub leader: String,
    /// The factor.
    pub multiplier: f64,
    /// Where it is written (a `<mimic>`, an MJCF `equality joint`, a plugin).
    pub source: String,
    /// Where.
    pub place: Place,
}

/// An element the importer does not use, kept so that nothing is dropped silently.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Unsupported {
    /// The element (`<sensor>`, `<tendon>`, ...).
    pub element: String,
    /// Why it is not imported.
    pub note: String,
    /// Where.
    pub place: Place,
}

/// A whole description.
#[derive(Debug, Clone)]
pub struct Mechanism {
    /// The robot's name.
    pub name: String,
    /// The format it was read from.
    pub format: Format,
    /// Links, in file order.
    pub links: Vec<Link>,
    /// Joints, in file order.
    pub joints: Vec<Joint>,
    /// Couplings between joints.
    pub couplings: Vec<Coupling>,
    /// Elements not imported.
    pub unsupported: Vec<Unsupported>,
    /// The gravity vector the file gives, if any.
    pub gravity: Option<Vector3<f64>>,
    /// The packages whose includes the xacro expansion left out (not found).
    pub missing_packages: Vec<String>,
}

impl Mechanism {
    /// An empty mechanism.
    pub fn new(name: &str, format: Format) -> Self {
        Mechanism {
            name: name.to_string(),
            format,
            links: Vec::new(),
            joints: Vec::new(),
            couplings: Vec::new(),
            unsupported: Vec::new(),
            gravity: None,
            missing_packages: Vec::new(),
        }
    }

    /// The link named `name`.
    pub fn link(&self, name: &str) -> Option<&Link> {
        self.links.iter().find(|l| l.name == name)
    }

    /// The joint named `name`.
    pub fn joint_mut(&mut self, name: &str) -> Option<&mut Joint> {
        self.joints.iter_mut().find(|j| j.name == name)
    }

    /// Records an element that is not imported.
    pub fn skip(&mut self, element: &crate::elem::Elem, note: impl Into<String>) {
        self.unsupported.push(Unsupported {
            element: format!("<{}>", element.name),
            note: note.into(),
            place: element.pos.place(),
        });
    }
}

/// A unit vector, or `None` for a zero one.
pub fn unit(v: Vector3<f64>) -> Option<Vector3<f64>> {
    let n = v.norm();
    (n > 1e-12 && n.is_finite()).then(|| v / n)
}

/// A name the model language accepts: letters, digits and `_`, not starting with a digit.
pub fn ident(s: &str) -> String {
    let mut out: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    while out.contains("__") {
        out = out.replace("__", "_");
    }
    let out = out.trim_matches('_').to_string();
    match out.chars().next() {
        None => "unnamed".into(),
        Some(c) if c.is_ascii_digit() => format!("n_{out}"),
        _ if matches!(out.as_str(), "ground" | "world" | "pi" | "g") => format!("{out}_link"),
        _ => out,
    }
}
