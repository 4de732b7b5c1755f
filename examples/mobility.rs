//! Verifies the paper's reduction of the Shrimp: Grübler's count of the modified model
//! (`MO = 6*18 - 5*14 - 4*1 - 3*7 - 2*6 = 1`), the rigid model's -20, and what the rank
//! analysis says about both.
//!
//! Run with `cargo run --release --example mobility`.

use quasistatic::Pipeline;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    for file in [
        "models/shrimp.ron",
        "models/shrimp_rigid.ron",
        "models/rocker_bogie.ron",
    ] {
        let p = Pipeline::load(file)?;
        let report = p.mobility(&p.model().default_state())?;
        println!("{}: {}", report.model, report.grubler.formula);
        println!(
            "  rank analysis: mobility {}, hyperstatism {}, internal forces determinate: {}",
            report.rank.mobility, report.rank.hyperstatism, report.rank.internal_forces_determinate
        );
        for f in &report.findings {
            println!("  - {f}");
        }
    }
    Ok(())
}
