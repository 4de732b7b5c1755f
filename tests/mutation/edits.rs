//! The mutation operators of `tests/mutation.rs`: line, number, degree-of-freedom, name,
//! deeply nested and byte-level edits of a model text, drawn from a seeded generator.

use super::{DEEP, PAREN_DEPTH};
use crate::common::Rng;

/// Replacements of a number.
const NUMBERS: [&str; 12] = [
    "0",
    "-1",
    "1",
    "1e308",
    "-1e308",
    "1e-300",
    "1e400",
    "123456789012345678901234567890",
    "-0.0",
    "inf",
    "NaN",
    "NAN_IN_QUOTES",
];

/// Factors of the number-scaling edit.
const SCALES: [f64; 8] = [-1.0, 0.5, 2.0, 10.0, 1e3, 1e6, 1e-3, 1e-6];

/// Replacements of a degree-of-freedom shorthand.
const DOFS: [&str; 14] = [
    "Revolute(X)",
    "Revolute(Y)",
    "Revolute(Z)",
    "Prismatic(X)",
    "Prismatic(Z)",
    "Cylindrical(Y)",
    "Universal(Y, X)",
    "Universal(Y, Y)",
    "Spherical",
    "SphericalSlider(Z)",
    "Fixed",
    "Dofs([Tx, Ry])",
    "Dofs([])",
    "Dofs([Ry, Ry, Rx, Tx, Ty, Tz, Rz])",
];

/// Strings appended as garbage.
const GARBAGE: [&str; 8] = [
    ")",
    "]])}",
    "Model()",
    "// trailing comment",
    "\u{0}\u{1}\u{7f}",
    "ü€𝄞",
    "(((((((((((",
    ",,,,",
];

/// The byte spans `[i, i + len)` where `is_start(text, i)` gives `Some(len)`, left to right and
/// not overlapping.
fn spans(text: &str, is_start: impl Fn(&str, usize) -> Option<usize>) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < text.len() {
        if let Some(len) = is_start(text, i) {
            out.push((i, i + len));
            i += len.max(1);
        } else {
            i += text[i..].chars().next().map_or(1, char::len_utf8);
        }
    }
    out
}

/// Numbers (`12`, `-0.5`, `7.0e10`) not part of a name.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    spans(text, |_, i| {
        let prev_ok = i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if !prev_ok || !b[i].is_ascii_digit() {
            return None;
        }
        let mut j = i;
        while j < b.len() && (b[j].is_ascii_digit() || b[j] == b'.') {
            j += 1;
        }
        if j < b.len() && (b[j] == b'e' || b[j] == b'E') {
            let mut k = j + 1;
            if k < b.len() && (b[k] == b'+' || b[k] == b'-') {
                k += 1;
            }
            if k < b.len() && b[k].is_ascii_digit() {
                while k < b.len() && b[k].is_ascii_digit() {
                    k += 1;
                }
                j = k;
            }
        }
        Some(j - i)
    })
}

/// Quoted strings, quotes excluded (`"max_trq"` gives the span of `max_trq`).
fn quoted_spans(text: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut open = None;
    for (i, c) in text.char_indices() {
        match (c, open) {
            ('"', None) => open = Some(i + 1),
            ('"', Some(s)) => {
                out.push((s, i));
                open = None;
            }
            ('\n', Some(_)) => open = None,
            _ => {}
        }
    }
    out
}

/// Identifiers (`body`, `Revolute`, `mass`).
fn identifier_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    spans(text, |_, i| {
        let prev_ok = i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if !prev_ok || !(b[i].is_ascii_alphabetic() || b[i] == b'_') {
            return None;
        }
        let mut j = i;
        while j < b.len() && (b[j].is_ascii_alphanumeric() || b[j] == b'_') {
            j += 1;
        }
        Some(j - i)
    })
}

/// True when byte `i` of `text` lies inside a quoted string on its line.
fn in_quotes(text: &str, i: usize) -> bool {
    let line_start = text[..i].rfind('\n').map_or(0, |k| k + 1);
    text[line_start..i].matches('"').count() % 2 == 1
}

/// A char boundary at or below `i`.
pub(crate) fn boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn pick<'a, T>(rng: &mut Rng, v: &'a [T]) -> Option<&'a T> {
    (!v.is_empty()).then(|| &v[rng.index(v.len())])
}

fn replace(text: &str, (a, b): (usize, usize), with: &str) -> String {
    format!("{}{with}{}", &text[..a], &text[b..])
}

