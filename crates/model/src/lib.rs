//! The model stage of quasistatic: a passively suspended wheeled robot described as data.
//!
//! A model is a graph of rigid parts connected by joints, each joint with its free degrees of
//! freedom; the ground is the implicit fixed part and wheel-ground contacts are joints to it.
//! This crate reads the RON model format ([`schema`]), parses every expression once into a
//! shared symbolic graph ([`expr`]), validates names, joints and geometry with errors that point
//! at the file, line and column ([`ModelError`]), and builds the symbolic kinematics in the
//! body frame ([`kinematics`]).
//!
//! ```
//! let text = r#"
//! Model(
//!     name: "pendulum-free wheel",
//!     space: Planar,
//!     parameters: { "r": 0.1, "m": 1.0 },
//!     state: { "delta": (default: 0.0) },
//!     parts: [
//!         (name: "body", mass: "m", com: [0, 0.3]),
//!         (name: "wheel", mass: 0.5, com: [0, "r"]),
//!     ],
//!     joints: [
//!         (name: "axle", parts: ("body", "wheel"), origin: [0, "r"], dofs: Revolute(Y),
//!          motor: (limit: 2.0)),
//!     ],
//!     contacts: [ (name: "contact", wheel: "wheel", radius: "r", angle: "delta") ],
//! )"#;
//! let model = quasistatic_model::load_str(text, "wheel.ron")?;
//! assert_eq!(model.parts().len(), 2);
//! assert_eq!(model.joints().len(), 2);
//! # Ok::<(), quasistatic_model::ModelError>(())
//! ```

pub mod builder;
mod checks;
pub mod closure;
pub mod dofs;
pub mod error;
pub mod examples;
pub mod expr;
pub mod kinematics;
pub mod model;
pub mod parts;
pub mod schema;
mod validate;

pub use builder::ModelBuilder;
pub use dofs::{Dof, JointDofs};
pub use error::{InvalidKind, Location, ModelError, SourceFile};
pub use expr::{ExprId, ExprPool, Tape};
pub use kinematics::{Kinematics, Pose, PoseEvaluator};
pub use model::{
    Body, Contact, Joint, JointId, Model, Motor, Part, PartId, Scenario, Spring, State,
    StateVariable,
};
pub use schema::{ModelFile, Space};

use validate::Validator;

/// Largest model file read, in bytes (64 MiB): a device or a multi-gigabyte file is refused
/// rather than read into memory.
pub const MAX_FILE_BYTES: u64 = 64 << 20;

/// Reads and validates a model file.
///
/// The file must be a regular file of at most [`MAX_FILE_BYTES`] of UTF-8 text; a leading
/// byte-order mark is accepted.
pub fn load_file(path: impl AsRef<std::path::Path>) -> Result<Model, ModelError> {
    let path = path.as_ref();
    let text = read_text(path)?;
    load_str(&text, &path.display().to_string())
}

/// Reads a text file of at most [`MAX_FILE_BYTES`], refusing anything that is not a regular file.
fn read_text(path: &std::path::Path) -> Result<String, ModelError> {
    quasistatic_files::read_text(path, "a model file", MAX_FILE_BYTES).map_err(|source| {
        ModelError::Io {
            path: path.display().to_string(),
            source,
        }
    })
}

/// Parses and validates a model given as text; `file` names it in errors. A leading UTF-8
/// byte-order mark is ignored.
pub fn load_str(text: &str, file: &str) -> Result<Model, ModelError> {
    load_str_with(text, file, &[])
}

/// [`load_file`] with parameters overridden: each `(name, value)` replaces the definition of a
/// parameter of the file (a design variant without editing the file).
pub fn load_file_with(
    path: impl AsRef<std::path::Path>,
    parameters: &[(String, f64)],
) -> Result<Model, ModelError> {
    let path = path.as_ref();
    let text = read_text(path)?;
    load_str_with(&text, &path.display().to_string(), parameters)
}

/// [`load_str`] with parameters overridden (see [`load_file_with`]). A name that is not a
/// parameter of the file, or a value that is not finite, is an error; parameters defined from
/// an overridden one follow it.
///
/// ```
/// use quasistatic_model::examples::TWO_WHEELS;
/// let weak = quasistatic_model::load_str_with(TWO_WHEELS, "two_wheels.ron", &[("max_trq".into(), 0.5)])?;
/// let limit = weak.motors().next().map(|(_, m)| weak.constant_value(m.limit));
/// assert_eq!(limit, Some(0.5));
/// assert!(quasistatic_model::load_str_with(TWO_WHEELS, "two_wheels.ron", &[("max_tq".into(), 0.5)]).is_err());
/// # Ok::<(), quasistatic_model::ModelError>(())
/// ```
pub fn load_str_with(
    text: &str,
    file: &str,
    parameters: &[(String, f64)],
) -> Result<Model, ModelError> {
    let source = SourceFile {
        name: file.to_string(),
        text: strip_bom(text).to_string(),
    };
    let mut spec = parse_spec(&source)?;
    override_parameters(&mut spec, parameters, file)?;
    Validator::new(&spec, Some(&source)).validate()
}

