//! Reading terrain files: bounded text reads, and the CSV readers for profiles and height maps.
//!
//! The CSV is parsed by hand: it is a few lines (comma-separated numbers, an optional header,
//! `#` comments and blank lines), and a hand-written reader can name the row, line and column
//! of every mistake without pulling in a CSV crate.

use std::path::Path;

use crate::error::{SourceText, TerrainError, quoted};
use crate::{MAX_FILE_BYTES, MAX_GRID_CELLS, MAX_PROFILE_POINTS};

/// Reads a text file of at most [`MAX_FILE_BYTES`], refusing anything that is not a regular
/// file; a leading byte-order mark is dropped.
pub(crate) fn read_text(path: &Path) -> Result<String, TerrainError> {
    quasistatic_files::read_text(path, "a terrain file", MAX_FILE_BYTES).map_err(|source| {
        TerrainError::Io {
            path: path.display().to_string(),
            source,
        }
    })
}

/// One data row of a CSV file: its 1-based row number (among data rows), and its fields with
/// their byte offsets in the file.
struct Row<'a> {
    number: usize,
    fields: Vec<(usize, &'a str)>,
}

/// The data rows of a CSV text: `#` starts a comment, blank lines are skipped, and a first
/// line none of whose fields is a number is a header.
fn rows<'a>(text: &'a str) -> impl Iterator<Item = Row<'a>> {
    let mut offset = 0;
    let mut first = true;
    let mut number = 0;
    text.split_inclusive('\n').filter_map(move |line| {
        let start = offset;
        offset += line.len();
        let content = line.split('#').next().unwrap_or("");
        if content.trim().is_empty() {
            return None;
        }
        let mut fields = Vec::new();
        let mut at = start;
        for field in content.split(',') {
            let lead = field.len() - field.trim_start().len();
            fields.push((at + lead, field.trim()));
            at += field.len() + 1;
        }
        let is_header = first && fields.iter().all(|(_, f)| f.parse::<f64>().is_err());
        first = false;
        if is_header {
            return None;
        }
        number += 1;
        Some(Row { number, fields })
    })
}

/// What is wrong with a coordinate or height `v`, if anything: not finite, or beyond
/// [`MAX_COORDINATE`](crate::MAX_COORDINATE).
pub(crate) fn coordinate_problem(v: f64) -> Option<String> {
    if !v.is_finite() {
        Some(format!("{v}, not a finite number"))
    } else if v.abs() > crate::MAX_COORDINATE {
        Some(format!(
            "{v:e}, beyond the {:e} m a terrain may reach",
            crate::MAX_COORDINATE
        ))
    } else {
        None
    }
}

/// A field as a finite number within [`MAX_COORDINATE`](crate::MAX_COORDINATE), or an error
/// naming the row, line and column.
fn number(
    source: &SourceText,
    row: &Row,
    (offset, field): (usize, &str),
) -> Result<f64, TerrainError> {
    match field.parse::<f64>() {
        Ok(v) => match coordinate_problem(v) {
            None => Ok(v),
            Some(problem) => Err(source.invalid_at(
                offset,
                field.len(),
                format!("row {} has the value {problem}", row.number),
                "give finite numbers in metres, at most 1e9 in magnitude",
            )),
        },
        Err(_) => Err(source.invalid_at(
            offset,
            field.len(),
            format!(
                "row {} has `{}`, which is not a number",
                row.number,
                quoted(field)
            ),
            "a row holds comma-separated numbers; only the first line may be a header",
        )),
    }
}

/// The points of a profile CSV file: rows `x,z` with x non-decreasing.
pub(crate) fn profile_points(source: &SourceText) -> Result<Vec<[f64; 2]>, TerrainError> {
    let mut points: Vec<[f64; 2]> = Vec::new();
    for row in rows(source.text) {
        if row.fields.len() != 2 {
            let (offset, _) = row.fields[0];
            return Err(source.invalid_at(
                offset,
                1,
                format!(
                    "row {} has {} fields, a profile row is `x,z`",
                    row.number,
                    row.fields.len()
                ),
                "write one point per line as `x,z`",
            ));
        }
        if points.len() >= MAX_PROFILE_POINTS {
            return Err(source.invalid_at(
                row.fields[0].0,
                1,
                format!("the profile has more than {MAX_PROFILE_POINTS} points"),
                "resample the profile more coarsely",
            ));
        }
        let x = number(source, &row, row.fields[0])?;
        let z = number(source, &row, row.fields[1])?;
        if let Some(&[previous, _]) = points.last()
            && x < previous
        {
            return Err(source.invalid_at(
                row.fields[0].0,
                row.fields[0].1.len(),
                format!(
                    "row {} has x = {x}, less than the x = {previous} of the row before",
                    row.number
                ),
                "x must not decrease along a profile; equal x make a vertical face",
            ));
        }
        points.push([x, z]);
    }
    Ok(points)
}

/// The heights of a height-map CSV file, row-major (row j first), with the number of columns
/// and rows. Every row must have as many values as the first.
pub(crate) fn grid_heights(source: &SourceText) -> Result<(Vec<f64>, usize, usize), TerrainError> {
    let mut heights = Vec::new();
    let mut columns = 0;
    let mut count = 0;
    for row in rows(source.text) {
        if count == 0 {
            columns = row.fields.len();
        } else if row.fields.len() != columns {
            let (offset, _) = row.fields[0];
            return Err(source.invalid_at(
                offset,
                1,
                format!(
                    "row {} has {} values, the first row has {columns}",
                    row.number,
                    row.fields.len()
                ),
                "a height map is rectangular: give every row the same number of values",
            ));
        }
        if heights.len() + columns > MAX_GRID_CELLS {
            return Err(source.invalid_at(
                row.fields[0].0,
                1,
                format!("the height map has more than {MAX_GRID_CELLS} cells"),
                "resample the height map more coarsely",
            ));
        }
        for &field in &row.fields {
            heights.push(number(source, &row, field)?);
        }
        count += 1;
    }
    Ok((heights, columns, count))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn source(text: &str) -> SourceText<'_> {
        SourceText {
            name: "t.csv",
            text,
        }
    }

    #[test]
    fn profile_rows_skip_header_comments_and_blank_lines() {
        let text = "x, z\n# a comment\n\n0, 0\n1,0.5 # trailing\n";
        let points = profile_points(&source(text)).ok();
        assert_eq!(points, Some(vec![[0.0, 0.0], [1.0, 0.5]]));
    }

    #[test]
    fn a_bad_number_names_its_row_and_line() {
        let text = "0,0\n1,abc\n";
        let e = profile_points(&source(text)).err();
        let location = e.as_ref().and_then(|e| e.location()).cloned();
        assert_eq!(location.map(|l| (l.line, l.column)), Some((2, 3)));
        assert!(e.is_some_and(|e| e.to_string().contains("row 2 has `abc`")));
        let e = profile_points(&source("0,0\n1,NaN\n")).err();
        assert!(e.is_some_and(|e| e.to_string().contains("not a finite number")));
    }

    #[test]
    fn a_ragged_grid_names_the_row() {
        let text = "0,0,0\n0,1,0\n0,0\n";
        let e = grid_heights(&source(text)).err();
        assert_eq!(
            e.as_ref().and_then(|e| e.location()).map(|l| l.line),
            Some(3)
        );
        assert!(e.is_some_and(|e| {
            e.to_string()
                .contains("row 3 has 2 values, the first row has 3")
        }));
        let ok = grid_heights(&source("1,2\n3,4\n")).ok();
        assert_eq!(ok, Some((vec![1.0, 2.0, 3.0, 4.0], 2, 2)));
    }
}
