//! Validation: turns a schema ([`ModelFile`]) into a [`Model`], with errors that point at the
//! file, line and column.
//!
//! [`Validator::validate`] checks one section after the other: parameters, state variables and
//! named states (`parameters.rs`), part names (`parts.rs`), joints with their motors, springs
//! and angles (`joints.rs`), the parts' masses and centres (`parts.rs`: after the joints, which
//! give a massless part its default centre), contacts (`contacts.rs`), gravity and the root's
//! attitude (`world.rs`), then the root and the spanning tree (`tree.rs`), and after the kinematics the loop closure
//! (`loops.rs`).
//! This file holds the helpers they share: error locations, scalars, vectors and directions.
//!
//! The order of the sections is also the order in which nodes enter the expression pool. Node
//! ids order the operands of sums and products, so they fix the printed expressions and the
//! order of floating-point operations: keep the order of the sections and of the checks in
//! them.

use crate::error::{InvalidKind, ModelError, SourceFile};
use crate::expr::{self, ExprError, ExprId, ExprPool};
use crate::kinematics::Kinematics;
use crate::model::{MAX_COORDINATE, MIN_DIRECTION, Model, PartId, Vec3};
use crate::schema::{ExprSrc, ModelFile, Space};
use std::collections::HashMap;

mod contacts;
mod joints;
mod loops;
mod parameters;
mod parts;
mod tree;
mod values;
mod world;

use crate::checks::{Rule, ValueCheck, ValueChecks};

/// Turns a schema into a validated model. `source` gives error locations.
pub(crate) struct Validator<'a> {
    spec: &'a ModelFile,
    source: Option<&'a SourceFile>,
    pool: ExprPool,
    names: HashMap<String, ExprId>,
    /// Values of the symbols validated so far: parameters at their values, state variables at
    /// their defaults (NaN until declared).
    symbol_values: Vec<f64>,
    /// The parts by name, once their names are checked.
    part_index: HashMap<&'a str, PartId>,
    /// Every check of a value made so far, for the designs of the model (`values.rs`).
    checks: Vec<ValueCheck>,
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

