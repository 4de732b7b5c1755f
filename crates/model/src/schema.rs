//! The RON schema of a model file: what a user writes, before validation.
//!
//! Every struct and enum denies unknown fields, so a typo in an optional field is an error
//! rather than a silently ignored line. Writing a [`ModelFile`] back with [`ModelFile::to_ron`]
//! gives a file that loads to the same model (the round trip).

use crate::dofs::{Dof, JointDofs};
use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// A scalar as written in a model file: a number or an expression string.
#[derive(Debug, Clone, PartialEq)]
pub enum ExprSrc {
    /// A plain number.
    Number(f64),
    /// An expression over parameters and state variables, such as `"L/2 + r*sin(delta_front)"`.
    Text(String),
}

impl ExprSrc {
    /// The expression text (numbers in their shortest form).
    pub fn text(&self) -> String {
        match self {
            ExprSrc::Number(v) => crate::expr::format_number(*v),
            ExprSrc::Text(s) => s.clone(),
        }
    }
}

impl From<f64> for ExprSrc {
    fn from(v: f64) -> Self {
        ExprSrc::Number(v)
    }
}

impl From<&str> for ExprSrc {
    fn from(s: &str) -> Self {
        ExprSrc::Text(s.to_string())
    }
}

impl Serialize for ExprSrc {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            ExprSrc::Number(v) => s.serialize_f64(*v),
            ExprSrc::Text(t) => s.serialize_str(t),
        }
    }
}

