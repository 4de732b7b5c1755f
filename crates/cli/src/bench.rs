//! `bench`: median microseconds per state of the reduction and of a chain, on one core, the
//! plan built once outside the timed loop; for sizing the controller of a rover.

use crate::out::{Out, outln};
use crate::{Common, Exit, load};
use miette::{IntoDiagnostic, Result, miette};

/// Largest `--repeat`.
const MAX_REPEAT: usize = 1_000_000;

/// `quasistatic bench`.
pub fn run(c: &Common, chain: &str, repeat: usize, out: &mut Out) -> Result<Exit> {
    if !(1..=MAX_REPEAT).contains(&repeat) {
        return Err(miette!(
            help = "give 1 to 1,000,000",
            "`--repeat` is {repeat}"
        ));
    }
    let (p, state) = load(c)?;
    let mut chain = crate::optimize::load_chain(chain)?;
    // The chain itself, without the certified reference computed beside it.
    chain.settings.reference = false;
    let quasistatic::Bench {
        reduce_us,
        optimize_us,
        report,
        ..
    } = p.bench(&state, &chain, repeat)?;
    let status = crate::optimize::status_name(report.status);
    if c.format.json {
        out.json(
            &serde_json::to_value(serde_json::json!({
                "model": p.model().name(),
                "reduce_us": reduce_us,
                "optimize_us": optimize_us,
                "repeat": repeat,
                "status": status,
                // As `optimize --json`: a result only when solved.
                "max_ratio": report.solution_ratio(),
            }))
            .into_diagnostic()?,
        )?;
        return Ok(Exit::Success);
    }
    outln!(
        out,
        "model {} ({} runs, one core, median)",
        p.model().name(),
        repeat
    );
    outln!(out, "  reduction       {reduce_us:>10.1} µs");
    outln!(
        out,
        "  chain           {optimize_us:>10.1} µs  ({status}, max |T|/N = {:.6})",
        report.max_ratio
    );
    Ok(Exit::Success)
}
