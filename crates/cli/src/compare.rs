//! `compare`: the metrics of several models side by side, over one terrain or one obstacle.

use crate::out::{Out, outln};
use crate::traverse::chains_of;
use crate::{Exit, table};
use miette::{IntoDiagnostic, Result, miette};
use quasistatic::capability::sweep::{Metric, Value};
use quasistatic::capability::{ClimbSettings, Obstacle};
use quasistatic::placement::StrategyStatus;
use quasistatic::terrain::Terrain;
use quasistatic::{Answer, Compared, Pipeline};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// What `compare` was asked.
pub struct Request<'a> {
    /// The model files.
    pub models: &'a [PathBuf],
    /// `--param NAME=VALUE` overrides, applied to every model.
    pub params: &'a [(String, f64)],
    /// `--terrain` (a traverse per model), or none for `--obstacle`.
    pub terrain: Option<&'a str>,
    /// Traverse range.
    pub range: (f64, f64, f64),
    /// `--obstacle` (a climb per model) when no terrain.
    pub obstacle: Obstacle,
    /// `--heights`.
    pub heights: &'a str,
    /// `--mu`.
    pub mus: &'a str,
    /// `--chains`.
    pub chains: &'a str,
    /// `--csv FILE`.
    pub csv: Option<&'a std::path::Path>,
    /// `--plot PREFIX`: one curve per model.
    pub plot: Option<&'a std::path::Path>,
    /// `--force`.
    pub force: bool,
    /// `--json`.
    pub json: bool,
}

/// A model's curve for the plot: the friction the followed chain needs, along the path or
/// against the height, each end with its reason where the report gives one.
fn curve(rover: &Compared, chain: &str) -> crate::plot::Curve {
    let name = rover.model.clone();
    match &rover.answer {
        Answer::Traverse(rep) => {
            let points = rep
                .positions
                .iter()
                .map(|q| (q.s, q.strategies.get(chain).and_then(|s| s.passing_mu())))
                .collect();
            crate::plot::Curve::new(name, points, |i| {
                let q = &rep.positions[i];
                match q.strategies.get(chain) {
                    Some(s) => {
                        // Solved to hold still, the climbing configuration failed.
                        let s = match &s.climb {
                            Some(c) if s.status == StrategyStatus::Solved => c,
                            _ => s,
                        };
                        let status = s.status.as_str().replace('_', " ");
                        Some(s.why().map_or(status, String::from))
                    }
                    None => Some(q.message.clone().unwrap_or_else(|| q.status.to_string())),
                }
            })
        }
        Answer::Climb(c) => {
            let points = c
                .heights
                .iter()
                .map(|h| (h.height, h.required_mu.get(chain).copied().flatten()))
                .collect();
            crate::plot::Curve::new(name, points, |i| {
                c.heights[i].failure.get(chain).cloned().flatten()
            })
        }
        _ => crate::plot::Curve::new(name, Vec::new(), |_| None),
    }
}

/// The question of the request: a traversal of `--terrain`, else a climb of `--obstacle`.
fn metric(r: &Request) -> Result<Metric> {
    Ok(match r.terrain {
        Some(t) => {
            let (from, to, step) = r.range;
            let path = crate::traverse::path_of(
                from,
                to,
                step,
                &crate::traverse::Path {
                    terrain: "",
                    y: 0.0,
                    heading: 0.0,
                },
            )?;
            Metric::Traverse {
                terrain: Terrain::parse_arg(t, std::path::Path::new("."))?,
                path,
                settings: Default::default(),
            }
        }
        None => Metric::Climb(ClimbSettings {
            obstacle: r.obstacle,
            heights: crate::climb::range(r.heights)?,
            mus: crate::climb::mus(r.mus)?,
            spacing: None,
            refine: 4,
        }),
    })
}