impl<'de> Deserialize<'de> for ExprSrc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = ExprSrc;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an expression string")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<ExprSrc, E> {
                Ok(ExprSrc::Number(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<ExprSrc, E> {
                Ok(ExprSrc::Number(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<ExprSrc, E> {
                Ok(ExprSrc::Number(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<ExprSrc, E> {
                Ok(ExprSrc::Text(v.to_string()))
            }
            fn visit_string<E: de::Error>(self, v: String) -> Result<ExprSrc, E> {
                Ok(ExprSrc::Text(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// A map from names to values that keeps the file's order and rejects duplicate names.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedMap<V>(pub Vec<(String, V)>);

impl<V> Default for NamedMap<V> {
    fn default() -> Self {
        NamedMap(Vec::new())
    }
}

impl<V> NamedMap<V> {
    /// The value stored under `name`.
    pub fn get(&self, name: &str) -> Option<&V> {
        self.0.iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }

    /// Iterates in file order.
    pub fn iter(&self) -> impl Iterator<Item = (&String, &V)> {
        self.0.iter().map(|(n, v)| (n, v))
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Inserts or replaces.
    pub fn insert(&mut self, name: &str, value: V) {
        match self.0.iter_mut().find(|(n, _)| n == name) {
            Some(slot) => slot.1 = value,
            None => self.0.push((name.to_string(), value)),
        }
    }
}

impl<V: Serialize> Serialize for NamedMap<V> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de, V: Deserialize<'de>> Deserialize<'de> for NamedMap<V> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct MapVisitor<V>(std::marker::PhantomData<V>);
        impl<'de, V: Deserialize<'de>> Visitor<'de> for MapVisitor<V> {
            type Value = NamedMap<V>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a map from names to values")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut out: Vec<(String, V)> = Vec::new();
                while let Some((k, v)) = map.next_entry::<String, V>()? {
                    if out.iter().any(|(n, _)| *n == k) {
                        return Err(de::Error::custom(format!(
                            "duplicate name `{k}`: every name in this map must be unique"
                        )));
                    }
                    out.push((k, v));
                }
                Ok(NamedMap(out))
            }
        }
        d.deserialize_map(MapVisitor(std::marker::PhantomData))
    }
}

/// Spatial (6 equations a part) or planar (3 equations a part: the x-z plane, rotations about y).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Space {
    /// Three dimensions.
    #[default]
    Spatial,
    /// The x-z plane.
    Planar,
}

impl Space {
    /// The indices of a part's equations among the six wrench components
    /// (`Fx Fy Fz Mx My Mz`): all six in space, `Fx Fz My` in the x-z plane.
    pub fn active_rows(self) -> &'static [usize] {
        match self {
            Space::Spatial => &[0, 1, 2, 3, 4, 5],
            Space::Planar => &[0, 2, 4],
        }
    }
}

/// One axis of a joint frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Axis {
    /// The frame's x axis.
    X,
    /// The frame's y axis.
    Y,
    /// The frame's z axis.
    Z,
}

impl Axis {
    /// The rotation about this axis.
    pub fn rotation(self) -> Dof {
        [Dof::Rx, Dof::Ry, Dof::Rz][self as usize]
    }
    /// The translation along this axis.
    pub fn translation(self) -> Dof {
        [Dof::Tx, Dof::Ty, Dof::Tz][self as usize]
    }
}

/// A state variable: its default value, unit and meaning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateVarSpec {
    /// Value when a state does not set it.
    #[serde(default)]
    pub default: f64,
    /// Unit, for reports (`rad` unless said otherwise).
    #[serde(default = "default_unit")]
    pub unit: String,
    /// What the variable means.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub doc: String,
}

fn default_unit() -> String {
    "rad".to_string()
}

/// A rotation of the root part about a fixed axis by an angle (for pitch and roll).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotationSpec {
    /// The axis, in the root part's nominal frame.
    pub axis: Vec<ExprSrc>,
    /// The angle (right-handed about `axis`), usually a state variable.
    pub angle: ExprSrc,
}

/// A rigid part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartSpec {
    /// Unique name (`ground` is reserved for the fixed part).
    pub name: String,
    /// Mass in kg (0 for a massless link).
    #[serde(default = "zero_expr")]
    pub mass: ExprSrc,
    /// Centre of mass in the nominal frame; also the point about which the part's moment
    /// equations are written. Defaults to the origin of the part's first joint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub com: Option<Vec<ExprSrc>>,
    /// What the part is.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub doc: String,
}

fn zero_expr() -> ExprSrc {
    ExprSrc::Number(0.0)
}

/// The freedoms of a joint, in its frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum DofSpec {
    /// One rotation about an axis (a pin).
    Revolute(Axis),
    /// One translation along an axis.
    Prismatic(Axis),
    /// Rotation about and translation along one axis.
    Cylindrical(Axis),
    /// Rotations about two axes.
    Universal(Axis, Axis),
    /// The three rotations (a ball joint).
    Spherical,
    /// The three rotations and one translation (a ball in a slot).
    SphericalSlider(Axis),
    /// No freedom.
    Fixed,
    /// An explicit set, such as `Dofs([Ry, Tx])`.
    Dofs(Vec<Dof>),
}

impl DofSpec {
    /// The free axes of this joint kind (`Revolute(Y)` frees `Ry`, `Spherical` the three
    /// rotations, ...).
    ///
    /// ```
    /// use quasistatic_model::schema::{Axis, DofSpec};
    /// use quasistatic_model::{Dof, JointDofs};
    /// assert_eq!(DofSpec::Revolute(Axis::Y).dofs(), JointDofs::from_dofs(&[Dof::Ry]));
    /// assert_eq!(DofSpec::Universal(Axis::Y, Axis::Z).dofs(), JointDofs::from_dofs(&[Dof::Ry, Dof::Rz]));
    /// assert_eq!(DofSpec::SphericalSlider(Axis::Z).dofs().count(), 4);
    /// ```
    pub fn dofs(&self) -> JointDofs {
        match self {
            DofSpec::Revolute(a) => JointDofs::from_dofs(&[a.rotation()]),
            DofSpec::Prismatic(a) => JointDofs::from_dofs(&[a.translation()]),
            DofSpec::Cylindrical(a) => JointDofs::from_dofs(&[a.rotation(), a.translation()]),
            DofSpec::Universal(a, b) => JointDofs::from_dofs(&[a.rotation(), b.rotation()]),
            DofSpec::Spherical => JointDofs::SPHERICAL,
            DofSpec::SphericalSlider(a) => JointDofs::SPHERICAL.with(a.translation()),
            DofSpec::Fixed => JointDofs::FIXED,
            DofSpec::Dofs(d) => JointDofs::from_dofs(d),
        }
    }
}

/// Orientation of a joint frame: its x and y axes in the nominal frame (z = x × y).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameSpec {
    /// The frame's x axis.
    pub x: Vec<ExprSrc>,
    /// The frame's y axis (made orthogonal to x).
    pub y: Vec<ExprSrc>,
}

