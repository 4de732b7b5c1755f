//! The validated model: parts, joints and contacts behind typed ids, expressions parsed into one
//! pool, the spanning tree of the part graph, and states.

use crate::dofs::{Dof, JointDofs};
use crate::error::{ModelError, SourceFile};
use crate::expr::{ExprId, ExprPool, SymbolKind, did_you_mean};
use crate::kinematics::Kinematics;
use crate::schema::{ModelFile, Space};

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
    /// The free axis it moves along or about.
    pub axis: Dof,
    /// Its value (usually a state variable).
    pub value: ExprId,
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

/// A validated model: read-only, so that what was validated (and fingerprinted) is what
/// every stage uses. Change a model through its schema ([`Model::spec`]) and validate again.
///
/// ```compile_fail
/// // A validated model cannot lose a part behind its plan's back (this once panicked in the
/// // statics, and a changed motor passed the plan's fingerprint check).
/// let mut model = quasistatic_model::load_str(quasistatic_model::examples::TWO_WHEELS, "m.ron")?;
/// model.parts.pop();
/// # Ok::<(), quasistatic_model::ModelError>(())
/// ```
///
/// ```
/// // Read it through its accessors; edit the schema and validate it again to change it.
/// let model = quasistatic_model::load_str(quasistatic_model::examples::TWO_WHEELS, "m.ron")?;
/// let mut spec = model.spec().clone();
/// spec.parts.pop();
/// assert!(quasistatic_model::from_spec(&spec).is_err(), "a joint names the removed part");
/// assert_eq!(model.parts().len(), 3, "the model is unchanged");
/// # Ok::<(), quasistatic_model::ModelError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Model {
    /// Robot name.
    pub(crate) name: String,
    /// Description.
    pub(crate) description: String,
    /// Spatial or planar.
    pub(crate) space: Space,
    /// All expressions.
    pub(crate) pool: ExprPool,
    /// Parameters in declaration order.
    pub(crate) parameters: Vec<Parameter>,
    /// State variables in declaration order.
    pub(crate) state: Vec<StateVariable>,
    /// Named states.
    pub(crate) scenarios: Vec<Scenario>,
    /// Moving parts.
    pub(crate) parts: Vec<Part>,
    /// Joints, then contacts, in file order.
    pub(crate) joints: Vec<Joint>,
    /// Gravity acceleration, world frame.
    pub(crate) gravity: Vec3,
    /// Root attitude rotations (axis, angle), outermost first.
    pub(crate) attitude: Vec<(Vec3, ExprId)>,
    /// The root part.
    pub(crate) root: PartId,
    /// The spanning tree.
    pub(crate) tree: SpanningTree,
    /// Symbolic poses, in the root part's frame.
    pub(crate) kinematics: Kinematics,
    /// The closure of the kinematic loops whose angles move.
    pub(crate) closure: crate::closure::ClosurePlan,
    /// The schema form it was validated from (read it with [`Model::spec`]); private, so that
    /// it cannot drift from the validated model.
    pub(crate) spec: ModelFile,
    /// The file it came from, for error locations.
    pub(crate) source: Option<SourceFile>,
    /// A hash of the schema this model was validated from (see [`Model::fingerprint`]).
    pub(crate) fingerprint: u64,
    /// The state variables' names, shared by every state of the model.
    pub(crate) state_names: std::sync::Arc<[String]>,
}

impl Model {
    /// Robot name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Description.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// Spatial or planar.
    pub fn space(&self) -> Space {
        self.space
    }

    /// All expressions.
    pub fn pool(&self) -> &ExprPool {
        &self.pool
    }

    /// Parameters in declaration order.
    pub fn parameters(&self) -> &[Parameter] {
        &self.parameters
    }

    /// State variables in declaration order.
    pub fn state_variables(&self) -> &[StateVariable] {
        &self.state
    }

    /// Named states.
    pub fn scenarios(&self) -> &[Scenario] {
        &self.scenarios
    }

    /// Moving parts, indexed by [`PartId`].
    pub fn parts(&self) -> &[Part] {
        &self.parts
    }

    /// Joints, then contacts, in file order, indexed by [`JointId`].
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Gravity acceleration, world frame.
    pub fn gravity(&self) -> Vec3 {
        self.gravity
    }

    /// Root attitude rotations (axis, angle), outermost first.
    pub fn attitude(&self) -> &[(Vec3, ExprId)] {
        &self.attitude
    }

