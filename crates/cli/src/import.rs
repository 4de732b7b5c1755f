//! `import`: a rover description (URDF, xacro, SDF, MJCF) as a model file, with the
//! diagnosis of its mechanism; the work is `quasistatic::import`, this module converts the
//! arguments, prints the diagnosis and writes the model all or nothing.

use crate::out::{Out, outln};
use crate::{Exit, files};
use miette::{Result, miette};
use quasistatic::import::{Format, ImportSettings, XacroSettings, import_file};
use std::path::PathBuf;

/// What `import` was asked.
pub struct Request {
    /// The description file.
    pub file: PathBuf,
    /// The import options.
    pub settings: ImportSettings,
    /// `-o`: the model file to write (the model is printed when absent).
    pub output: Option<PathBuf>,
    /// `--force`.
    pub force: bool,
    /// `--json`.
    pub json: bool,
}

/// `NAME=VALUE` pairs of a repeatable option.
pub fn pairs(option: &str, values: &[String]) -> Result<Vec<(String, String)>> {
    values
        .iter()
        .map(|a| {
            a.split_once('=')
                .map(|(n, v)| (n.trim().to_string(), v.trim().to_string()))
                .filter(|(n, _)| !n.is_empty())
                .ok_or_else(|| {
                    miette!(
                        help = format!("write {option} NAME=VALUE"),
                        "`{option} {a}` is not NAME=VALUE"
                    )
                })
        })
        .collect()
}

/// The import settings of the command's options.
#[allow(clippy::too_many_arguments)]
pub fn settings(
    format: Option<Format>,
    root: Option<String>,
    wheels: Vec<String>,
    passive: Vec<String>,
    lock: Vec<String>,
    differential: &[String],
    args: &[String],
    packages: &[String],
    masses: &[String],
    radius: Option<f64>,
) -> Result<ImportSettings> {
    let masses = pairs("--mass", masses)?
        .into_iter()
        .map(|(n, v)| {
            v.parse::<f64>()
                .ok()
                .filter(|m| m.is_finite() && *m >= 0.0)
                .map(|m| (n.clone(), m))
                .ok_or_else(|| {
                    miette!(
                        help = "give the mass in kg, a non-negative number",
                        "`--mass {n}={v}` is not a mass"
                    )
                })
        })
        .collect::<Result<Vec<_>>>()?;
    let differential = differential
        .iter()
        .map(|d| {
            d.split_once(',')
                .map(|(a, b)| (a.trim().to_string(), b.trim().to_string()))
                .ok_or_else(|| {
                    miette!(
                        help = "name the two rocker joints: --differential LEFT,RIGHT",
                        "`--differential {d}` is not two joints"
                    )
                })
        })
        .collect::<Result<Vec<_>>>()?;
    if let Some(r) = radius.filter(|r| !(r.is_finite() && *r > 0.0)) {
        return Err(miette!(
            help = "give the wheel radius in metres",
            "`--radius {r}` is not a radius"
        ));
    }
    Ok(ImportSettings {
        format,
        root,
        wheels,
        passive,
        lock,
        differential,
        masses,
        radius,
        xacro: XacroSettings {
            args: pairs("--arg", args)?.into_iter().collect(),
            packages: pairs("--package", packages)?
                .into_iter()
                .map(|(n, d)| (n, PathBuf::from(d)))
                .collect(),
        },
    })
}

/// `quasistatic import`.
pub fn run(r: &Request, out: &mut Out) -> Result<Exit> {
    if let Some(o) = &r.output {
        files::check(std::slice::from_ref(o), r.force).map_err(files::output_error)?;
    }
    let imported = import_file(&r.file, &r.settings)?;
    if let Some(o) = &r.output {
        files::write_all(std::slice::from_ref(o), r.force, |_, tmp| {
            std::fs::write(tmp, &imported.text).map_err(|e| e.to_string())
        })
        .map_err(files::output_error)?;
    }
    if r.json {
        let value = serde_json::json!({
            "model": r.output.as_ref().map(|o| o.display().to_string()),
            "text": if r.output.is_none() { Some(&imported.text) } else { None },
            "diagnosis": imported.diagnosis,
        });
        out.json(&value)?;
    } else {
        if r.output.is_none() {
            // The diagnosis as comments after the model, so that the output is a model file.
            out.raw(&imported.text);
            for line in imported.diagnosis.to_text().lines() {
                outln!(out, "// {line}");
            }
        } else {
            out.raw(&imported.diagnosis.to_text());
        }
        if let Some(o) = &r.output {
            outln!(out, "wrote {}", o.display());
        }
    }
    Ok(Exit::Success)
}
