//! Tidy CSV tables (one row per position, height or design) for spreadsheets and pandas,
//! written all or nothing like the pictures.

use crate::files;
use miette::Result;
use std::path::Path;

/// A CSV field, quoted when it holds a comma, a quote or a line break.
pub fn field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// A sweep's or a comparison's cell as text: numbers (and a missing one) through `number`,
/// counts as integers, text as it is.
pub fn cell(
    v: Option<&quasistatic::capability::sweep::Value>,
    number: impl Fn(Option<f64>) -> String,
) -> String {
    use quasistatic::capability::sweep::Value;
    match v {
        Some(Value::Number(x)) => number(Some(*x)),
        Some(Value::Count(n)) => n.to_string(),
        Some(Value::Text(t)) => t.clone(),
        Some(Value::Missing) | None => number(None),
    }
}

/// A number as a CSV cell (empty for none): the shortest round-trip form, in exponent form
/// for very small or very large magnitudes, `0` for minus zero.
pub fn number(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| {
        if x == 0.0 {
            "0".into()
        } else if x.abs() < 1e-4 || x.abs() >= 1e15 {
            format!("{x:e}")
        } else {
            x.to_string()
        }
    })
}

/// Writes `header` and `rows` (cells already rendered) to `path`; an existing file is replaced
/// only with `force`.
pub fn write(path: &Path, force: bool, header: &[String], rows: &[Vec<String>]) -> Result<()> {
    let mut text = header
        .iter()
        .map(|h| field(h))
        .collect::<Vec<_>>()
        .join(",");
    text.push('\n');
    for row in rows {
        text.push_str(&row.join(","));
        text.push('\n');
    }
    files::write_all(&[path.to_path_buf()], force, |_, tmp| {
        std::fs::write(tmp, &text).map_err(|e| e.to_string())
    })
    .map_err(crate::files::output_error)
}
