//! Reduces the Shrimp's 108 equilibrium equations to the paper's `M (15x20) U = R` at a state,
//! parameterises the 5-dimensional torque space and checks the recovered internal forces.
//!
//! Run with `cargo run --release --example reduce -- [MODEL] [STATE]`.

use quasistatic::Pipeline;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .map(String::as_str)
        .unwrap_or("models/shrimp.ron");
    let pipeline = Pipeline::load(path)?;
    let state = pipeline.state(args.get(2).map(String::as_str), &[])?;
    let eqs = pipeline.plan().equations();
    println!(
        "{}: {} equations, {} unknowns ({} of interest, {} internal)",
        pipeline.model().name(),
        eqs.equations().len(),
        eqs.unknowns().len(),
        eqs.interest(),
        eqs.internal()
    );
    let reduced = pipeline.reduce(&state)?;
    let space = reduced.solution_space(&eqs.unknowns()[..eqs.interest()])?;
    println!(
        "M is {}x{} of rank {}; solution space of dimension {}",
        reduced.rows(),
        reduced.cols(),
        space.rank,
        space.dimension
    );
    let free: Vec<&str> = space
        .free
        .iter()
        .map(|&k| eqs.unknowns()[k].name.as_str())
        .collect();
    println!("free unknowns: {}", free.join(", "));
    // A point of the solution space and the internal forces it implies.
    let z: Vec<f64> = (0..space.dimension)
        .map(|k| 0.1 * (k as f64 + 1.0))
        .collect();
    let u = space.point(&z);
    let x = pipeline.plan().recover(&reduced, &u)?;
    let worst = pipeline
        .plan()
        .residuals(&reduced, &x)?
        .iter()
        .map(|(r, s)| r.abs() / s.max(1.0))
        .fold(0.0, f64::max);
    println!("largest relative per-part residual with the recovered internal forces: {worst:.2e}");
    Ok(())
}
