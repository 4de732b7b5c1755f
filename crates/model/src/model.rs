//! The validated model: parts, joints and contacts behind typed ids, expressions parsed into one
//! pool, the spanning tree of the part graph, and states.

use crate::dofs::{Dof, JointDofs};
use crate::error::{ModelError, SourceFile};
use crate::expr::{self, ExprError, ExprId, ExprPool, SymbolKind, did_you_mean};
use crate::kinematics::Kinematics;
use crate::kinematics::{norm, orthonormal_frame};
use crate::schema::{DofSpec, ExprSrc, ModelFile, Space, SpringSpec};
use std::collections::{HashMap, VecDeque};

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
    /// Coordinate.
    pub coordinate: Option<Coordinate>,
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

/// A validated model.
#[derive(Debug, Clone)]
pub struct Model {
    /// Robot name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Spatial or planar.
    pub space: Space,
    /// All expressions.
    pub pool: ExprPool,
    /// Parameters in declaration order.
    pub parameters: Vec<Parameter>,
    /// State variables in declaration order.
    pub state: Vec<StateVariable>,
    /// Named states.
    pub scenarios: Vec<Scenario>,
    /// Moving parts.
    pub parts: Vec<Part>,
    /// Joints, then contacts, in file order.
    pub joints: Vec<Joint>,
    /// Gravity acceleration, world frame.
    pub gravity: Vec3,
    /// Root attitude rotations (axis, angle), outermost first.
    pub attitude: Vec<(Vec3, ExprId)>,
    /// The root part.
    pub root: PartId,
    /// The spanning tree.
    pub tree: SpanningTree,
    /// Symbolic poses, in the root part's frame.
    pub kinematics: Kinematics,
    /// The schema form it was validated from (read it with [`Model::spec`]); private, so that
    /// it cannot drift from the validated model.
    spec: ModelFile,
    /// The file it came from, for error locations.
    pub source: Option<SourceFile>,
    /// A hash of the schema this model was validated from (see [`Model::fingerprint`]).
    fingerprint: u64,
}

