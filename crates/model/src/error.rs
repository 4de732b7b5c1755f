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
pub const EXCERPT_WIDTH: usize = 160;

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
        let mut offset = offset.min(self.text.len());
        while !self.text.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
        let column = before[line_start..].chars().count() + 1;
        Location {
            file: self.name.clone(),
            line,
            column,
            offset,
            len: len.max(1),
        }
    }

    /// Byte offset of a 1-based line and column.
    pub fn offset_of(&self, line: usize, column: usize) -> usize {
        let mut offset = 0;
        for (i, l) in self.text.split_inclusive('\n').enumerate() {
            if i + 1 == line {
                return offset
                    + l.char_indices()
                        .nth(column.saturating_sub(1))
                        .map(|(b, _)| b)
                        .unwrap_or(l.len());
            }
            offset += l.len();
        }
        self.text.len()
    }

    /// The first quoted occurrence of `text` at or after byte `from`, as the span of the
    /// string's contents.
    pub fn find_quoted(&self, text: &str, from: usize) -> Option<(usize, usize)> {
        let needle = format!("\"{text}\"");
        let from = from.min(self.text.len());
        self.text[from..]
            .find(&needle)
            .map(|i| (from + i + 1, text.len()))
    }

    /// The first occurrence of `key:` at or after byte `from`.
    pub fn find_key(&self, key: &str, from: usize) -> Option<(usize, usize)> {
        let from = from.min(self.text.len());
        let hay = &self.text[from..];
        let mut start = 0;
        while let Some(i) = hay[start..].find(key) {
            let at = start + i;
            let before_ok = at == 0
                || !hay.as_bytes()[at - 1].is_ascii_alphanumeric()
                    && hay.as_bytes()[at - 1] != b'_';
            let after = hay[at + key.len()..].trim_start();
            if before_ok && after.starts_with(':') {
                return Some((from + at, key.len()));
            }
            start = at + key.len();
        }
        None
    }

    /// A named source for miette excerpts: the whole text.
    pub fn named(&self) -> NamedSource<String> {
        NamedSource::new(&self.name, self.text.clone())
    }

    /// The excerpt miette shows for the span `(offset, len)`, and the span in it: the file's
    /// text with every line but the span's and its two neighbours on each side emptied, and
    /// lines longer than [`EXCERPT_WIDTH`] cut to a window around the span (marked `…`), so
    /// that line numbers stay right and an error on a line of ten million values prints a
    /// short message quickly (it printed 20 MB).
    pub fn excerpt(&self, offset: usize, len: usize) -> (NamedSource<String>, SourceSpan) {
        let text = &self.text;
        let floor = |mut i: usize, s: &str| {
            i = i.min(s.len());
            while !s.is_char_boundary(i) {
                i -= 1;
            }
            i
        };
        let ceil = |mut i: usize, s: &str| {
            i = i.min(s.len());
            while !s.is_char_boundary(i) {
                i += 1;
            }
            i
        };
        let offset = floor(offset, text);
        let end = ceil(offset.saturating_add(len.max(1)), text);
        let span_line = text[..offset].matches('\n').count();
        let mut out = String::new();
        let mut span = (0, 1);
        let mut start = 0;
        for (i, line) in text.split_inclusive('\n').enumerate() {
            let content = line.strip_suffix('\n').unwrap_or(line);
            let newline = &line[content.len()..];
            if i + 2 >= span_line && i <= span_line + 2 {
                if i == span_line {
                    let (at, to) = (offset - start, (end - start).min(content.len()));
                    let (a, b) = if content.len() <= EXCERPT_WIDTH {
                        (0, content.len())
                    } else {
                        let half = EXCERPT_WIDTH / 2;
                        (
                            floor(at.saturating_sub(half), content),
                            ceil(to.max(at) + half, content),
                        )
                    };
                    if a > 0 {
                        out.push('…');
                    }
                    let base = out.len();
                    out.push_str(&content[a..b]);
                    span = (base + at - a, to.saturating_sub(at).clamp(1, b - at + 1));
                    if b < content.len() {
                        out.push('…');
                    }
                } else if content.len() <= EXCERPT_WIDTH {
                    out.push_str(content);
                } else {
                    out.push_str(&content[..floor(EXCERPT_WIDTH, content)]);
                    out.push('…');
                }
            }
            out.push_str(newline);
            start += line.len();
        }
        let span = (
            span.0.min(out.len()),
            span.1.min(out.len() - span.0.min(out.len())).max(1),
        );
        (NamedSource::new(&self.name, out), span.into())
    }
}
