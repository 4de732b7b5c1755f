//! `compare`: the metrics of several models side by side, over one terrain or one obstacle.

use crate::out::{Out, outln};
use crate::traverse::chains_of;
use crate::{Exit, table};
use miette::{IntoDiagnostic, Result, miette};
use quasistatic::Pipeline;
use quasistatic::capability::{ClimbSettings, Obstacle};
use quasistatic::placement::Rover;
use quasistatic::terrain::Terrain;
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

/// One model's metrics, by column.
/// A model's metrics by column, and its curve for the plot (the required friction of the
/// exact chain, or of the last chain, along the path or against the height).
type Metrics = (BTreeMap<String, Option<f64>>, Vec<crate::plot::Sample>);

/// The chain a comparison plot follows: `exact` when it runs, else the last one.
fn plotted(chains: &[(String, quasistatic::optimize::Chain)]) -> String {
    chains
        .iter()
        .find(|(n, _)| n == "exact")
        .or(chains.last())
        .map(|(n, _)| n.clone())
        .unwrap_or_default()
}

fn metrics(r: &Request, path: &std::path::Path) -> Result<Metrics> {
    let p = Pipeline::load_with(path, r.params)?;
    let model = p.model();
    let rover = Rover::new(model).map_err(quasistatic::Error::from)?;
    let chains = crate::traverse::chain_pairs(r.chains)?;
    let mut row = BTreeMap::new();
    let curve: Vec<crate::plot::Sample>;
    let chain = plotted(&chains);
    if let Some(t) = r.terrain {
        let terrain = Terrain::parse_arg(t, std::path::Path::new("."))?;
        let (from, to, step) = r.range;
        let stations = crate::traverse::path_of(
            from,
            to,
            step,
            &crate::traverse::Path {
                terrain: "",
                y: 0.0,
                heading: 0.0,
            },
        )?;
        let named = chains_of(r.chains)?;
        let rep = p
            .traverse(&terrain, &stations, &named, &Default::default())
            .map_err(|e| miette!("{}: {e}", path.display()))?;
        for (chain, mu) in &rep.summary.required_mu {
            row.insert(format!("required_mu_{chain}"), *mu);
        }
        for (chain, mu) in &rep.summary.climb_mu {
            row.insert(format!("climb_mu_{chain}"), *mu);
        }
        // The friction to drive the path (climbing where a wheel is in a corner).
        curve = rep
            .positions
            .iter()
            .map(|q| (q.s, q.strategies.get(&chain).and_then(|s| s.passing_mu())))
            .collect();
        let margin = rep
            .positions
            .iter()
            .filter_map(|q| q.stability.as_ref().map(|s| s.static_margin))
            .fold(f64::INFINITY, f64::min);
        row.insert(
            "min_static_margin".into(),
            margin.is_finite().then_some(margin),
        );
    } else {
        let obstacle = r.obstacle;
        let radius = rover.max_wheel_radius();
        let settings = ClimbSettings {
            obstacle,
            heights: crate::climb::range(r.heights, radius)?,
            mus: crate::climb::mus(r.mus)?,
            spacing: None,
            refine: 4,
        };
        let c = p
            .climb(&crate::traverse::named(&chains), &settings)
            .map_err(|e| miette!("{}: {e}", path.display()))?;
        curve = c
            .heights
            .iter()
            .map(|h| (h.height, h.required_mu.get(&chain).copied().flatten()))
            .collect();
        for (mu, per) in &c.h_max {
            for (chain, h) in per {
                row.insert(format!("h_max_{chain}_mu{mu}"), Some(*h));
                row.insert(format!("h_max_over_r_{chain}_mu{mu}"), Some(*h / radius));
            }
        }
    }
    Ok((row, curve))
}

/// `quasistatic compare`.
pub fn run(r: &Request, out: &mut Out) -> Result<Exit> {
    if r.models.len() < 2 {
        return Err(miette!(
            help = "name two or more model files",
            "compare needs several models"
        ));
    }
    let mut rows: Vec<(String, BTreeMap<String, Option<f64>>)> = Vec::new();
    let mut curves: Vec<(String, Vec<crate::plot::Sample>)> = Vec::new();
    for path in r.models {
        let name = Pipeline::load_with(path, r.params)?
            .model()
            .name()
            .to_string();
        let (row, curve) = metrics(r, path)?;
        rows.push((name.clone(), row));
        curves.push((name, curve));
    }
    if let Some(prefix) = r.plot {
        let chain = plotted(&crate::traverse::chain_pairs(r.chains)?);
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
            strategies: curves,
            events: Vec::new(),
            profile: Vec::new(),
        };
        let mut svg = prefix.as_os_str().to_owned();
        svg.push(".svg");
        let mut png = prefix.as_os_str().to_owned();
        png.push(".png");
        crate::files::write_all(&[svg.into(), png.into()], r.force, |_, tmp| {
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
                c.extend(
                    columns
                        .iter()
                        .map(|k| table::number(row.get(k).copied().flatten())),
                );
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
    for k in &columns {
        let cells: Vec<String> = rows
            .iter()
            .map(|(_, row)| {
                let v = row.get(k).copied().flatten();
                format!(
                    "{:>width$}",
                    v.map_or("-".to_string(), |x| format!("{x:.4}"))
                )
            })
            .collect();
        outln!(out, "{k:<key$} {}", cells.join(" "));
    }
    Ok(Exit::Success)
}
