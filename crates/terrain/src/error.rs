//! Errors of the terrain crate, with file, line and column and a hint, rendered by miette.

use miette::{Diagnostic, NamedSource, SourceSpan};
use quasistatic_files::source;
use thiserror::Error;

/// Where in a terrain file, CSV file or command-line argument something is: the file, the
/// 1-based line and column, and the byte span.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// File name as given to the loader (`<memory>` for strings, `--terrain` for an argument).
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in characters).
    pub column: usize,
    /// Byte offset of the start.
    pub offset: usize,
    /// Length in bytes (at least 1).
    pub len: usize,
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.column)
    }
}

/// An error of the terrain crate.
#[derive(Debug, Error, Diagnostic)]
#[non_exhaustive]
pub enum TerrainError {
    /// A file could not be read: missing, not a regular file, too large, not UTF-8.
    #[error("cannot read terrain file {path}: {source}")]
    #[diagnostic(
        code(quasistatic::terrain::io),
        help("check the path (paths in a terrain file are relative to that file's directory)")
    )]
    Io {
        /// The path.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },

    /// A terrain file is not valid RON for the schema (a syntax error, an unknown kind or
    /// field, a missing field).
    #[error("{location}: {message}")]
    #[diagnostic(code(quasistatic::terrain::syntax))]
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

    /// A terrain is well-formed but unusable: a value that is not finite or out of its range,
    /// a ragged or non-numeric CSV row, a profile whose x decreases, a grid that is too large.
    #[error("{}{message}", location.as_ref().map(|l| format!("{l}: ")).unwrap_or_default())]
    #[diagnostic(code(quasistatic::terrain::invalid))]
    Invalid {
        /// Where, when the terrain came from a file.
        location: Option<Location>,
        /// What, naming the field, row or line.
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

    /// A command-line terrain shorthand (`step:at=0.5,height=0.1`) is malformed: an unknown
    /// kind or key, a missing key, a value that is not a number.
    #[error("invalid terrain `{}`: {message}", source::quote(.arg, source::QUOTE_WIDTH))]
    #[diagnostic(code(quasistatic::terrain::shorthand))]
    Shorthand {
        /// The argument as given.
        arg: String,
        /// What.
        message: String,
        /// How to fix it.
        #[help]
        help: Option<String>,
        /// The argument, for the excerpt.
        #[source_code]
        src: NamedSource<String>,
        /// The span to underline.
        #[label("here")]
        span: SourceSpan,
    },

    /// A point at which the terrain is not defined (outside a profile or a height map).
    #[error("the point (x = {x} m, y = {y} m) is off the terrain, which is defined for {extent}")]
    #[diagnostic(
        code(quasistatic::terrain::off_terrain),
        help("keep the rover on the terrain, or extend the profile or height map")
    )]
    OffTerrain {
        /// x of the point, m.
        x: f64,
        /// y of the point, m.
        y: f64,
        /// The terrain's extent, e.g. `x in [0, 2] m`.
        extent: String,
    },

    /// A wheel-terrain contact cannot be computed: a wheel input that is not finite, a zero or
    /// vertical axle, a non-positive radius, or a wheel plane whose section of the terrain is
    /// not a curve this crate can follow.
    #[error("wheel contact: {message}")]
    #[diagnostic(code(quasistatic::terrain::contact))]
    Contact {
        /// What.
        message: String,
        /// How to fix it.
        #[help]
        help: Option<String>,
    },
}

impl TerrainError {
    /// The location, when the error has one.
    pub fn location(&self) -> Option<&Location> {
        match self {
            TerrainError::Syntax { location, .. } => Some(location),
            TerrainError::Invalid { location, .. } => location.as_ref(),
            _ => None,
        }
    }

    /// An invalid-terrain error without a location.
    pub(crate) fn invalid(message: impl Into<String>, help: impl Into<String>) -> Self {
        TerrainError::Invalid {
            location: None,
            message: message.into(),
            help: Some(help.into()),
            src: None,
            span: None,
        }
    }

    /// A contact error with a hint.
    pub(crate) fn contact(message: impl Into<String>, help: impl Into<String>) -> Self {
        TerrainError::Contact {
            message: message.into(),
            help: Some(help.into()),
        }
    }
}

/// The text of a file with its name, to turn byte offsets into locations and to attach an
/// excerpt to an error.
#[derive(Debug, Clone)]
pub(crate) struct SourceText<'a> {
    /// File name.
    pub name: &'a str,
    /// Contents.
    pub text: &'a str,
}

