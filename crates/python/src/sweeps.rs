//! The design sweeps of `quasistatic.sweep` and `quasistatic.dask.sweep`: one function that
//! evaluates rows of designs with the metrics of `capability::sweep`.

use crate::convert::{OrRaise, argument, chain_of, strategies_of, terrain_of, with_measure};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quasistatic::capability::sweep::{Design, Metric, Row, Value};
use quasistatic::capability::{ClimbSettings, Obstacle};
use quasistatic::{Parallelism, Path};

/// A chain named `name`, with the RON text of its file when it is one.
type ChainSpec = (String, Option<String>);

/// The rows of designs of a sweep (see `quasistatic.sweep`): the model text, the parameter
/// names and one list of values per design, and the metric with its settings. Returns one
/// dict per row: `design` (the index in `designs` plus `offset`), `state`, and the metric's
/// columns. With `parallel` the designs run on all cores (rayon); without, on this thread
/// (the GIL released either way).
#[pyfunction]
#[pyo3(signature = (text, file, names, designs, metric, *, offset = 0, states = vec![None], chain = ("exact".to_string(), None), measure = None, chains = vec![("equal_torques".to_string(), None), ("exact".to_string(), None)], heights = "0.5r:4r:0.5r".to_string(), mus = vec![0.5, 0.8, 1.0], terrain = None, path = (0.0, 1.0, 0.01), parallel = true))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn evaluate_designs<'py>(
    py: Python<'py>,
    text: &str,
    file: &str,
    names: Vec<String>,
    designs: Vec<Vec<f64>>,
    metric: &str,
    offset: usize,
    states: Vec<Option<String>>,
    chain: ChainSpec,
    measure: Option<&str>,
    chains: Vec<ChainSpec>,
    heights: String,
    mus: Vec<f64>,
    terrain: Option<ChainSpec>,
    path: (f64, f64, f64),
    parallel: bool,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    if let Some(mu) = mus.iter().find(|m| !(m.is_finite() && **m > 0.0)) {
        return Err(argument(
            format!("the friction coefficient {mu} is not positive"),
            "give positive numbers",
        ));
    }
    let metric = match metric {
        "optimize" => Metric::Optimize {
            states,
            chain: with_measure(chain_of(py, &chain.0, chain.1.as_deref())?, measure)?,
        },
        "climb" => Metric::Climb(ClimbSettings {
            obstacle: Obstacle::Step,
            heights: heights.parse().or_raise(py)?,
            mus,
            spacing: None,
            refine: 4,
        }),
        "gradeability" => Metric::Gradeability { mus },
        "traverse" => {
            let Some((arg, text)) = terrain else {
                return Err(argument(
                    "the traverse metric needs a terrain".into(),
                    "add terrain=\"step:at=0.5,height=0.1\" and path=(start, stop, step)",
                ));
            };
            let (from, to, step) = path;
            Metric::Traverse {
                terrain: terrain_of(py, &arg, text.as_deref())?,
                path: Path::new(from, to, step).map_err(|e| argument(e.to_string(), e.help()))?,
                settings: Default::default(),
            }
        }
        other => {
            return Err(argument(
                format!("unknown metric `{other}`"),
                "give \"optimize\", \"climb\", \"gradeability\" or \"traverse\"",
            ));
        }
    };
    let chains = strategies_of(py, &chains)?;
    if let Some(d) = designs.iter().find(|d| d.len() != names.len()) {
        return Err(argument(
            format!(
                "a design has {} values for {} parameters",
                d.len(),
                names.len()
            ),
            "give one value per parameter name",
        ));
    }
    let designs: Vec<Design> = designs
        .iter()
        .map(|values| names.iter().cloned().zip(values.iter().copied()).collect())
        .collect();
    let parallelism = if parallel {
        Parallelism::Global
    } else {
        Parallelism::Sequential
    };
    let result = py.detach(|| -> Result<Vec<Vec<Row>>, quasistatic::Error> {
        match quasistatic::Pipeline::from_str(text, file) {
            Ok(base) => {
                let report = base.sweep(&designs, &metric, &chains, &parallelism)?;
                Ok(report.designs.into_iter().map(|d| d.rows).collect())
            }
            // The model as it is written does not load: every design's rows say why.
            Err(e) => {
                let rows = Row::errors(&metric, &e.to_string());
                Ok(designs.iter().map(|_| rows.clone()).collect())
            }
        }
    });
    let rows = result.or_raise(py)?;
    let mut out = Vec::new();
    for (i, per) in rows.into_iter().enumerate() {
        for row in per {
            let d = PyDict::new(py);
            d.set_item("design", offset + i)?;
            d.set_item("state", row.state)?;
            for (k, v) in row.values {
                match v {
                    Value::Number(x) => d.set_item(k, x)?,
                    Value::Count(n) => d.set_item(k, n)?,
                    Value::Text(s) => d.set_item(k, s)?,
                    Value::Missing => d.set_item(k, f64::NAN)?,
                }
            }
            out.push(d);
        }
    }
    Ok(out)
}