/// An edit's new text and what was done, or why there was nothing to edit.
type Edit = Result<(String, String), &'static str>;

/// One edit of `text`; returns the new text and what was done.
/// `deep` allows the deep-nesting edit (one per mutant, so that two do not add up).
fn mutate_once(text: &str, rng: &mut Rng, deep: bool) -> (String, String, bool) {
    let op = match rng.index(18) {
        10 if !deep => 15,
        op => op,
    };
    let edit = match op {
        0..=2 => edit_lines(text, rng, op),
        3..=5 | 16..=17 => edit_number(text, rng, op),
        6 => edit_dofs(text, rng),
        7..=8 | 14 => edit_name(text, rng, op),
        10 => edit_deep(text, rng),
        _ => edit_bytes(text, rng, op),
    };
    match edit {
        Ok((text, what)) => (text, what, op == 10),
        Err(nothing) => (text.to_string(), nothing.to_string(), false),
    }
}

/// Delete, duplicate or swap lines.
fn edit_lines(text: &str, rng: &mut Rng, op: usize) -> Edit {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let n = lines.len().max(1);
    let join = |v: &[&str]| v.concat();
    Ok({
        match op {
            0 => {
                let k = rng.index(n);
                let mut v = lines.clone();
                if k < v.len() {
                    v.remove(k);
                }
                (join(&v), format!("delete line {}", k + 1))
            }
            1 => {
                let k = rng.index(n);
                let mut v = lines.clone();
                if k < v.len() {
                    v.insert(k, lines[k]);
                }
                (join(&v), format!("duplicate line {}", k + 1))
            }
            _ => {
                let (a, b) = (rng.index(n), rng.index(n));
                let mut v = lines.clone();
                if a < v.len() && b < v.len() {
                    v.swap(a, b);
                }
                (join(&v), format!("swap lines {} and {}", a + 1, b + 1))
            }
        }
    })
}

/// Replace a number by an extreme one, or scale it.
fn edit_number(text: &str, rng: &mut Rng, op: usize) -> Edit {
    Ok({
        match op {
            3..=5 => {
                let spans = number_spans(text);
                let Some(&span) = pick(rng, &spans) else {
                    return Err("no number");
                };
                let with = *pick(rng, &NUMBERS).unwrap();
                let quoted = in_quotes(text, span.0);
                let with = match (with, quoted) {
                    ("NAN_IN_QUOTES", true) => "0/0".to_string(),
                    ("NAN_IN_QUOTES", false) => "\"0/0\"".to_string(),
                    (w, _) => w.to_string(),
                };
                (
                    replace(text, span, &with),
                    format!("number `{}` -> `{with}`", &text[span.0..span.1]),
                )
            }
            _ => {
                // Scale a number: the model stays valid more often, in another numerical regime.
                let spans = number_spans(text);
                let Some(&span) = pick(rng, &spans) else {
                    return Err("no number");
                };
                let old = &text[span.0..span.1];
                let factor = *pick(rng, &SCALES).unwrap();
                let with = match old.parse::<f64>() {
                    Ok(v) => format!("{:e}", v * factor),
                    Err(_) => old.to_string(),
                };
                (
                    replace(text, span, &with),
                    format!("number `{old}` -> `{with}` (x {factor:e})"),
                )
            }
        }
    })
}

/// Change a `Revolute(..)` into another degree-of-freedom shorthand.
fn edit_dofs(text: &str, rng: &mut Rng) -> Edit {
    Ok({
        let starts: Vec<(usize, usize)> = text
            .match_indices("Revolute(")
            .filter_map(|(i, _)| text[i..].find(')').map(|k| (i, i + k + 1)))
            .collect();
        let Some(&span) = pick(rng, &starts) else {
            return Err("no revolute");
        };
        let with = *pick(rng, &DOFS).unwrap();
        (
            replace(text, span, with),
            format!("`{}` -> `{with}`", &text[span.0..span.1]),
        )
    })
}

