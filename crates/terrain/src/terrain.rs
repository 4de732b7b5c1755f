//! The validated [`Terrain`]: built from a terrain file or a kind, with its heights, extent and
//! description.

use std::path::Path;

use crate::build::{self, Origin};
use crate::error::{SourceText, TerrainError};
use crate::files;
use crate::schema::{TerrainFile, TerrainKind};
use crate::shape::Shape;

/// A ground surface `z = h(x, y)` in the world frame (x forward along the path, y left, z up,
/// metres), validated and ready for heights and wheel contacts.
///
/// ```
/// use quasistatic_terrain::{Terrain, TerrainKind};
/// let step = Terrain::from_kind(
///     &TerrainKind::Step { at: 0.5, height: 0.1, y_min: None, y_max: None },
///     std::path::Path::new("."),
/// )?;
/// assert_eq!(step.height(0.4, 0.0)?, 0.0);
/// assert_eq!(step.height(0.5, 0.0)?, 0.1);
/// assert_eq!(step.to_string(), "step of 0.1 m at x = 0.5 m");
/// # Ok::<(), quasistatic_terrain::TerrainError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    name: Option<String>,
    kind: &'static str,
    description: String,
    pub(crate) shape: Shape,
}

/// The extent of a terrain: where it is defined (infinite ends when unbounded) and the range
/// of its heights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// `[x_min, x_max]`, m.
    pub x: [f64; 2],
    /// `[y_min, y_max]`, m.
    pub y: [f64; 2],
    /// `[z_min, z_max]`: the lowest and highest heights, m.
    pub z: [f64; 2],
}

impl Bounds {
    /// Whether (x, y) lies in the terrain's domain (ends included).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        self.x[0] <= x && x <= self.x[1] && self.y[0] <= y && y <= self.y[1]
    }
}

impl std::fmt::Display for Terrain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.description)
    }
}

impl Terrain {
    /// Level ground at z = 0.
    pub fn flat() -> Terrain {
        Terrain {
            name: None,
            kind: "Flat",
            description: "flat ground".into(),
            shape: Shape::Plane { height: 0.0 },
        }
    }

    /// A step: z = 0 for x < `at`, z = `height` beyond (a drop when negative); an error for a
    /// non-finite number.
    ///
    /// ```
    /// let step = quasistatic_terrain::Terrain::step(0.5, 0.1)?;
    /// assert_eq!(step.height(0.6, 0.0)?, 0.1);
    /// # Ok::<(), quasistatic_terrain::TerrainError>(())
    /// ```
    pub fn step(at: f64, height: f64) -> Result<Terrain, TerrainError> {
        Terrain::from_kind(
            &TerrainKind::Step {
                at,
                height,
                y_min: None,
                y_max: None,
            },
            Path::new("."),
        )
    }

    /// A ramp from z = 0 at `at` rising by `rise` over `length` metres, then level.
    pub fn ramp(at: f64, length: f64, rise: f64) -> Result<Terrain, TerrainError> {
        Terrain::from_kind(
            &TerrainKind::Ramp {
                at,
                length,
                rise,
                y_min: None,
                y_max: None,
            },
            Path::new("."),
        )
    }

    /// `count` steps of `rise` every `run` metres from `at`.
    pub fn stairs(at: f64, rise: f64, run: f64, count: u64) -> Result<Terrain, TerrainError> {
        Terrain::from_kind(
            &TerrainKind::Stairs {
                at,
                rise,
                run,
                count,
                y_min: None,
                y_max: None,
            },
            Path::new("."),
        )
    }

    /// One smooth bump of `amplitude` over `length` metres from `at`.
    pub fn sine(at: f64, length: f64, amplitude: f64) -> Result<Terrain, TerrainError> {
        Terrain::from_kind(
            &TerrainKind::Sine {
                at,
                length,
                amplitude,
                y_min: None,
                y_max: None,
            },
            Path::new("."),
        )
    }

    /// Reads and validates a RON terrain file; `file:` paths in it are relative to its
    /// directory.
    ///
    /// The file must be a regular file of at most [`MAX_FILE_BYTES`](crate::MAX_FILE_BYTES)
    /// of UTF-8 text.
    pub fn load_file(path: impl AsRef<Path>) -> Result<Terrain, TerrainError> {
        let path = path.as_ref();
        let text = files::read_text(path)?;
        let base = path.parent().unwrap_or(Path::new("."));
        Terrain::load_str(&text, &path.display().to_string(), base)
    }