/// A motor on a free axis: its torque (force, on a translation) is an unknown.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorSpec {
    /// The driven axis; defaults to the joint's only free rotation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<Dof>,
    /// Largest torque magnitude the motor gives (N·m).
    pub limit: ExprSrc,
}

/// A spring on a free axis: a known torque.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum SpringSpec {
    /// A torque given directly, positive about the axis, acting on the joint's second part.
    Torque {
        /// The axis; defaults to the joint's only free rotation.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        axis: Option<Dof>,
        /// The torque expression.
        torque: ExprSrc,
    },
    /// A torsion spring: torque `-(preload + stiffness * (angle - rest))` on the second part,
    /// where `angle` is the joint's `angle` (0 when it has none).
    Torsion {
        /// The axis; defaults to the joint's only free rotation.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        axis: Option<Dof>,
        /// N·m/rad.
        stiffness: ExprSrc,
        /// Angle at which the spring gives only its preload.
        #[serde(default = "zero_expr")]
        rest: ExprSrc,
        /// Torque at the rest angle.
        #[serde(default = "zero_expr")]
        preload: ExprSrc,
    },
}

/// A joint between two parts (either may be `ground`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// Unique name.
    pub name: String,
    /// The two parts; reactions, motor and spring torques act positively on the second.
    pub parts: (String, String),
    /// The joint origin in the nominal frame (planar: `[x, z]`).
    pub origin: Vec<ExprSrc>,
    /// Orientation of the joint frame; defaults to the nominal frame's axes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<FrameSpec>,
    /// The free axes in the joint frame; the other axes carry reactions.
    pub dofs: DofSpec,
    /// A motor on a free axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor: Option<MotorSpec>,
    /// A spring on a free axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spring: Option<SpringSpec>,
    /// The joint coordinate (usually a state variable): moves the parts beyond this joint,
    /// about (along) its only free rotation (translation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle: Option<ExprSrc>,
    /// The axis of `angle`, needed when the joint frees several rotations (a spherical or
    /// universal joint on a loop): `Ry`, ...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle_axis: Option<Dof>,
    /// Several coordinates instead of `angle`, one per free axis, applied in order (the two
    /// angles of a universal joint): `angles: [(axis: Ry, angle: "a"), (axis: Rz, angle: "b")]`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub angles: Vec<AngleSpec>,
    /// The range of `angle` (rad, or m along a translation), numbers or parameters:
    /// `range: (-0.6, 0.4)`. A placement that needs the angle outside it is refused (the
    /// suspension's end stops).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<(ExprSrc, ExprSrc)>,
    /// What the joint is.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub doc: String,
}

impl JointSpec {
    /// A joint `name` between `parts` at `origin` with freedoms `dofs`, and nothing else (no
    /// frame, motor, spring, angle, range or doc): the start of a joint written in code.
    pub fn new(
        name: impl Into<String>,
        parts: (String, String),
        origin: Vec<ExprSrc>,
        dofs: DofSpec,
    ) -> JointSpec {
        JointSpec {
            name: name.into(),
            parts,
            origin,
            frame: None,
            dofs,
            motor: None,
            spring: None,
            angle: None,
            angle_axis: None,
            angles: Vec::new(),
            range: None,
            doc: String::new(),
        }
    }
}

/// One of several coordinates of a joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AngleSpec {
    /// The free axis it turns about (or moves along).
    pub axis: Dof,
    /// Its value (usually a state variable).
    pub angle: ExprSrc,
}

