//! Positions in the text of an input file and bounded excerpts of it, shared by the located
//! errors of models, terrains and chain files: byte offsets to lines and columns and back, and
//! the excerpt an error quotes, which stays short however long the offending line is.
//!
//! ```
//! use quasistatic_files::source;
//! let text = format!("a: 1\nb: [{}oops]\n", "1,".repeat(1_000_000));
//! let at = text.find("oops").unwrap_or(0);
//! assert_eq!(source::position(&text, at).line, 2);
//! let excerpt = source::excerpt(&text, at, 4);
//! assert!(excerpt.text.len() < 1_000);
//! assert_eq!(&excerpt.text[excerpt.offset..excerpt.offset + 4], "oops");
//! assert!(source::quote(&text, 20).chars().count() <= 21);
//! ```

use std::borrow::Cow;

/// The widest line an excerpt shows, in bytes; a longer one is cut to a window around the
/// span (marked `…`).
pub const EXCERPT_WIDTH: usize = 160;

/// The most characters a message quotes of a token taken from an input (a field, a name, a
/// value): a longer one is cut and marked `…`.
pub const QUOTE_WIDTH: usize = 80;

/// A byte offset with its 1-based line and column (in characters).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Position {
    /// Byte offset, on a character boundary.
    pub offset: usize,
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
}

/// The position of byte `offset` of `text` (clamped to the text and moved back to a character
/// boundary).
pub fn position(text: &str, offset: usize) -> Position {
    let offset = floor_boundary(text, offset);
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    let column = before[line_start..].chars().count() + 1;
    Position {
        offset,
        line,
        column,
    }
}

/// The byte offset of a 1-based line and column (in characters); the end of the line for a
/// column past it, the end of the text for a line past it.
pub fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let mut offset = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return offset
                + l.char_indices()
                    .nth(column.saturating_sub(1))
                    .map(|(b, _)| b)
                    .unwrap_or(l.len());
        }
        offset += l.len();
    }
    text.len()
}

/// The first occurrence of `key:` (`key` as a whole word, then optional blanks and a colon)
/// at or after byte `from`, as `(offset, key.len())`.
pub fn find_key(text: &str, key: &str, from: usize) -> Option<(usize, usize)> {
    let from = floor_boundary(text, from);
    let hay = &text[from..];
    let bytes = hay.as_bytes();
    let mut start = 0;
    while let Some(i) = hay[start..].find(key) {
        let at = start + i;
        let before_ok =
            at == 0 || !(bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_');
        let after = hay[at + key.len()..].trim_start();
        if before_ok && after.starts_with(':') {
            return Some((from + at, key.len()));
        }
        start = at + key.len();
    }
    None
}

/// The text an error shows for a span, and the span in it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Excerpt {
    /// The excerpt: the file's text with every line but the span's and its two neighbours on
    /// each side emptied, and lines longer than [`EXCERPT_WIDTH`] cut to a window around the
    /// span (marked `…`); its line numbers are the file's.
    pub text: String,
    /// Byte offset of the span in `text`.
    pub offset: usize,
    /// Length of the span in `text`, in bytes (at least 1 when `text` is not empty).
    pub len: usize,
}

/// The excerpt of `text` around the span `(offset, len)` (see [`Excerpt`]).
///
/// A span longer than half of [`EXCERPT_WIDTH`] is cut to its start. Its size is the span's
/// few lines, each at most about [`EXCERPT_WIDTH`] bytes, plus one
/// newline for every other line of the file: an error on a line of ten million values prints
/// a short message quickly (it printed 20 MB and took minutes).
///
/// Complexity: linear in the length of `text`.
pub fn excerpt(text: &str, offset: usize, len: usize) -> Excerpt {
    let offset = floor_boundary(text, offset);
    let end = ceil_boundary(text, offset.saturating_add(len.max(1)));
    let span_line = text[..offset].matches('\n').count();
    let mut out = String::new();
    let mut span = (0, 1);
    let mut start = 0;
    for (i, line) in text.split_inclusive('\n').enumerate() {
        let content = line.strip_suffix('\n').unwrap_or(line);
        let newline = &line[content.len()..];
        if i + 2 >= span_line && i <= span_line + 2 {
            if i == span_line {
                // A span longer than half the width is marked by its start.
                let at = offset - start;
                let to = (end - start)
                    .min(content.len())
                    .min(ceil_boundary(content, at + EXCERPT_WIDTH / 2));
                let (a, b) = if content.len() <= EXCERPT_WIDTH {
                    (0, content.len())
                } else {
                    let half = EXCERPT_WIDTH / 2;
                    (
                        floor_boundary(content, at.saturating_sub(half)),
                        ceil_boundary(content, to.max(at) + half),
                    )
                };
                if a > 0 {
                    out.push('…');
                }
                let base = out.len();
                out.push_str(&content[a..b]);
                span = (base + at - a, to.saturating_sub(at).clamp(1, b - at + 1));
                if b < content.len() {
                    out.push('…');
                }
            } else if content.len() <= EXCERPT_WIDTH {
                out.push_str(content);
            } else {
                out.push_str(&content[..floor_boundary(content, EXCERPT_WIDTH)]);
                out.push('…');
            }
        }
        out.push_str(newline);
        start += line.len();
    }
    let offset = span.0.min(out.len());
    let len = span.1.min(out.len() - offset).max(1);
    Excerpt {
        text: out,
        offset,
        len,
    }
}

/// `token` as a message quotes it: whole when it has at most `max` characters, otherwise its
/// first `max` characters and `…` (a field of ten million characters is not repeated in the
/// message about it).
pub fn quote(token: &str, max: usize) -> Cow<'_, str> {
    match token.char_indices().nth(max) {
        None => Cow::Borrowed(token),
        Some((cut, _)) => Cow::Owned(format!("{}…", &token[..cut])),
    }
}

