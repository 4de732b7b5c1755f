//! `grade`: the steepest slopes a rover holds and its tip-over angles.

use crate::out::{Out, outln};
use crate::{Common, Exit, load};
use miette::{IntoDiagnostic, Result, miette};
use quasistatic::capability::gradeability;

/// `quasistatic grade`.
pub fn run(c: &Common, mus: &str, chain: &str, out: &mut Out) -> Result<Exit> {
    let (p, _) = load(c)?;
    let mus = crate::climb::mus(mus)?;
    if mus.is_empty() {
        return Err(miette!(
            help = "for example --mu 0.5,0.8,1",
            "`--mu` names no friction coefficient"
        ));
    }
    let chain = crate::optimize::load_chain(chain)?;
    let report = gradeability(p.model(), p.plan(), &chain, &mus).map_err(|e| miette!("{e}"))?;
    if c.format.json {
        out.json(&serde_json::to_value(&report).into_diagnostic()?)?;
        return Ok(Exit::Success);
    }
    outln!(out, "model {}", report.model);
    outln!(out, "tip-over angles (degrees, nominal pose):");
    for (dir, a) in &report.tip_over {
        outln!(out, "  {dir:<18} {a:>7.2}");
    }
    for g in &report.gradeability {
        outln!(out, "steepest slopes held with mu = {} (degrees):", g.mu);
        for (dir, s) in &g.slopes {
            outln!(
                out,
                "  {dir:<18} {:>7.2}  (then {})",
                s.degrees,
                s.limited_by
            );
        }
    }
    Ok(Exit::Success)
}
