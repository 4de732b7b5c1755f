//! Writing a set of output files all or nothing: each file is rendered into a temporary file
//! beside it and renamed into place only once every one of them has been rendered; an existing
//! file is replaced only when asked to, and a symbolic link is never written through.

pub mod interrupt;
pub mod stdio;

use std::fs;
use std::io::ErrorKind;
use std::path::{Path, PathBuf};

/// Writes every path of `targets` by calling `render(k, temporary)` for the `k`-th of them,
/// then renaming the temporaries into place.
///
/// Before anything is rendered, each target is checked: a symbolic link is refused, and so is
/// an existing file unless `force`. If a rendering fails, every temporary is deleted and no
/// target is touched. The temporary of `dir/name.ext` is `dir/.name.tmp-<pid>.ext` (the
/// picture backends choose the format from the extension, so it stays last); the temporaries
/// are on the process's list of [`interrupt`], which removes them on SIGINT and SIGTERM.
pub fn write_all<F>(targets: &[PathBuf], force: bool, mut render: F) -> Result<(), String>
where
    F: FnMut(usize, &Path) -> Result<(), String>,
{
    check(targets, force)?;
    let mut temps = Temporaries::default();
    for t in targets {
        let tmp = temporary_path(t);
        // `create_new` reserves the name and never opens an existing file or link.
        interrupt::create(&tmp).map_err(|e| {
            format!(
                "cannot write {}: cannot create the temporary file {}: {e}",
                t.display(),
                tmp.display()
            )
        })?;
        temps.0.push(tmp);
    }
    for (k, (t, tmp)) in targets.iter().zip(&temps.0).enumerate() {
        render(k, tmp).map_err(|e| format!("cannot write {}: {e}", t.display()))?;
    }
    // Checked again just before the renames, in case a file appeared meanwhile. `rename`
    // replaces a directory entry and never follows a link that is there.
    for t in targets {
        check_target(t, force)?;
    }
    let mut done: Vec<&Path> = Vec::new();
    for (t, tmp) in targets.iter().zip(&temps.0) {
        if let Err(e) = interrupt::rename(tmp, t) {
            let written = if done.is_empty() {
                String::new()
            } else {
                let names: Vec<String> = done.iter().map(|p| p.display().to_string()).collect();
                format!(" (already written: {})", names.join(", "))
            };
            return Err(format!("cannot write {}: {e}{written}", t.display()));
        }
        done.push(t);
    }
    temps.0.clear();
    Ok(())
}

/// The diagnostic of an output that cannot be written: `--force` is suggested only where it
/// helps (a file that exists); the other messages (a symbolic link, a device, a missing
/// directory, `-`) say themselves what to do.
pub fn output_error(message: String) -> miette::Report {
    if message.ends_with("pass --force to overwrite it") {
        miette::miette!(help = "add --force to replace it", "{message}")
    } else {
        miette::miette!("{message}")
    }
}

/// Whether every target may be written: its directory exists, and it is not a symbolic link,
/// nor an existing file unless `force`, and no two are one file. [`write_all`] checks this too; calling it first
/// refuses before any long computation.
pub fn check(targets: &[PathBuf], force: bool) -> Result<(), String> {
    // Two outputs of one run with one name: the second would replace the first (with
    // `--force`) or be refused after the first was written.
    for (k, t) in targets.iter().enumerate() {
        if targets[..k].iter().any(|u| same_file_name(t, u)) {
            return Err(format!(
                "{} is named for two outputs of this run: give each output its own name",
                t.display()
            ));
        }
    }
    for t in targets {
        check_directory(t)?;
        check_target(t, force)?;
    }
    Ok(())
}

/// Whether two output names are one file: equal paths, or equal names in one directory (as
/// `a/b.svg` and `./a/b.svg`).
fn same_file_name(a: &Path, b: &Path) -> bool {
    let dir = |p: &Path| {
        let d = p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        fs::canonicalize(d).unwrap_or_else(|_| d.to_path_buf())
    };
    a == b || (a.file_name() == b.file_name() && dir(a) == dir(b))
}

