//! Prints the symbolic equilibrium equations of the ThreeWheels rover, as text and as LaTeX.
//!
//! Run with `cargo run --release --example equations`.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = quasistatic::model::load_file("models/three_wheels.ron")?;
    let equations = quasistatic::statics::Equations::new(&model);
    println!("{}", equations.to_text());
    println!("{}", equations.to_latex());
    Ok(())
}
