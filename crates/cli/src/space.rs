//! The `space` command: pictures of the slip measure over a 2-dimensional solution space (the
//! paper's Fig. 6), written all or nothing.

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use miette::Result;
use quasistatic::Error;
use quasistatic::optimize::{Chain, ChainSettings, ChainStatus, problem_at};
use quasistatic::statics::UnknownKind;
use serde_json::json;

use crate::out::{Out, outln};
use crate::{Common, files, load, plot};

/// The four pictures of prefix `p`: `p.svg`, `p_section.svg`, `p.png`, `p_section.png`.
fn targets(prefix: &Path) -> Vec<PathBuf> {
    let with = |suffix: &str, ext: &str| {
        let mut s: OsString = prefix.as_os_str().to_os_string();
        s.push(suffix);
        s.push(ext);
        PathBuf::from(s)
    };
    let mut all = Vec::new();
    for ext in [".svg", ".png"] {
        all.push(with("", ext));
        all.push(with("_section", ext));
    }
    all
}

/// The prefix must end in a file name: not empty, not a directory such as `/`, `out/`, `.`.
fn check_prefix(prefix: &Path) -> Result<()> {
    let text = prefix.as_os_str().to_string_lossy();
    let last = text.rsplit(std::path::is_separator).next().unwrap_or("");
    if last.is_empty() || last == "." || last == ".." {
        return Err(miette::miette!(
            "--output needs a file name prefix, for example --output fig6 (got `{text}`)"
        ));
    }
    Ok(())
}

pub fn space(
    c: &Common,
    output: &Path,
    resolution: usize,
    force: bool,
    out: &mut Out,
) -> Result<()> {
    check_prefix(output)?;
    let written = targets(output);
    files::check(&written, force).map_err(|e| miette::miette!("{e}"))?;
    let (p, state) = load(c)?;
    let problem = problem_at(p.model(), p.plan(), &state, &[], &ChainSettings::default())
        .map_err(Error::from)?;
    let space = &problem.space();
    if space.dimension != 2 {
        return Err(miette::miette!(
            help = "`space` draws a plane: use a model whose torques have two degrees of freedom, such as models/three_wheels.ron",
            "the solution space of {} has dimension {}, not 2",
            p.model().name(),
            space.dimension
        ));
    }
    let unknowns = &p.plan().equations().unknowns()[..p.plan().interest()];
    let (fx, fy) = (space.free[0], space.free[1]);
    let limits: Vec<f64> = p.plan().motor_limits().to_vec();
    let motor_cols: Vec<usize> = (0..unknowns.len())
        .filter(|&k| unknowns[k].kind == UnknownKind::Torque)
        .collect();
    let limit_of = |col: usize| motor_cols.iter().position(|&c| c == col).map(|k| limits[k]);
    let report = p.optimize(&state, &Chain::exact())?;
    let opt = (report.status == ChainStatus::Solved)
        .then(|| (report.unknowns[fx], report.unknowns[fy], report.max_ratio));
    let span = |col: usize, centre: f64| {
        limit_of(col)
            .map(|l| (-1.5 * l, 1.5 * l))
            .unwrap_or((centre - 2.0, centre + 2.0))
    };
    let (x0, x1) = span(fx, opt.map(|o| o.0).unwrap_or(0.0));
    let (y0, y1) = span(fy, opt.map(|o| o.1).unwrap_or(0.0));
    let n = resolution;
    let axis = |lo: f64, hi: f64| -> Vec<f64> {
        (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect()
    };
    let (xs, ys) = (axis(x0, x1), axis(y0, y1));
    // The solution-space coordinates are the free unknowns themselves.
    let ratios = |x: f64, y: f64| -> Vec<f64> {
        (0..problem.wheels().len())
            .map(|i| problem.ratio(i, &[x, y]))
            .collect()
    };
    let over_limit = |x: f64, y: f64| {
        let u = space.at(&[x, y]);
        motor_cols
            .iter()
            .zip(&limits)
            .any(|(&c, &l)| u[c].abs() > l)
    };
    let mut values = Vec::with_capacity(n * n);
    let mut over = Vec::with_capacity(n * n);
    for &y in &ys {
        for &x in &xs {
            values.push(ratios(x, y).into_iter().fold(0.0, f64::max));
            over.push(over_limit(x, y));
        }
    }
    let wheel_names: Vec<String> = problem
        .wheels()
        .iter()
        .map(|w| format!("{} ({})", w.part, w.contact))
        .collect();
    let section_y = opt.map(|o| o.1).unwrap_or(0.5 * (y0 + y1));
    let section: Vec<(f64, Vec<(String, f64)>)> = xs
        .iter()
        .map(|&x| {
            let named = wheel_names.iter().cloned().zip(ratios(x, section_y));
            (x, named.collect())
        })
        .collect();
    let label = |col: usize| format!("{} [N m]", unknowns[col].name);
    let sample = plot::SpaceSample {
        title: format!(
            "{}: max |T_i|/N_i over the solution space{}",
            p.model().name(),
            c.state
                .as_ref()
                .map(|s| format!(" (state {s})"))
                .unwrap_or_default()
        ),
        x_label: label(fx),
        y_label: label(fy),
        xs,
        ys,
        values,
        over_limit: over,
        optimum: opt,
        section_y,
        section,
    };
    // Every other target is a cross-section (see `targets`).
    files::write_all(&written, force, |k, tmp| {
        if k % 2 == 0 {
            plot::render_space(&sample, tmp)
        } else {
            plot::render_section(&sample, tmp)
        }
    })
    .map_err(|e| miette::miette!("{e}"))?;
    if c.format.json {
        return out.json(&json!({
            "files": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            "optimum": opt.map(|(x, y, f)| json!({"x": x, "y": y, "max_ratio": f})),
            "x": unknowns[fx].name,
            "y": unknowns[fy].name,
        }));
    }
    for w in &written {
        outln!(out, "wrote {}", w.display());
    }
    if let Some((x, y, f)) = opt {
        outln!(
            out,
            "optimum: {} = {x:.5}, {} = {y:.5}, max |T|/N = {f:.6}",
            unknowns[fx].name,
            unknowns[fy].name
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_need_a_file_name() {
        for bad in ["", "/", "out/", ".", "..", "a/.", "a/.."] {
            assert!(check_prefix(Path::new(bad)).is_err(), "{bad:?}");
        }
        for good in ["fig6", "out/fig6", "/tmp/x/fig6", ".hidden"] {
            assert!(check_prefix(Path::new(good)).is_ok(), "{good:?}");
        }
    }

    #[test]
    fn four_targets_pictures_then_sections() {
        let names: Vec<String> = targets(Path::new("d/fig6"))
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        assert_eq!(
            names,
            [
                "d/fig6.svg",
                "d/fig6_section.svg",
                "d/fig6.png",
                "d/fig6_section.png"
            ]
        );
    }
}
