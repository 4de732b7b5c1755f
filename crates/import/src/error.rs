//! Errors of the import, each located in the description it comes from (file, line, column)
//! with what is wrong and how to fix it.

use miette::Diagnostic;
use thiserror::Error;

/// Where in a description file something is.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Place {
    /// The file, as given (an included file by its resolved path).
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
}

impl std::fmt::Display for Place {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.column)
    }
}

/// An error of the import.
#[derive(Debug, Error, Diagnostic)]
#[non_exhaustive]
pub enum ImportError {
    /// A file could not be read (missing, not a regular file, too large, not UTF-8).
    #[error("cannot read {path}: {source}")]
    #[diagnostic(
        code(quasistatic::import::io),
        help("check the path and the file's permissions")
    )]
    Io {
        /// The path.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The text is not well-formed XML.
    #[error("{place}: malformed XML: {message}")]
    #[diagnostic(code(quasistatic::import::xml), help("{hint}"))]
    Xml {
        /// Where.
        place: Place,
        /// What the XML parser says.
        message: String,
        /// How to fix it.
        hint: String,
    },
    /// The description is well-formed but wrong or unsupported where it matters: an unknown
    /// joint type, a missing link, a bad number, an unresolved include or macro.
    #[error("{place}: {message}")]
    #[diagnostic(code(quasistatic::import::invalid), help("{hint}"))]
    Invalid {
        /// Where.
        place: Place,
        /// What is wrong.
        message: String,
        /// How to fix it.
        hint: String,
    },
    /// A problem with the whole description or with the options (no wheels found, a root link
    /// that does not exist, a glob that matches nothing).
    #[error("{message}")]
    #[diagnostic(code(quasistatic::import::mechanism), help("{hint}"))]
    Mechanism {
        /// What is wrong.
        message: String,
        /// How to fix it.
        hint: String,
    },
    /// The model written from the description does not load (a bug of the importer or a
    /// mechanism the model language cannot express); the text is kept for inspection.
    #[error("the imported model does not load: {message}")]
    #[diagnostic(
        code(quasistatic::import::model),
        help("this is a limitation of the importer: report it with the description file")
    )]
    Model {
        /// The model error, as text.
        message: String,
        /// The model text that failed.
        text: String,
    },
}

impl ImportError {
    /// A located error.
    pub(crate) fn at(place: Place, message: impl Into<String>, hint: impl Into<String>) -> Self {
        ImportError::Invalid {
            place,
            message: message.into(),
            hint: hint.into(),
        }
    }

    /// An error about the whole mechanism or the options.
    pub(crate) fn mechanism(message: impl Into<String>, hint: impl Into<String>) -> Self {
        ImportError::Mechanism {
            message: message.into(),
            hint: hint.into(),
        }
    }

    /// This error with a hint naming the packages whose includes were left out (see
    /// [`crate::Mechanism::missing_packages`]): the part of the mechanism it misses may be in
    /// them.
    pub(crate) fn with_missing_packages(self, missing: &[String]) -> Self {
        if missing.is_empty() {
            return self;
        }
        let list = missing
            .iter()
            .map(|m| format!("`{m}`"))
            .collect::<Vec<_>>()
            .join(", ");
        let more = format!(
            "; the includes of packages {list} were left out because they are not found: if the mechanism is in them, give each with --package NAME=DIR"
        );
        match self {
            ImportError::Invalid {
                place,
                message,
                hint,
            } => ImportError::Invalid {
                place,
                message,
                hint: hint + &more,
            },
            ImportError::Mechanism { message, hint } => ImportError::Mechanism {
                message,
                hint: hint + &more,
            },
            other => other,
        }
    }

    /// The place of a located error.
    pub fn place(&self) -> Option<&Place> {
        match self {
            ImportError::Xml { place, .. } | ImportError::Invalid { place, .. } => Some(place),
            _ => None,
        }
    }

    /// The hint, when there is one.
    pub fn hint(&self) -> Option<&str> {
        match self {
            ImportError::Xml { hint, .. }
            | ImportError::Invalid { hint, .. }
            | ImportError::Mechanism { hint, .. } => Some(hint),
            _ => None,
        }
    }
}