/// What an error points at inside an item.
#[derive(Clone, Copy)]
enum Inner<'a> {
    /// The item's name.
    None,
    /// A quoted value after the name (a part a joint names).
    Quoted(&'a str),
    /// A key after the name (`mass`, `origin`, `motor` ...).
    Key(&'a str),
}

impl<'a> At<'a> {
    /// The item `name` of `section`.
    fn item(section: &'a str, name: &'a str) -> Self {
        At::Item {
            section,
            name,
            inner: Inner::None,
        }
    }

    /// The key `key` of the item `name` of `section`.
    fn item_key(section: &'a str, name: &'a str, key: &'a str) -> Self {
        At::Item {
            section,
            name,
            inner: Inner::Key(key),
        }
    }

    /// The quoted value `value` in the item `name` of `section`.
    fn item_quoted(section: &'a str, name: &'a str, value: &'a str) -> Self {
        At::Item {
            section,
            name,
            inner: Inner::Quoted(value),
        }
    }
}

impl<'a> Validator<'a> {
    pub(crate) fn new(spec: &'a ModelFile, source: Option<&'a SourceFile>) -> Self {
        Validator {
            spec,
            source,
            pool: ExprPool::new(),
            names: HashMap::new(),
            symbol_values: Vec::new(),
            part_index: HashMap::new(),
            checks: Vec::new(),
        }
    }

    /// Validates the model, section by section (see the module documentation).
    pub(crate) fn validate(mut self) -> Result<Model, ModelError> {
        let spec = self.spec;
        let parameters = self.parameters()?;
        let state = self.state_variables()?;
        let scenarios = self.named_states(&state)?;
        self.part_names()?;
        self.joint_names()?;
        let mut joints = self.joints()?;
        let parts = self.parts(&joints)?;
        self.contacts(&parts, &mut joints)?;
        let gravity = self.gravity()?;
        let attitude = self.attitude()?;
        let root = self.root()?;
        let tree = self.spanning_tree(&parts, &joints, root)?;
        let mut model = Model {
            name: spec.name.clone(),
            description: spec.description.clone(),
            space: spec.space,
            pool: std::sync::Arc::new(std::mem::take(&mut self.pool)),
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
            closure: Default::default(),
            spec: spec.clone(),
            source: self.source.cloned().map(std::sync::Arc::new),
            fingerprint: 0,
            state_names: spec.state.iter().map(|(name, _)| name.clone()).collect(),
            checks: std::sync::Arc::new(ValueChecks::empty()),
        };
        model.kinematics = Kinematics::build(&mut model);
        self.loops(&mut model)?;
        let shape = shape_fingerprint(spec);
        model.fingerprint = schema_fingerprint(shape, spec);
        let checks = std::mem::take(&mut self.checks);
        let loop_parameters = (0..model.parameters.len())
            .filter(|&p| {
                model
                    .closure
                    .groups
                    .iter()
                    .any(|g| g.tape.reads_parameter(p))
            })
            .collect();
        model.checks = std::sync::Arc::new(ValueChecks::new(
            &model.pool,
            &model.parameter_values(),
            checks,
            shape,
            loop_parameters,
        ));
        Ok(model)
    }

    /// The identity frame. Its numbers 0 and 1 enter the pool when the joints are validated.
    fn identity(&mut self) -> [Vec3; 3] {
        let zero = self.pool.zero();
        let one = self.pool.one();
        [[one, zero, zero], [zero, one, zero], [zero, zero, one]]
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

    /// The second item named `name` of `section` (the first when there is only one), for
    /// duplicate names.
    fn second_occurrence(&self, section: &str, name: &str) -> Option<(usize, usize)> {
        let src = self.source?;
        let (s, _) = src.find_key(section, 0)?;
        let (first, len) = src.find_quoted(name, s)?;
        src.find_quoted(name, first + len + 1)
            .or(Some((first, len)))
    }

    /// An error of kind `kind` at `at`; an empty `help` gives none.
    fn invalid(
        &self,
        kind: InvalidKind,
        at: At,
        message: impl Into<String>,
        help: impl Into<String>,
    ) -> ModelError {
        self.invalid_span(kind, self.span(at), message, help)
    }

    /// An error of kind `kind` at a byte span of the file, if there is a file.
    fn invalid_span(
        &self,
        kind: InvalidKind,
        span: Option<(usize, usize)>,
        message: impl Into<String>,
        help: impl Into<String>,
    ) -> ModelError {
        let help = help.into();
        let help = (!help.is_empty()).then_some(help);
        match (self.source, span) {
            (Some(src), Some((off, len))) => {
                let (excerpt, span) = src.excerpt(off, len);
                ModelError::Invalid {
                    kind,
                    location: Some(src.location(off, len)),
                    message: message.into(),
                    help,
                    src: Some(excerpt),
                    span: Some(span),
                }
            }
            _ => ModelError::Invalid {
                kind,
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
                    return Err(self.invalid(
                        InvalidKind::BadValue,
                        at,
                        format!("{what} is {v}"),
                        "give a finite number",
                    ));
                }
                return Ok(self.pool.constant(*v));
            }
            ExprSrc::Text(text) => {
                // The name table is lent to the parser, not copied: a copy per expression made
                // validation quadratic in the size of the model.
                let names = std::mem::take(&mut self.names);
                let parsed = expr::parse(text, &mut self.pool, &names);
                self.names = names;
                parsed.map_err(|e| self.expr_error(text, &e, at, what))?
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
                InvalidKind::BadValue,
                at,
                format!("{what} evaluates to {v}{when}"),
                "the value must be a finite number: look for a division by zero, the square root or logarithm of a negative number, asin or acos outside [-1, 1], or a number too large",
            ));
        }
        self.checks.push(ValueCheck::Finite(e));
        Ok(e)
    }

    /// A scalar made of numbers and parameters only, checked by `rule`; returns it and its
    /// value. Every property of the robot that must be positive or non-negative goes through
    /// here.
    fn constant_scalar(
        &mut self,
        src: &ExprSrc,
        at: At,
        what: &str,
        rule: Rule,
    ) -> Result<(ExprId, f64), ModelError> {
        let e = self.scalar(src, at, what)?;
        let dependent = self.pool.depends_on_state(e);
        if dependent && rule != Rule::Material {
            return Err(self.invalid(
                InvalidKind::StateDependent,
                at,
                format!("{what} depends on the state"),
                "it is a property of the robot: write it with numbers and parameters only",
            ));
        }
        let v = self.value(e);
        if dependent || !rule.admits(v) {
            let kind = if dependent {
                InvalidKind::StateDependent
            } else {
                InvalidKind::BadValue
            };
            return Err(self.invalid(kind, at, format!("{what} is {v}"), rule.help()));
        }
        self.checks.push(ValueCheck::Rule(e, rule));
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
        self.invalid_span(e.kind, inside.or(self.span(at)), message, help)
    }

    /// A point: three components, two (x, z) in planar models.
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
                InvalidKind::BadValue,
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
                InvalidKind::BadValue,
                at,
                format!("{what} has a component of {big}"),
                format!("coordinates are limited to {MAX_COORDINATE:e} (SI units), which keeps the equilibrium inside floating-point range"),
            ));
        }
        self.checks.push(ValueCheck::Coordinates(v));
        Ok(v)
    }

    /// A direction: always three components, also in planar models.
    fn direction(&mut self, src: &[ExprSrc], at: At, what: &str) -> Result<Vec3, ModelError> {
        if src.len() != 3 {
            return Err(self.invalid(
                InvalidKind::BadValue,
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
        let length = norm3(self.values(v));
        if !(MIN_DIRECTION..=MAX_COORDINATE).contains(&length) {
            let kind = if length < MIN_DIRECTION {
                InvalidKind::Degenerate
            } else {
                InvalidKind::BadValue
            };
            return Err(self.invalid(
                kind,
                at,
                format!("{what} has length {length}"),
                "give a direction with a length between 1e-9 and 1e6, such as [0, 1, 0]",
            ));
        }
        self.checks.push(ValueCheck::Direction(v));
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
                InvalidKind::BadName,
                at,
                format!("{what} name `{name}` is not an identifier"),
                "use letters, digits and underscores, starting with a letter",
            ));
        }
        Ok(())
    }
}

/// A deterministic hash of a schema (its debug form covers every field and number): of its
/// [shape](shape_fingerprint) and its parameters, so that a design's is found from its
/// parameters alone.
pub(crate) fn schema_fingerprint(shape: u64, spec: &ModelFile) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    shape.hash(&mut h);
    format!("{:?}", spec.parameters).hash(&mut h);
    h.finish()
}

/// A deterministic hash of a schema but for its parameters section.
fn shape_fingerprint(spec: &ModelFile) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut shape = spec.clone();
    shape.parameters = Default::default();
    let mut h = std::collections::hash_map::DefaultHasher::new();
    format!("{shape:?}").hash(&mut h);
    h.finish()
}

fn norm3(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[cfg(test)]
mod tests;
