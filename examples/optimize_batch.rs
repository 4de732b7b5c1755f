//! Times `Pipeline::optimize_batch` over many Shrimp states on all cores: the Rust side of the
//! Python bindings' benchmark (`crates/python/bench/batch.py` runs the same states).
//!
//! `cargo run --release --example optimize_batch -- [N] [CHAIN]` (default 10000 states, the
//! `exact` chain): the states are `step_front` with the pitch `0.1 i / N`, `i < N`.

use quasistatic::Pipeline;
use quasistatic::optimize::{Chain, ChainStatus};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let n: usize = args
        .next()
        .map(|a| a.parse())
        .transpose()?
        .unwrap_or(10_000);
    let chain_name = args.next().unwrap_or_else(|| "exact".to_string());
    let chain = match chain_name.as_str() {
        "paper" => Chain::paper(),
        "exact" => Chain::exact(),
        other => return Err(format!("unknown chain `{other}`: give paper or exact").into()),
    };
    let pipeline = Pipeline::load("models/shrimp.ron")?;
    let states = (0..n)
        .map(|i| {
            let pitch = 0.1 * i as f64 / n as f64;
            pipeline.state(Some("step_front"), &[("pitch", pitch)])
        })
        .collect::<Result<Vec<_>, _>>()?;
    // The best of ten runs, as the Python benchmark reports.
    let mut best = f64::INFINITY;
    let mut solved = 0;
    for _ in 0..10 {
        let start = std::time::Instant::now();
        let reports = pipeline.optimize_batch(&states, &chain, &Default::default());
        best = best.min(start.elapsed().as_secs_f64());
        solved = reports
            .iter()
            .filter(|r| matches!(r, Ok(r) if r.status == ChainStatus::Solved))
            .count();
    }
    println!(
        "rust: {n} states, chain {chain_name}: {best:.3} s ({:.1} us a state), {solved} solved",
        best * 1e6 / n as f64
    );
    Ok(())
}
