//! The validated [`Terrain`]: built from a terrain file or a kind, with its heights, extent and
//! description.

use std::path::Path;

use crate::error::{SourceText, TerrainError};
use crate::files;
use crate::schema::{Pair, TerrainFile, TerrainKind};
use crate::shape::{Grid, Polyline, Shape, SineBump, YRange};
use crate::{MAX_GRID_CELLS, MAX_PROFILE_POINTS, MAX_STAIRS};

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
        let check = Check {
            origin,
            kind: kind.name(),
        };
        let (shape, description) = match kind {
            TerrainKind::Flat {
                height,
                y_min,
                y_max,
            } => {
                let h = check.finite("height", height.unwrap_or(0.0))?;
                let y = check.y_range(*y_min, *y_max)?;
                let description = if h == 0.0 {
                    "flat ground".to_string()
                } else {
                    format!("flat ground at z = {} m", num(h))
                };
                let shape = if y.is_all() {
                    Shape::Plane { height: h }
                } else {
                    let line = Polyline::new(vec![[0.0, h], [1.0, h]], false);
                    Shape::Extruded { line, y }
                };
                (shape, description + &lateral(&y))
            }
            TerrainKind::Step {
                at,
                height,
                y_min,
                y_max,
            } => {
                let at = check.finite("at", *at)?;
                let h = check.finite("height", *height)?;
                let y = check.y_range(*y_min, *y_max)?;
                let word = if h < 0.0 { "drop" } else { "step" };
                let description = format!("{word} of {} m at x = {} m", num(h.abs()), num(at));
                let line = Polyline::new(vec![[at, 0.0], [at, h]], false);
                (Shape::Extruded { line, y }, description + &lateral(&y))
            }
            TerrainKind::Ramp {
                at,
                length,
                rise,
                y_min,
                y_max,
            } => {
                let at = check.finite("at", *at)?;
                let length = check.positive("length", *length)?;
                let rise = check.finite("rise", *rise)?;
                let y = check.y_range(*y_min, *y_max)?;
                let end = check.finite("at + length", at + length)?;
                let description = format!(
                    "ramp {} {} m over {} m from x = {} m ({} deg)",
                    if rise < 0.0 { "falling" } else { "rising" },
                    num(rise.abs()),
                    num(length),
                    num(at),
                    num((rise / length).atan().to_degrees()),
                );
                let line = Polyline::new(vec![[at, 0.0], [end, rise]], false);
                (Shape::Extruded { line, y }, description + &lateral(&y))
            }
            TerrainKind::Sine {
                at,
                length,
                amplitude,
                y_min,
                y_max,
            } => {
                let at = check.finite("at", *at)?;
                let length = check.positive("length", *length)?;
                let amplitude = check.finite("amplitude", *amplitude)?;
                let y = check.y_range(*y_min, *y_max)?;
                check.finite("at + length", at + length)?;
                let description = format!(
                    "sine {} of {} m over {} m from x = {} m",
                    if amplitude < 0.0 { "dip" } else { "bump" },
                    num(amplitude.abs()),
                    num(length),
                    num(at)
                );
                let bump = SineBump {
                    at,
                    length,
                    amplitude,
                };
                (Shape::Sine { bump, y }, description + &lateral(&y))
            }
            TerrainKind::Stairs {
                at,
                rise,
                run,
                count,
                y_min,
                y_max,
            } => {
                let at = check.finite("at", *at)?;
                let rise = check.finite("rise", *rise)?;
                let run = check.positive("run", *run)?;
                let y = check.y_range(*y_min, *y_max)?;
                if !(1..=MAX_STAIRS).contains(count) {
                    return Err(check.field(
                        "count",
                        format!("`count` of the Stairs is {count}, not in 1 ..= {MAX_STAIRS}"),
                        "give the number of steps",
                    ));
                }
                let mut points = Vec::with_capacity(2 * *count as usize);
                for k in 1..=*count {
                    let x = at + (k - 1) as f64 * run;
                    points.push([x, (k - 1) as f64 * rise]);
                    points.push([x, k as f64 * rise]);
                }
                check.finite("at + count run", at + *count as f64 * run)?;
                check.finite("count rise", *count as f64 * rise)?;
                let description = format!(
                    "{count} stairs {} of {} m rise and {} m run from x = {} m",
                    if rise < 0.0 { "down" } else { "up" },
                    num(rise.abs()),
                    num(run),
                    num(at)
                );
                let line = Polyline::new(points, false);
                (Shape::Extruded { line, y }, description + &lateral(&y))
            }
            TerrainKind::Profile { points, file } => {
                let (points, from, field) = match (points, file) {
                    (Some(points), None) => {
                        (inline_profile(points, &check)?, String::new(), "points")
                    }
                    (None, Some(file)) => {
                        let path = base_dir.join(file);
                        let text = files::read_text(&path)?;
                        let name = path.display().to_string();
                        let source = SourceText {
                            name: &name,
                            text: &text,
                        };
                        let points = files::profile_points(&source)?;
                        (points, format!(" from {file}"), "file")
                    }
                    _ => {
                        return Err(check.field(
                            "points",
                            "a Profile takes exactly one of `points` and `file`".into(),
                            "give `points: [(x, z), ...]` or `file: \"profile.csv\"`",
                        ));
                    }
                };
                check_profile(&points, &check, field)?;
                let line = Polyline::new(points, true);
                let description = format!(
                    "profile of {} points{from} for x in [{}, {}] m",
                    line.xs.len(),
                    num(line.x_first()),
                    num(line.x_last())
                );
                (
                    Shape::Extruded {
                        line,
                        y: YRange::ALL,
                    },
                    description,
                )
            }
            TerrainKind::HeightMap {
                file,
                heights,
                spacing,
                origin,
            } => height_map(file, heights, *spacing, *origin, &check, base_dir)?,
        };
        Ok(Terrain {
            name,
            kind: kind.name(),
            description,
            shape,
        })
    }
}