/// `prefix.ext` for each extension (`plot` and `plot.svg`, `plot.png` for a prefix `plot`).
pub fn with_extensions(prefix: &Path, extensions: &[&str]) -> Vec<PathBuf> {
    extensions
        .iter()
        .map(|ext| {
            let mut s = prefix.as_os_str().to_owned();
            s.push(".");
            s.push(ext);
            PathBuf::from(s)
        })
        .collect()
}

/// Every file of `--csv FILE` and `--plot PREFIX` (`PREFIX.svg`, `PREFIX.png`), checked
/// together before the work.
pub fn csv_and_plot(csv: Option<&Path>, plot: Option<&Path>) -> Vec<PathBuf> {
    let mut names: Vec<PathBuf> = csv.iter().map(|f| f.to_path_buf()).collect();
    if let Some(prefix) = plot {
        names.extend(with_extensions(prefix, &["svg", "png"]));
    }
    names
}

/// Every output of a run checked together before any is computed or written (see [`check`]),
/// as the command's diagnostic.
pub fn check_outputs(targets: &[PathBuf], force: bool) -> miette::Result<()> {
    check(targets, force).map_err(output_error)
}

/// The temporary file beside `target`: `dir/.name.tmp-<pid>.ext`.
fn temporary_path(target: &Path) -> PathBuf {
    let pid = std::process::id();
    let stem = target
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match target.extension() {
        Some(ext) => format!(".{stem}.tmp-{pid}.{}", ext.to_string_lossy()),
        None => format!(".{stem}.tmp-{pid}"),
    };
    target.with_file_name(name)
}

/// The directory of `target` must exist.
fn check_directory(target: &Path) -> Result<(), String> {
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if dir.is_dir() {
        Ok(())
    } else {
        Err(format!(
            "cannot write {}: the directory {} does not exist; create it first, or name a file in an existing directory",
            target.display(),
            dir.display()
        ))
    }
}

/// A target may be written when it does not exist, or when it is an existing file (not a
/// link, not a directory) and `force` is given.
fn check_target(target: &Path, force: bool) -> Result<(), String> {
    // `-` means standard output to most tools; a picture or table written to a file named
    // `-` surprises (and `--animate -` did so).
    if target.as_os_str() == "-" {
        return Err(
            "`-` is not a file name here: these outputs are written to files, name one (standard output carries the report)"
                .into(),
        );
    }
    match fs::symlink_metadata(target) {
        Ok(m) if m.file_type().is_symlink() => Err(format!(
            "{} is a symbolic link: refusing to write through it; name the file it points to, or another file",
            target.display()
        )),
        Ok(m) if m.is_dir() => Err(format!(
            "{} is a directory: choose another --output prefix",
            target.display()
        )),
        // A device, a pipe or a socket is never replaced, `--force` or not (a rename over
        // /dev/full turned the machine's device into a plain file).
        Ok(m) if !m.is_file() => Err(format!(
            "{} is not a regular file (a device, a pipe or a socket): outputs replace only files; name a file",
            target.display()
        )),
        Ok(_) if !force => Err(format!(
            "{} exists: pass --force to overwrite it",
            target.display()
        )),
        Ok(_) => Ok(()),
        Err(e) if e.kind() == ErrorKind::NotFound => Ok(()),
        Err(e) => Err(format!("cannot write {}: {e}", target.display())),
    }
}

/// Temporary files still to delete (on every early return).
#[derive(Default)]
struct Temporaries(Vec<PathBuf>);

impl Drop for Temporaries {
    fn drop(&mut self) {
        for p in &self.0 {
            interrupt::remove(p);
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn fresh_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "quasistatic_cli_files_{name}_{}",
            std::process::id()
        ));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    /// `--animate -` wrote a GIF to a file named `-`.
    #[test]
    fn a_dash_is_not_an_output_file() {
        let e = check(&[PathBuf::from("-")], true).unwrap_err();
        assert!(e.contains("`-` is not a file name"), "{e}");
    }

