//! `climb`: the climbing envelope of a rover over a step or stairs.

use crate::out::{Out, outln};
use crate::traverse::chains_of;
use crate::{Common, Exit, load};
use miette::{IntoDiagnostic, Result, miette};
use quasistatic::capability::{ClimbSettings, Heights, Obstacle};

/// What `climb` was asked.
pub struct Request<'a> {
    /// `--obstacle`, with `--run` and `--count` for stairs.
    pub obstacle: Obstacle,
    /// `--heights H0:H1:DH`, each a number of metres or of wheel radii (`1.5r`).
    pub heights: &'a str,
    /// `--mu LIST`.
    pub mus: &'a str,
    /// `--chains LIST`.
    pub chains: &'a str,
    /// `--spacing`.
    pub spacing: Option<f64>,
    /// `--refine`.
    pub refine: usize,
    /// `--csv FILE`.
    pub csv: Option<&'a std::path::Path>,
    /// `--plot PREFIX`.
    pub plot: Option<&'a std::path::Path>,
    /// `--force` for the CSV file and the pictures.
    pub force: bool,
}

/// `H0:H1:DH`, both ends included, each a number of metres or of wheel radii (`1.5r`).
pub(crate) fn range(text: &str) -> Result<Heights> {
    text.parse::<Heights>()
        .map_err(|e| miette!("`--heights`: {}", quasistatic::Error::from(e)))
}

pub(crate) fn mus(text: &str) -> Result<Vec<f64>> {
    text.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            let v: f64 = s.parse().map_err(|_| {
                miette!(
                    help = "for example --mu 0.5,0.8,1",
                    "`{s}` is not a friction coefficient"
                )
            })?;
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(miette!(
                    help = "give positive numbers",
                    "the friction coefficient {v} is not positive"
                ))
            }
        })
        .collect()
}

/// `quasistatic climb`.
pub fn run(c: &Common, r: &Request, out: &mut Out) -> Result<Exit> {
    crate::files::check_outputs(&crate::files::csv_and_plot(r.csv, r.plot), r.force)?;
    let (p, _) = load(c)?;
    let obstacle = r.obstacle;
    let settings = ClimbSettings {
        obstacle,
        heights: range(r.heights)?,
        mus: mus(r.mus)?,
        spacing: r.spacing,
        refine: r.refine.min(30),
    };
    let chains = chains_of(r.chains)?;
    let report = p.climb(&chains, &settings).map_err(|e| miette!("{e}"))?;
    if let Some(file) = r.csv {
        use crate::table::{field, number, write};
        let header: Vec<String> = ["height", "h_over_r", "strategy", "required_mu", "failure"]
            .map(String::from)
            .to_vec();
        let rows: Vec<Vec<String>> = report
            .heights
            .iter()
            .flat_map(|h| {
                chains
                    .iter()
                    .map(move |quasistatic::NamedChain { name, .. }| {
                        vec![
                            number(Some(h.height)),
                            number(Some(h.h_over_r)),
                            name.clone(),
                            number(h.required_mu[name]),
                            field(h.failure[name].as_deref().unwrap_or("")),
                        ]
                    })
            })
            .collect();
        write(file, r.force, &header, &rows)?;
    }
    if let Some(prefix) = r.plot {
        let sample = quasistatic_plot_sample(&report, &chains);
        let targets = crate::files::with_extensions(prefix, &["svg", "png"]);
        crate::files::write_all(&targets, r.force, |_, tmp| {
            crate::plot::render_path(&sample, tmp)
        })
        .map_err(crate::files::output_error)?;
    }
    if c.format.json {
        out.json(&serde_json::to_value(&report).into_diagnostic()?)?;
        return Ok(Exit::Success);
    }
    outln!(
        out,
        "model {} climbing a {} (wheel radius {} m)",
        report.model,
        match obstacle {
            Obstacle::Step => "step".to_string(),
            Obstacle::Stairs { run, count } => format!("stairs of {count} steps every {run} m"),
        },
        report.radius
    );
    outln!(
        out,
        "the friction to climb: the largest along the path, with a wheel in the obstacle's corner on the obstacle alone (the ground contact's normal force at zero, the lift-off condition)"
    );
    let names: Vec<&String> = chains.iter().map(|c| &c.name).collect();
    let mut header = format!("{:>9} {:>6}", "height", "h/r");
    for n in &names {
        header.push_str(&format!(" {n:>14}"));
    }
    outln!(out, "{header}");
    for row in &report.heights {
        let mut line = format!("{:>9.4} {:>6.2}", row.height, row.h_over_r);
        for n in &names {
            let cell = row.required_mu[*n].map_or("-".to_string(), |m| format!("{m:.4}"));
            line.push_str(&format!(" {cell:>14}"));
        }
        outln!(out, "{line}");
        for n in &names {
            if let Some(f) = &row.failure[*n] {
                outln!(out, "{:>17}{n}: {f}", "");
            }
        }
    }
    outln!(out, "largest height climbed (m):");
    for (mu, per) in &report.h_max {
        let cells: Vec<String> = names
            .iter()
            .map(|n| format!("{n} {:.4}", per[*n]))
            .collect();
        outln!(out, "  mu = {mu:<6} {}", cells.join(", "));
        // Why each envelope ends where it does (none where the whole range is climbed).
        for n in &names {
            if let Some(Some(end)) = report.limit.get(mu).and_then(|per| per.get(*n)) {
                outln!(out, "{:>14}{n} ends {end}", "");
            }
        }
    }
    Ok(Exit::Success)
}

/// The climbing envelope as a picture: the required friction against the height, per strategy.
fn quasistatic_plot_sample(
    report: &quasistatic::capability::ClimbReport,
    chains: &[quasistatic::NamedChain],
) -> crate::plot::PathSample {
    crate::plot::PathSample {
        title: format!("{}: climbing envelope", report.model),
        x_label: format!("obstacle height [m] (wheel radius {} m)", report.radius),
        y_label: "friction to climb max sqrt(T_i^2 + L_i^2)/N_i".into(),
        curves: chains
            .iter()
            .map(|quasistatic::NamedChain { name, .. }| {
                let points = report
                    .heights
                    .iter()
                    .map(|h| (h.height, h.required_mu[name]))
                    .collect();
                crate::plot::Curve::new(name.clone(), points, |i| {
                    report.heights[i].failure.get(name).cloned().flatten()
                })
            })
            .collect(),
        events: Vec::new(),
        profile: Vec::new(),
        features: Vec::new(),
    }
}
