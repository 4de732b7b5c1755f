//! The design sweeps of `quasistatic.sweep` and `quasistatic.dask.sweep`: one function that
//! evaluates rows of designs with the metrics of `capability::sweep`.

use crate::convert::{argument, chain_of, strategies_of, terrain_of, with_measure};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quasistatic::capability::sweep::{self, Metric, Value};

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
    use rayon::prelude::*;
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
        "climb" => Metric::Climb { heights, mus },
        "gradeability" => Metric::Gradeability { mus },
        "traverse" => {
            let Some((arg, text)) = terrain else {
                return Err(argument(
                    "the traverse metric needs a terrain".into(),
                    "add terrain=\"step:at=0.5,height=0.1\" and path=(start, stop, step)",
                ));
            };
            let (from, to, step) = path;
            if !(step > 0.0) || !(to >= from) || !from.is_finite() || !to.is_finite() {
                return Err(argument(
                    "the traverse path is empty or reversed".into(),
                    "give path=(start, stop, step) with start <= stop and step > 0",
                ));
            }
            Metric::Traverse {
                terrain: terrain_of(py, &arg, text.as_deref())?,
                from,
                to,
                step,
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
    let one = |values: &Vec<f64>| -> Vec<sweep::Row> {
        let design: Vec<(String, f64)> =
            names.iter().cloned().zip(values.iter().copied()).collect();
        match quasistatic::model::load_str_with(text, file, &design) {
            Ok(model) => {
                let p = quasistatic::Pipeline::new(model);
                sweep::evaluate(p.model(), p.plan(), &metric, &chains)
            }
            Err(e) => {
                let message = quasistatic::Error::from(e).to_string();
                let state_names: Vec<Option<String>> = match &metric {
                    Metric::Optimize { states, .. } => states.clone(),
                    _ => vec![None],
                };
                state_names
                    .into_iter()
                    .map(|state| sweep::Row {
                        state,
                        values: [("error".to_string(), Value::Text(message.clone()))].into(),
                    })
                    .collect()
            }
        }
    };
    let rows: Vec<Vec<sweep::Row>> = py.detach(|| {
        if parallel {
            designs.par_iter().map(one).collect()
        } else {
            designs.iter().map(one).collect()
        }
    });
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
