//! The validated model: parts, joints and contacts behind typed ids, expressions parsed into one
//! pool, the spanning tree of the part graph, and states.

use crate::dofs::Dof;
use crate::error::{ModelError, SourceFile};
use crate::expr::{ExprId, ExprPool, SymbolKind, did_you_mean};
use crate::kinematics::frames::Kinematics;
pub use crate::parts::{
    Body, Contact, Coordinate, Joint, JointId, MAX_COORDINATE, MAX_FRAME_COSINE, MAX_MAGNITUDE,
    MIN_DIRECTION, Motor, Parameter, Part, PartId, Rolling, Scenario, SpanningTree, Spring, State,
    StateVariable, Vec3,
};
use crate::schema::{ModelFile, Space};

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
    /// All expressions, shared by the designs of one model (see [`Model::with_parameters`]).
    pub(crate) pool: std::sync::Arc<ExprPool>,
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
    pub(crate) closure: crate::closure::plan::ClosurePlan,
    /// The schema form it was validated from (read it with [`Model::spec`]); private, so that
    /// it cannot drift from the validated model.
    pub(crate) spec: ModelFile,
    /// The file it came from, for error locations.
    pub(crate) source: Option<std::sync::Arc<SourceFile>>,
    /// A hash of the schema this model was validated from (see [`Model::fingerprint`]).
    pub(crate) fingerprint: u64,
    /// The state variables' names, shared by every state of the model.
    pub(crate) state_names: std::sync::Arc<[String]>,
    /// The checks of values the validation made, for designs (see [`Model::with_parameters`]).
    pub(crate) checks: std::sync::Arc<crate::checks::ValueChecks>,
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
    pub fn closure(&self) -> &crate::closure::plan::ClosurePlan {
        &self.closure
    }

    /// The file it came from, for error locations.
    pub fn source(&self) -> Option<&SourceFile> {
        self.source.as_deref()
    }

    /// A hash of the model's schema, identical for two loads of the same text. Structures built
    /// once per model (a reduction plan) keep it, so that using them with another model is an
    /// error rather than silently wrong numbers.
    pub fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    /// The identity of this model's structure: the same for a model and its designs
    /// ([`Model::with_parameters`]), which differ only in parameter values, and distinct for
    /// every model validated in this process. Once-per-structure data (a reduction plan) built
    /// for one design is valid for the others with their numbers.
    pub fn structure(&self) -> u64 {
        self.checks.structure()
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

    /// The parts that look like wheels without a contact: a part whose only joint is a
    /// motor's, and that touches nothing (a driven wheel whose contact is missing spins
    /// freely and leaves the rover without that support). Each with its motor's joint.
    ///
    /// ```
    /// use quasistatic_model::examples::TWO_WHEELS;
    /// let model = quasistatic_model::load_str(TWO_WHEELS, "two_wheels.ron")?;
    /// assert!(model.wheels_without_contact().is_empty());
    /// # Ok::<(), quasistatic_model::ModelError>(())
    /// ```
    pub fn wheels_without_contact(&self) -> Vec<(PartId, JointId)> {
        let part_of = |b: Body| match b {
            Body::Part(p) => Some(p),
            Body::Ground => None,
        };
        (0..self.parts.len())
            .map(PartId)
            .filter_map(|p| {
                let mut joints =
                    self.joints.iter().enumerate().filter(|(_, j)| {
                        part_of(j.parent) == Some(p) || part_of(j.child) == Some(p)
                    });
                let (only, joint) = joints.next()?;
                let leaf = joints.next().is_none();
                (leaf && joint.motor.is_some() && joint.contact.is_none())
                    .then_some((p, JointId(only)))
            })
            .collect()
    }

    /// Parameter values in declaration order.
    pub fn parameter_values(&self) -> Vec<f64> {
        self.parameters.iter().map(|p| p.value).collect()
    }

    /// The state variable `e` is, if it is a bare one (not an expression of it).
    pub fn bare_state_variable(&self, e: ExprId) -> Option<usize> {
        match self.pool.node(e) {
            crate::expr::Node::Symbol(s) => match self.pool.symbols()[s as usize].kind {
                SymbolKind::State(k) => Some(k),
                SymbolKind::Parameter(_) => None,
            },
            _ => None,
        }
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
            closed: None,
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
