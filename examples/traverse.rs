//! The Shrimp over a step of one wheel diameter: the friction it needs at every position to
//! hold still and to drive on, and the certified bounds of the exact optimum.
//!
//! `cargo run --release --example traverse`

use quasistatic::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let pipeline = Pipeline::load("models/shrimp.ron")?;
    let terrain = Terrain::step(0.5, 0.1)?;
    let path = Path::new(0.0, 1.0, 0.05)?;
    let report = pipeline.traverse(&terrain, &path, &[NamedChain::exact()], &Default::default())?;
    println!(
        "{:>8} {:<10} {:>10} {:>10}  certified bounds",
        "s", "status", "hold", "drive"
    );
    for position in &report.positions {
        let Some(exact) = position.strategy("exact") else {
            continue;
        };
        let figure = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.4}"));
        let bounds = exact
            .certificate()
            .map(|c| {
                format!(
                    "[{:.6}, {:.6}]{}",
                    c.lower,
                    c.upper,
                    if c.certified { "" } else { " (not certified)" }
                )
            })
            .unwrap_or_default();
        println!(
            "{:>8.4} {:<10} {:>10} {:>10}  {bounds}",
            position.s,
            position.status,
            figure(exact.required_mu),
            figure(exact.passing_mu())
        );
    }
    println!(
        "friction to drive the path: {}",
        report.summary.climb_mu["exact"].map_or("-".into(), |m| format!("{m:.4}"))
    );
    Ok(())
}
