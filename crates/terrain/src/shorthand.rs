//! Command-line terrain shorthands: `step:at=0.5,height=0.1` and friends, for `--terrain`.
//!
//! | shorthand | keys (required, then optional) |
//! |---|---|
//! | `flat` | -, then `height` (0), `y_min`, `y_max` |
//! | `step:...` | `at`, `height`, then `y_min`, `y_max` |
//! | `ramp:...` | `at`, `length`, `rise`, then `y_min`, `y_max` |
//! | `sine:...` | `at`, `length`, `amplitude`, then `y_min`, `y_max` |
//! | `stairs:...` | `at`, `rise`, `run`, `count`, then `y_min`, `y_max` |
//! | `profile:FILE.csv` | - (the whole rest is the path) |
//! | `heightmap:FILE.csv,...` | `dx`, then `dy` (= `dx`), `x0` (0), `y0` (0) |
//!
//! Values are in metres; `count` is a whole number. Anything else that names an existing file
//! is read as a RON terrain file. Paths are relative to the directory the caller gives (the
//! working directory for the command line).

use std::path::Path;

use crate::build::Origin;
use crate::error::{TerrainError, did_you_mean, quoted, shorthand_error as error};
use crate::schema::{Pair, TerrainKind};
use crate::terrain::Terrain;

/// The shorthand kinds, as written on the command line.
pub const SHORTHAND_KINDS: [&str; 7] = [
    "flat",
    "step",
    "ramp",
    "sine",
    "stairs",
    "profile",
    "heightmap",
];

impl Terrain {
    /// Reads a command-line terrain: a shorthand such as `step:at=0.5,height=0.1` (see the
    /// [module docs](crate::shorthand) for the kinds and keys) or the path of a RON terrain
    /// file. Paths, in a shorthand or to a file, are relative to `base_dir`.
    ///
    /// ```
    /// use quasistatic_terrain::Terrain;
    /// let here = std::path::Path::new(".");
    /// let t = Terrain::parse_arg("stairs:at=0.6,rise=0.12,run=0.3,count=3", here)?;
    /// assert!((t.height(1.3, 0.0)? - 0.36).abs() < 1e-12);
    /// let e = Terrain::parse_arg("step:at=0.5,hieght=0.1", here).unwrap_err();
    /// assert!(e.to_string().contains("unknown key `hieght`"));
    /// # Ok::<(), quasistatic_terrain::TerrainError>(())
    /// ```
    ///
    /// # Errors
    /// [`TerrainError::Shorthand`] for an unknown kind or key, a missing key or a value that
    /// is not a number (located in the argument, with the valid keys); the errors of
    /// [`Terrain::load_file`] for a file.
    pub fn parse_arg(arg: &str, base_dir: &Path) -> Result<Terrain, TerrainError> {
        let (kind, rest, rest_at) = match arg.split_once(':') {
            Some((kind, rest)) => (kind, rest, kind.len() + 1),
            None => (arg, "", arg.len()),
        };
        let lower = kind.trim().to_ascii_lowercase();
        if !SHORTHAND_KINDS.contains(&lower.as_str()) {
            let path = base_dir.join(arg);
            if path.is_file() || looks_like_path(arg) {
                return Terrain::load_file(path);
            }
            let help = match did_you_mean(kind.trim(), SHORTHAND_KINDS) {
                Some(s) => format!(
                    "did you mean `{s}`? the kinds are {}, or give the path of a RON terrain file",
                    SHORTHAND_KINDS.join(", ")
                ),
                None => format!(
                    "the kinds are {}, or give the path of a RON terrain file",
                    SHORTHAND_KINDS.join(", ")
                ),
            };
            return Err(error(
                arg,
                (0, kind.len()),
                format!("no terrain kind or file is named `{}`", quoted(kind)),
                help,
            ));
        }
        let spec = match lower.as_str() {
            "profile" => {
                if rest.trim().is_empty() {
                    return Err(error(
                        arg,
                        (0, arg.len()),
                        "a profile needs its CSV file".into(),
                        "write `profile:FILE.csv`".into(),
                    ));
                }
                TerrainKind::Profile {
                    points: None,
                    file: Some(rest.trim().to_string()),
                }
            }
            "heightmap" => height_map(arg, rest, rest_at)?,
            _ => {
                let items = Items::parse(arg, &lower, rest, rest_at)?;
                analytic(&items)?
            }
        };
        Terrain::build(None, &spec, &Origin::Arg(arg), base_dir)
    }
}

