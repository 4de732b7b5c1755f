//! The RON terrain format: `Terrain(name: "...", kind: Step(at: 1.0, height: 0.1))`.
//!
//! These types are the file as written, before validation;
//! [`Terrain::from_spec`](crate::Terrain::from_spec) checks the values and reads the CSV files
//! they name.
//!
//! Every struct and enum denies unknown fields, so that a misspelt optional field (`y_mn`) is
//! an error rather than silently ignored. A kind without fields is still written with
//! parentheses: `Flat()`.

use serde::{Deserialize, Serialize};

use crate::error::{SourceText, TerrainError, did_you_mean, quoted};

/// A terrain file: an optional name and the kind of ground.
///
/// ```
/// use quasistatic_terrain::{TerrainFile, TerrainKind};
/// let file = TerrainFile::parse("Terrain(name: \"step\", kind: Step(at: 1.0, height: 0.1))", "t.ron")?;
/// assert!(matches!(file.kind, TerrainKind::Step { at: 1.0, .. }));
/// # Ok::<(), quasistatic_terrain::TerrainError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Terrain", deny_unknown_fields)]
pub struct TerrainFile {
    /// A name for reports and plots.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The ground surface.
    pub kind: TerrainKind,
}

/// The kinds of ground, in the world frame (x forward along the path, y left, z up; metres).
///
/// The analytic kinds ([`Flat`](TerrainKind::Flat), [`Step`](TerrainKind::Step),
/// [`Ramp`](TerrainKind::Ramp), [`Sine`](TerrainKind::Sine), [`Stairs`](TerrainKind::Stairs))
/// take optional `y_min` and `y_max`: the feature then exists only for y in `[y_min, y_max]`
/// and the ground is at z = 0 elsewhere (one-sided obstacles).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum TerrainKind {
    /// Level ground at z = `height` (default 0).
    Flat {
        /// Height of the ground, m (default 0).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        height: Option<f64>,
        /// Lowest y of the feature, m (default: unbounded).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        y_min: Option<f64>,
        /// Highest y of the feature, m (default: unbounded).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        y_max: Option<f64>,
    },
    /// z = 0 for x < `at`, z = `height` for x >= `at`: a vertical face at x = `at` (a drop
    /// when `height` is negative).
    Step {
        /// x of the face, m.
        at: f64,
        /// Height of the upper level (negative: a drop), m.
        height: f64,
        /// Lowest y of the feature, m (default: unbounded).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        y_min: Option<f64>,
        /// Highest y of the feature, m (default: unbounded).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        y_max: Option<f64>,
    },
    /// z = 0 before `at`, rising linearly to `rise` at `at + length`, then constant.
    Ramp {
        /// x where the ramp starts, m.
        at: f64,
        /// Horizontal length of the ramp, m (positive).
        length: f64,
        /// Height gained over the ramp (negative: a descent), m.
        rise: f64,
        /// Lowest y of the feature, m (default: unbounded).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        y_min: Option<f64>,
        /// Highest y of the feature, m (default: unbounded).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        y_max: Option<f64>,
    },
    /// One smooth bump `amplitude * (1 - cos(2 pi (x - at) / length)) / 2` on
    /// `[at, at + length]`, z = 0 elsewhere.
    Sine {
        /// x where the bump starts, m.
        at: f64,
        /// Length of the bump, m (positive).
        length: f64,
        /// Height of the bump's top (negative: a dip), m.
        amplitude: f64,
        /// Lowest y of the feature, m (default: unbounded).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        y_min: Option<f64>,
        /// Highest y of the feature, m (default: unbounded).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        y_max: Option<f64>,
    },
    /// `count` steps with vertical faces: step k (k = 1 ..= count) at x = at + (k - 1) run,
    /// of height k rise.
    Stairs {
        /// x of the first face, m.
        at: f64,
        /// Height of each step (negative: stairs down), m.
        rise: f64,
        /// Horizontal length of each tread, m (positive).
        run: f64,
        /// Number of steps, 1 ..= [`MAX_STAIRS`](crate::MAX_STAIRS).
        count: u64,
        /// Lowest y of the feature, m (default: unbounded).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        y_min: Option<f64>,
        /// Highest y of the feature, m (default: unbounded).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        y_max: Option<f64>,
    },
    /// A polyline of (x, z) points with x non-decreasing, given inline (`points`) or as a CSV
    /// file of `x,z` rows (`file`); two consecutive points with equal x make a vertical face.
    /// The terrain is defined only for x in `[x_first, x_last]`.
    Profile {
        /// The points, `[(x, z), ...]` or `[[x, z], ...]`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        points: Option<Vec<Pair>>,
        /// A CSV file of `x,z` rows, relative to the terrain file's directory.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        file: Option<String>,
    },
    /// A grid of heights with bilinear interpolation, given inline (`heights`, one list per
    /// row) or as a CSV file (`file`): row j is y = y0 + j dy, column i is x = x0 + i dx. The
    /// terrain is defined only inside the grid.
    HeightMap {
        /// A CSV file of heights, relative to the terrain file's directory.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        file: Option<String>,
        /// The heights, one list per row (row j at y = y0 + j dy).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        heights: Option<Vec<Vec<f64>>>,
        /// `[dx, dy]`, the grid spacing, m (positive).
        spacing: Pair,
        /// `[x0, y0]`, the position of the first height, m (default `[0, 0]`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        origin: Option<Pair>,
    },
}

