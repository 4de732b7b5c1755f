//! `sweep`: a grid of designs over model parameters, one metric per design, on all cores (the
//! metrics are the library's, `quasistatic::capability::sweep`).

use crate::args::values::SweepMetric;
use crate::out::{Out, outln};
use crate::traverse::chain_pairs;
use crate::{Exit, table};
use miette::{Result, miette};
use quasistatic::Pipeline;
use quasistatic::capability::sweep::{self, Metric};
use quasistatic::terrain::Terrain;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Largest grid without `--yes`.
pub const MAX_DESIGNS: usize = 1_000;

/// What `sweep` was asked.
pub struct Request<'a> {
    /// The model file.
    pub model: &'a std::path::Path,
    /// `--param NAME=A:B:STEP` (or `NAME=VALUE`), repeatable.
    pub params: &'a [String],
    /// `--metric`.
    pub metric: SweepMetric,
    /// `--heights` (climb).
    pub heights: &'a str,
    /// `--mu` (climb, gradeability).
    pub mus: &'a str,
    /// `--chains`.
    pub chains: &'a str,
    /// `--terrain`, `--from`, `--to`, `--step` (traverse).
    pub terrain: Option<&'a str>,
    /// Traverse range.
    pub range: (f64, f64, f64),
    /// `--csv FILE`.
    pub csv: Option<&'a PathBuf>,
    /// `--force` for the CSV file.
    pub force: bool,
    /// `--yes`: allow a grid larger than [`MAX_DESIGNS`].
    pub yes: bool,
    /// `--json`.
    pub json: bool,
}

/// One axis of the grid.
fn axis(spec: &str) -> Result<(String, Vec<f64>)> {
    let Some((name, values)) = spec.split_once('=') else {
        return Err(miette!(
            help = "write NAME=A:B:STEP or NAME=VALUE, for example --param k_fork=0.1:0.5:0.1",
            "`--param {spec}` is not a parameter range"
        ));
    };
    let name = name.trim().to_string();
    let num = |t: &str| -> Result<f64> {
        let v: f64 = t.trim().parse().map_err(|_| {
            miette!(
                help = "write numbers",
                "`{t}` in `--param {spec}` is not a number"
            )
        })?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(miette!(
                help = "give finite numbers",
                "`{t}` in `--param {spec}` is not finite"
            ))
        }
    };
    let parts: Vec<&str> = values.split(':').collect();
    let list = match parts.as_slice() {
        [v] => vec![num(v)?],
        [a, b, d] => {
            let (a, b, d) = (num(a)?, num(b)?, num(d)?);
            if !(d > 0.0) {
                return Err(miette!(
                    help = "give a positive step",
                    "the step of `--param {spec}` is {d}"
                ));
            }
            if b < a {
                return Err(miette!(
                    help = "write the smaller value first",
                    "`--param {spec}` is reversed: {b} < {a}"
                ));
            }
            let n = ((b - a) / d + 1e-9).floor() + 1.0;
            if !(n <= 1e6) {
                return Err(miette!(
                    help = "use a larger step",
                    "`--param {spec}` has {n} values"
                ));
            }
            (0..n as usize)
                .map(|i| sweep::tidy(a + d * i as f64))
                .collect()
        }
        _ => {
            return Err(miette!(
                help = "write NAME=A:B:STEP (both ends included) or NAME=VALUE",
                "`--param {spec}` is not a range"
            ));
        }
    };
    Ok((name, list))
}

/// One design's metrics, by column name; an error becomes the `error` column.
fn evaluate(
    r: &Request,
    metric: &std::result::Result<Metric, String>,
    design: &[(String, f64)],
) -> BTreeMap<String, serde_json::Value> {
    let result: std::result::Result<BTreeMap<String, serde_json::Value>, String> = (|| {
        let p = Pipeline::load_with(r.model, design).map_err(|e| e.to_string())?;
        let chains = chain_pairs(r.chains).map_err(|e| e.to_string())?;
        let metric = metric.as_ref().map_err(Clone::clone)?;
        let rows = sweep::evaluate(p.model(), p.plan(), metric, &chains);
        Ok(rows
            .into_iter()
            .flat_map(|row| row.values)
            .map(|(k, v)| (k, json_of(v)))
            .collect())
    })();
    result.unwrap_or_else(|e| BTreeMap::from([("error".to_string(), e.into())]))
}

/// A cell as JSON (a number that is not finite, or a missing one, is null).
fn json_of(v: sweep::Value) -> serde_json::Value {
    match v {
        sweep::Value::Number(x) => x.into(),
        sweep::Value::Count(n) => n.into(),
        sweep::Value::Text(s) => s.into(),
        sweep::Value::Missing => serde_json::Value::Null,
    }
}

/// The metric of the request; what is wrong with its settings is every design's error.
fn metric_of(r: &Request) -> std::result::Result<Metric, String> {
    match r.metric {
        SweepMetric::Gradeability => Ok(Metric::Gradeability {
            mus: crate::climb::mus(r.mus).map_err(|e| e.to_string())?,
        }),
        SweepMetric::Climb => Ok(Metric::Climb {
            heights: r.heights.to_string(),
            mus: crate::climb::mus(r.mus).map_err(|e| e.to_string())?,
        }),
        SweepMetric::Traverse => {
            let Some(t) = r.terrain else {
                return Err("the traverse metric needs --terrain".into());
            };
            let terrain =
                Terrain::parse_arg(t, std::path::Path::new(".")).map_err(|e| e.to_string())?;
            let (from, to, step) = r.range;
            Ok(Metric::Traverse {
                terrain,
                from,
                to,
                step,
            })
        }
    }
}

