//! Validation of a terrain kind into a shape and its description: finite values, positive
//! lengths, bounded counts and sizes, ordered profiles, rectangular grids, with errors located
//! at the offending field of the file or the argument.

use std::path::Path;

use crate::error::{SourceText, TerrainError};
use crate::files;
use crate::schema::{Pair, TerrainKind};
use crate::shape::{Grid, Polyline, Shape, SineBump, YRange};
use crate::{MAX_GRID_CELLS, MAX_PROFILE_POINTS, MAX_STAIRS};

/// The shape of a kind and its description; `origin` locates errors and `base_dir` resolves
/// the kind's files.
pub(crate) fn shape(
    kind: &TerrainKind,
    origin: &Origin,
    base_dir: &Path,
) -> Result<(Shape, String), TerrainError> {
    let check = Check {
        origin,
        kind: kind.name(),
    };
    match kind {
        TerrainKind::Flat {
            height,
            y_min,
            y_max,
        } => flat(height.unwrap_or(0.0), (*y_min, *y_max), &check),
        TerrainKind::Step {
            at,
            height,
            y_min,
            y_max,
        } => step(*at, *height, (*y_min, *y_max), &check),
        TerrainKind::Ramp {
            at,
            length,
            rise,
            y_min,
            y_max,
        } => ramp(*at, *length, *rise, (*y_min, *y_max), &check),
        TerrainKind::Sine {
            at,
            length,
            amplitude,
            y_min,
            y_max,
        } => sine(*at, *length, *amplitude, (*y_min, *y_max), &check),
        TerrainKind::Stairs {
            at,
            rise,
            run,
            count,
            y_min,
            y_max,
        } => stairs(*at, *rise, *run, *count, (*y_min, *y_max), &check),
        TerrainKind::Profile { points, file } => profile(points, file, &check, base_dir),
        TerrainKind::HeightMap {
            file,
            heights,
            spacing,
            origin,
        } => height_map(file, heights, *spacing, *origin, &check, base_dir),
    }
}

/// A lateral range as given.
type Lateral = (Option<f64>, Option<f64>);

/// Level ground, everywhere (a plane) or over a lateral range.
fn flat(height: f64, lateral: Lateral, check: &Check) -> Result<(Shape, String), TerrainError> {
    let h = check.finite("height", height)?;
    let y = check.y_range(lateral)?;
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
    Ok((shape, description + &describe_lateral(&y)))
}

/// A step: a vertical face at `at`.
fn step(
    at: f64,
    height: f64,
    lateral: Lateral,
    check: &Check,
) -> Result<(Shape, String), TerrainError> {
    let at = check.finite("at", at)?;
    let h = check.finite("height", height)?;
    let y = check.y_range(lateral)?;
    let word = if h < 0.0 { "drop" } else { "step" };
    let description = format!("{word} of {} m at x = {} m", num(h.abs()), num(at));
    let line = Polyline::new(vec![[at, 0.0], [at, h]], false);
    Ok((
        Shape::Extruded { line, y },
        description + &describe_lateral(&y),
    ))
}

/// A ramp from `at` over `length`.
fn ramp(
    at: f64,
    length: f64,
    rise: f64,
    lateral: Lateral,
    check: &Check,
) -> Result<(Shape, String), TerrainError> {
    let at = check.finite("at", at)?;
    let length = check.positive("length", length)?;
    let rise = check.finite("rise", rise)?;
    let y = check.y_range(lateral)?;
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
    Ok((
        Shape::Extruded { line, y },
        description + &describe_lateral(&y),
    ))
}

/// A sine bump from `at` over `length`.
fn sine(
    at: f64,
    length: f64,
    amplitude: f64,
    lateral: Lateral,
    check: &Check,
) -> Result<(Shape, String), TerrainError> {
    let at = check.finite("at", at)?;
    let length = check.positive("length", length)?;
    let amplitude = check.finite("amplitude", amplitude)?;
    let y = check.y_range(lateral)?;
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
    Ok((Shape::Sine { bump, y }, description + &describe_lateral(&y)))
}

/// `count` stairs from `at`.
fn stairs(
    at: f64,
    rise: f64,
    run: f64,
    count: u64,
    lateral: Lateral,
    check: &Check,
) -> Result<(Shape, String), TerrainError> {
    let at = check.finite("at", at)?;
    let rise = check.finite("rise", rise)?;
    let run = check.positive("run", run)?;
    let y = check.y_range(lateral)?;
    if !(1..=MAX_STAIRS).contains(&count) {
        return Err(check.field(
            "count",
            format!("`count` of the Stairs is {count}, not in 1 ..= {MAX_STAIRS}"),
            "give the number of steps",
        ));
    }
    let mut points = Vec::with_capacity(2 * count as usize);
    for k in 1..=count {
        let x = at + (k - 1) as f64 * run;
        points.push([x, (k - 1) as f64 * rise]);
        points.push([x, k as f64 * rise]);
    }
    check.finite("at + count run", at + count as f64 * run)?;
    check.finite("count rise", count as f64 * rise)?;
    let description = format!(
        "{count} stairs {} of {} m rise and {} m run from x = {} m",
        if rise < 0.0 { "down" } else { "up" },
        num(rise.abs()),
        num(run),
        num(at)
    );
    let line = Polyline::new(points, false);
    Ok((
        Shape::Extruded { line, y },
        description + &describe_lateral(&y),
    ))
}

