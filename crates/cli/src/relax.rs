//! `relax`: the joint freedoms that make a hyperstatic model isostatic, and `relax --check`.

use crate::out::{Out, outln};
use crate::{Common, Exit, files, load};
use miette::{IntoDiagnostic, Result, miette};
use quasistatic::mobility::MobilitySettings;
use quasistatic::mobility::relax::{RULES, RelaxSettings, apply, check, suggest};
use std::path::PathBuf;

/// What `relax` was asked.
pub struct Request {
    /// `--max`.
    pub max: usize,
    /// `--write`.
    pub write: Option<PathBuf>,
    /// `--pick` (1-based).
    pub pick: usize,
    /// `--force`.
    pub force: bool,
    /// `--check`.
    pub check: bool,
    /// `--mobility` (for `--check`).
    pub mobility: usize,
}

fn dofs(v: &[quasistatic::model::Dof]) -> String {
    if v.is_empty() {
        "fixed".into()
    } else {
        v.iter().map(|d| d.name()).collect::<Vec<_>>().join(" ")
    }
}

/// `quasistatic relax`.
pub fn relax(c: &Common, r: &Request, out: &mut Out) -> Result<Exit> {
    let (p, state) = load(c)?;
    let model = p.model();
    if r.check {
        let report = check(model, r.mobility, 4, &MobilitySettings::default())
            .map_err(quasistatic::Error::from)?;
        if c.format.json {
            out.json(&serde_json::to_value(&report).into_diagnostic()?)?;
        } else {
            outln!(out, "model {}: {}", report.model, report.formula);
            outln!(
                out,
                "{}: {}",
                if report.valid { "valid" } else { "not valid" },
                report.reason
            );
        }
        return Ok(if report.valid {
            Exit::Success
        } else {
            Exit::Failed
        });
    }
    if !(1..=50).contains(&r.max) {
        return Err(miette!(help = "give 1 to 50", "`--max` is {}", r.max));
    }
    let settings = RelaxSettings {
        max: r.max,
        ..RelaxSettings::default()
    };
    let report = suggest(model, &state, &settings).map_err(quasistatic::Error::from)?;
    if let Some(path) = &r.write {
        let Some(s) = report.suggestions.get(r.pick.saturating_sub(1)) else {
            return Err(miette!(
                help = "relax prints the suggestions; --pick chooses one of them, from 1",
                "there is no suggestion {} to write (the model has {})",
                r.pick,
                report.suggestions.len()
            ));
        };
        let text = apply(model, s)
            .to_ron()
            .map_err(|e| miette!("cannot write the relaxed model: {e}"))?;
        files::write_all(std::slice::from_ref(path), r.force, |_, tmp| {
            std::fs::write(tmp, &text).map_err(|e| e.to_string())
        })
        .map_err(crate::files::output_error)?;
    }
    if c.format.json {
        let mut v = serde_json::to_value(&report).into_diagnostic()?;
        v["rules"] = serde_json::Value::from(RULES);
        out.json(&v)?;
        return Ok(Exit::Success);
    }
    outln!(
        out,
        "model {}: mobility {}, hyperstatism {}",
        report.model,
        report.mobility,
        report.hyperstatism
    );
    if !report.note.is_empty() {
        outln!(out, "{}", report.note);
    }
    for (k, s) in report.suggestions.iter().enumerate() {
        outln!(
            out,
            "suggestion {}: {} joints changed; isostatic with mobility {} at {} random states",
            k + 1,
            s.changes.len(),
            s.mobility,
            s.states_checked
        );
        for ch in &s.changes {
            outln!(
                out,
                "  {:<28} {} -> {}: {}",
                ch.joint,
                dofs(&ch.from),
                dofs(&ch.to),
                ch.explanation
            );
        }
    }
    if !report.suggestions.is_empty() {
        outln!(out, "ranking: {RULES}");
    }
    if let Some(path) = &r.write {
        outln!(out, "wrote suggestion {} to {}", r.pick, path.display());
    }
    Ok(Exit::Success)
}