impl SourceText<'_> {
    /// Line and column of a byte span.
    pub fn location(&self, offset: usize, len: usize) -> Location {
        let at = source::position(self.text, offset);
        Location {
            file: self.name.to_string(),
            line: at.line,
            column: at.column,
            offset: at.offset,
            len: len.max(1),
        }
    }

    /// Byte offset of a 1-based line and column (in characters).
    pub fn offset_of(&self, line: usize, column: usize) -> usize {
        source::offset_of(self.text, line, column)
    }

    /// The first occurrence of `key:` (as a whole word) at or after byte `from`.
    pub fn find_key(&self, key: &str, from: usize) -> Option<(usize, usize)> {
        source::find_key(self.text, key, from)
    }

    /// An invalid-terrain error at a byte span.
    pub fn invalid_at(
        &self,
        offset: usize,
        len: usize,
        message: impl Into<String>,
        help: impl Into<String>,
    ) -> TerrainError {
        let location = self.location(offset, len);
        let (src, span) = self.excerpt(location.offset, location.len);
        TerrainError::Invalid {
            span: Some(span),
            location: Some(location),
            message: message.into(),
            help: Some(help.into()),
            src: Some(src),
        }
    }

    /// The excerpt miette shows for the span `(offset, len)`, and the span in it: a bounded
    /// window of the file around the span ([`source::excerpt`]), so that an error on a line of
    /// ten million values does not print the line.
    pub fn excerpt(&self, offset: usize, len: usize) -> (NamedSource<String>, SourceSpan) {
        let e = source::excerpt(self.text, offset, len);
        (
            NamedSource::new(self.name, e.text),
            (e.offset, e.len).into(),
        )
    }
}

/// The candidate closest to `name` in edit distance (a transposition counts as one edit), ignoring ASCII case, when it is close
/// enough to be a likely typo (at most a third of the longer name's length, but always one
/// edit). Ties go to the earlier candidate, so the answer is the same on every run.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let lower = name.to_ascii_lowercase();
    let length = name.chars().count();
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        // The distance is at least the difference of the lengths, more than the limit when
        // `name` is over twice as long: a huge token is not compared character by character.
        if length > 2 * c.chars().count() + 1 {
            continue;
        }
        let d = strsim::osa_distance(&lower, &c.to_ascii_lowercase());
        let limit = (name.len().max(c.len()) / 3).max(1);
        if d <= limit && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}

/// A token of the user's input (a name, a key, a value) as a message quotes it: at most
/// [`source::QUOTE_WIDTH`] characters, so that a field of ten million characters is not
/// repeated in full.
pub(crate) fn quoted(token: &str) -> std::borrow::Cow<'_, str> {
    source::quote(token, source::QUOTE_WIDTH)
}

/// The name a shorthand's source has in diagnostics.
const ARG_NAME: &str = "--terrain";

/// A shorthand error at a byte span of the argument.
pub(crate) fn shorthand_error(
    arg: &str,
    (offset, len): (usize, usize),
    message: String,
    help: String,
) -> TerrainError {
    let (src, span) = SourceText {
        name: ARG_NAME,
        text: arg,
    }
    .excerpt(offset, len);
    TerrainError::Shorthand {
        arg: arg.to_string(),
        message,
        help: Some(help),
        src,
        span,
    }
}

/// An error about a field of the terrain, located at its key in the argument (for values
/// that parse but are out of range).
pub(crate) fn error_at_key(arg: &str, field: &str, message: String, help: &str) -> TerrainError {
    let key = match field {
        "spacing" => "dx",
        "origin" => "x0",
        _ => field.split_whitespace().last().unwrap_or(field),
    };
    let needle = format!("{key}=");
    let span = arg
        .match_indices(&needle)
        .find(|(i, _)| *i == 0 || matches!(arg.as_bytes()[i - 1], b',' | b':' | b' '))
        .map(|(i, _)| (i, key.len()))
        .unwrap_or((0, arg.len()));
    shorthand_error(arg, span, message, help.into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn did_you_mean_finds_typos_and_ignores_unrelated_names() {
        let kinds = [
            "Flat",
            "Step",
            "Ramp",
            "Sine",
            "Stairs",
            "Profile",
            "HeightMap",
        ];
        assert_eq!(did_you_mean("Stpe", kinds), Some("Step"));
        assert_eq!(did_you_mean("heightmap", kinds), Some("HeightMap"));
        assert_eq!(did_you_mean("Stair", kinds), Some("Stairs"));
        assert_eq!(did_you_mean("Volcano", kinds), None);
    }

    #[test]
    fn locations_count_lines_and_characters() {
        let s = SourceText {
            name: "t.ron",
            text: "a\nbé c: 1\n",
        };
        let off = s.find_key("c", 0).map(|(o, _)| o);
        assert_eq!(off, Some(6));
        let l = s.location(6, 1);
        assert_eq!((l.line, l.column), (2, 4));
        assert_eq!(s.offset_of(2, 4), 6);
        assert_eq!(l.to_string(), "t.ron:2:4");
    }
}
