//! `relax`: the joint freedoms that make a hyperstatic model isostatic, and `relax --check`.

use crate::out::{Out, outln};
use crate::{Common, Exit, files, load};
use miette::{IntoDiagnostic, Result, miette};
use quasistatic::mobility::MobilitySettings;
use quasistatic::mobility::relax::{RULES, RelaxSettings, check, edit_source, suggest};
use std::path::PathBuf;

/// What `relax` was asked.
pub struct Request {
    /// `--max`.
    pub max: usize,
    /// `--write [FILE]`: `Some(None)` writes into the model file itself.
    pub write: Option<Option<PathBuf>>,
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
    let written = match &r.write {
        Some(target) => {
            let Some(s) = report.suggestions.get(r.pick.saturating_sub(1)) else {
                return Err(miette!(
                    help = "relax prints the suggestions; --pick chooses one of them, from 1",
                    "there is no suggestion {} to write (the model has {})",
                    r.pick,
                    report.suggestions.len()
                ));
            };
            // The model's own text with the changes in place: its comments, layout, name and
            // description kept. Into the model file itself that is the request (no --force
            // needed); another file follows the usual rules.
            let text = edit_source(model, s).map_err(quasistatic::Error::from)?;
            let (path, force) = match target {
                Some(path) => (path.clone(), r.force),
                None => (c.model.clone(), true),
            };
            files::write_all(std::slice::from_ref(&path), force, |_, tmp| {
                std::fs::write(tmp, &text).map_err(|e| e.to_string())
            })
            .map_err(crate::files::output_error)?;
            Some(path)
        }
        None => None,
    };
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
    // Each cause (a loop's redundancy) is stated once, under the suggestions, and the
    // changes refer to it by number: suggestions that free several joints of one loop share
    // it.
    let mut causes: Vec<&str> = Vec::new();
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
            let mut groups: Vec<(usize, Vec<&str>)> = Vec::new();
            for r in &ch.reasons {
                let n = match causes.iter().position(|c| *c == r.cause) {
                    Some(n) => n,
                    None => {
                        causes.push(&r.cause);
                        causes.len() - 1
                    }
                };
                match groups.iter_mut().find(|(m, _)| *m == n) {
                    Some((_, axes)) => axes.push(r.dof.name()),
                    None => groups.push((n, vec![r.dof.name()])),
                }
            }
            let why: Vec<String> = groups
                .iter()
                .map(|(n, axes)| format!("frees {} [{}]", axes.join(", "), n + 1))
                .collect();
            outln!(
                out,
                "  {:<28} {} -> {}: {}",
                ch.joint,
                dofs(&ch.from),
                dofs(&ch.to),
                why.join("; ")
            );
        }
    }
    if !causes.is_empty() {
        outln!(out, "why:");
        for (n, cause) in causes.iter().enumerate() {
            outln!(out, "  [{}] {cause}", n + 1);
        }
    }
    if !report.suggestions.is_empty() {
        outln!(out, "ranking: {RULES}");
    }
    if let Some(path) = &written {
        outln!(
            out,
            "wrote suggestion {} into {} (each change marked with a comment)",
            r.pick,
            path.display()
        );
    }
    Ok(Exit::Success)
}