/// Where a kind came from, to locate its errors: a RON file (searching for the field after
/// the `kind:` key), a command-line shorthand, or nowhere.
pub(crate) enum Origin<'a> {
    /// Built in code.
    None,
    /// A terrain file.
    Ron {
        /// The file.
        source: SourceText<'a>,
        /// Byte offset of the `kind:` key.
        from: usize,
    },
    /// A `--terrain` shorthand.
    Arg(&'a str),
}

/// The validation of one kind: checks values and locates errors at their field.
struct Check<'a> {
    origin: &'a Origin<'a>,
    kind: &'static str,
}

impl Check<'_> {
    /// An error about `field`, located at it when the kind came from a file or an argument.
    fn field(&self, field: &str, message: String, help: &str) -> TerrainError {
        match self.origin {
            Origin::None => TerrainError::invalid(message, help),
            Origin::Ron { source, from } => {
                let key = field.split_whitespace().next().unwrap_or(field);
                let (offset, len) = source.find_key(key, *from).unwrap_or((*from, "kind".len()));
                source.invalid_at(offset, len, message, help)
            }
            Origin::Arg(arg) => crate::shorthand::error_at_key(arg, field, message, help),
        }
    }

    /// `value`, if finite.
    fn finite(&self, field: &str, value: f64) -> Result<f64, TerrainError> {
        if value.is_finite() {
            Ok(value)
        } else {
            Err(self.field(
                field,
                format!(
                    "`{field}` of the {} is {value}, not a finite number",
                    self.kind
                ),
                "give a finite number in metres",
            ))
        }
    }

    /// `value`, if finite and positive.
    fn positive(&self, field: &str, value: f64) -> Result<f64, TerrainError> {
        let value = self.finite(field, value)?;
        if value > 0.0 {
            Ok(value)
        } else {
            Err(self.field(
                field,
                format!(
                    "`{field}` of the {} must be positive, not {value}",
                    self.kind
                ),
                "give a positive length in metres",
            ))
        }
    }

    /// The lateral range, with `y_min < y_max` when both are given.
    fn y_range(&self, min: Option<f64>, max: Option<f64>) -> Result<YRange, TerrainError> {
        let lo = min.map(|v| self.finite("y_min", v)).transpose()?;
        let hi = max.map(|v| self.finite("y_max", v)).transpose()?;
        if let (Some(lo), Some(hi)) = (lo, hi)
            && !(lo < hi)
        {
            return Err(self.field(
                "y_min",
                format!(
                    "`y_min` ({lo}) of the {} must be less than `y_max` ({hi})",
                    self.kind
                ),
                "the feature lies for y in [y_min, y_max]",
            ));
        }
        Ok(YRange {
            min: lo.unwrap_or(f64::NEG_INFINITY),
            max: hi.unwrap_or(f64::INFINITY),
        })
    }
}