/// Whether an argument reads as a file path rather than a kind (so that a missing file says
/// so rather than "unknown kind").
fn looks_like_path(arg: &str) -> bool {
    arg.contains('/') || arg.contains('\\') || arg.ends_with(".ron")
}

/// The `key=value` items of a shorthand, with their byte offsets in the argument.
struct Items<'a> {
    arg: &'a str,
    kind: &'static str,
    /// (key, value, offset of the key, offset of the value).
    items: Vec<(&'a str, &'a str, usize, usize)>,
}

impl<'a> Items<'a> {
    /// Splits `rest` (starting at byte `at` of `arg`) into items and checks their keys
    /// against the kind's.
    fn parse(
        arg: &'a str,
        kind: &str,
        rest: &'a str,
        at: usize,
    ) -> Result<Items<'a>, TerrainError> {
        let (kind, keys) = keys_of(kind);
        let mut items: Vec<(&str, &str, usize, usize)> = Vec::new();
        let mut offset = at;
        for item in rest.split(',') {
            let start = offset + (item.len() - item.trim_start().len());
            offset += item.len() + 1;
            let trimmed = item.trim();
            if trimmed.is_empty() {
                if rest.trim().is_empty() {
                    break;
                }
                return Err(error(
                    arg,
                    (start.min(arg.len().saturating_sub(1)), 1),
                    "an empty item".into(),
                    "separate `key=value` items by single commas".into(),
                ));
            }
            let Some((key, value)) = trimmed.split_once('=') else {
                return Err(error(
                    arg,
                    (start, trimmed.len()),
                    format!("`{}` is not `key=value`", quoted(trimmed)),
                    format!("the keys of a {kind} are: {}", keys.join(", ")),
                ));
            };
            let key = key.trim_end();
            let value_at = start + trimmed.find('=').unwrap_or(0) + 1;
            let value_at = value_at + (value.len() - value.trim_start().len());
            if !keys.contains(&key) {
                let list = keys.join(", ");
                let help = match did_you_mean(key, keys.iter().copied()) {
                    Some(s) => format!("did you mean `{s}`? the keys of a {kind} are: {list}"),
                    None => format!("the keys of a {kind} are: {list}"),
                };
                return Err(error(
                    arg,
                    (start, key.len()),
                    format!("unknown key `{}` for a {kind}", quoted(key)),
                    help,
                ));
            }
            if items.iter().any(|(k, ..)| *k == key) {
                return Err(error(
                    arg,
                    (start, key.len()),
                    format!("the key `{}` is given twice", quoted(key)),
                    "keep one of them".into(),
                ));
            }
            items.push((key, value.trim(), start, value_at));
        }
        Ok(Items { arg, kind, items })
    }

    /// The value of `key` as a finite number, if given.
    fn number(&self, key: &str) -> Result<Option<f64>, TerrainError> {
        let Some(&(_, value, _, at)) = self.items.iter().find(|(k, ..)| *k == key) else {
            return Ok(None);
        };
        match value.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            Ok(_) => Err(error(
                self.arg,
                (at, value.len()),
                format!("`{key}={}` is not a finite number", quoted(value)),
                "give a finite number in metres".into(),
            )),
            Err(_) => Err(error(
                self.arg,
                (at, value.len()),
                format!("`{key}={}` is not a number", quoted(value)),
                format!("give `{key}` as a number in metres, e.g. `{key}=0.1`"),
            )),
        }
    }

    /// The value of a required `key` as a finite number.
    fn required(&self, key: &str) -> Result<f64, TerrainError> {
        self.number(key)?.ok_or_else(|| self.missing(key))
    }

    /// A missing-key error listing the kind's required keys.
    fn missing(&self, key: &str) -> TerrainError {
        let (_, keys) = keys_of(self.kind);
        let required: Vec<&str> = keys
            .iter()
            .copied()
            .filter(|k| !k.starts_with("y_"))
            .collect();
        error(
            self.arg,
            (0, self.arg.len()),
            format!("a {} needs `{key}`", self.kind),
            format!(
                "write `{}:{}`",
                self.kind,
                required
                    .iter()
                    .map(|k| format!("{k}=..."))
                    .collect::<Vec<_>>()
                    .join(",")
            ),
        )
    }

    /// The value of a required `key` as a whole number.
    fn count(&self, key: &str) -> Result<u64, TerrainError> {
        let Some(&(_, value, _, at)) = self.items.iter().find(|(k, ..)| *k == key) else {
            return Err(self.missing(key));
        };
        value.parse::<u64>().map_err(|_| {
            error(
                self.arg,
                (at, value.len()),
                format!("`{key}={}` is not a whole number", quoted(value)),
                format!("give the number of steps, e.g. `{key}=3`"),
            )
        })
    }
}

