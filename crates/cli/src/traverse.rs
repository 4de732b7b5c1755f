//! `place` and `traverse`: the rover on a terrain, at one station or swept along a path.

use crate::out::{Out, outln};
use crate::{Common, Exit, load};
use miette::{IntoDiagnostic, Result, miette};
use quasistatic::placement::{NamedChain, PositionReport, TraverseReport};
use quasistatic::terrain::Terrain;

mod json;
mod pictures;

/// Where the rover goes: the terrain argument and the station's lateral offset and heading.
pub struct Path<'a> {
    /// `--terrain`: a shorthand (`step:at=0.5,height=0.1`) or a terrain file.
    pub terrain: &'a str,
    /// `--y`.
    pub y: f64,
    /// `--heading`.
    pub heading: f64,
}

fn terrain_of(arg: &str) -> Result<Terrain> {
    Ok(Terrain::parse_arg(arg, std::path::Path::new("."))?)
}

/// The chains of a comma list of `equal_torques`, `paper`, `exact` or chain files: the
/// built-in `exact` is the reference, the others are compared against it (so they need not
/// compute the certified reference again at every position).
pub(crate) fn chains_of(list: &str) -> Result<Vec<NamedChain>> {
    let mut out = Vec::new();
    for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        out.push(match NamedChain::builtin(name) {
            Some(chain) => chain,
            None => NamedChain::compared(name, crate::optimize::load_chain(name)?),
        });
    }
    if out.is_empty() {
        return Err(miette!(
            help = "for example --chains equal_torques,paper,exact",
            "`--chains` names no chain"
        ));
    }
    Ok(out)
}

fn finite(name: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(miette!(help = "give a finite number", "`--{name}` is {v}"))
    }
}

/// The library's path from `from` to `to` (inclusive) every `step`, at the lateral offset and
/// heading of `path`: checked and bounded by `placement::Path::new`.
pub(crate) fn path_of(
    from: f64,
    to: f64,
    step: f64,
    path: &Path,
) -> Result<quasistatic::placement::Path> {
    let error = |e: quasistatic::placement::PathError| miette!(help = e.help(), "{e}");
    quasistatic::placement::Path::new(from, to, step)
        .and_then(|p| p.with_y(path.y))
        .and_then(|p| p.with_heading(path.heading))
        .map_err(error)
}

/// `quasistatic place`.
pub fn place(c: &Common, path: &Path, at: f64, chains: &str, out: &mut Out) -> Result<Exit> {
    let at = finite("at", at)?;
    let report = sweep(c, path, &path_of(at, at, 1.0, path)?, chains, false)?;
    let Some(position) = report.positions.first() else {
        return Err(miette!("no position was placed"));
    };
    if c.format.json {
        out.json(&serde_json::to_value(position).into_diagnostic()?)?;
    } else {
        print_position(position, out)?;
    }
    Ok(Exit::Success)
}

/// `quasistatic traverse`.
pub fn traverse(
    c: &Common,
    path: &Path,
    range: (f64, f64, f64),
    chains: &str,
    files: Outputs,
    out: &mut Out,
) -> Result<Exit> {
    let (from, to, step) = range;
    let stations = path_of(from, to, step, path)?;
    // The views' stations are checked before the sweep, not after its work.
    let views = files
        .view
        .map(|list| view_stations(list, from, to))
        .transpose()?;
    // Every output name is checked before the sweep and before any file is written: a name
    // given twice (`--csv p.svg --plot p`) or one that cannot be written refuses the run.
    crate::files::check_outputs(&output_names(&files, views.as_deref()), files.force)?;
    let report = sweep(c, path, &stations, chains, true)?;
    if let Some(file) = files.csv {
        write_csv(&report, file, files.force)?;
    }
    if let Some(prefix) = files.plot {
        let terrain = terrain_of(path.terrain)?;
        pictures::draw_path(&report, &terrain, path.y, prefix, files.force)?;
        if let Some(views) = &views {
            let (p, _) = load(c)?;
            let drawing = pictures::Drawing::new(p.model(), path.y, path.heading)?;
            pictures::draw_views(&report, &drawing, &terrain, views, prefix, files.force)?;
        }
    }
    if let Some(gif) = files.animate {
        let terrain = terrain_of(path.terrain)?;
        let (p, _) = load(c)?;
        let drawing = pictures::Drawing::new(p.model(), path.y, path.heading)?;
        pictures::animate(&report, &drawing, &terrain, gif, files.force)?;
    }
    if c.format.json {
        out.stream_json(&json::ReportJson(&report))?;
        return Ok(Exit::Success);
    }
    print_traverse(&report, out)?;
    Ok(Exit::Success)
}

