//! Optimal wheel torques for the Shrimp: the paper's chain, the certified optimum, and a chain
//! with a stage of our own (a pass that only reports the current ratio).
//!
//! Run with `cargo run --release --example optimize`.

use quasistatic::Pipeline;
use quasistatic::optimize::{
    Chain, ChainState, Condition, Problem, Stage, StageError, StageReport, StageScratch,
    StageStatus,
};

/// A user-defined stage: reports the slip ratio of the current point.
struct Report;

impl Stage for Report {
    fn name(&self) -> &str {
        "report"
    }

    fn run(
        &self,
        problem: &Problem,
        state: &ChainState,
        _scratch: &mut StageScratch,
    ) -> Result<StageReport, StageError> {
        Ok(match state.current() {
            Some(z) => {
                StageReport::with_point(self.name(), problem, z.to_vec(), 0, "current point")
            }
            None => StageReport::new(self.name(), StageStatus::Skipped, "no point yet"),
        })
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let p = Pipeline::load("models/shrimp.ron")?;
    let state = p.state(Some("step_front"), &[("pitch", 0.1)])?;
    let mut chain = Chain::paper();
    chain.push(Report, Condition::Always);
    let report = p.optimize(&state, &chain)?;
    println!(
        "status {:?}, max |T|/N = {:.6}",
        report.status, report.max_ratio
    );
    if let Some(c) = &report.reference {
        let word = if c.certified {
            "certified"
        } else {
            "uncertified"
        };
        println!("{word} optimum in [{:.6}, {:.6}]", c.lower, c.upper);
    }
    for s in &report.stages {
        println!(
            "  {:<18} {:?} f = {:?} ({:.0} µs) {}",
            s.name, s.status, s.objective, s.micros, s.note
        );
    }
    for (joint, torque) in &report.torques {
        println!("  {joint:<18} {torque:>9.5} N m");
    }
    Ok(())
}