    #[test]
    fn temporaries_keep_the_extension_last() {
        let t = temporary_path(Path::new("out/fig6_section.svg"));
        assert_eq!(
            t,
            PathBuf::from(format!("out/.fig6_section.tmp-{}.svg", std::process::id()))
        );
    }

    #[test]
    fn a_failed_rendering_leaves_nothing() {
        let dir = fresh_dir("fail");
        let targets: Vec<PathBuf> = ["a.svg", "b.svg", "c.svg"]
            .iter()
            .map(|n| dir.join(n))
            .collect();
        let r = write_all(&targets, false, |k, tmp| {
            if k == 2 {
                Err("plotting failed: no".into())
            } else {
                fs::write(tmp, "x").map_err(|e| e.to_string())
            }
        });
        let e = r.unwrap_err();
        assert_eq!(
            e,
            format!(
                "cannot write {}: plotting failed: no",
                dir.join("c.svg").display()
            )
        );
        assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
        let _ = fs::remove_dir_all(&dir);
    }

    /// The temporaries are on the process's list while they exist, so that SIGINT and
    /// SIGTERM remove them, and off it once renamed or removed.
    #[test]
    fn temporaries_are_listed_while_they_exist() {
        let dir = fresh_dir("listed");
        let targets = [dir.join("a.svg"), dir.join("b.svg")];
        let mut seen = Vec::new();
        let r = write_all(&targets, false, |k, tmp| {
            seen.push(interrupt::listed(tmp));
            if k == 1 {
                return Err("no".into());
            }
            fs::write(tmp, "x").map_err(|e| e.to_string())
        });
        assert!(r.is_err());
        assert_eq!(seen, [true, true]);
        let mut written = Vec::new();
        write_all(&targets, false, |_, tmp| {
            written.push(tmp.to_path_buf());
            fs::write(tmp, "x").map_err(|e| e.to_string())
        })
        .unwrap();
        assert!(written.iter().all(|t| !interrupt::listed(t) && !t.exists()));
        assert_eq!(entries(&dir), ["a.svg", "b.svg"]);
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn existing_files_need_force_and_links_are_refused() {
        let dir = fresh_dir("force");
        let target = dir.join("a.svg");
        fs::write(&target, "old").unwrap();
        let write = |force| {
            write_all(std::slice::from_ref(&target), force, |_, tmp| {
                fs::write(tmp, "new").map_err(|e| e.to_string())
            })
        };
        assert!(
            write(false)
                .unwrap_err()
                .ends_with("exists: pass --force to overwrite it")
        );
        assert_eq!(fs::read_to_string(&target).unwrap(), "old");
        write(true).unwrap();
        assert_eq!(fs::read_to_string(&target).unwrap(), "new");
        assert_eq!(entries(&dir), ["a.svg"]);
        #[cfg(unix)]
        {
            let victim = dir.join("victim.txt");
            fs::write(&victim, "keep").unwrap();
            fs::remove_file(&target).unwrap();
            std::os::unix::fs::symlink(&victim, &target).unwrap();
            assert!(
                write(true)
                    .unwrap_err()
                    .contains("is a symbolic link: refusing to write through it")
            );
            assert_eq!(fs::read_to_string(&victim).unwrap(), "keep");
            assert_eq!(entries(&dir), ["a.svg", "victim.txt"]);
        }
        let _ = fs::remove_dir_all(&dir);
    }

    /// A device is never replaced, even with `force` (`--csv /dev/full --force` turned the
    /// device into a plain file), and nothing is written for it.
    #[test]
    fn a_device_is_never_replaced() {
        let null = Path::new("/dev/null");
        if !null.exists() {
            return;
        }
        let e = write_all(&[null.to_path_buf()], true, |_, tmp| {
            fs::write(tmp, "x").map_err(|e| e.to_string())
        })
        .unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
        let kind = fs::symlink_metadata(null).unwrap().file_type();
        assert!(!kind.is_file(), "/dev/null was replaced");
    }
}
