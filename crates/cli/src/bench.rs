//! `bench`: median microseconds per state of the reduction and of a chain, on one core, the
//! plan built once outside the timed loop; for sizing the controller of a rover.

use crate::out::{Out, outln};
use crate::{Common, Exit, load};
use miette::{IntoDiagnostic, Result, miette};
use std::time::Instant;

/// Largest `--repeat`.
const MAX_REPEAT: usize = 1_000_000;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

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
    // One untimed run: the first call allocates and fills caches.
    let report = p.optimize(&state, &chain)?;
    p.reduce(&state)?;
    let mut reduce = Vec::with_capacity(repeat);
    let mut optimize = Vec::with_capacity(repeat);
    for _ in 0..repeat {
        let t = Instant::now();
        std::hint::black_box(p.reduce(std::hint::black_box(&state))?);
        reduce.push(t.elapsed().as_secs_f64() * 1e6);
        let t = Instant::now();
        std::hint::black_box(p.optimize(std::hint::black_box(&state), &chain)?);
        optimize.push(t.elapsed().as_secs_f64() * 1e6);
    }
    let (reduce_us, optimize_us) = (median(reduce), median(optimize));
    let status = crate::optimize::status_name(report.status);
    if c.json {
        out.json(
            &serde_json::to_value(serde_json::json!({
                "model": p.model().name,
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
        p.model().name,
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