impl Model {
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
        Ok(state)
    }

    /// Sets one state variable by name, checking the name and that the value is finite.
    pub fn set(&self, state: &mut State, name: &str, value: f64) -> Result<(), ModelError> {
        let Some(k) = self.state.iter().position(|v| v.name == name) else {
            let is_param = self.parameters.iter().any(|p| p.name == name);
            let help = if is_param {
                format!(
                    "`{name}` is a parameter, fixed by the model file: edit the file to change it"
                )
            } else {
                match did_you_mean(name, self.state.iter().map(|v| v.name.as_str())) {
                    Some(s) => format!("did you mean `{s}`?"),
                    None => format!(
                        "the state variables are: {}",
                        self.state
                            .iter()
                            .map(|v| v.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                }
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
        state.values[k] = value;
        Ok(())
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

    /// Checks that every value of a state is a finite number.
    pub fn check_state(&self, state: &State) -> Result<(), ModelError> {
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

/// Values of the state variables, in declaration order.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// One value per state variable.
    pub values: Vec<f64>,
}

/// Turns a schema into a validated model. `source` gives error locations.
pub(crate) struct Validator<'a> {
    spec: &'a ModelFile,
    source: Option<&'a SourceFile>,
    pool: ExprPool,
    names: HashMap<String, ExprId>,
    /// Values of the symbols validated so far: parameters at their values, state variables at
    /// their defaults (NaN until declared).
    symbol_values: Vec<f64>,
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

/// What a constant scalar must be.
#[derive(Clone, Copy, PartialEq)]
enum Rule {
    /// A positive number (radius, motor limit, material data).
    Positive,
    /// Zero or more (mass).
    NonNegative,
}

/// What an error points at in the file.
#[derive(Clone, Copy)]
enum At<'a> {
    /// A key at the top level.
    Key(&'a str),
    /// An item of a section (by its name string), optionally a quoted value or key inside it.
    Item {
        section: &'a str,
        name: &'a str,
        inner: Inner<'a>,
    },
    /// A name in a top-level map section.
    MapKey { section: &'a str, name: &'a str },
}

#[derive(Clone, Copy)]
enum Inner<'a> {
    None,
    Quoted(&'a str),
    Key(&'a str),
}

impl<'a> Validator<'a> {
    pub(crate) fn new(spec: &'a ModelFile, source: Option<&'a SourceFile>) -> Self {
        Validator {
            spec,
            source,
            pool: ExprPool::new(),
            names: HashMap::new(),
            symbol_values: Vec::new(),
        }
    }

    fn span(&self, at: At) -> Option<(usize, usize)> {
        let src = self.source?;
        match at {
            At::Key(k) => src.find_key(k, 0),
            At::MapKey { section, name } => {
                let (s, _) = src.find_key(section, 0)?;
                src.find_quoted(name, s)
            }
            At::Item {
                section,
                name,
                inner,
            } => {
                let (s, _) = src.find_key(section, 0)?;
                let (item, len) = src.find_quoted(name, s)?;
                match inner {
                    Inner::None => Some((item, len)),
                    Inner::Quoted(v) => src.find_quoted(v, item + len + 1).or(Some((item, len))),
                    Inner::Key(k) => src.find_key(k, item).or(Some((item, len))),
                }
            }
        }
    }

    fn invalid(&self, at: At, message: impl Into<String>, help: impl Into<String>) -> ModelError {
        self.invalid_span(self.span(at), message, help)
    }

    fn invalid_span(
        &self,
        span: Option<(usize, usize)>,
        message: impl Into<String>,
        help: impl Into<String>,
    ) -> ModelError {
        let help = help.into();
        let help = (!help.is_empty()).then_some(help);
        match (self.source, span) {
            (Some(src), Some((off, len))) => ModelError::Invalid {
                location: Some(src.location(off, len)),
                message: message.into(),
                help,
                src: Some(src.named()),
                span: Some((off, len.max(1)).into()),
            },
            _ => ModelError::Invalid {
                location: None,
                message: message.into(),
                help,
                src: None,
                span: None,
            },
        }
    }

    /// Parses one scalar; `at` locates the item the scalar belongs to, `what` names it. The
    /// value at the parameters and the state defaults must be a finite number: a constant
    /// `acos(2)` or `0/0` is an error here, with its location, rather than a NaN later.
    fn scalar(&mut self, src: &ExprSrc, at: At, what: &str) -> Result<ExprId, ModelError> {
        let e = match src {
            ExprSrc::Number(v) => {
                if !v.is_finite() {
                    return Err(self.invalid(at, format!("{what} is {v}"), "give a finite number"));
                }
                return Ok(self.pool.constant(*v));
            }
            ExprSrc::Text(text) => {
                let names = self.names.clone();
                expr::parse(text, &mut self.pool, &names)
                    .map_err(|e| self.expr_error(text, &e, at, what))?
            }
        };
        let v = self.value(e);
        if !v.is_finite() {
            let when = if self.pool.depends_on_state(e) {
                " at the default state"
            } else {
                ""
            };
            return Err(self.invalid(
                at,
                format!("{what} evaluates to {v}{when}"),
                "the value must be a finite number: look for a division by zero, the square root or logarithm of a negative number, asin or acos outside [-1, 1], or a number too large",
            ));
        }
        Ok(e)
    }

    /// A scalar made of numbers and parameters only, checked by `rule`; returns it and its value.
    fn constant_scalar(
        &mut self,
        src: &ExprSrc,
        at: At,
        what: &str,
        rule: Rule,
    ) -> Result<(ExprId, f64), ModelError> {
        let e = self.scalar(src, at, what)?;
        if self.pool.depends_on_state(e) {
            return Err(self.invalid(
                at,
                format!("{what} depends on the state"),
                "it is a property of the robot: write it with numbers and parameters only",
            ));
        }
        let v = self.value(e);
        let ok = match rule {
            Rule::Positive => v > 0.0,
            Rule::NonNegative => v >= 0.0,
        };
        if !ok || v > MAX_MAGNITUDE {
            let expected = match rule {
                Rule::Positive => "a positive number",
                Rule::NonNegative => "zero or more",
            };
            return Err(self.invalid(
                at,
                format!("{what} is {v}"),
                format!("give {expected} (SI units), at most {MAX_MAGNITUDE:e}"),
            ));
        }
        Ok((e, v))
    }

    fn expr_error(&self, text: &str, e: &ExprError, at: At, what: &str) -> ModelError {
        let message = format!("in {what}, `{text}`: {}", e.message);
        let help = e.help.clone().unwrap_or_default();
        // Point inside the string when it can be found after the item.
        let item = self.span(at).map(|(o, _)| o.saturating_sub(1)).unwrap_or(0);
        let inside = self
            .source
            .and_then(|s| s.find_quoted(text, item))
            .map(|(o, _)| (o + e.offset, e.len));
        self.invalid_span(inside.or(self.span(at)), message, help)
    }

    fn vector(&mut self, src: &[ExprSrc], at: At, what: &str) -> Result<Vec3, ModelError> {
        let planar = self.spec.space == Space::Planar;
        let want = if planar { 2 } else { 3 };
        if src.len() != want {
            let form = if planar {
                "[x, z] in a planar model"
            } else {
                "[x, y, z]"
            };
            return Err(self.invalid(
                at,
                format!("{what} has {} components", src.len()),
                format!("write it as {form}"),
            ));
        }
        let v = if planar {
            let x = self.scalar(&src[0], at, what)?;
            let z = self.scalar(&src[1], at, what)?;
            [x, self.pool.zero(), z]
        } else {
            [
                self.scalar(&src[0], at, what)?,
                self.scalar(&src[1], at, what)?,
                self.scalar(&src[2], at, what)?,
            ]
        };
        if let Some(big) = v
            .iter()
            .map(|&e| self.value(e))
            .find(|x| x.abs() > MAX_COORDINATE)
        {
            return Err(self.invalid(
                at,
                format!("{what} has a component of {big}"),
                format!("coordinates are limited to {MAX_COORDINATE:e} (SI units), which keeps the equilibrium inside floating-point range"),
            ));
        }
        Ok(v)
    }

    /// A direction: always three components, also in planar models.
    fn direction(&mut self, src: &[ExprSrc], at: At, what: &str) -> Result<Vec3, ModelError> {
        if src.len() != 3 {
            return Err(self.invalid(
                at,
                format!("{what} has {} components", src.len()),
                "write a direction as [x, y, z], also in planar models",
            ));
        }
        let v = [
            self.scalar(&src[0], at, what)?,
            self.scalar(&src[1], at, what)?,
            self.scalar(&src[2], at, what)?,
        ];
        let length = self.values(v).iter().map(|x| x * x).sum::<f64>().sqrt();
        if !(MIN_DIRECTION..=MAX_COORDINATE).contains(&length) {
            return Err(self.invalid(
                at,
                format!("{what} has length {length}"),
                "give a direction with a length between 1e-9 and 1e6, such as [0, 1, 0]",
            ));
        }
        Ok(v)
    }

    /// Value of `e` at the parameters and the state defaults (NaN for symbols not yet declared).
    fn value(&self, e: ExprId) -> f64 {
        self.pool.eval(e, &self.symbol_values)
    }

    /// Values of a vector of expressions, see [`Validator::value`].
    fn values(&self, v: Vec3) -> [f64; 3] {
        v.map(|e| self.value(e))
    }

    fn check_name(&self, name: &str, at: At, what: &str) -> Result<(), ModelError> {
        let ok = !name.is_empty()
            && name
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !ok {
            return Err(self.invalid(
                at,
                format!("{what} name `{name}` is not an identifier"),
                "use letters, digits and underscores, starting with a letter",
            ));
        }
        Ok(())
    }

    pub(crate) fn validate(mut self) -> Result<Model, ModelError> {
        let spec = self.spec;
        // Parameters, in order: each may use the ones before it.
        let mut parameters: Vec<Parameter> = Vec::new();
        for (i, (name, src)) in spec.parameters.iter().enumerate() {
            let at = At::MapKey {
                section: "parameters",
                name,
            };
            self.check_name(name, at, "parameter")?;
            if name == "pi" || expr::Func::ALL.iter().any(|(n, _)| n == name) {
                return Err(self.invalid(
                    at,
                    format!("parameter `{name}` has the name of a built-in"),
                    "rename it",
                ));
            }
            let definition = self.scalar(src, at, &format!("parameter `{name}`"))?;
            let value = self.value(definition);
            let symbol = self.pool.symbol(name, SymbolKind::Parameter(i));
            self.symbol_values.push(value);
            self.names.insert(name.clone(), symbol);
            parameters.push(Parameter {
                name: name.clone(),
                symbol,
                definition,
                value,
            });
        }
        let mut state = Vec::new();
        for (k, (name, var)) in spec.state.iter().enumerate() {
            let at = At::MapKey {
                section: "state",
                name,
            };
            self.check_name(name, at, "state variable")?;
            if self.names.contains_key(name) {
                return Err(self.invalid(
                    at,
                    format!("`{name}` is both a parameter and a state variable"),
                    "rename one of them",
                ));
            }
            if !var.default.is_finite() {
                return Err(self.invalid(
                    at,
                    format!("state variable `{name}` has default {}", var.default),
                    "give a finite number",
                ));
            }
            let symbol = self.pool.symbol(name, SymbolKind::State(k));
            self.symbol_values.push(var.default);
            self.names.insert(name.clone(), symbol);
            state.push(StateVariable {
                name: name.clone(),
                symbol,
                default: var.default,
                unit: var.unit.clone(),
                doc: var.doc.clone(),
            });
        }
        let mut scenarios = Vec::new();
        for (name, values) in spec.states.iter() {
            let mut out = Vec::new();
            for (var, value) in values.iter() {
                let Some(k) = state.iter().position(|s| s.name == *var) else {
                    let help = match did_you_mean(var, state.iter().map(|s| s.name.as_str())) {
                        Some(s) => format!("did you mean `{s}`?"),
                        None => "declare it under `state`".to_string(),
                    };
                    let at = At::Item {
                        section: "states",
                        name,
                        inner: Inner::Quoted(var),
                    };
                    return Err(self.invalid(
                        at,
                        format!("state `{name}` sets unknown state variable `{var}`"),
                        help,
                    ));
                };
                if !value.is_finite() {
                    let at = At::Item {
                        section: "states",
                        name,
                        inner: Inner::Quoted(var),
                    };
                    return Err(self.invalid(
                        at,
                        format!("state `{name}` sets `{var}` to {value}"),
                        "give a finite number",
                    ));
                }
                out.push((k, *value));
            }
            scenarios.push(Scenario {
                name: name.clone(),
                values: out,
            });
        }

        // Parts.
        if spec.parts.is_empty() {
            return Err(self.invalid(
                At::Key("parts"),
                "the model has no parts",
                "add at least the body under `parts`",
            ));
        }
        let mut part_index: HashMap<&str, PartId> = HashMap::new();
        for (i, p) in spec.parts.iter().enumerate() {
            let at = At::Item {
                section: "parts",
                name: &p.name,
                inner: Inner::None,
            };
            self.check_name(&p.name, at, "part")?;
            if p.name == "ground" {
                return Err(self.invalid(
                    at,
                    "`ground` is the implicit fixed part",
                    "rename the part; joints may name `ground` directly",
                ));
            }
            if part_index.insert(&p.name, PartId(i)).is_some() {
                return Err(self.invalid_span(
                    self.second_occurrence("parts", &p.name),
                    format!("duplicate part name `{}`", p.name),
                    "every part needs its own name",
                ));
            }
        }
        let lookup_body = |v: &Validator, name: &str, at: At| -> Result<Body, ModelError> {
            if name == "ground" {
                return Ok(Body::Ground);
            }
            match part_index.get(name) {
                Some(&p) => Ok(Body::Part(p)),
                None => {
                    let mut candidates: Vec<&str> = part_index.keys().copied().collect();
                    candidates.sort_unstable();
                    candidates.push("ground");
                    let help = match did_you_mean(name, candidates.iter().copied()) {
                        Some(s) => format!("did you mean `{s}`?"),
                        None => format!("the parts are: {}", candidates.join(", ")),
                    };
                    Err(v.invalid(at, format!("unknown part `{name}`"), help))
                }
            }
        };

        // Joints and contacts share one namespace.
        let mut joint_names: HashMap<&str, ()> = HashMap::new();
        for name in spec
            .joints
            .iter()
            .map(|j| j.name.as_str())
            .chain(spec.contacts.iter().map(|c| c.name.as_str()))
        {
            if joint_names.insert(name, ()).is_some() {
                let section = if spec.joints.iter().filter(|j| j.name == name).count() > 1 {
                    "joints"
                } else {
                    "contacts"
                };
                return Err(self.invalid_span(
                    self.second_occurrence(section, name),
                    format!("duplicate joint or contact name `{name}`"),
                    "joints and contacts share one namespace: give each its own name",
                ));
            }
        }

        let zero = self.pool.zero();
        let one = self.pool.one();
        let identity: [Vec3; 3] = [[one, zero, zero], [zero, one, zero], [zero, zero, one]];
        let mut joints: Vec<Joint> = Vec::new();
        for js in &spec.joints {
            let name = js.name.as_str();
            let at = At::Item {
                section: "joints",
                name,
                inner: Inner::None,
            };
            self.check_name(name, at, "joint")?;
            let parent = lookup_body(
                &self,
                &js.parts.0,
                At::Item {
                    section: "joints",
                    name,
                    inner: Inner::Quoted(&js.parts.0),
                },
            )?;
            let child = lookup_body(
                &self,
                &js.parts.1,
                At::Item {
                    section: "joints",
                    name,
                    inner: Inner::Quoted(&js.parts.1),
                },
            )?;
            if parent == child {
                let what = if parent == Body::Ground {
                    "connects the ground to itself"
                } else {
                    "connects a part to itself"
                };
                return Err(self.invalid(
                    At::Item {
                        section: "joints",
                        name,
                        inner: Inner::Key("parts"),
                    },
                    format!("joint `{name}` {what} (`{}`)", js.parts.0),
                    "a joint connects two different parts",
                ));
            }
            let origin = self.vector(
                &js.origin,
                At::Item {
                    section: "joints",
                    name,
                    inner: Inner::Key("origin"),
                },
                &format!("the origin of joint `{name}`"),
            )?;
            let frame = match &js.frame {
                None => identity,
                Some(f) => {
                    let fat = At::Item {
                        section: "joints",
                        name,
                        inner: Inner::Key("frame"),
                    };
                    let what = format!("the frame of joint `{name}`");
                    let x = self.direction(&f.x, fat, &what)?;
                    let y = self.direction(&f.y, fat, &what)?;
                    // Both are non-zero (checked by `direction`); they must be perpendicular:
                    // a frame is not silently made orthogonal, since a typo such as
                    // `y: [1, 0, 0]` next to `x: [1, 0, 0]` would otherwise give some frame.
                    let (xv, yv) = (self.values(x), self.values(y));
                    let cosine =
                        (xv[0] * yv[0] + xv[1] * yv[1] + xv[2] * yv[2]) / (norm3(xv) * norm3(yv));
                    if !(cosine.abs() <= MAX_FRAME_COSINE) {
                        return Err(self.invalid(
                            fat,
                            format!(
                                "{what} is not orthogonal: its x and y make an angle of {:.4} degrees",
                                cosine.clamp(-1.0, 1.0).acos().to_degrees()
                            ),
                            "give a y perpendicular to x, for example x: [1, 0, 0], y: [0, 1, 0]",
                        ));
                    }
                    let frame = orthonormal_frame(&mut self.pool, x, y);
                    let values: Vec<f64> = frame.iter().flatten().map(|&e| self.value(e)).collect();
                    if values.iter().any(|v| !v.is_finite()) {
                        return Err(self.invalid(
                            fat,
                            format!("{what} is degenerate: its x and y are parallel or zero"),
                            "give two independent directions",
                        ));
                    }
                    if spec.space == Space::Planar && (values[4].abs() - 1.0).abs() > 1e-9 {
                        return Err(self.invalid(fat, format!("{what} turns the y axis out of the normal of the x-z plane"), "in a planar model a frame's y must be [0, 1] direction or its opposite: give x in the plane and y = +-Y"));
                    }
                    frame
                }
            };
            let dofs = JointDofs::from_spec(&js.dofs);
            let dat = At::Item {
                section: "joints",
                name,
                inner: Inner::Key("dofs"),
            };
            if let DofSpec::Universal(a, b) = js.dofs
                && a == b
            {
                return Err(self.invalid(
                    dat,
                    format!("joint `{name}` is a universal joint about the same axis twice"),
                    "name two different axes",
                ));
            }
            if spec.space == Space::Planar
                && let Some(d) = dofs.free().find(|d| !Dof::PLANAR.contains(d))
            {
                return Err(self.invalid(
                    dat,
                    format!(
                        "joint `{name}` frees {}, which does not exist in a planar model",
                        d.name()
                    ),
                    "planar models move in the x-z plane: use Tx, Tz and Ry",
                ));
            }
            let axis_for = |v: &Validator,
                            given: Option<Dof>,
                            what: &str,
                            key: &str|
             -> Result<Dof, ModelError> {
                let at = At::Item {
                    section: "joints",
                    name,
                    inner: Inner::Key(key),
                };
                match given {
                    Some(d) if dofs.contains(d) => Ok(d),
                    Some(d) => Err(v.invalid(at, format!("the {what} of joint `{name}` acts on {}, which the joint constrains", d.name()), format!("a {what} needs a free axis; joint `{name}` frees: {dofs}"))),
                    None => dofs.unique_coordinate().ok_or_else(|| {
                        if dofs.count() == 0 {
                            v.invalid(at, format!("joint `{name}` is fixed, so it cannot carry a {what}"), "free an axis under `dofs`")
                        } else {
                            v.invalid(at, format!("the {what} of joint `{name}` needs an axis: the joint frees {dofs}"), format!("add `axis: {}` (or another free axis) to the {what}", dofs.free().next().map(Dof::name).unwrap_or("Ry")))
                        }
                    }),
                }
            };
            let coordinate = match &js.angle {
                None => None,
                Some(src) => {
                    let axis = axis_for(&self, None, "angle", "angle")?;
                    let value = self.scalar(
                        src,
                        At::Item {
                            section: "joints",
                            name,
                            inner: Inner::Key("angle"),
                        },
                        &format!("the angle of joint `{name}`"),
                    )?;
                    Some(Coordinate { axis, value })
                }
            };
            let motor = match &js.motor {
                None => None,
                Some(m) => {
                    let axis = axis_for(&self, m.axis, "motor", "motor")?;
                    let (limit, _) = self.constant_scalar(
                        &m.limit,
                        At::Item {
                            section: "joints",
                            name,
                            inner: Inner::Key("motor"),
                        },
                        &format!("the motor limit of joint `{name}`"),
                        Rule::Positive,
                    )?;
                    Some(Motor { axis, limit })
                }
            };
            let spring = match &js.spring {
                None => None,
                Some(s) => {
                    let sat = At::Item {
                        section: "joints",
                        name,
                        inner: Inner::Key("spring"),
                    };
                    let what = format!("the spring of joint `{name}`");
                    match s {
                        SpringSpec::Torque { axis, torque } => {
                            let axis = axis_for(&self, *axis, "spring", "spring")?;
                            Some(Spring {
                                axis,
                                torque: self.scalar(torque, sat, &what)?,
                            })
                        }
                        SpringSpec::Torsion {
                            axis,
                            stiffness,
                            rest,
                            preload,
                        } => {
                            let axis = axis_for(&self, *axis, "spring", "spring")?;
                            let k = self.scalar(stiffness, sat, &what)?;
                            let q0 = self.scalar(rest, sat, &what)?;
                            let p = self.scalar(preload, sat, &what)?;
                            let q = coordinate
                                .as_ref()
                                .filter(|c| c.axis == axis)
                                .map(|c| c.value)
                                .unwrap_or(zero);
                            let dq = self.pool.sub(q, q0);
                            let kdq = self.pool.mul(k, dq);
                            let t = self.pool.add(p, kdq);
                            Some(Spring {
                                axis,
                                torque: self.pool.neg(t),
                            })
                        }
                    }
                }
            };
            if let (Some(m), Some(s)) = (&motor, &spring)
                && m.axis == s.axis
            {
                return Err(self.invalid(At::Item { section: "joints", name, inner: Inner::Key("spring") }, format!("joint `{name}` has a motor and a spring on the same axis {}", m.axis.name()), "a motor torque is unknown and a spring torque known: put them on different axes or different joints"));
            }
            joints.push(Joint {
                name: name.to_string(),
                parent,
                child,
                origin,
                frame,
                dofs,
                motor,
                spring,
                coordinate,
                contact: None,
                doc: js.doc.clone(),
            });
        }

        // Parts' masses and centres need the joints for the default centre.
        let mut parts = Vec::new();
        for (i, p) in spec.parts.iter().enumerate() {
            let at = At::Item {
                section: "parts",
                name: &p.name,
                inner: Inner::None,
            };
            let (mass, m) = self.constant_scalar(
                &p.mass,
                At::Item {
                    section: "parts",
                    name: &p.name,
                    inner: Inner::Key("mass"),
                },
                &format!("the mass of part `{}`", p.name),
                Rule::NonNegative,
            )?;
            let com = match &p.com {
                Some(c) => self.vector(
                    c,
                    At::Item {
                        section: "parts",
                        name: &p.name,
                        inner: Inner::Key("com"),
                    },
                    &format!("the centre of mass of part `{}`", p.name),
                )?,
                None => {
                    let first = joints.iter().find(|j| {
                        j.parent == Body::Part(PartId(i)) || j.child == Body::Part(PartId(i))
                    });
                    match first {
                        Some(j) if m == 0.0 => j.origin,
                        _ if m == 0.0 => [zero, zero, zero],
                        _ => {
                            return Err(self.invalid(
                                at,
                                format!("part `{}` has a mass but no centre of mass", p.name),
                                "add `com: [x, y, z]` (planar: `[x, z]`)",
                            ));
                        }
                    }
                }
            };
            parts.push(Part {
                name: p.name.clone(),
                mass,
                com,
                doc: p.doc.clone(),
            });
        }

        // Contacts become joints from the ground to the wheel.
        for cs in &spec.contacts {
            let name = cs.name.as_str();
            let at = At::Item {
                section: "contacts",
                name,
                inner: Inner::None,
            };
            self.check_name(name, at, "contact")?;
            let wheel = match lookup_body(
                &self,
                &cs.wheel,
                At::Item {
                    section: "contacts",
                    name,
                    inner: Inner::Quoted(&cs.wheel),
                },
            )? {
                Body::Part(p) => p,
                Body::Ground => {
                    return Err(self.invalid(
                        at,
                        format!("contact `{name}` names the ground as its wheel"),
                        "name the wheel part",
                    ));
                }
            };
            let (radius, r) = self.constant_scalar(
                &cs.radius,
                At::Item {
                    section: "contacts",
                    name,
                    inner: Inner::Key("radius"),
                },
                &format!("the radius of contact `{name}`"),
                Rule::Positive,
            )?;
            if r > MAX_COORDINATE {
                return Err(self.invalid(
                    At::Item {
                        section: "contacts",
                        name,
                        inner: Inner::Key("radius"),
                    },
                    format!("contact `{name}` has radius {r}"),
                    format!(
                        "a wheel radius is a positive number of metres, at most {MAX_COORDINATE:e}"
                    ),
                ));
            }
            let angle = self.scalar(
                &cs.angle,
                At::Item {
                    section: "contacts",
                    name,
                    inner: Inner::Key("angle"),
                },
                &format!("the contact angle of `{name}`"),
            )?;
            let center = match &cs.center {
                Some(c) => self.vector(
                    c,
                    At::Item {
                        section: "contacts",
                        name,
                        inner: Inner::Key("center"),
                    },
                    &format!("the wheel centre of contact `{name}`"),
                )?,
                None => parts[wheel.0].com,
            };
            let axis = match &cs.axis {
                Some(a) => {
                    if spec.space == Space::Planar {
                        return Err(self.invalid(
                            At::Item {
                                section: "contacts",
                                name,
                                inner: Inner::Key("axis"),
                            },
                            format!("contact `{name}` gives a wheel axis in a planar model"),
                            "planar wheels turn about y: remove `axis`",
                        ));
                    }
                    self.direction(
                        a,
                        At::Item {
                            section: "contacts",
                            name,
                            inner: Inner::Key("axis"),
                        },
                        &format!("the wheel axis of contact `{name}`"),
                    )?
                }
                None => [zero, one, zero],
            };
            let rolling = match &cs.rolling {
                None => None,
                Some(r) => {
                    let rat = At::Item {
                        section: "contacts",
                        name,
                        inner: Inner::Key("rolling"),
                    };
                    let data = |v: &mut Self, src: &ExprSrc, label: &str| {
                        let what = format!("the rolling resistance of `{name}`: {label}");
                        // Moduli are in Pa: allow them past the general magnitude bound.
                        let e = v.scalar(src, rat, &what)?;
                        let x = v.value(e);
                        if v.pool.depends_on_state(e) || !(x > 0.0) {
                            return Err(v.invalid(
                                rat,
                                format!("{what} is {x}"),
                                "give a positive number (SI units) made of numbers and parameters",
                            ));
                        }
                        Ok::<_, ModelError>(e)
                    };
                    Some(Rolling {
                        contact_length: data(&mut self, &r.contact_length, "contact_length")?,
                        wheel_modulus: data(&mut self, &r.wheel_modulus, "wheel_modulus")?,
                        ground_modulus: data(&mut self, &r.ground_modulus, "ground_modulus")?,
                    })
                }
            };
            let dofs = match (spec.space, cs.lateral) {
                (Space::Planar, _) => JointDofs::from_dofs(&[Dof::Ry]),
                (Space::Spatial, true) => JointDofs::SPHERICAL,
                (Space::Spatial, false) => JointDofs::SPHERICAL.with(Dof::Ty),
            };
            joints.push(Joint {
                name: name.to_string(),
                parent: Body::Ground,
                child: Body::Part(wheel),
                origin: center,
                frame: identity,
                dofs,
                motor: None,
                spring: None,
                coordinate: None,
                contact: Some(Contact {
                    wheel,
                    radius,
                    angle,
                    lateral: cs.lateral && spec.space == Space::Spatial,
                    center,
                    axis,
                    rolling,
                }),
                doc: cs.doc.clone(),
            });
        }

        let gravity = match &spec.gravity {
            Some(g) => self.vector(g, At::Key("gravity"), "gravity")?,
            None => {
                let g = self.pool.constant(-9.81);
                [zero, zero, g]
            }
        };
        let mut attitude = Vec::new();
        for r in &spec.attitude {
            let axis = self.direction(&r.axis, At::Key("attitude"), "an attitude axis")?;
            let angle = self.scalar(&r.angle, At::Key("attitude"), "an attitude angle")?;
            // `direction` has checked its length; it must not move with the state.
            if axis.iter().any(|&a| self.pool.depends_on_state(a)) {
                return Err(self.invalid(
                    At::Key("attitude"),
                    "an attitude axis depends on the state",
                    "give the axis with numbers and parameters; the angle carries the state",
                ));
            }
            let n = norm(&mut self.pool, axis);
            // `direction` has checked that the length is finite and not zero.
            self.pool.assume_nonzero(n);
            let axis = axis.map(|a| self.pool.div(a, n));
            if spec.space == Space::Planar && (self.value(axis[1]).abs() - 1.0).abs() > 1e-9 {
                return Err(self.invalid(
                    At::Key("attitude"),
                    "a planar model can only rotate about the y axis",
                    "use `axis: [0, 1, 0]` or `axis: [0, -1, 0]`",
                ));
            }
            attitude.push((axis, angle));
        }

        let root = match &spec.root {
            None => PartId(0),
            Some(name) => match lookup_body(&self, name, At::Key("root"))? {
                Body::Part(p) => p,
                Body::Ground => {
                    return Err(self.invalid(
                        At::Key("root"),
                        "the root cannot be the ground",
                        "name the main body",
                    ));
                }
            },
        };
        let tree = self.spanning_tree(&parts, &joints, root)?;

        let mut model = Model {
            name: spec.name.clone(),
            description: spec.description.clone(),
            space: spec.space,
            pool: self.pool,
            parameters,
            state,
            scenarios,
            parts,
            joints,
            gravity,
            attitude,
            root,
            tree,
            kinematics: Kinematics::default(),
            spec: spec.clone(),
            source: self.source.cloned(),
            fingerprint: schema_fingerprint(spec),
        };
        model.kinematics = Kinematics::build(&mut model);
        Ok(model)
    }

    fn second_occurrence(&self, section: &str, name: &str) -> Option<(usize, usize)> {
        let src = self.source?;
        let (s, _) = src.find_key(section, 0)?;
        let (first, len) = src.find_quoted(name, s)?;
        src.find_quoted(name, first + len + 1)
            .or(Some((first, len)))
    }

    /// Spanning tree over internal joints (Kruskal, then breadth-first from the root).
    fn spanning_tree(
        &self,
        parts: &[Part],
        joints: &[Joint],
        root: PartId,
    ) -> Result<SpanningTree, ModelError> {
        let mut touched = vec![false; parts.len()];
        for j in joints {
            if let Some(p) = j.parent.part() {
                touched[p.0] = true;
            }
            if let Some(c) = j.child.part() {
                touched[c.0] = true;
            }
        }
        if let Some(p) = touched.iter().position(|t| !t) {
            let name = &parts[p].name;
            return Err(self.invalid(
                At::Item {
                    section: "parts",
                    name,
                    inner: Inner::None,
                },
                format!("part `{name}` is connected to nothing"),
                "add a joint from it to another part, or remove it",
            ));
        }
        let n = parts.len();
        // Kruskal: joints with a coordinate first (they must move parts, so they must be tree
        // edges), then the most constrained joints, so that the loop-closing joints (chords)
        // carry as few reaction unknowns as possible.
        let space_dims = self.spec.space;
        let constrained = |j: &Joint| match space_dims {
            Space::Spatial => 6 - j.dofs.count(),
            Space::Planar => 3 - j.dofs.free().filter(|d| Dof::PLANAR.contains(d)).count(),
        };
        let mut edges: Vec<usize> = (0..joints.len())
            .filter(|&i| !joints[i].is_ground())
            .collect();
        edges.sort_by_key(|&i| {
            (
                joints[i].coordinate.is_none(),
                std::cmp::Reverse(constrained(&joints[i])),
                i,
            )
        });
        let mut sets = petgraph::unionfind::UnionFind::<usize>::new(n);
        let mut in_tree = vec![false; joints.len()];
        let mut adjacency: Vec<Vec<(usize, PartId)>> = vec![Vec::new(); n];
        for i in edges {
            let (Some(a), Some(b)) = (joints[i].parent.part(), joints[i].child.part()) else {
                continue;
            };
            if sets.union(a.0, b.0) {
                in_tree[i] = true;
                adjacency[a.0].push((i, b));
                adjacency[b.0].push((i, a));
            }
        }
        let mut parent_joint = vec![None; n];
        let mut parent = vec![None; n];
        let mut seen = vec![false; n];
        let mut order = vec![root];
        seen[root.0] = true;
        let mut queue: VecDeque<PartId> = VecDeque::from([root]);
        while let Some(p) = queue.pop_front() {
            for &(j, other) in &adjacency[p.0] {
                if !seen[other.0] {
                    seen[other.0] = true;
                    parent_joint[other.0] = Some(JointId(j));
                    parent[other.0] = Some(p);
                    order.push(other);
                    queue.push_back(other);
                }
            }
        }
        if let Some(p) = seen.iter().position(|s| !s) {
            let name = &parts[p].name;
            return Err(self.invalid(
                At::Item { section: "parts", name, inner: Inner::None },
                format!("part `{name}` is not connected to the root part `{}` through joints", parts[root.0].name),
                "every part must hang from the body through joints; contacts alone do not hold a part",
            ));
        }
        let chords: Vec<JointId> = joints
            .iter()
            .enumerate()
            .filter(|(i, j)| !in_tree[*i] && !j.is_ground())
            .map(|(i, _)| JointId(i))
            .collect();
        // A coordinate on a tree joint inside a loop would move one side of the loop only.
        let mut depth = vec![0usize; n];
        for &p in order.iter().skip(1) {
            if let Some(q) = parent[p.0] {
                depth[p.0] = depth[q.0] + 1;
            }
        }
        for &c in &chords {
            let (Some(mut a), Some(mut b)) = (joints[c.0].parent.part(), joints[c.0].child.part())
            else {
                continue;
            };
            while a != b {
                let step = if depth[a.0] >= depth[b.0] {
                    &mut a
                } else {
                    &mut b
                };
                let (Some(j), Some(up)) = (parent_joint[step.0], parent[step.0]) else {
                    break;
                };
                if joints[j.0].coordinate.is_some() {
                    let name = &joints[j.0].name;
                    return Err(self.invalid(
                        At::Item { section: "joints", name, inner: Inner::Key("angle") },
                        format!("the angle of joint `{name}` would open the kinematic loop closed by joint `{}`", joints[c.0].name),
                        "loops keep their nominal geometry (loop closure is not solved yet): put joint angles only on joints outside loops",
                    ));
                }
                *step = up;
            }
        }
        for &c in &chords {
            if joints[c.0].coordinate.is_some() {
                let name = &joints[c.0].name;
                return Err(self.invalid(
                    At::Item { section: "joints", name, inner: Inner::Key("angle") },
                    format!("the angle of joint `{name}` cannot move parts: the joint closes a kinematic loop"),
                    "put the angle on another joint of the loop",
                ));
            }
        }
        for j in joints {
            if j.coordinate.is_some() && j.is_ground() {
                let name = &j.name;
                return Err(self.invalid(
                    At::Item {
                        section: "joints",
                        name,
                        inner: Inner::Key("angle"),
                    },
                    format!(
                        "joint `{name}` connects to the ground, so its angle cannot move parts"
                    ),
                    "the ground does not move: describe the pose with the root's attitude",
                ));
            }
        }
        Ok(SpanningTree {
            order,
            parent_joint,
            parent,
            chords,
        })
    }
}

/// A deterministic hash of a schema (its debug form covers every field and number).
fn schema_fingerprint(spec: &ModelFile) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    format!("{spec:?}").hash(&mut h);
    h.finish()
}

fn norm3(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}