/// The names of the kinds, as written in a terrain file.
pub const KIND_NAMES: [&str; 7] = [
    "Flat",
    "Step",
    "Ramp",
    "Sine",
    "Stairs",
    "Profile",
    "HeightMap",
];

impl TerrainKind {
    /// The kind's name as written in a terrain file (`"Step"`).
    pub fn name(&self) -> &'static str {
        match self {
            TerrainKind::Flat { .. } => "Flat",
            TerrainKind::Step { .. } => "Step",
            TerrainKind::Ramp { .. } => "Ramp",
            TerrainKind::Sine { .. } => "Sine",
            TerrainKind::Stairs { .. } => "Stairs",
            TerrainKind::Profile { .. } => "Profile",
            TerrainKind::HeightMap { .. } => "HeightMap",
        }
    }
}

/// Two numbers, written `[a, b]` or `(a, b)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair(pub [f64; 2]);

impl Serialize for Pair {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeSeq;
        let mut seq = serializer.serialize_seq(Some(2))?;
        seq.serialize_element(&self.0[0])?;
        seq.serialize_element(&self.0[1])?;
        seq.end()
    }
}

impl<'de> Deserialize<'de> for Pair {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct PairVisitor;
        impl<'de> serde::de::Visitor<'de> for PairVisitor {
            type Value = Pair;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("two numbers, `[a, b]`")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Pair, A::Error> {
                let a: f64 = seq
                    .next_element()?
                    .ok_or_else(|| serde::de::Error::invalid_length(0, &self))?;
                let b: f64 = seq
                    .next_element()?
                    .ok_or_else(|| serde::de::Error::invalid_length(1, &self))?;
                if seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    return Err(serde::de::Error::invalid_length(3, &self));
                }
                Ok(Pair([a, b]))
            }
        }
        // `deserialize_any` lets RON give either a list `[a, b]` or a tuple `(a, b)`.
        deserializer.deserialize_any(PairVisitor)
    }
}

impl TerrainFile {
    /// Parses a terrain file's text without validating the values; `file` names it in
    /// errors. A leading UTF-8 byte-order mark is ignored.
    pub fn parse(text: &str, file: &str) -> Result<TerrainFile, TerrainError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        parse_source(&SourceText { name: file, text })
    }

    /// The file as RON text (pretty, with implicit `Some`), which [`TerrainFile::parse`]
    /// reads back.
    pub fn to_ron(&self) -> Result<String, ron::Error> {
        let pretty = ron::ser::PrettyConfig::new()
            .struct_names(true)
            .extensions(ron::extensions::Extensions::IMPLICIT_SOME);
        ron::ser::to_string_pretty(self, pretty)
    }
}

/// Parses RON text into a [`TerrainFile`], turning RON's errors into located ones with a hint.
pub(crate) fn parse_source(source: &SourceText) -> Result<TerrainFile, TerrainError> {
    let options =
        ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    options.from_str::<TerrainFile>(source.text).map_err(|e| {
        let offset = source.offset_of(e.span.start.line, e.span.start.col);
        let end = source
            .offset_of(e.span.end.line, e.span.end.col)
            .max(offset + 1);
        let (message, help) = describe(&e.code);
        let help = help.or_else(|| {
            quasistatic_files::source::syntax_hint(source.text, offset, &message).map(Into::into)
        });
        let location = source.location(offset, end - offset);
        let (src, span) = source.excerpt(location.offset, location.len);
        TerrainError::Syntax {
            span,
            location,
            message,
            help,
            src,
        }
    })
}

