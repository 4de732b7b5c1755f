//! Bounded reading of input files, the one reader of every file quasistatic takes as input
//! (models, terrains, chains, profiles): a device, a FIFO or a directory is refused before it
//! is opened, a file larger than the bound before it is read, and at most the bound plus one
//! byte is ever read (a file that grows while it is read is caught too). [`source`] turns
//! offsets in such a file into lines and columns and cuts the bounded excerpts that errors
//! quote.
//!
//! ```
//! let dir = std::env::temp_dir();
//! let path = dir.join("quasistatic_files_doc.txt");
//! std::fs::write(&path, "\u{feff}text").unwrap();
//! assert_eq!(quasistatic_files::read_text(&path, "note", 1024).unwrap(), "text");
//! assert!(quasistatic_files::read_text(&path, "note", 3).is_err());
//! assert!(quasistatic_files::read_text(&dir, "note", 1024).is_err());
//! # std::fs::remove_file(&path).unwrap();
//! ```

pub mod source;

use std::io::{Error, ErrorKind, Read};
use std::path::Path;

/// Reads `path` as UTF-8 text of at most `max_bytes` bytes, dropping a leading byte-order
/// mark; `what` names the kind of file in the messages ("a model file"). The error is an
/// [`std::io::Error`] (kind `InvalidData` for a file that is not a regular one, too large or
/// not UTF-8) for the caller to wrap with the path.
pub fn read_text(path: &Path, what: &str, max_bytes: u64) -> Result<String, Error> {
    let invalid = |message: String| Error::new(ErrorKind::InvalidData, message);
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(invalid("it is not a regular file".into()));
    }
    if meta.len() > max_bytes {
        return Err(invalid(format!(
            "it has {} bytes, more than the {max_bytes} {what} may have",
            meta.len()
        )));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        return Err(invalid(format!(
            "it has more than the {max_bytes} bytes {what} may have"
        )));
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        invalid(format!(
            "it is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ))
    })?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}
