//! Conversions at the boundary: library errors into located Python exceptions, and the
//! arguments Python passes (chains, measures, strategies, terrains) into library values.

use crate::{ChainError, ModelError, PlacementError, QuasistaticError, TerrainError};
use pyo3::prelude::*;
use quasistatic::NamedChain;
use quasistatic::capability::sweep;
use quasistatic::optimize::{Chain, ChainStatus, SlipMeasure};
use quasistatic::terrain::Terrain;

/// A located Python exception from any error of the library.
pub(crate) fn error(py: Python<'_>, e: &quasistatic::Error) -> PyErr {
    use miette::Diagnostic;
    let hint = e.help().map(|h| h.to_string());
    let mut message = e.to_string();
    if let Some(h) = &hint {
        message.push_str(&format!("\nhelp: {h}"));
    }
    let err = match e {
        quasistatic::Error::Model(_) => ModelError::new_err(message),
        quasistatic::Error::Terrain(_) => TerrainError::new_err(message),
        quasistatic::Error::Optimize(_) => ChainError::new_err(message),
        quasistatic::Error::Placement(_)
        | quasistatic::Error::Mjcf(_)
        | quasistatic::Error::Position(_) => PlacementError::new_err(message),
        quasistatic::Error::Path(_) => pyo3::exceptions::PyValueError::new_err(message),
        // A capability analysis by the kind of its cause: what it was given, or the model,
        // terrain or placement it stands on.
        quasistatic::Error::Capability(c) => {
            use quasistatic::capability::CapabilityError as C;
            match c {
                C::Model(_) => ModelError::new_err(message),
                C::Terrain(_) => TerrainError::new_err(message),
                C::Placement(_) => PlacementError::new_err(message),
                _ => pyo3::exceptions::PyValueError::new_err(message),
            }
        }
        _ => QuasistaticError::new_err(message),
    };
    let location = match e {
        quasistatic::Error::Model(m) => m.location().map(|l| (l.file.clone(), l.line, l.column)),
        quasistatic::Error::Terrain(t) => terrain_location(t),
        _ => None,
    };
    let value = err.value(py);
    let (file, line, column) = match location {
        Some((f, l, c)) => (Some(f), Some(l), Some(c)),
        None => (None, None, None),
    };
    // Setting attributes on a fresh exception instance cannot fail short of memory
    // exhaustion; if it does, the exception still carries the full message.
    let _ = value.setattr("file", file);
    let _ = value.setattr("line", line);
    let _ = value.setattr("column", column);
    let _ = value.setattr("hint", hint);
    err
}

pub(crate) fn terrain_location(
    t: &quasistatic::terrain::TerrainError,
) -> Option<(String, usize, usize)> {
    use quasistatic::terrain::TerrainError;
    match t {
        TerrainError::Syntax { location, .. } => {
            Some((location.file.clone(), location.line, location.column))
        }
        _ => None,
    }
}

/// Converts any library error at a call site.
pub(crate) trait OrRaise<T> {
    fn or_raise(self, py: Python<'_>) -> PyResult<T>;
}

impl<T, E: Into<quasistatic::Error>> OrRaise<T> for Result<T, E> {
    fn or_raise(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| error(py, &e.into()))
    }
}

/// A value error with a hint, for arguments of the bindings themselves.
pub(crate) fn argument(message: String, hint: &str) -> PyErr {
    pyo3::exceptions::PyValueError::new_err(format!("{message}\nhelp: {hint}"))
}

/// A chain by name (`equal_torques`, `paper`, `exact`) or from the RON text of a chain file
/// (`text`), or else from the file `spec` names.
pub(crate) fn chain_of(py: Python<'_>, spec: &str, text: Option<&str>) -> PyResult<Chain> {
    if let Some(text) = text {
        return Chain::from_ron(text, spec).or_raise(py);
    }
    match Chain::builtin(spec) {
        Some(chain) => Ok(chain),
        None => Chain::load_file(spec).map_err(|e| {
            let message = match &e {
                quasistatic::optimize::OptimizeError::ChainRead { .. } => format!(
                    "{e}\nhelp: give `equal_torques`, `paper`, `exact` or the path of a chain file"
                ),
                _ => e.to_string(),
            };
            let err = ChainError::new_err(message);
            let _ = err.value(py).setattr(
                "hint",
                "give `equal_torques`, `paper`, `exact` or the path of a chain file",
            );
            err
        }),
    }
}

pub(crate) fn with_measure(mut chain: Chain, measure: Option<&str>) -> PyResult<Chain> {
    match measure {
        None => {}
        Some("paper") => chain.settings.measure = SlipMeasure::Traction,
        Some("cone") => chain.settings.measure = SlipMeasure::FrictionCone,
        Some(other) => {
            return Err(argument(
                format!("unknown slip measure `{other}`"),
                "give \"paper\" or \"cone\"",
            ));
        }
    }
    Ok(chain)
}

/// The strategies of a list of names (files allowed), as the command line's `--chains`: the
/// built-in `exact` as the reference, the others compared against it.
pub(crate) fn strategies_of(
    py: Python<'_>,
    specs: &[(String, Option<String>)],
) -> PyResult<Vec<NamedChain>> {
    if specs.is_empty() {
        return Err(argument(
            "no chain given".into(),
            "for example chains=[\"equal_torques\", \"paper\", \"exact\"]",
        ));
    }
    specs
        .iter()
        .map(|(name, text)| match (text, NamedChain::builtin(name)) {
            (None, Some(chain)) => Ok(chain),
            _ => Ok(NamedChain::compared(
                name.clone(),
                chain_of(py, name, text.as_deref())?,
            )),
        })
        .collect()
}

pub(crate) fn terrain_of(py: Python<'_>, arg: &str, text: Option<&str>) -> PyResult<Terrain> {
    match text {
        Some(text) => Terrain::load_str(text, arg, std::path::Path::new(".")).or_raise(py),
        None => Terrain::parse_arg(arg, std::path::Path::new(".")).or_raise(py),
    }
}

pub(crate) fn status_name(status: ChainStatus) -> String {
    sweep::status_name(status)
}