/// A lowercase message and a hint for a RON error.
fn describe(code: &ron::Error) -> (String, Option<String>) {
    use ron::Error as E;
    match code {
        E::NoSuchEnumVariant {
            expected, found, ..
        } => {
            let list = expected.join(", ");
            let help = match did_you_mean(found, expected.iter().copied()) {
                Some(s) => format!("did you mean `{s}`? the kinds are: {list}"),
                None => format!("the kinds are: {list}"),
            };
            (
                format!("unknown terrain kind `{}`", quoted(found)),
                Some(help),
            )
        }
        E::NoSuchStructField {
            expected,
            found,
            outer,
        } => {
            let outer = outer.as_deref().unwrap_or("Terrain");
            let list = expected.join(", ");
            let help = match did_you_mean(found, expected.iter().copied()) {
                Some(s) => format!("did you mean `{s}`? the fields of `{outer}` are: {list}"),
                None => format!("the fields of `{outer}` are: {list}"),
            };
            (
                format!("unknown field `{}` in `{outer}`", quoted(found)),
                Some(help),
            )
        }
        E::MissingStructField { field, outer } => {
            let outer = outer.as_deref().unwrap_or("Terrain");
            (
                format!("missing field `{field}` in `{outer}`"),
                Some(format!("add `{field}: ...` to `{outer}(...)`")),
            )
        }
        E::DuplicateStructField { field, outer } => {
            let outer = outer.as_deref().unwrap_or("Terrain");
            (
                format!("field `{field}` given twice in `{outer}`"),
                Some("keep one of them".into()),
            )
        }
        E::ExpectedStructLike | E::ExpectedNamedStructLike(_) => (
            lowercase(&code.to_string()),
            Some(format!(
                "a kind is written with parentheses, even without fields, e.g. `Flat()`; the kinds are: {}",
                KIND_NAMES.join(", ")
            )),
        ),
        E::ExpectedDifferentStructName { found, .. } => (
            format!(
                "a terrain file holds `Terrain(...)`, not `{}(...)`",
                quoted(found)
            ),
            Some("write `Terrain(name: \"...\", kind: ...)`".into()),
        ),
        _ => (lowercase(&code.to_string()), None),
    }
}

/// The most characters of RON's own message an error repeats (a message that quotes a huge
/// value is cut in the middle).
const MESSAGE_WIDTH: usize = 240;

/// RON's message with a lowercase first letter and no trailing period, at most about
/// [`MESSAGE_WIDTH`] characters.
fn lowercase(message: &str) -> String {
    let message = quasistatic_files::source::elide(message, MESSAGE_WIDTH);
    let message = message.trim_end_matches('.');
    let mut chars = message.chars();
    match chars.next() {
        Some(c) => c.to_lowercase().chain(chars).collect(),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn syntax(text: &str) -> (String, Option<String>, usize, usize) {
        match TerrainFile::parse(text, "t.ron") {
            Err(TerrainError::Syntax {
                message,
                help,
                location,
                ..
            }) => (message, help, location.line, location.column),
            other => panic!("expected a syntax error, got {other:?}"),
        }
    }

    #[test]
    fn pairs_are_lists_or_tuples() {
        let a = TerrainFile::parse(
            "Terrain(kind: Profile(points: [[0, 0], (1, 0.5)]))",
            "t.ron",
        );
        let Ok(TerrainFile {
            kind:
                TerrainKind::Profile {
                    points: Some(points),
                    ..
                },
            ..
        }) = a
        else {
            panic!("{a:?}")
        };
        assert_eq!(points, vec![Pair([0.0, 0.0]), Pair([1.0, 0.5])]);
        let (message, ..) = syntax("Terrain(kind: Profile(points: [[0, 0, 1]]))");
        assert!(message.contains("found 3 elements"), "{message}");
    }

    #[test]
    fn unknown_kind_suggests_the_nearest() {
        let (message, help, line, column) = syntax("// c\nTerrain(kind: Stpe(at: 1, height: 2))");
        assert_eq!(message, "unknown terrain kind `Stpe`");
        assert!(
            help.as_deref()
                .is_some_and(|h| h.starts_with("did you mean `Step`?"))
        );
        assert_eq!((line, column), (2, 15));
    }

    #[test]
    fn unknown_field_in_a_variant_is_an_error() {
        let (message, help, line, _) =
            syntax("Terrain(\n kind: Step(at: 1, height: 2,\n y_mn: 0))");
        assert_eq!(message, "unknown field `y_mn` in `Step`");
        assert!(
            help.as_deref()
                .is_some_and(|h| h.contains("did you mean `y_min`?"))
        );
        assert_eq!(line, 3);
    }

    #[test]
    fn missing_field_and_bare_kind_have_hints() {
        let (message, help, ..) = syntax("Terrain(kind: Step(at: 1))");
        assert_eq!(message, "missing field `height` in `Step`");
        assert!(help.is_some());
        let (_, help, ..) = syntax("Terrain(kind: Flat)");
        assert!(help.as_deref().is_some_and(|h| h.contains("Flat()")));
        let (message, ..) = syntax("Ground(kind: Flat())");
        assert!(message.contains("`Ground(...)`"), "{message}");
    }

    #[test]
    fn files_round_trip_through_ron() {
        let file = TerrainFile {
            name: Some("mound".into()),
            kind: TerrainKind::HeightMap {
                file: None,
                heights: Some(vec![vec![0.0, 1.0], vec![2.0, 3.0]]),
                spacing: Pair([0.5, 0.25]),
                origin: Some(Pair([-1.0, 2.0])),
            },
        };
        let text = file.to_ron().unwrap_or_default();
        assert_eq!(TerrainFile::parse(&text, "t.ron").ok(), Some(file));
    }
}