/// `quasistatic sweep`.
pub fn run(r: &Request, out: &mut Out) -> Result<Exit> {
    use rayon::prelude::*;
    if r.metric == SweepMetric::Traverse {
        let Some(t) = r.terrain else {
            return Err(miette!(
                help = "add --terrain T --from S0 --to S1 --step DS",
                "the traverse metric needs a terrain"
            ));
        };
        Terrain::parse_arg(t, std::path::Path::new(".")).map_err(quasistatic::Error::from)?;
        let (a, b, d) = r.range;
        // The library's path checks and bounds the range (as `traverse` and `compare`).
        quasistatic::placement::Path::new(a, b, d)
            .map_err(|e| miette!(help = e.help, "{}", e.message))?;
    }
    // Check the model and the chains once, with their located errors.
    Pipeline::load(r.model)?;
    chain_pairs(r.chains)?;
    if r.params.is_empty() {
        return Err(miette!(
            help = "for example --param k_fork=0.1:0.5:0.1",
            "`sweep` needs at least one --param"
        ));
    }
    let axes = r
        .params
        .iter()
        .map(|s| axis(s))
        .collect::<Result<Vec<_>>>()?;
    let size: f64 = axes.iter().map(|(_, v)| v.len() as f64).product();
    if size > MAX_DESIGNS as f64 && !r.yes {
        return Err(miette!(
            help = "narrow the ranges, or add --yes to run it anyway",
            "the grid has {size} designs, more than {MAX_DESIGNS}"
        ));
    }
    let designs = sweep::grid(&axes);
    // Unknown parameter names and values the model refuses are errors before the sweep runs.
    if let Some(first) = designs.first() {
        Pipeline::load_with(r.model, first)?;
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(designs.len() as u64),
        indicatif::ProgressDrawTarget::stderr(),
    );
    let metric = metric_of(r);
    let rows: Vec<BTreeMap<String, serde_json::Value>> = designs
        .par_iter()
        .map(|d| {
            let row = evaluate(r, &metric, d);
            bar.inc(1);
            row
        })
        .collect();
    bar.finish_and_clear();
    // A sweep none of whose designs could be evaluated is an error, not a table of errors.
    if !rows.is_empty() && rows.iter().all(|row| row.contains_key("error")) {
        let first = rows[0]
            .get("error")
            .and_then(|e| e.as_str())
            .unwrap_or("unknown error")
            .to_string();
        return Err(miette!(
            help = "fix the error above; it is the first design's, and every design failed",
            "none of the {} designs could be evaluated: {first}",
            rows.len()
        ));
    }
    let mut metric_columns: Vec<String> = Vec::new();
    for row in &rows {
        for k in row.keys() {
            if !metric_columns.contains(k) {
                metric_columns.push(k.clone());
            }
        }
    }
    metric_columns.sort();
    let param_columns: Vec<String> = axes.iter().map(|(n, _)| n.clone()).collect();
    if let Some(path) = r.csv {
        let header: Vec<String> = param_columns
            .iter()
            .chain(&metric_columns)
            .cloned()
            .collect();
        let cells: Vec<Vec<String>> = designs
            .iter()
            .zip(&rows)
            .map(|(d, row)| {
                let mut cells: Vec<String> =
                    d.iter().map(|(_, v)| table::number(Some(*v))).collect();
                cells.extend(metric_columns.iter().map(|c| match row.get(c) {
                    None | Some(serde_json::Value::Null) => String::new(),
                    Some(serde_json::Value::String(s)) => table::field(s),
                    Some(serde_json::Value::Number(n)) => table::number(n.as_f64()),
                    Some(v) => v.to_string(),
                }));
                cells
            })
            .collect();
        table::write(path, r.force, &header, &cells)?;
    }
    if r.json {
        let designs_json: Vec<serde_json::Value> = designs
            .iter()
            .zip(&rows)
            .map(|(d, row)| {
                let params: serde_json::Map<String, serde_json::Value> =
                    d.iter().map(|(n, v)| (n.clone(), (*v).into())).collect();
                serde_json::json!({"parameters": params, "metrics": row})
            })
            .collect();
        out.json(&serde_json::json!({"metric": r.metric.name(), "designs": designs_json}))?;
        return Ok(Exit::Success);
    }
    let header: Vec<String> = param_columns
        .iter()
        .chain(&metric_columns)
        .cloned()
        .collect();
    outln!(out, "{}", header.join("  "));
    for (d, row) in designs.iter().zip(&rows) {
        let mut cells: Vec<String> = d.iter().map(|(_, v)| format!("{v:.4}")).collect();
        cells.extend(metric_columns.iter().map(|c| match row.get(c) {
            None | Some(serde_json::Value::Null) => "-".to_string(),
            Some(serde_json::Value::Number(n)) => {
                n.as_f64().map_or(n.to_string(), |x| format!("{x:.4}"))
            }
            Some(serde_json::Value::String(s)) => s.clone(),
            Some(v) => v.to_string(),
        }));
        outln!(out, "{}", cells.join("  "));
    }
    if let Some(path) = r.csv {
        outln!(out, "wrote {}", path.display());
    }
    Ok(Exit::Success)
}
