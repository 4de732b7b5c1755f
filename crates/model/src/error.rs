//! Errors of the model stage, with file, line and column and a hint, rendered by miette.

use miette::{Diagnostic, NamedSource, SourceSpan};
use thiserror::Error;

/// Where in a model file something is: the file, the 1-based line and column, and the span.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// File name as given to the loader (`<memory>` for strings and builders).
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in characters).
    pub column: usize,
    /// Byte offset of the start.
    pub offset: usize,
    /// Length in bytes.
    pub len: usize,
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.column)
    }
}

/// What a [`ModelError::Invalid`] is about, for callers that act on the kind of mistake rather
/// than show the message (which names the part, joint or variable).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum InvalidKind {
    /// A name that is not declared: a part, a state variable, a name or a function in an
    /// expression.
    UnknownName,
    /// A name given twice: two parts, two joints or contacts, a parameter that is also a state
    /// variable.
    DuplicateName,
    /// A name that is not an identifier, or that is reserved (`ground`, `pi`, a function).
    BadName,
    /// A value that is not a finite number, out of its range, negative where it must not be,
    /// missing, or a list of the wrong length.
    BadValue,
    /// An expression that does not parse: a syntax error, or nesting too deep.
    Expression,
    /// Geometry without a direction: a zero axis, parallel or non-orthogonal frame axes.
    Degenerate,
    /// A property of the robot (a mass, a radius, a motor limit, material data, an attitude
    /// axis) that depends on the state.
    StateDependent,
    /// The shape of the part graph: no parts, a part connected to nothing or not to the root, a
    /// joint from a part to itself, the ground as a wheel or as the root, a joint angle that
    /// cannot move parts (on a loop or on a joint to the ground).
    Structure,
    /// Freedoms: a motor, spring or angle on a constrained or ambiguous axis, a motor and a
    /// spring on one axis, a universal joint about one axis twice, or motion out of the plane
    /// of a planar model (a joint freedom, a frame, an attitude or wheel axis).
    Dofs,
    /// A misuse of [`ModelBuilder`](crate::ModelBuilder), such as naming a joint that does not
    /// exist.
    Builder,
}

/// An error of the model stage.
#[derive(Debug, Error, Diagnostic)]
#[non_exhaustive]
pub enum ModelError {
    /// The file could not be read.
    #[error("cannot read model file {path}: {source}")]
    #[diagnostic(
        code(quasistatic::model::io),
        help("check the path and the file's permissions")
    )]
    Io {
        /// The path.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },

    /// The file is not valid RON for the schema (a syntax error, an unknown field or variant).
    #[error("{location}: {message}")]
    #[diagnostic(code(quasistatic::model::syntax))]
    Syntax {
        /// Where.
        location: Location,
        /// What.
        message: String,
        /// How to fix it.
        #[help]
        help: Option<String>,
        /// The file, for the excerpt.
        #[source_code]
        src: NamedSource<String>,
        /// The span to underline.
        #[label("here")]
        span: SourceSpan,
    },

    /// The file is well-formed but the model is inconsistent (unknown names, bad joints ...).
    #[error("{}{message}", location.as_ref().map(|l| format!("{l}: ")).unwrap_or_default())]
    #[diagnostic(code(quasistatic::model::invalid))]
    Invalid {
        /// What kind of mistake (see also [`ModelError::invalid_kind`]).
        kind: InvalidKind,
        /// Where, when the model came from a file.
        location: Option<Location>,
        /// What, naming the part, joint or variable.
        message: String,
        /// How to fix it.
        #[help]
        help: Option<String>,
        /// The file, for the excerpt.
        #[source_code]
        src: Option<NamedSource<String>>,
        /// The span to underline.
        #[label("here")]
        span: Option<SourceSpan>,
    },

    /// A state is unusable: an unknown variable, a value that is not a finite number, or a
    /// configuration whose geometry is degenerate.
    #[error("invalid state: {message}")]
    #[diagnostic(code(quasistatic::model::state))]
    State {
        /// What, naming the variable, part or joint.
        message: String,
        /// How to fix it.
        #[help]
        help: Option<String>,
    },
}

impl ModelError {
    /// A state error with a hint.
    pub fn state(message: impl Into<String>, help: impl Into<String>) -> Self {
        ModelError::State {
            message: message.into(),
            help: Some(help.into()),
        }
    }

    /// The kind of an [`ModelError::Invalid`] error; none for the other variants.
    ///
    /// ```
    /// use quasistatic_model::{InvalidKind, ModelBuilder, Space};
    /// let e = ModelBuilder::new("m", Space::Planar).build().unwrap_err();
    /// assert_eq!(e.invalid_kind(), Some(InvalidKind::Structure)); // no parts
    /// ```
    pub fn invalid_kind(&self) -> Option<InvalidKind> {
        match self {
            ModelError::Invalid { kind, .. } => Some(*kind),
            _ => None,
        }
    }

    /// The location, when the error has one.
    pub fn location(&self) -> Option<&Location> {
        match self {
            ModelError::Syntax { location, .. } => Some(location),
            ModelError::Invalid { location, .. } => location.as_ref(),
            _ => None,
        }
    }
}

/// The widest line an error excerpt shows, in bytes; a longer one is cut to a window around
/// the span.
pub use quasistatic_files::source::EXCERPT_WIDTH;

/// The text of a model file with its name, to turn byte offsets into locations.
#[derive(Debug, Clone)]
pub struct SourceFile {
    /// File name.
    pub name: String,
    /// Contents.
    pub text: String,
}

impl SourceFile {
    /// Line and column of a byte offset.
    pub fn location(&self, offset: usize, len: usize) -> Location {
        let at = quasistatic_files::source::position(&self.text, offset);
        Location {
            file: self.name.clone(),
            line: at.line,
            column: at.column,
            offset: at.offset,
            len: len.max(1),
        }
    }

    /// Byte offset of a 1-based line and column.
    pub fn offset_of(&self, line: usize, column: usize) -> usize {
        quasistatic_files::source::offset_of(&self.text, line, column)
    }

    /// The first quoted occurrence of `text` at or after byte `from`, as the span of the
    /// string's contents.
    pub fn find_quoted(&self, text: &str, from: usize) -> Option<(usize, usize)> {
        let needle = format!("\"{text}\"");
        let from = from.min(self.text.len());
        self.text
            .get(from..)?
            .find(&needle)
            .map(|i| (from + i + 1, text.len()))
    }

    /// The first occurrence of `key:` at or after byte `from`.
    pub fn find_key(&self, key: &str, from: usize) -> Option<(usize, usize)> {
        quasistatic_files::source::find_key(&self.text, key, from)
    }

    /// A named source for miette excerpts: the whole text.
    pub fn named(&self) -> NamedSource<String> {
        NamedSource::new(&self.name, self.text.clone())
    }

    /// The excerpt miette shows for the span `(offset, len)`, and the span in it: the file's
    /// text with every line but the span's and its two neighbours on each side emptied, and
    /// lines longer than [`EXCERPT_WIDTH`] cut to a window around the span (marked `…`), so
    /// that line numbers stay right and an error on a line of ten million values prints a
    /// short message quickly (it printed 20 MB); see [`quasistatic_files::source::excerpt`].
    pub fn excerpt(&self, offset: usize, len: usize) -> (NamedSource<String>, SourceSpan) {
        let e = quasistatic_files::source::excerpt(&self.text, offset, len);
        (
            NamedSource::new(&self.name, e.text),
            (e.offset, e.len).into(),
        )
    }
}