/// The kind's canonical name and keys.
fn keys_of(kind: &str) -> (&'static str, &'static [&'static str]) {
    match kind {
        "flat" => ("flat", &["height", "y_min", "y_max"]),
        "step" => ("step", &["at", "height", "y_min", "y_max"]),
        "ramp" => ("ramp", &["at", "length", "rise", "y_min", "y_max"]),
        "sine" => ("sine", &["at", "length", "amplitude", "y_min", "y_max"]),
        "stairs" => ("stairs", &["at", "rise", "run", "count", "y_min", "y_max"]),
        _ => ("heightmap", &["dx", "dy", "x0", "y0"]),
    }
}

/// The kind of an analytic shorthand.
fn analytic(items: &Items) -> Result<TerrainKind, TerrainError> {
    let (y_min, y_max) = (items.number("y_min")?, items.number("y_max")?);
    Ok(match items.kind {
        "flat" => TerrainKind::Flat {
            height: items.number("height")?,
            y_min,
            y_max,
        },
        "step" => TerrainKind::Step {
            at: items.required("at")?,
            height: items.required("height")?,
            y_min,
            y_max,
        },
        "ramp" => TerrainKind::Ramp {
            at: items.required("at")?,
            length: items.required("length")?,
            rise: items.required("rise")?,
            y_min,
            y_max,
        },
        "sine" => TerrainKind::Sine {
            at: items.required("at")?,
            length: items.required("length")?,
            amplitude: items.required("amplitude")?,
            y_min,
            y_max,
        },
        _ => TerrainKind::Stairs {
            at: items.required("at")?,
            rise: items.required("rise")?,
            run: items.required("run")?,
            count: items.count("count")?,
            y_min,
            y_max,
        },
    })
}

/// The kind of a `heightmap:FILE.csv,dx=..` shorthand.
fn height_map(arg: &str, rest: &str, at: usize) -> Result<TerrainKind, TerrainError> {
    let (file, keys, keys_at) = match rest.split_once(',') {
        Some((file, keys)) => (file.trim(), keys, at + file.len() + 1),
        None => (rest.trim(), "", arg.len()),
    };
    if file.is_empty() {
        return Err(error(
            arg,
            (0, arg.len()),
            "a height map needs its CSV file".into(),
            "write `heightmap:FILE.csv,dx=...`".into(),
        ));
    }
    let items = Items::parse(arg, "heightmap", keys, keys_at)?;
    let dx = items.required("dx")?;
    let dy = items.number("dy")?.unwrap_or(dx);
    let x0 = items.number("x0")?.unwrap_or(0.0);
    let y0 = items.number("y0")?.unwrap_or(0.0);
    Ok(TerrainKind::HeightMap {
        file: Some(file.to_string()),
        heights: None,
        spacing: Pair([dx, dy]),
        origin: Some(Pair([x0, y0])),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(arg: &str) -> Result<Terrain, TerrainError> {
        Terrain::parse_arg(arg, Path::new("."))
    }

    fn message_and_span(arg: &str) -> (String, Option<String>, (usize, usize)) {
        match parse(arg) {
            Err(TerrainError::Shorthand {
                message,
                help,
                span,
                ..
            }) => (message, help, (span.offset(), span.len())),
            other => panic!("expected a shorthand error for {arg}, got {other:?}"),
        }
    }

    #[test]
    fn shorthands_build_their_kinds() -> Result<(), TerrainError> {
        assert_eq!(parse("flat")?.to_string(), "flat ground");
        assert_eq!(parse("flat:height=0.2")?.height(3.0, 1.0)?, 0.2);
        assert_eq!(
            parse("step:at=0.5,height=0.1")?.to_string(),
            "step of 0.1 m at x = 0.5 m"
        );
        let one_side = parse("step:at=0.5,height=0.1,y_min=0,y_max=1")?;
        assert_eq!(
            (one_side.height(1.0, 0.5)?, one_side.height(1.0, -0.5)?),
            (0.1, 0.0)
        );
        assert!((parse("ramp: at=1, length=2, rise=1")?.height(2.0, 0.0)? - 0.5).abs() < 1e-15);
        assert!((parse("sine:at=0,length=1,amplitude=0.1")?.height(0.5, 0.0)? - 0.1).abs() < 1e-15);
        assert_eq!(
            parse("Stairs:at=0,rise=0.1,run=0.3,count=2")?.height(0.4, 0.0)?,
            0.2
        );
        Ok(())
    }

    #[test]
    fn unknown_keys_name_the_valid_ones() {
        let (message, help, span) = message_and_span("step:at=0.5,hieght=0.1");
        assert_eq!(message, "unknown key `hieght` for a step");
        assert_eq!(
            help.as_deref(),
            Some("did you mean `height`? the keys of a step are: at, height, y_min, y_max")
        );
        assert_eq!(span, (12, 6));
    }

    #[test]
    fn missing_keys_and_bad_values_are_errors() {
        let (message, help, _) = message_and_span("ramp:at=0,length=1");
        assert_eq!(message, "a ramp needs `rise`");
        assert_eq!(
            help.as_deref(),
            Some("write `ramp:at=...,length=...,rise=...`")
        );
        let (message, _, span) = message_and_span("step:at=abc,height=0.1");
        assert_eq!(
            (message.as_str(), span),
            ("`at=abc` is not a number", (8, 3))
        );
        let (message, ..) = message_and_span("step:at=nan,height=0.1");
        assert_eq!(message, "`at=nan` is not a finite number");
        let (message, ..) = message_and_span("stairs:at=0,rise=0.1,run=0.3,count=2.5");
        assert_eq!(message, "`count=2.5` is not a whole number");
        let (message, ..) = message_and_span("step:at=1,at=2,height=0");
        assert_eq!(message, "the key `at` is given twice");
        let (message, ..) = message_and_span("step:at=1,,height=0");
        assert_eq!(message, "an empty item");
        let (message, _, span) = message_and_span("ramp:at=0,length=-1,rise=1");
        assert_eq!(
            (message.as_str(), span),
            ("`length` of the Ramp must be positive, not -1", (10, 6))
        );
    }

    #[test]
    fn unknown_kinds_suggest_the_nearest() {
        let (message, help, span) = message_and_span("stari:at=0");
        assert_eq!(message, "no terrain kind or file is named `stari`");
        assert!(
            help.as_deref()
                .is_some_and(|h| h.starts_with("did you mean `stairs`?"))
        );
        assert_eq!(span, (0, 5));
        assert!(matches!(
            parse("no/such/terrain.ron"),
            Err(TerrainError::Io { .. })
        ));
        // A table that cannot be read is named with the terrain that reads it.
        let (message, _, _) = message_and_span("profile:no_such.csv");
        assert!(message.starts_with("cannot read the table `no_such.csv` of the Profile"));
    }
}