fn sweep(
    c: &Common,
    path: &Path,
    stations: &quasistatic::placement::Path,
    chains: &str,
    bar: bool,
) -> Result<TraverseReport> {
    let (pipeline, _) = load(c)?;
    let terrain = terrain_of(path.terrain)?;
    let chains = chains_of(chains)?;
    let count = stations.stations().len();
    // Each position is ticked twice: once placed, once optimised.
    let progress = if bar && count > 20 {
        let pb = indicatif::ProgressBar::with_draw_target(
            Some(2 * count as u64),
            indicatif::ProgressDrawTarget::stderr(),
        );
        Some(pb)
    } else {
        None
    };
    let tick = || {
        if let Some(pb) = &progress {
            pb.inc(1);
        }
    };
    // The positions just after each contact event are added (the default settings), so that
    // the required friction does not miss a peak between stations.
    let report =
        pipeline.traverse_with_progress(&terrain, stations, &chains, &Default::default(), &tick);
    if let Some(pb) = &progress {
        pb.finish_and_clear();
    }
    Ok(report?)
}

/// The files `traverse` writes besides its output.
pub struct Outputs<'a> {
    /// `--csv`.
    pub csv: Option<&'a std::path::Path>,
    /// `--plot PREFIX`.
    pub plot: Option<&'a std::path::Path>,
    /// `--view S,S,...`.
    pub view: Option<&'a str>,
    /// `--animate FILE.gif`.
    pub animate: Option<&'a std::path::Path>,
    /// `--force`.
    pub force: bool,
}

/// The stations of `--view` (a comma list), each a number on the path from `from` to `to`:
/// NaN, an infinity or a station far off the path would be drawn at the nearest position
/// under its own name.
fn view_stations(list: &str, from: f64, to: f64) -> Result<Vec<(&str, f64)>> {
    let slack = 1e-9 * (1.0 + from.abs().max(to.abs()));
    let mut views = Vec::new();
    for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let s: f64 = item.parse().map_err(|_| {
            miette!(
                help = "for example --view 0.2,0.5",
                "`{item}` in --view is not a station"
            )
        })?;
        if !(s >= from - slack && s <= to + slack) {
            return Err(miette!(
                help = format!("give stations between --from {from} and --to {to}"),
                "`{item}` in --view is not a station of the path"
            ));
        }
        views.push((item, s));
    }
    Ok(views)
}

/// Every file a traversal writes for its `--csv`, `--plot`, `--view` and `--animate`.
fn output_names(files: &Outputs, views: Option<&[(&str, f64)]>) -> Vec<std::path::PathBuf> {
    let mut names: Vec<std::path::PathBuf> = files.csv.iter().map(|f| f.to_path_buf()).collect();
    if let Some(prefix) = files.plot {
        names.extend(path_targets(prefix));
        for (item, _) in views.unwrap_or_default() {
            names.extend(view_targets(prefix, item));
        }
    }
    names.extend(files.animate.map(|f| f.to_path_buf()));
    names
}