/// A profile, inline or from a CSV file.
fn profile(
    points: &Option<Vec<Pair>>,
    file: &Option<String>,
    check: &Check,
    base_dir: &Path,
) -> Result<(Shape, String), TerrainError> {
    let (points, from, field) = match (points, file) {
        (Some(points), None) => (inline_profile(points, check)?, String::new(), "points"),
        (None, Some(file)) => {
            let path = base_dir.join(file);
            let text = check.table(file, &path)?;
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
    check_profile(&points, check, field)?;
    let line = Polyline::new(points, true);
    let description = format!(
        "profile of {} points{from} for x in [{}, {}] m",
        line.xs.len(),
        num(line.x_first()),
        num(line.x_last())
    );
    let y = YRange::ALL;
    Ok((Shape::Extruded { line, y }, description))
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
pub(crate) struct Check<'a> {
    origin: &'a Origin<'a>,
    kind: &'static str,
}

impl Check<'_> {
    /// The text of the table `file` that the terrain names (at `path`): a table that cannot
    /// be read is an error at the terrain's `file` field, so that it names the terrain file
    /// and its line as well as the table.
    fn table(&self, file: &str, path: &Path) -> Result<String, TerrainError> {
        files::read_text(path).map_err(|e| match e {
            TerrainError::Io { source, .. } => self.field(
                "file",
                format!(
                    "cannot read the table `{file}` of the {} ({}): {source}",
                    self.kind,
                    path.display()
                ),
                "check the name: a table's path is relative to the terrain file's directory",
            ),
            other => other,
        })
    }

    /// An error about `field`, located at it when the kind came from a file or an argument.
    fn field(&self, field: &str, message: String, help: &str) -> TerrainError {
        match self.origin {
            Origin::None => TerrainError::invalid(message, help),
            Origin::Ron { source, from } => {
                let key = field.split_whitespace().next().unwrap_or(field);
                let (offset, len) = source.find_key(key, *from).unwrap_or((*from, "kind".len()));
                source.invalid_at(offset, len, message, help)
            }
            Origin::Arg(arg) => crate::error::error_at_key(arg, field, message, help),
        }
    }

    /// `value`, if finite and within [`MAX_COORDINATE`](crate::MAX_COORDINATE).
    fn finite(&self, field: &str, value: f64) -> Result<f64, TerrainError> {
        match files::coordinate_problem(value) {
            None => Ok(value),
            Some(problem) => Err(self.field(
                field,
                format!("`{field}` of the {} is {problem}", self.kind),
                "give a finite number in metres, at most 1e9 in magnitude",
            )),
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
    fn y_range(&self, (min, max): Lateral) -> Result<YRange, TerrainError> {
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
        if let Some(problem) =
            files::coordinate_problem(p.0[0]).or(files::coordinate_problem(p.0[1]))
        {
            return Err(check.field(
                "points",
                format!(
                    "a coordinate of point {} of the profile is {problem}",
                    k + 1
                ),
                "give finite numbers in metres, at most 1e9 in magnitude",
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
            let text = check.table(file, &path)?;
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
        if let Some((i, problem)) = row
            .iter()
            .enumerate()
            .find_map(|(i, v)| Some((i, files::coordinate_problem(*v)?)))
        {
            return Err(check.field(
                "heights",
                format!(
                    "value {} of row {} of the height map is {problem}",
                    i + 1,
                    j + 1
                ),
                "give finite heights in metres, at most 1e9 in magnitude",
            ));
        }
        values.extend_from_slice(row);
    }
    Ok((values, nx, ny))
}

/// ` for y in [a, b] m` for a lateral range, nothing for the whole axis.
fn describe_lateral(y: &YRange) -> String {
    match (y.min.is_finite(), y.max.is_finite()) {
        (true, true) => format!(" for y in [{}, {}] m", num(y.min), num(y.max)),
        (true, false) => format!(" for y >= {} m", num(y.min)),
        (false, true) => format!(" for y <= {} m", num(y.max)),
        (false, false) => String::new(),
    }
}

/// A number for a description: up to four decimals, without trailing zeros; in exponent
/// form when very small or large (`1e300`, not 300 digits).
pub(crate) fn num(v: f64) -> String {
    if v != 0.0 && v.abs() < 1e-3 {
        return format!("{v:.3e}");
    }
    if v.abs() >= 1e7 {
        let s = format!("{v:.3e}");
        // 1.000e300 -> 1e300
        return match s.split_once('e') {
            Some((m, e)) => {
                let m = m.trim_end_matches('0').trim_end_matches('.');
                format!("{m}e{e}")
            }
            None => s,
        };
    }
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}