/// `quasistatic compare`.
pub fn run(r: &Request, out: &mut Out) -> Result<Exit> {
    if r.models.len() < 2 {
        return Err(miette!(
            help = "name two or more model files",
            "compare needs several models"
        ));
    }
    crate::files::check_outputs(&crate::files::csv_and_plot(r.csv, r.plot), r.force)?;
    let pipelines = r
        .models
        .iter()
        .map(|path| Pipeline::load_with(path, r.params))
        .collect::<std::result::Result<Vec<_>, _>>()?;
    let chains = chains_of(r.chains)?;
    let metric = metric(r)?;
    let report = Pipeline::compare(&pipelines, &metric, &chains)?;
    let chain = report.followed.clone().unwrap_or_default();
    let rows: Vec<(String, BTreeMap<String, Value>)> = report
        .rovers
        .iter()
        .map(|c| {
            let values = c.rows.iter().flat_map(|row| row.values.clone()).collect();
            (c.model.clone(), values)
        })
        .collect();
    let curves: Vec<crate::plot::Curve> = report.rovers.iter().map(|c| curve(c, &chain)).collect();
    if let Some(prefix) = r.plot {
        let sample = crate::plot::PathSample {
            title: match r.terrain {
                Some(t) => format!("required friction ({chain}) on {t}"),
                None => format!("climbing envelope ({chain})"),
            },
            x_label: if r.terrain.is_some() {
                "station s (root x) [m]".into()
            } else {
                "step height [m]".into()
            },
            y_label: "required friction max |T_i|/N_i".into(),
            curves,
            events: Vec::new(),
            profile: Vec::new(),
            features: Vec::new(),
        };
        let targets = crate::files::with_extensions(prefix, &["svg", "png"]);
        crate::files::write_all(&targets, r.force, |_, tmp| {
            crate::plot::render_path(&sample, tmp)
        })
        .map_err(crate::files::output_error)?;
    }
    let mut columns: Vec<String> = Vec::new();
    for (_, row) in &rows {
        for k in row.keys() {
            if !columns.contains(k) {
                columns.push(k.clone());
            }
        }
    }
    if let Some(file) = r.csv {
        let mut header = vec!["model".to_string()];
        header.extend(columns.iter().cloned());
        let cells: Vec<Vec<String>> = rows
            .iter()
            .map(|(name, row)| {
                let mut c = vec![table::field(name)];
                c.extend(columns.iter().map(|k| match row.get(k) {
                    Some(Value::Text(s)) => table::field(s),
                    v => table::cell(v, table::number),
                }));
                c
            })
            .collect();
        table::write(file, r.force, &header, &cells)?;
    }
    if r.json {
        let models: Vec<serde_json::Value> = rows
            .iter()
            .map(|(name, row)| serde_json::json!({"model": name, "metrics": row}))
            .collect();
        out.json(
            &serde_json::to_value(serde_json::json!({ "models": models })).into_diagnostic()?,
        )?;
        return Ok(Exit::Success);
    }
    let width = rows.iter().map(|(n, _)| n.len()).max().unwrap_or(5).max(5);
    let key = columns.iter().map(String::len).max().unwrap_or(6).max(6);
    outln!(
        out,
        "{:<key$} {}",
        "metric",
        rows.iter()
            .map(|(n, _)| format!("{n:>width$}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    // Texts (why an envelope ends, why a chain fails) do not fit a column: they follow the
    // table, one line per rover, and the table marks them.
    let is_text = |k: &String| {
        rows.iter()
            .any(|(_, row)| matches!(row.get(k), Some(Value::Text(_))))
    };
    for k in columns.iter().filter(|k| !is_text(k)) {
        let cells: Vec<String> = rows
            .iter()
            .map(|(_, row)| {
                let v = table::cell(row.get(k), |x| {
                    x.map_or("-".to_string(), |x| format!("{x:.4}"))
                });
                format!("{v:>width$}")
            })
            .collect();
        outln!(out, "{k:<key$} {}", cells.join(" "));
    }
    for k in columns.iter().filter(|k| is_text(k)) {
        for (name, row) in &rows {
            if let Some(Value::Text(why)) = row.get(k) {
                outln!(out, "{name} {k}: {why}");
            }
        }
    }
    Ok(Exit::Success)
}