/// The files of `--plot PREFIX`: the friction along the path and the stability margin.
pub(crate) fn path_targets(prefix: &std::path::Path) -> Vec<std::path::PathBuf> {
    let stab = prefix.with_file_name(format!(
        "{}_stability",
        prefix
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("path")
    ));
    let mut names = crate::files::with_extensions(prefix, &["svg", "png"]);
    names.extend(crate::files::with_extensions(&stab, &["svg", "png"]));
    names
}

/// The files of the side view `--view ITEM` with `--plot PREFIX`.
pub(crate) fn view_targets(prefix: &std::path::Path, item: &str) -> Vec<std::path::PathBuf> {
    let base = prefix.with_file_name(format!(
        "{}_view_{}",
        prefix
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("view"),
        item
    ));
    crate::files::with_extensions(&base, &["svg", "png"])
}

/// The traversal as a tidy table: one row per position.
fn write_csv(r: &TraverseReport, file: &std::path::Path, force: bool) -> Result<()> {
    use crate::table::{field, number, write};
    let vars = r.state_names();
    let chains = r.chain_names();
    let mut header: Vec<String> = ["s", "status", "lifted", "z", "static_margin", "force_angle"]
        .map(String::from)
        .to_vec();
    header.extend(vars.iter().cloned());
    for c in &chains {
        for k in [
            "status",
            "max_ratio",
            "required_mu",
            "climb_mu",
            "load_spread",
        ] {
            header.push(format!("{c}_{k}"));
        }
    }
    let rows: Vec<Vec<String>> = r
        .positions
        .iter()
        .map(|p| {
            let mut row = vec![
                number(Some(p.s)),
                p.status.to_string(),
                field(&p.lifted.join(" ")),
                number(p.z),
                number(p.stability.as_ref().map(|s| s.static_margin)),
                number(p.stability.as_ref().map(|s| s.force_angle)),
            ];
            row.extend(vars.iter().map(|v| number(p.state.get(v).copied())));
            for c in &chains {
                let s = p.strategies.get(c);
                row.push(s.map(|s| s.status.to_string()).unwrap_or_default());
                row.push(number(s.and_then(|s| s.max_ratio)));
                row.push(number(s.and_then(|s| s.required_mu)));
                row.push(number(s.and_then(|s| s.passing_mu())));
                row.push(number(s.and_then(|s| s.load_spread)));
            }
            row
        })
        .collect();
    write(file, force, &header, &rows)
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |x| format!("{x:.4}"))
}

fn print_position(p: &PositionReport, out: &mut Out) -> Result<()> {
    outln!(out, "status {} at s = {}", p.status, p.s);
    if let Some(m) = &p.message {
        outln!(out, "  {m}");
    }
    for e in &p.events {
        outln!(out, "  event: {e}");
    }
    if let Some(z) = p.z {
        outln!(out, "root height z = {z:.6} m");
    }
    if !p.state.is_empty() {
        outln!(out, "state:");
        for (k, v) in &p.state {
            outln!(out, "  {k:<28} {v:>12.6}");
        }
    }
    if !p.contacts.is_empty() {
        outln!(out, "contacts:");
        for (k, c) in &p.contacts {
            outln!(
                out,
                "  {k:<24} angle {:>9.5} rad  point {:?}{}",
                c.angle,
                c.point
                    .iter()
                    .map(|x| (x * 1e6).round() / 1e6)
                    .collect::<Vec<_>>(),
                if c.lifted { "  lifted" } else { "" }
            );
            if let Some(b) = &c.behind {
                outln!(
                    out,
                    "  {:<24} angle {:>9.5} rad  point {:?}  (second point of {k}{})",
                    b.contact.as_deref().unwrap_or("-"),
                    b.angle,
                    b.point
                        .iter()
                        .map(|x| (x * 1e6).round() / 1e6)
                        .collect::<Vec<_>>(),
                    if b.contact.is_none() {
                        ", carries no force"
                    } else {
                        ""
                    }
                );
            }
        }
    }
    if let Some(c) = &p.climb {
        outln!(
            out,
            "{} in a corner: `required friction` holds the rover still on both points; `to climb` releases the ground contact (its normal force at zero){}",
            c.corners.join(", "),
            if c.lifted.is_empty() {
                String::new()
            } else {
                format!(", and {} lift", c.lifted.join(", "))
            }
        );
    }
    for (name, s) in &p.strategies {
        outln!(
            out,
            "chain {name}: {} max_ratio {} ({} measure), required friction {}",
            s.status,
            fmt_opt(s.max_ratio),
            s.measure,
            fmt_opt(s.required_mu)
        );
        if let Some(w) = &s.warning {
            outln!(out, "  warning: {w}");
        }
        if let Some(c) = &s.climb {
            outln!(
                out,
                "  to climb: {} max_ratio {}, required friction {}{}",
                c.status,
                fmt_opt(c.max_ratio),
                fmt_opt(c.required_mu),
                c.message
                    .as_deref()
                    .map(|m| format!(" ({m})"))
                    .unwrap_or_default()
            );
        }
    }
    Ok(())
}

