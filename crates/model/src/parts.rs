//! What a model is made of, behind typed ids: its parts, joints and contacts, the spanning
//! tree of the part graph, and its states. The validated [`Model`](crate::Model) holds them;
//! the kinematics and the loop closure are built from them.

use crate::dofs::{Dof, JointDofs};
use crate::error::ModelError;
use crate::expr::{ExprId, did_you_mean};

/// A point or direction: three expressions (x, y, z) in the root part's nominal frame.
pub type Vec3 = [ExprId; 3];

/// Typed index of a moving part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PartId(pub usize);

/// Typed index of a joint (contacts are joints too).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct JointId(pub usize);

/// One side of a joint: the fixed ground or a moving part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Body {
    /// The implicit fixed part.
    Ground,
    /// A moving part.
    Part(PartId),
}

impl Body {
    /// The part, unless this is the ground.
    pub fn part(self) -> Option<PartId> {
        match self {
            Body::Ground => None,
            Body::Part(p) => Some(p),
        }
    }
}

/// A named parameter with its definition and value.
#[derive(Debug, Clone)]
pub struct Parameter {
    /// Name.
    pub name: String,
    /// Its symbol in the pool.
    pub symbol: ExprId,
    /// Its definition (over earlier parameters).
    pub definition: ExprId,
    /// Its value.
    pub value: f64,
}

/// A state variable.
#[derive(Debug, Clone)]
pub struct StateVariable {
    /// Name.
    pub name: String,
    /// Its symbol in the pool.
    pub symbol: ExprId,
    /// Default value.
    pub default: f64,
    /// Unit.
    pub unit: String,
    /// Meaning.
    pub doc: String,
}

/// A named state of the model file.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// (state variable index, value) pairs.
    pub values: Vec<(usize, f64)>,
}

/// A moving rigid part.
#[derive(Debug, Clone)]
pub struct Part {
    /// Name.
    pub name: String,
    /// Mass, kg.
    pub mass: ExprId,
    /// Centre of mass (also the reference point of the part's moment equations), nominal frame.
    pub com: Vec3,
    /// Meaning.
    pub doc: String,
}

/// A motor on a free joint axis.
#[derive(Debug, Clone)]
pub struct Motor {
    /// The driven axis.
    pub axis: Dof,
    /// Largest torque magnitude.
    pub limit: ExprId,
}

/// A spring on a free joint axis (a known torque).
#[derive(Debug, Clone)]
pub struct Spring {
    /// The axis.
    pub axis: Dof,
    /// Torque on the joint's second part, positive about the axis.
    pub torque: ExprId,
}

/// The coordinate of a joint: moves the parts beyond it.
#[derive(Debug, Clone)]
pub struct Coordinate {
    /// The free axis it moves along or about (the held axis of a fixed joint, see `held`).
    pub axis: Dof,
    /// Its value (usually a state variable).
    pub value: ExprId,
    /// True for the angle of a fixed joint (`dofs: Fixed` with an `angle` and an
    /// `angle_axis`): the joint is held at that angle, as a servo holds it. The angle is
    /// set by the state; it is no freedom of the mechanism, no unknown of the placement and
    /// no angle the loop closure solves for.
    pub held: bool,
}

/// Hertz-Foeppl rolling resistance data of a contact.
#[derive(Debug, Clone)]
pub struct Rolling {
    /// Contact patch length `l`, m.
    pub contact_length: ExprId,
    /// Wheel modulus `E1`, Pa.
    pub wheel_modulus: ExprId,
    /// Ground modulus `E2`, Pa.
    pub ground_modulus: ExprId,
}

/// A wheel-ground contact: its joint connects the ground to the wheel.
#[derive(Debug, Clone)]
pub struct Contact {
    /// The wheel part.
    pub wheel: PartId,
    /// Wheel radius.
    pub radius: ExprId,
    /// Contact angle from the downward vertical, in the wheel plane.
    pub angle: ExprId,
    /// True when the contact carries a lateral force.
    pub lateral: bool,
    /// Wheel centre, nominal frame.
    pub center: Vec3,
    /// Wheel axis, nominal frame.
    pub axis: Vec3,
    /// Rolling resistance, if the file gives the material data.
    pub rolling: Option<Rolling>,
}

/// A joint between two bodies. Reactions, motor and spring torques act positively on `child`
/// and negatively on `parent`.
#[derive(Debug, Clone)]
pub struct Joint {
    /// Name.
    pub name: String,
    /// First body.
    pub parent: Body,
    /// Second body.
    pub child: Body,
    /// Origin, nominal frame (for contacts: unused, the kinematics computes the contact point).
    pub origin: Vec3,
    /// Frame axes (x, y, z columns), nominal frame.
    pub frame: [Vec3; 3],
    /// Free axes in the joint frame.
    pub dofs: JointDofs,
    /// Motor.
    pub motor: Option<Motor>,
    /// Spring.
    pub spring: Option<Spring>,
    /// Coordinates, applied in order from the first part to the second (usually none or one).
    pub coordinates: Vec<Coordinate>,
    /// The range of its one coordinate (`range:` in the file), where the model gives one.
    pub range: Option<(f64, f64)>,
    /// Contact data, for wheel-ground contacts.
    pub contact: Option<Contact>,
    /// Meaning.
    pub doc: String,
}

