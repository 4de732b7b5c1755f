//! `quasistatic.import_model`: a URDF, xacro, SDF or MJCF description as a model file's text
//! and its diagnosis, as `quasistatic import` gives them.

use crate::ModelError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quasistatic::import::{Format, ImportSettings, import_file};
use std::path::PathBuf;

/// The format named `name` (`urdf`, `xacro`, `sdf`, `mjcf`).
fn format_of(name: &str) -> PyResult<Format> {
    match name.to_ascii_lowercase().as_str() {
        "urdf" => Ok(Format::Urdf),
        "xacro" => Ok(Format::Xacro),
        "sdf" => Ok(Format::Sdf),
        "mjcf" => Ok(Format::Mjcf),
        other => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "format `{other}` is none of urdf, xacro, sdf, mjcf"
        ))),
    }
}

/// Imports the robot description at `path` (the CLI's `quasistatic import`): returns a dict
/// with `text` (the RON model, which `Pipeline.from_str` or a file takes as it is) and
/// `diagnosis` (the mobility, the joints' roles, what is wrong with the description).
#[pyfunction]
#[pyo3(signature = (path, format=None, root=None, wheels=None, passive=None, lock=None,
                    differential=None, args=None, packages=None, masses=None, radius=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn import_model<'py>(
    py: Python<'py>,
    path: PathBuf,
    format: Option<&str>,
    root: Option<String>,
    wheels: Option<Vec<String>>,
    passive: Option<Vec<String>>,
    lock: Option<Vec<String>>,
    differential: Option<Vec<(String, String)>>,
    args: Option<std::collections::BTreeMap<String, String>>,
    packages: Option<std::collections::BTreeMap<String, PathBuf>>,
    masses: Option<std::collections::BTreeMap<String, f64>>,
    radius: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut settings = ImportSettings {
        format: format.map(format_of).transpose()?,
        root,
        wheels: wheels.unwrap_or_default(),
        passive: passive.unwrap_or_default(),
        lock: lock.unwrap_or_default(),
        differential: differential.unwrap_or_default(),
        masses: masses.unwrap_or_default().into_iter().collect(),
        radius,
        ..Default::default()
    };
    settings.xacro.args = args.unwrap_or_default();
    settings.xacro.packages = packages.unwrap_or_default();
    let imported = py.detach(|| import_file(&path, &settings)).map_err(|e| {
        use miette::Diagnostic;
        let mut message = e.to_string();
        if let Some(h) = e.help() {
            message.push_str(&format!("\nhelp: {h}"));
        }
        ModelError::new_err(message)
    })?;
    let d = PyDict::new(py);
    d.set_item("text", &imported.text)?;
    d.set_item("diagnosis", pythonize::pythonize(py, &imported.diagnosis)?)?;
    Ok(d)
}