/// A message of `text` shortened to at most about `max` characters: whole when it fits,
/// otherwise its start and its end with ` … ` between them (a parser's message that repeats a
/// huge value keeps what it says about the value, which comes last).
pub fn elide(text: &str, max: usize) -> Cow<'_, str> {
    let count = text.chars().count();
    if count <= max {
        return Cow::Borrowed(text);
    }
    let head = max * 2 / 3;
    let tail = max - head;
    let cut = text
        .char_indices()
        .nth(head)
        .map(|(i, _)| i)
        .unwrap_or(text.len());
    let resume = text
        .char_indices()
        .nth(count - tail)
        .map(|(i, _)| i)
        .unwrap_or(text.len());
    Cow::Owned(format!("{} … {}", &text[..cut], &text[resume..]))
}

/// `i` clamped to `s` and moved back to a character boundary.
fn floor_boundary(s: &str, i: usize) -> usize {
    let mut i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// `i` clamped to `s` and moved on to a character boundary.
fn ceil_boundary(s: &str, i: usize) -> usize {
    let mut i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i += 1;
    }
    i
}

/// A hint for a RON syntax error that the parser's message alone does not explain, from the
/// message and the text at the error's byte `offset`: an unclosed comment, a decimal number
/// where a whole one is expected (RON reads `2.5` as `2` and then stops at the point), a
/// bare word where text is expected.
///
/// ```
/// use quasistatic_files::source::syntax_hint;
/// let text = "Stairs(count: 2.5)";
/// let hint = syntax_hint(text, 15, "Expected comma").unwrap();
/// assert!(hint.contains("whole number"));
/// assert!(syntax_hint("(a: 1) /* x", 7, "Unclosed block comment").unwrap().contains("*/"));
/// ```
pub fn syntax_hint(text: &str, offset: usize, message: &str) -> Option<&'static str> {
    let message = message.to_ascii_lowercase();
    let at = text.get(offset..).and_then(|t| t.chars().next());
    let after_digit = text
        .get(..offset)
        .and_then(|t| t.chars().next_back())
        .is_some_and(|c| c.is_ascii_digit());
    if message.contains("unclosed block comment") {
        Some("close the comment with `*/` (comments are `// ...` to the line's end or `/* ... */`)")
    } else if message.contains("unclosed line comment") {
        Some("end the file with a newline after the comment")
    } else if message.contains("expected integer")
        || (message.contains("expected comma") && at == Some('.') && after_digit)
    {
        Some("a whole number is expected here: write it without a decimal point, e.g. `3`")
    } else if message.contains("expected string") {
        Some("write text in double quotes, e.g. \"m_body\"")
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_count_lines_and_characters() {
        let text = "a\nbé c: 1\n";
        assert_eq!(find_key(text, "c", 0), Some((6, 1)));
        let p = position(text, 6);
        assert_eq!((p.line, p.column), (2, 4));
        assert_eq!(offset_of(text, 2, 4), 6);
        // Inside a character: moved back to its start.
        assert_eq!(position(text, 4).offset, 3);
    }

    #[test]
    fn keys_are_whole_words_followed_by_a_colon() {
        let text = "xkind: 1, kind : 2";
        assert_eq!(find_key(text, "kind", 0), Some((10, 4)));
        assert_eq!(find_key("kind 3", "kind", 0), None);
    }

    #[test]
    fn a_huge_line_is_cut_to_a_window_around_the_span() {
        let long = "é".repeat(100_000);
        let text = format!("first\n{long}BAD{long}\nlast\n");
        let at = text.find("BAD").unwrap_or(0);
        let e = excerpt(&text, at, 3);
        assert!(e.text.len() < 3 * EXCERPT_WIDTH, "{} bytes", e.text.len());
        assert_eq!(&e.text[e.offset..e.offset + e.len], "BAD");
        assert_eq!(e.text.lines().count(), text.lines().count());
        assert!(e.text.starts_with("first\n…") && e.text.ends_with("…\nlast\n"));
        // A huge span is marked by its start.
        let token = "9".repeat(1_000_000);
        let text = format!("a\n{token}\n");
        let e = excerpt(&text, 2, token.len());
        assert!(e.text.len() < 2 * EXCERPT_WIDTH && e.len <= EXCERPT_WIDTH / 2);
        assert_eq!(e.offset, 2);
    }

    #[test]
    fn far_lines_are_emptied_and_short_files_kept() {
        let text = "0\n1\n2\n3\n4\n5\n6\n7\n";
        let e = excerpt(text, 8, 1);
        assert_eq!(e.text, "\n\n2\n3\n4\n5\n6\n\n");
        assert_eq!(&e.text[e.offset..e.offset + 1], "4");
        let empty = excerpt("", 5, 1);
        assert_eq!((empty.text.as_str(), empty.offset), ("", 0));
    }

    #[test]
    fn quotes_are_bounded() {
        assert_eq!(quote("short", 80), "short");
        let long = "x".repeat(1_000);
        let q = quote(&long, 10);
        assert_eq!(q, format!("{}…", "x".repeat(10)));
        assert_eq!(quote("ééé", 2), "éé…");
        let message = format!("invalid type: string \"{long}\", expected f64");
        let e = elide(&message, 60);
        assert!(e.chars().count() <= 63, "{e}");
        assert!(
            e.starts_with("invalid type") && e.ends_with("expected f64"),
            "{e}"
        );
        assert_eq!(elide("fits", 10), "fits");
    }
}
