//! `sweep`: a grid of designs over model parameters, one metric per design, on all cores (the
//! metrics are the library's, `quasistatic::capability::sweep`).

use crate::args::values::SweepMetric;
use crate::out::{Out, outln};
use crate::traverse::chains_of;
use crate::{Exit, table};
use miette::{Result, miette};
use quasistatic::Pipeline;
use quasistatic::capability::sweep::{self, Metric, Value};
use quasistatic::capability::{ClimbSettings, Obstacle};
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
            if b < a {
                return Err(miette!(
                    help = "write the smaller value first",
                    "`--param {spec}` is reversed: {b} < {a}"
                ));
            }
            quasistatic::capability::steps(a, b, d, "values", 1_000_000)
                .map_err(|e| miette!("`--param {spec}`: {e}"))?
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

/// The metric of the request, checked before any design runs.
fn metric_of(r: &Request) -> Result<Metric> {
    Ok(match r.metric {
        SweepMetric::Gradeability => Metric::Gradeability {
            mus: crate::climb::mus(r.mus)?,
        },
        SweepMetric::Climb => Metric::Climb(ClimbSettings {
            obstacle: Obstacle::Step,
            heights: crate::climb::range(r.heights)?,
            mus: crate::climb::mus(r.mus)?,
            spacing: None,
            refine: 4,
        }),
        SweepMetric::Traverse => {
            let Some(t) = r.terrain else {
                return Err(miette!(
                    help = "add --terrain T --from S0 --to S1 --step DS",
                    "the traverse metric needs a terrain"
                ));
            };
            let (from, to, step) = r.range;
            Metric::Traverse {
                terrain: Terrain::parse_arg(t, std::path::Path::new("."))
                    .map_err(quasistatic::Error::from)?,
                path: quasistatic::placement::Path::new(from, to, step)
                    .map_err(quasistatic::Error::from)?,
                settings: Default::default(),
            }
        }
    })
}

/// `quasistatic sweep`.
pub fn run(r: &Request, out: &mut Out) -> Result<Exit> {
    // The table's name is checked before the designs are computed.
    crate::files::check_outputs(
        &crate::files::csv_and_plot(r.csv.map(|p| p.as_path()), None),
        r.force,
    )?;
    let metric = metric_of(r)?;
    // Check the model and the chains once, with their located errors.
    let base = Pipeline::load(r.model)?;
    let chains = chains_of(r.chains)?;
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
    let designs = sweep::grid(&axes).map_err(quasistatic::Error::from)?;
    // Unknown parameter names and values the model refuses are errors before the sweep runs.
    if let Some(first) = designs.first() {
        base.with_parameters(first)?;
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(designs.len() as u64),
        indicatif::ProgressDrawTarget::stderr(),
    );
    let report =
        base.sweep_with_progress(&designs, &metric, &chains, &Default::default(), &|| {
            bar.inc(1)
        })?;
    bar.finish_and_clear();
    let rows: Vec<BTreeMap<String, Value>> = report
        .designs
        .iter()
        .map(|d| d.rows.iter().flat_map(|row| row.values.clone()).collect())
        .collect();
    // A sweep none of whose designs could be evaluated is an error, not a table of errors.
    if !rows.is_empty() && rows.iter().all(|row| row.contains_key("error")) {
        let first = table::cell(rows[0].get("error"), |_| "unknown error".into());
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
                    Some(Value::Text(s)) => table::field(s),
                    v => table::cell(v, table::number),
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
        cells.extend(metric_columns.iter().map(|c| {
            table::cell(row.get(c), |x| {
                x.map_or("-".to_string(), |x| {
                    if x.is_finite() {
                        format!("{x:.4}")
                    } else {
                        format!("{x}")
                    }
                })
            })
        }));
        outln!(out, "{}", cells.join("  "));
    }
    if let Some(path) = r.csv {
        outln!(out, "wrote {}", path.display());
    }
    Ok(Exit::Success)
}