/// Rename an identifier or a quoted name, or put another quoted expression in its place.
fn edit_name(text: &str, rng: &mut Rng, op: usize) -> Edit {
    Ok({
        match op {
            7..=8 => {
                // Rename an identifier or a quoted name: a typo, another name of the file, empty.
                let ids = if rng.unit() < 0.5 {
                    quoted_spans(text)
                } else {
                    identifier_spans(text)
                };
                let Some(&span) = pick(rng, &ids) else {
                    return Err("no identifier");
                };
                let old = &text[span.0..span.1];
                let with = match rng.index(4) {
                    0 => format!("{old}x"),
                    1 => String::new(),
                    2 => old.chars().rev().collect(),
                    _ => {
                        let &(a, b) = pick(rng, &ids).unwrap();
                        text[a..b].to_string()
                    }
                };
                (
                    replace(text, span, &with),
                    format!("rename `{old}` -> `{with}`"),
                )
            }
            _ => {
                // Replace a quoted expression by another of the file (a part name by a state
                // variable, an angle by a parameter...).
                let q = quoted_spans(text);
                let (Some(&a), Some(&b)) = (pick(rng, &q), pick(rng, &q)) else {
                    return Err("no quoted string");
                };
                let with = text[b.0..b.1].to_string();
                (
                    replace(text, a, &with),
                    format!("`{}` -> `{with}`", &text[a.0..a.1]),
                )
            }
        }
    })
}

/// Deep nesting inside a quoted expression.
fn edit_deep(text: &str, rng: &mut Rng) -> Edit {
    Ok({
        // Deep nesting inside a quoted expression.
        let q = quoted_spans(text);
        let Some(&span) = pick(rng, &q) else {
            return Err("no quoted string");
        };
        let old = &text[span.0..span.1];
        let (with, what) = match rng.index(4) {
            0 => (
                format!(
                    "{}{old}{}",
                    "(".repeat(PAREN_DEPTH),
                    ")".repeat(PAREN_DEPTH)
                ),
                "parentheses",
            ),
            1 => (format!("{}{old}", "- ".repeat(DEEP)), "minus signs"),
            2 => (
                format!("{}{old}", "(".repeat(PAREN_DEPTH)),
                "open parentheses",
            ),
            _ => (
                format!("{old}{}", "^1".repeat(DEEP)),
                "powers (right-associative)",
            ),
        };
        (
            replace(text, span, &with),
            format!("deep {what} around `{old}`"),
        )
    })
}

/// Delete a bracket, append garbage, insert a byte-order mark, truncate, or edit a byte.
fn edit_bytes(text: &str, rng: &mut Rng, op: usize) -> Edit {
    Ok({
        match op {
            9 => {
                let brackets: Vec<(usize, usize)> = text
                    .char_indices()
                    .filter(|(_, c)| "()[]{}".contains(*c))
                    .map(|(i, _)| (i, i + 1))
                    .collect();
                let Some(&span) = pick(rng, &brackets) else {
                    return Err("no bracket");
                };
                (
                    replace(text, span, ""),
                    format!("delete `{}` at byte {}", &text[span.0..span.1], span.0),
                )
            }
            11 => {
                let g = *pick(rng, &GARBAGE).unwrap();
                (format!("{text}{g}"), format!("append {g:?}"))
            }
            12 => {
                let at = if rng.unit() < 0.5 {
                    0
                } else {
                    boundary(text, rng.index(text.len() + 1))
                };
                (
                    format!("{}\u{FEFF}{}", &text[..at], &text[at..]),
                    format!("BOM at byte {at}"),
                )
            }
            13 => {
                let at = boundary(text, rng.index(text.len() + 1));
                (text[..at].to_string(), format!("truncate at byte {at}"))
            }
            _ => {
                // A random byte-level edit: delete, or insert one ASCII character.
                let at = boundary(text, rng.index(text.len() + 1));
                if rng.unit() < 0.5 && at < text.len() {
                    let end = at + text[at..].chars().next().map_or(1, char::len_utf8);
                    (
                        replace(text, (at, end), ""),
                        format!("delete byte {at} `{}`", &text[at..end]),
                    )
                } else {
                    let c = (b' ' + rng.index(95) as u8) as char;
                    (
                        format!("{}{c}{}", &text[..at], &text[at..]),
                        format!("insert `{c}` at byte {at}"),
                    )
                }
            }
        }
    })
}

/// A mutant: one to three edits.
pub(crate) fn mutant(text: &str, rng: &mut Rng) -> (String, Vec<String>) {
    let edits = match rng.index(20) {
        0..=11 => 1,
        12..=16 => 2,
        _ => 3,
    };
    let mut text = text.to_string();
    let mut what = Vec::new();
    let mut deep = true;
    for _ in 0..edits {
        let (t, w, was_deep) = mutate_once(&text, rng, deep);
        deep &= !was_deep;
        text = t;
        what.push(w);
    }
    (text, what)
}