/// The points of an inline profile, finite and at most [`MAX_PROFILE_POINTS`].
fn inline_profile(points: &[Pair], check: &Check) -> Result<Vec<[f64; 2]>, TerrainError> {
    if points.len() > MAX_PROFILE_POINTS {
        return Err(check.field(
            "points",
            format!(
                "the profile has {} points, more than {MAX_PROFILE_POINTS}",
                points.len()
            ),
            "resample the profile more coarsely",
        ));
    }
    for (k, p) in points.iter().enumerate() {
        if !(p.0[0].is_finite() && p.0[1].is_finite()) {
            return Err(check.field(
                "points",
                format!(
                    "point {} of the profile, ({}, {}), is not finite",
                    k + 1,
                    p.0[0],
                    p.0[1]
                ),
                "give finite numbers",
            ));
        }
    }
    Ok(points.iter().map(|p| p.0).collect())
}

/// At least two points, x non-decreasing, not all at one x; errors are located at `field`.
fn check_profile(points: &[[f64; 2]], check: &Check, field: &str) -> Result<(), TerrainError> {
    if points.len() < 2 {
        return Err(check.field(
            field,
            format!("a profile needs at least 2 points, it has {}", points.len()),
            "give the profile as (x, z) points with x non-decreasing",
        ));
    }
    for k in 1..points.len() {
        if points[k][0] < points[k - 1][0] {
            return Err(check.field(
                field,
                format!(
                    "point {} of the profile has x = {}, less than the x = {} of point {}",
                    k + 1,
                    points[k][0],
                    points[k - 1][0],
                    k
                ),
                "x must not decrease along a profile; equal x make a vertical face",
            ));
        }
    }
    if points[0][0] == points[points.len() - 1][0] {
        return Err(check.field(
            field,
            format!("all points of the profile are at x = {}", points[0][0]),
            "a profile must span a range of x",
        ));
    }
    Ok(())
}