    /// The root part.
    pub fn root(&self) -> PartId {
        self.root
    }

    /// The spanning tree.
    pub fn tree(&self) -> &SpanningTree {
        &self.tree
    }

    /// Symbolic poses, in the root part's frame.
    pub fn kinematics(&self) -> &Kinematics {
        &self.kinematics
    }

    /// The closure of the kinematic loops whose angles move.
    pub fn closure(&self) -> &crate::closure::ClosurePlan {
        &self.closure
    }

    /// The file it came from, for error locations.
    pub fn source(&self) -> Option<&SourceFile> {
        self.source.as_ref()
    }

    /// A hash of the model's schema, identical for two loads of the same text. Structures built
    /// once per model (a reduction plan) keep it, so that using them with another model is an
    /// error rather than silently wrong numbers.
    pub fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    /// The schema form the model was validated from: edit a copy and validate it again
    /// ([`crate::from_spec`]) to change the model, or write it back with
    /// [`ModelFile::to_ron`].
    pub fn spec(&self) -> &ModelFile {
        &self.spec
    }

    /// The axes that exist in this model's space.
    pub fn space_dofs(&self) -> &'static [Dof] {
        match self.space {
            Space::Spatial => &Dof::ALL,
            Space::Planar => &Dof::PLANAR,
        }
    }

    /// Equations per part (6 or 3).
    pub fn equations_per_part(&self) -> usize {
        self.space_dofs().len()
    }

    /// Looks a part up by name.
    pub fn part_id(&self, name: &str) -> Option<PartId> {
        self.parts.iter().position(|p| p.name == name).map(PartId)
    }

    /// Looks a joint (or contact) up by name.
    pub fn joint_id(&self, name: &str) -> Option<JointId> {
        self.joints.iter().position(|j| j.name == name).map(JointId)
    }

    /// The part behind an id.
    pub fn part(&self, id: PartId) -> &Part {
        &self.parts[id.0]
    }

    /// The joint behind an id.
    pub fn joint(&self, id: JointId) -> &Joint {
        &self.joints[id.0]
    }

    /// Name of a body.
    pub fn body_name(&self, b: Body) -> &str {
        match b {
            Body::Ground => "ground",
            Body::Part(p) => &self.parts[p.0].name,
        }
    }

    /// The contacts, in file order.
    pub fn contacts(&self) -> impl Iterator<Item = (JointId, &Contact)> {
        self.joints
            .iter()
            .enumerate()
            .filter_map(|(i, j)| j.contact.as_ref().map(|c| (JointId(i), c)))
    }

    /// The motors, in file order.
    pub fn motors(&self) -> impl Iterator<Item = (JointId, &Motor)> {
        self.joints
            .iter()
            .enumerate()
            .filter_map(|(i, j)| j.motor.as_ref().map(|m| (JointId(i), m)))
    }

    /// Parameter values in declaration order.
    pub fn parameter_values(&self) -> Vec<f64> {
        self.parameters.iter().map(|p| p.value).collect()
    }

    /// Value of an expression that depends only on parameters (NaN when it depends on the state).
    pub fn constant_value(&self, e: ExprId) -> f64 {
        let mut values = vec![f64::NAN; self.pool.symbols().len()];
        for (i, s) in self.pool.symbols().iter().enumerate() {
            if let SymbolKind::Parameter(p) = s.kind {
                values[i] = self.parameters[p].value;
            }
        }
        self.pool.eval(e, &values)
    }

    /// Value of an expression at a state.
    pub fn value_at(&self, e: ExprId, state: &State) -> f64 {
        let mut values = vec![f64::NAN; self.pool.symbols().len()];
        for (i, s) in self.pool.symbols().iter().enumerate() {
            values[i] = match s.kind {
                SymbolKind::Parameter(p) => self.parameters[p].value,
                SymbolKind::State(k) => state.values.get(k).copied().unwrap_or(f64::NAN),
            };
        }
        self.pool.eval(e, &values)
    }

    /// The default state.
    pub fn default_state(&self) -> State {
        State {
            values: self.state.iter().map(|v| v.default).collect(),
            names: self.state_names.clone(),
        }
    }

    /// A named state (defaults for the variables it does not set), or the default state.
    pub fn state(&self, name: Option<&str>) -> Result<State, ModelError> {
        let mut state = self.default_state();
        let Some(name) = name else { return Ok(state) };
        let Some(s) = self.scenarios.iter().find(|s| s.name == name) else {
            let names: Vec<&str> = self.scenarios.iter().map(|s| s.name.as_str()).collect();
            let help = match did_you_mean(name, names.iter().copied()) {
                Some(s) => format!("did you mean `{s}`?"),
                None if names.is_empty() => "this model file defines no named states".to_string(),
                None => format!("the model's states are: {}", names.join(", ")),
            };
            return Err(ModelError::state(
                format!("model `{}` has no state named `{name}`", self.name),
                help,
            ));
        };
        for &(k, v) in &s.values {
            state.values[k] = v;
        }
        self.close(&mut state)?;
        Ok(state)
    }

    /// Sets one state variable by name, checking the name and that the value is finite.
    pub fn set(&self, state: &mut State, name: &str, value: f64) -> Result<(), ModelError> {
        let is_variable = self.state.iter().any(|v| v.name == name);
        if !is_variable && self.parameters.iter().any(|p| p.name == name) {
            return Err(ModelError::state(
                format!("unknown state variable `{name}`"),
                format!(
                    "`{name}` is a parameter, not a state variable: override it with `--param {name}=VALUE` (the library's `load_file_with`)"
                ),
            ));
        }
        if state.names.is_empty() && state.values.len() == self.state.len() {
            state.names = self.state_names.clone();
        }
        state.set(name, value)
    }

    /// Applies an assignment `VAR=VALUE` (as given to `--set`).
    pub fn assign(&self, state: &mut State, assignment: &str) -> Result<(), ModelError> {
        let Some((name, value)) = assignment.split_once('=') else {
            return Err(ModelError::state(
                format!("`{assignment}` is not an assignment"),
                "write VAR=VALUE, for example --set pitch=0.1",
            ));
        };
        let (name, value) = (name.trim(), value.trim());
        let v: f64 = value.parse().map_err(|_| {
            ModelError::state(
                format!("the value `{value}` given to `{name}` is not a number"),
                "write a decimal number, for example --set pitch=0.1745",
            )
        })?;
        self.set(state, name, v)
    }

    /// Checks that every value of a state is a finite number and that its kinematic loops are
    /// closed ([`ClosurePlan::check`](crate::closure::ClosurePlan::check)).
    pub fn check_state(&self, state: &State) -> Result<(), ModelError> {
        self.check_state_in(state, &mut crate::closure::ClosureScratch::default())
    }

    /// [`Model::check_state`] in the closure check's buffers `buffers` (see
    /// [`ClosurePlan::check_in`](crate::closure::ClosurePlan::check_in)).
    pub fn check_state_in(
        &self,
        state: &State,
        buffers: &mut crate::closure::ClosureScratch,
    ) -> Result<(), ModelError> {
        self.check_values(state)?;
        self.closure.check_in(self, state, buffers)
    }

    /// Solves the kinematic loops at `state` for their dependent angles (see
    /// [`ClosurePlan::close`](crate::closure::ClosurePlan::close)).
    pub fn close(&self, state: &mut State) -> Result<crate::closure::ClosureReport, ModelError> {
        self.closure.close(self, state)
    }

    /// Checks that a state has one finite value per state variable.
    pub fn check_values(&self, state: &State) -> Result<(), ModelError> {
        if state.values.len() != self.state.len() {
            return Err(ModelError::state(
                format!(
                    "the state has {} values, the model {} state variables",
                    state.values.len(),
                    self.state.len()
                ),
                "make states with Model::state or Model::default_state",
            ));
        }
        for (v, var) in state.values.iter().zip(&self.state) {
            if !v.is_finite() {
                return Err(ModelError::state(
                    format!("state variable `{}` is {v}", var.name),
                    "give every state variable a finite value",
                ));
            }
        }
        Ok(())
    }
}

/// Values of the state variables, in declaration order, with their names.
///
/// Make states with [`Model::state`] or [`Model::default_state`]; then set variables by name:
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
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// One value per state variable.
    pub values: Vec<f64>,
    /// The variables' names (shared with the model).
    names: std::sync::Arc<[String]>,
}

impl State {
    /// A state from bare values, without names (for code that manages its own layout):
    /// [`State::set`] cannot find a variable in it, [`Model::set`] can.
    pub fn from_values(values: Vec<f64>) -> State {
        State {
            values,
            names: std::sync::Arc::from(Vec::new()),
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