impl Model {
    /// The same model with parameters overridden (see [`load_str_with`]): a design of a sweep.
    /// The structure (expressions, spanning tree, kinematics, closure plan) is this model's,
    /// shared (see [`Model::structure`]); every check of a value the validation made (finite
    /// values, positive masses and radii, bounded coordinates, non-zero directions,
    /// perpendicular frames, ordered ranges, closed loops) is made again at the new values,
    /// and the default state closed again. Where one fails, the overridden schema is validated
    /// in full from its file's text, so that the error keeps its location.
    ///
    /// ```
    /// use quasistatic_model::examples::TWO_WHEELS;
    /// let base = quasistatic_model::load_str(TWO_WHEELS, "two_wheels.ron")?;
    /// let weak = base.with_parameters(&[("max_trq".into(), 0.5)])?;
    /// let limit = weak.motors().next().map(|(_, m)| weak.constant_value(m.limit));
    /// assert_eq!(limit, Some(0.5));
    /// assert_ne!(weak.fingerprint(), base.fingerprint());
    /// # Ok::<(), quasistatic_model::ModelError>(())
    /// ```
    pub fn with_parameters(&self, parameters: &[(String, f64)]) -> Result<Model, ModelError> {
        let mut spec = self.spec().clone();
        let file = self.source().map_or("<model>", |s| s.name.as_str());
        override_parameters(&mut spec, parameters, file)?;
        // The structure is the same for every value of the parameters: only the checks of
        // values, the closure's choice of angles and the default state are made again. Where
        // one of them comes out otherwise, the schema is validated in full, for its error.
        match self.rebound(spec) {
            Ok(model) => Ok(model),
            Err(spec) => Validator::new(&spec, self.source()).validate(),
        }
    }
}

/// Replaces parameter definitions of `spec` by numbers.
fn override_parameters(
    spec: &mut ModelFile,
    parameters: &[(String, f64)],
    file: &str,
) -> Result<(), ModelError> {
    for (name, value) in parameters {
        let invalid = |kind: InvalidKind, message: String, help: String| ModelError::Invalid {
            kind,
            location: None,
            message,
            help: Some(help),
            src: None,
            span: None,
        };
        if spec.parameters.get(name).is_none() {
            let names: Vec<&str> = spec.parameters.iter().map(|(n, _)| n.as_str()).collect();
            let help = match expr::did_you_mean(name, names.iter().copied()) {
                Some(s) => format!("did you mean `{s}`?"),
                None if names.is_empty() => "the model file defines no parameters".into(),
                None => format!("the parameters are: {}", names.join(", ")),
            };
            return Err(invalid(
                InvalidKind::UnknownName,
                format!("{file}: the parameter override `{name}` names no parameter of the model"),
                help,
            ));
        }
        if !value.is_finite() {
            return Err(invalid(
                InvalidKind::BadValue,
                format!("{file}: the parameter override `{name}` is {value}"),
                "give a finite number".into(),
            ));
        }
        spec.parameters
            .insert(name, schema::ExprSrc::Number(*value));
    }
    Ok(())
}

fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// Validates a model given in schema form (a builder's output); errors carry no file location.
pub fn from_spec(spec: &ModelFile) -> Result<Model, ModelError> {
    Validator::new(spec, None).validate()
}

/// Parses a model file's text into its schema form without validating it (for tools that edit
/// models in code); `file` names it in errors.
pub fn parse_str(text: &str, file: &str) -> Result<ModelFile, ModelError> {
    parse_spec(&SourceFile {
        name: file.to_string(),
        text: strip_bom(text).to_string(),
    })
}

fn parse_spec(source: &SourceFile) -> Result<ModelFile, ModelError> {
    let options =
        ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    options.from_str::<ModelFile>(&source.text).map_err(|e| {
        let pos = e.span.start;
        let offset = source.offset_of(pos.line, pos.col);
        let end = source
            .offset_of(e.span.end.line, e.span.end.col)
            .max(offset + 1);
        let message = e.code.to_string();
        let help = syntax_help(&message).or_else(|| {
            quasistatic_files::source::syntax_hint(&source.text, offset, &message).map(Into::into)
        });
        let location = source.location(offset, end - offset);
        let (src, span) = source.excerpt(offset, end - offset);
        ModelError::Syntax {
            location,
            message: message.trim_end_matches('.').to_string(),
            help,
            src,
            span,
        }
    })
}

fn syntax_help(message: &str) -> Option<String> {
    if message.contains("Unexpected field") || message.contains("unknown field") {
        Some(
            "check the spelling of the field; the schema is in the README's model format section"
                .into(),
        )
    } else if message.contains("variant") {
        Some("check the spelling: degrees of freedom are Tx Ty Tz Rx Ry Rz; joint kinds are Revolute(Y), Spherical, Universal(Y, Z), ...".into())
    } else if message.contains("missing field") || message.contains("Unexpected missing field") {
        Some("add the field; see the README's model format section".into())
    } else {
        None
    }
}