/// Validates a height map and reads its file.
fn height_map(
    file: &Option<String>,
    heights: &Option<Vec<Vec<f64>>>,
    spacing: Pair,
    origin: Option<Pair>,
    check: &Check,
    base_dir: &Path,
) -> Result<(Shape, String), TerrainError> {
    let dx = check.positive("spacing", spacing.0[0])?;
    let dy = check.positive("spacing", spacing.0[1])?;
    let [x0, y0] = origin.map(|p| p.0).unwrap_or([0.0, 0.0]);
    let x0 = check.finite("origin", x0)?;
    let y0 = check.finite("origin", y0)?;
    let (values, nx, ny, from) = match (file, heights) {
        (Some(file), None) => {
            let path = base_dir.join(file);
            let text = files::read_text(&path)?;
            let name = path.display().to_string();
            let source = SourceText {
                name: &name,
                text: &text,
            };
            let (values, nx, ny) = files::grid_heights(&source)?;
            if nx < 2 || ny < 2 {
                return Err(source.invalid_at(
                    0,
                    1,
                    format!("the height map is {nx} x {ny}, smaller than 2 x 2"),
                    "give at least two rows of at least two heights",
                ));
            }
            (values, nx, ny, format!(" from {file}"))
        }
        (None, Some(rows)) => {
            let (values, nx, ny) = inline_grid(rows, check)?;
            (values, nx, ny, String::new())
        }
        _ => {
            return Err(check.field(
                "spacing",
                "a HeightMap takes exactly one of `file` and `heights`".into(),
                "give `file: \"map.csv\"` or `heights: [[...], ...]`",
            ));
        }
    };
    let grid = Grid {
        x0,
        y0,
        dx,
        dy,
        nx,
        ny,
        z_min: values.iter().copied().fold(f64::INFINITY, f64::min),
        z_max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        heights: values,
    };
    check.finite("spacing", grid.x_last())?;
    check.finite("spacing", grid.y_last())?;
    let description = format!(
        "height map of {nx} x {ny} points{from} for x in [{}, {}] m, y in [{}, {}] m",
        num(x0),
        num(grid.x_last()),
        num(y0),
        num(grid.y_last())
    );
    Ok((Shape::Grid(grid), description))
}

/// The heights of an inline grid, rectangular, finite, at least 2 x 2 and at most
/// [`MAX_GRID_CELLS`].
fn inline_grid(rows: &[Vec<f64>], check: &Check) -> Result<(Vec<f64>, usize, usize), TerrainError> {
    let nx = rows.first().map(Vec::len).unwrap_or(0);
    let ny = rows.len();
    if nx < 2 || ny < 2 {
        return Err(check.field(
            "heights",
            format!("the height map is {nx} x {ny}, smaller than 2 x 2"),
            "give at least two rows of at least two heights",
        ));
    }
    if nx.saturating_mul(ny) > MAX_GRID_CELLS {
        return Err(check.field(
            "heights",
            format!("the height map has {nx} x {ny} cells, more than {MAX_GRID_CELLS}"),
            "resample the height map more coarsely",
        ));
    }
    let mut values = Vec::with_capacity(nx * ny);
    for (j, row) in rows.iter().enumerate() {
        if row.len() != nx {
            return Err(check.field(
                "heights",
                format!(
                    "row {} of the height map has {} values, the first row has {nx}",
                    j + 1,
                    row.len()
                ),
                "a height map is rectangular: give every row the same number of values",
            ));
        }
        if let Some(i) = row.iter().position(|v| !v.is_finite()) {
            return Err(check.field(
                "heights",
                format!(
                    "value {} of row {} of the height map is {}, not a finite number",
                    i + 1,
                    j + 1,
                    row[i]
                ),
                "give finite heights in metres",
            ));
        }
        values.extend_from_slice(row);
    }
    Ok((values, nx, ny))
}

/// ` for y in [a, b] m` for a lateral range, nothing for the whole axis.
fn lateral(y: &YRange) -> String {
    match (y.min.is_finite(), y.max.is_finite()) {
        (true, true) => format!(" for y in [{}, {}] m", num(y.min), num(y.max)),
        (true, false) => format!(" for y >= {} m", num(y.min)),
        (false, true) => format!(" for y <= {} m", num(y.max)),
        (false, false) => String::new(),
    }
}

/// A number for a description: up to four decimals, without trailing zeros.
pub(crate) fn num(v: f64) -> String {
    if v != 0.0 && v.abs() < 1e-3 {
        return format!("{v:.3e}");
    }
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kind(text: &str) -> Result<Terrain, TerrainError> {
        Terrain::load_str(text, "t.ron", Path::new("."))
    }

    #[test]
    fn descriptions_read_as_sentences() {
        let cases = [
            ("Flat()", "flat ground"),
            ("Flat(height: 0.25)", "flat ground at z = 0.25 m"),
            ("Step(at: 0.5, height: -0.1)", "drop of 0.1 m at x = 0.5 m"),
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