impl Joint {
    /// The part that carries the joint's geometry: the first moving side.
    pub fn carrier(&self) -> Option<PartId> {
        self.parent.part().or(self.child.part())
    }

    /// True when one side is the ground.
    pub fn is_ground(&self) -> bool {
        self.parent == Body::Ground || self.child == Body::Ground
    }
}

/// Spanning tree of the part graph over internal joints, rooted at the root part.
#[derive(Debug, Clone)]
pub struct SpanningTree {
    /// Parts in breadth-first order from the root.
    pub order: Vec<PartId>,
    /// For each part, the tree joint to its parent (none for the root).
    pub parent_joint: Vec<Option<JointId>>,
    /// For each part, its parent part.
    pub parent: Vec<Option<PartId>>,
    /// Internal joints that close kinematic loops.
    pub chords: Vec<JointId>,
}

/// Values of the state variables, in declaration order, with their names.
///
/// Make states with [`Model::state`](crate::Model::state) or [`Model::default_state`](crate::Model::default_state); then set variables by name:
///
/// ```
/// use quasistatic_model::examples::TWO_WHEELS;
/// let model = quasistatic_model::load_str(TWO_WHEELS, "two_wheels.ron")?;
/// let mut state = model.state(Some("slope"))?;
/// state.set("pitch", 0.2)?;
/// assert_eq!(state.get("pitch"), Some(0.2));
/// assert!(state.set("pich", 0.2).is_err()); // did you mean `pitch`?
/// # Ok::<(), quasistatic_model::ModelError>(())
/// ```
#[derive(Debug, Clone)]
pub struct State {
    /// One value per state variable.
    pub values: Vec<f64>,
    /// The variables' names (shared with the model).
    pub(crate) names: std::sync::Arc<[String]>,
    /// The model (fingerprint) whose closure closed these values (the hash of their loop
    /// angles), so that the reduction does not check the closure again; a change of a loop
    /// angle makes it stale.
    pub(crate) closed: Option<(u64, u64)>,
}

/// States are equal when their values and names are, however they were closed.
impl PartialEq for State {
    fn eq(&self, other: &State) -> bool {
        self.values == other.values && self.names == other.names
    }
}

/// A hash of the bits of `values` (FNV-1a over each value's bits, with `-0.0` as `0.0`).
pub(crate) fn values_hash(values: impl Iterator<Item = f64>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for v in values {
        let bits = if v == 0.0 { 0 } else { v.to_bits() };
        h = (h ^ bits).wrapping_mul(0x0100_0000_01b3);
    }
    h
}

impl State {
    /// A state from bare values, without names (for code that manages its own layout):
    /// [`State::set`] cannot find a variable in it, [`Model::set`](crate::Model::set) can.
    pub fn from_values(values: Vec<f64>) -> State {
        State {
            values,
            names: std::sync::Arc::from(Vec::new()),
            closed: None,
        }
    }

    /// The variables' names, in declaration order (empty for [`State::from_values`]).
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The value of variable `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        let k = self.names.iter().position(|n| n == name)?;
        self.values.get(k).copied()
    }

    /// Sets variable `name`, checking that it exists and that the value is finite.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        let slot = self
            .names
            .iter()
            .position(|n| n == name)
            .filter(|&k| k < self.values.len());
        let Some(k) = slot else {
            let help = match did_you_mean(name, self.names.iter().map(String::as_str)) {
                Some(s) => format!("did you mean `{s}`?"),
                None if self.names.is_empty() => {
                    "this state has no variable names: make it with Model::state".to_string()
                }
                None => format!("the state variables are: {}", self.names.join(", ")),
            };
            return Err(ModelError::state(
                format!("unknown state variable `{name}`"),
                help,
            ));
        };
        if !value.is_finite() {
            return Err(ModelError::state(
                format!("state variable `{name}` is set to {value}"),
                "give a finite number",
            ));
        }
        self.values[k] = value;
        Ok(())
    }
}

/// Largest magnitude of a coordinate (m), so that lever arms, moments and their squares stay far
/// inside floating-point range.
pub const MAX_COORDINATE: f64 = 1e6;

/// Largest magnitude of a mass (kg) or of a motor limit (N m), for the same reason.
pub const MAX_MAGNITUDE: f64 = 1e9;

/// Smallest length of a direction (a joint frame axis, an attitude or wheel axis) before it is
/// normalised.
pub const MIN_DIRECTION: f64 = 1e-9;

/// Largest cosine of the angle between a joint frame's x and y axes: they must be perpendicular.
pub const MAX_FRAME_COSINE: f64 = 1e-6;