    /// Parses and validates a terrain given as RON text; `file` names it in errors and
    /// `base_dir` resolves the `file:` paths in it.
    pub fn load_str(text: &str, file: &str, base_dir: &Path) -> Result<Terrain, TerrainError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let source = SourceText { name: file, text };
        let spec = crate::schema::parse_source(&source)?;
        let from = source.find_key("kind", 0).map(|(o, _)| o).unwrap_or(0);
        let origin = Origin::Ron { source, from };
        Terrain::build(spec.name.clone(), &spec.kind, &origin, base_dir)
    }

    /// Validates a terrain file given in schema form; `base_dir` resolves its `file:` paths.
    /// Errors carry no file location.
    pub fn from_spec(spec: &TerrainFile, base_dir: &Path) -> Result<Terrain, TerrainError> {
        Terrain::build(spec.name.clone(), &spec.kind, &Origin::None, base_dir)
    }

    /// Validates a kind of terrain without a name; `base_dir` resolves its `file:` paths.
    pub fn from_kind(kind: &TerrainKind, base_dir: &Path) -> Result<Terrain, TerrainError> {
        Terrain::build(None, kind, &Origin::None, base_dir)
    }

    /// The name given in the terrain file, if any.
    pub fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    /// The kind's name as written in a terrain file (`"Step"`).
    pub fn kind_name(&self) -> &'static str {
        self.kind
    }

    /// The ground height at (x, y), m.
    ///
    /// # Errors
    /// [`TerrainError::OffTerrain`] outside a profile or a height map, and
    /// [`TerrainError::Invalid`] for coordinates that are not finite.
    pub fn height(&self, x: f64, y: f64) -> Result<f64, TerrainError> {
        self.shape.height(x, y)
    }

    /// Where the terrain is defined and the range of its heights.
    pub fn bounds(&self) -> Bounds {
        let [x, y, z] = self.shape.bounds();
        Bounds { x, y, z }
    }

    /// Validates a kind; `origin` locates errors.
    pub(crate) fn build(
        name: Option<String>,
        kind: &TerrainKind,
        origin: &Origin,
        base_dir: &Path,
    ) -> Result<Terrain, TerrainError> {
        let (shape, description) = build::shape(kind, origin, base_dir)?;
        Ok(Terrain {
            name,
            kind: kind.name(),
            description,
            shape,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::build::num;

    fn kind(text: &str) -> Result<Terrain, TerrainError> {
        Terrain::load_str(text, "t.ron", Path::new("."))
    }

    #[test]
    fn descriptions_read_as_sentences() {
        let cases = [
            ("Flat()", "flat ground"),
            ("Flat(height: 0.25)", "flat ground at z = 0.25 m"),
            ("Step(at: 0.5, height: -0.1)", "drop of 0.1 m at x = 0.5 m"),
            // Large numbers in a short form, not nine digits.
            ("Step(at: 5e8, height: 0.1)", "step of 0.1 m at x = 5e8 m"),
            ("Step(at: 0, height: 1.25e8)", "step of 1.25e8 m at x = 0 m"),
            (
                "Step(at: 1, height: 0.1, y_min: 0, y_max: 1)",
                "step of 0.1 m at x = 1 m for y in [0, 1] m",
            ),
            (
                "Ramp(at: 0, length: 1, rise: 1)",
                "ramp rising 1 m over 1 m from x = 0 m (45 deg)",
            ),
            (
                "Sine(at: 1, length: 0.4, amplitude: 0.05)",
                "sine bump of 0.05 m over 0.4 m from x = 1 m",
            ),
            (
                "Stairs(at: 0.6, rise: 0.12, run: 0.3, count: 3)",
                "3 stairs up of 0.12 m rise and 0.3 m run from x = 0.6 m",
            ),
            (
                "Profile(points: [(0, 0), (2, 0.5)])",
                "profile of 2 points for x in [0, 2] m",
            ),
        ];
        for (k, expected) in cases {
            let t = kind(&format!("Terrain(kind: {k})"));
            assert_eq!(
                t.map(|t| t.to_string()).ok().as_deref(),
                Some(expected),
                "{k}"
            );
        }
        assert_eq!(num(1e-4), "1.000e-4");
        assert_eq!(num(-0.00001 * 0.0), "0");
    }

    #[test]
    fn bad_values_are_located_at_their_field() {
        let e = kind("Terrain(\n  kind: Ramp(at: 0, rise: 0.1,\n    length: 0))").err();
        let location = e
            .as_ref()
            .and_then(|e| e.location())
            .map(|l| (l.line, l.column));
        assert_eq!(location, Some((3, 5)));
        assert!(e.is_some_and(|e| {
            e.to_string()
                .contains("`length` of the Ramp must be positive")
        }));
        let e = kind("Terrain(kind: Step(at: NaN, height: 0.1))").err();
        assert!(e.is_some_and(|e| e.to_string().contains("`at` of the Step is NaN")));
        let e = kind("Terrain(kind: Stairs(at: 0, rise: 0.1, run: 0.3, count: 0))").err();
        assert!(e.is_some_and(|e| e.to_string().contains("`count` of the Stairs is 0")));
        let e = kind("Terrain(kind: Stairs(at: 0, rise: 0.1, run: 0.3, count: 10001))").err();
        assert!(e.is_some());
        let e = kind("Terrain(kind: Flat(y_min: 1, y_max: 0))").err();
        assert!(e.is_some_and(|e| e.to_string().contains("must be less than `y_max`")));
    }

    /// Coordinates past 1e9 m are refused where they are given: a step of 1e308 m placed a
    /// wheel at a height of NaN.
    #[test]
    fn coordinates_beyond_a_million_kilometres_are_refused() {
        for text in [
            "Terrain(kind: Step(at: 0.5, height: 1e308))",
            "Terrain(kind: Ramp(at: -2e9, length: 1, rise: 0.1))",
            "Terrain(kind: Profile(points: [(0, 0), (1, -1e10)]))",
            "Terrain(kind: HeightMap(heights: [[0, 0], [0, 5e9]], spacing: [1, 1]))",
        ] {
            let e = kind(text).err().map(|e| e.to_string()).unwrap_or_default();
            assert!(
                e.contains("beyond the 1e9 m a terrain may reach"),
                "{text}: {e}"
            );
        }
        assert!(kind("Terrain(kind: Flat(height: -9e8))").is_ok());
    }

    #[test]
    fn profiles_and_grids_are_checked() {
        let e = kind("Terrain(kind: Profile(points: [(0, 0), (1, 0), (0.5, 0)]))").err();
        assert!(e.is_some_and(|e| e.to_string().contains("point 3 of the profile has x = 0.5")));
        let e = kind("Terrain(kind: Profile(points: [(0, 0)]))").err();
        assert!(e.is_some_and(|e| e.to_string().contains("at least 2 points")));
        let e = kind("Terrain(kind: Profile())").err();
        assert!(e.is_some_and(|e| e.to_string().contains("exactly one of")));
        let e = kind("Terrain(kind: HeightMap(heights: [[0, 0], [0]], spacing: [1, 1]))").err();
        assert!(e.is_some_and(|e| {
            e.to_string()
                .contains("row 2 of the height map has 1 values")
        }));
        let e = kind("Terrain(kind: HeightMap(heights: [[0, 0], [0, 0]], spacing: [1, 0]))").err();
        assert!(e.is_some_and(|e| {
            e.to_string()
                .contains("`spacing` of the HeightMap must be positive")
        }));
        let e = kind("Terrain(kind: HeightMap(heights: [[0, 0]], spacing: [1, 1]))").err();
        assert!(e.is_some_and(|e| e.to_string().contains("smaller than 2 x 2")));
    }

    /// A table that cannot be read is an error at the `file` field of the terrain file that
    /// names it (file, line, column), not only the table's path.
    #[test]
    fn a_missing_table_is_located_in_the_terrain_file() {
        let text = "Terrain(\n  kind: HeightMap(file: \"nowhere.csv\", spacing: [1, 1]),\n)";
        let e = Terrain::load_str(text, "map.ron", Path::new("/nonexistent")).err();
        let location = e.as_ref().and_then(|e| e.location()).map(|l| l.to_string());
        assert_eq!(location.as_deref(), Some("map.ron:2:19"));
        let message = e.map(|e| e.to_string()).unwrap_or_default();
        assert!(
            message.contains("cannot read the table `nowhere.csv` of the HeightMap"),
            "{message}"
        );
    }

    #[test]
    fn heights_and_bounds_of_a_grid_and_a_profile() -> Result<(), TerrainError> {
        let grid = kind(
            "Terrain(kind: HeightMap(heights: [[0, 1], [2, 3]], spacing: [2, 1], origin: [1, -1]))",
        )?;
        assert!((grid.height(2.0, -0.5)? - 1.5).abs() < 1e-15);
        let b = grid.bounds();
        assert_eq!((b.x, b.y, b.z), ([1.0, 3.0], [-1.0, 0.0], [0.0, 3.0]));
        assert!(matches!(
            grid.height(3.5, 0.0),
            Err(TerrainError::OffTerrain { .. })
        ));
        let profile = kind("Terrain(kind: Profile(points: [(0, 0), (1, 0), (1, 0.2), (2, 0.2)]))")?;
        assert_eq!(profile.height(1.0, 5.0)?, 0.2);
        let e = profile.height(2.5, 0.0).err().map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some(
                "the point (x = 2.5 m, y = 0 m) is off the terrain, which is defined for x in [0, 2] m"
            )
        );
        assert!(profile.height(f64::NAN, 0.0).is_err());
        Ok(())
    }
}