/// Hertz-Foeppl rolling resistance data of a wheel (section II of the paper).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RollingSpec {
    /// Length `l` of the rectangular contact patch (the wheel width), m.
    pub contact_length: ExprSrc,
    /// Elasticity modulus of the wheel `E1`, Pa.
    pub wheel_modulus: ExprSrc,
    /// Elasticity modulus of the ground `E2`, Pa.
    pub ground_modulus: ExprSrc,
}

/// A wheel-ground contact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// Unique name (shares the namespace of joints).
    pub name: String,
    /// The wheel part.
    pub wheel: String,
    /// Wheel radius, m.
    pub radius: ExprSrc,
    /// Contact angle from the downward vertical, in the plane of the wheel, positive when the
    /// contact point is ahead of the wheel centre (usually a state variable).
    pub angle: ExprSrc,
    /// True when the contact carries a lateral force (3 free rotations); false adds the free
    /// lateral translation (4 freedoms). Ignored by planar models (1 freedom).
    #[serde(default)]
    pub lateral: bool,
    /// Wheel centre in the nominal frame; defaults to the wheel's centre of mass.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<Vec<ExprSrc>>,
    /// Wheel axis in the nominal frame; defaults to `[0, 1, 0]` (pointing left).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<Vec<ExprSrc>>,
    /// Rolling resistance; none when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling: Option<RollingSpec>,
    /// What the contact is.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub doc: String,
}

/// A model file, as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Model")]
pub struct ModelFile {
    /// The robot's name.
    pub name: String,
    /// What the model is.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Spatial or planar.
    #[serde(default)]
    pub space: Space,
    /// Gravity acceleration vector in the world frame (planar: `[x, z]`); default `[0, 0, -9.81]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<Vec<ExprSrc>>,
    /// Named numbers or expressions over earlier parameters.
    #[serde(default)]
    pub parameters: NamedMap<ExprSrc>,
    /// State variables with their defaults and units.
    #[serde(default)]
    pub state: NamedMap<StateVarSpec>,
    /// Named states (scenarios): values for some state variables.
    #[serde(default)]
    pub states: NamedMap<NamedMap<f64>>,
    /// The part the kinematics starts from (the body); defaults to the first part.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub root: Option<String>,
    /// Rotations of the root part relative to the world, outermost first (pitch, roll).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub attitude: Vec<RotationSpec>,
    /// The moving parts.
    pub parts: Vec<PartSpec>,
    /// The joints between parts.
    #[serde(default)]
    pub joints: Vec<JointSpec>,
    /// The wheel-ground contacts.
    #[serde(default)]
    pub contacts: Vec<ContactSpec>,
    /// Which joint angles of each group of kinematic loops are independent; the others follow
    /// from the loop closure. A group that no entry names gets its independent angles chosen
    /// by the framework (the mobility report says which).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub loops: Vec<LoopSpec>,
}

/// The independent angles of one group of kinematic loops (loops that share joint angles move
/// together and are closed together).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopSpec {
    /// A name for reports and errors (`front fork`).
    pub name: String,
    /// The state variables, all angles of joints of one loop group, that are given; the other
    /// angles of the group are solved for.
    pub independent: Vec<String>,
    /// Meaning.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub doc: String,
}

impl ModelFile {
    /// Writes the model back as RON, in the form [`crate::load_str`] reads and a person would
    /// write: `Model(` at the top, one line per part, joint, contact and state variable, short
    /// arrays such as coordinates on one line, no struct names and no `Some(..)`.
    pub fn to_ron(&self) -> Result<String, ron::Error> {
        let pretty = ron::ser::PrettyConfig::new()
            .struct_names(false)
            .depth_limit(2)
            .extensions(ron::extensions::Extensions::IMPLICIT_SOME);
        let text = ron::ser::to_string_pretty(self, pretty)?;
        // The loader enables implicit `Some` itself, so the extension header is not needed;
        // the top-level struct gets its name back.
        let body = text
            .strip_prefix("#![enable(implicit_some)]")
            .unwrap_or(&text)
            .trim_start();
        Ok(format!("Model{body}\n"))
    }
}