fn print_traverse(r: &TraverseReport, out: &mut Out) -> Result<()> {
    outln!(out, "model {} on {}", r.model, r.terrain);
    let names: Vec<&String> = r.summary.required_mu.keys().collect();
    let mut header = format!("{:>10}  {:<13}", "s", "status");
    for n in &names {
        header.push_str(&format!(" {:>14}", n));
    }
    outln!(out, "{header}");
    for p in &r.positions {
        let mut line = format!("{:>10.4}  {:<13}", p.s, p.status);
        for n in &names {
            let v = p.strategies.get(*n).and_then(|s| s.required_mu);
            line.push_str(&format!(" {:>14}", fmt_opt(v)));
        }
        if !p.lifted.is_empty() {
            line.push_str(&format!("  lifted: {}", p.lifted.join(", ")));
        }
        if let Some(c) = &p.climb {
            let climbs: Vec<String> = names
                .iter()
                .map(|n| fmt_opt(p.strategies.get(*n).and_then(|s| s.passing_mu())))
                .collect();
            line.push_str(&format!(
                "  corner: {} (to climb: {})",
                c.corners.join(", "),
                climbs.join(" ")
            ));
        }
        outln!(out, "{line}");
        // Why: a position without a placement, and every chain without a solution.
        if let Some(m) = &p.message {
            outln!(out, "{:>12}{m}", "");
        }
        for n in &names {
            if let Some(s) = p.strategies.get(*n)
                && s.status != quasistatic::placement::StrategyStatus::Solved
            {
                let why = s.why();
                outln!(
                    out,
                    "{:>12}{n} {}: {}",
                    "",
                    s.status,
                    why.unwrap_or("no reason given")
                );
            }
        }
    }
    let corners = r.positions.iter().any(|p| p.climb.is_some());
    outln!(
        out,
        "required friction coefficient along the path (largest sqrt(T^2 + L^2)/N){}:",
        if corners {
            ", to hold still at each position and to drive (climbing where a wheel is in a corner)"
        } else {
            ""
        }
    );
    for (n, v) in &r.summary.required_mu {
        let first = r
            .positions
            .iter()
            .find(|p| p.strategies.get(n).is_none_or(|s| s.required_mu.is_none()));
        let none = || match first {
            Some(p) => format!("- (no solution at s = {:.4} m)", p.s),
            None => "- (some position has no solution)".to_string(),
        };
        let drive = r.summary.climb_mu.get(n).copied().flatten();
        if corners {
            outln!(
                out,
                "  {n:<14} hold {}  drive {}",
                v.map_or_else(none, |x| format!("{x:.4}")),
                drive.map_or_else(none, |x| format!("{x:.4}"))
            );
        } else {
            outln!(
                out,
                "  {n:<14} {}",
                v.map_or_else(none, |x| format!("{x:.4}"))
            );
        }
    }
    Ok(())
}
