//! Prints the symbolic equilibrium equations of the ThreeWheels rover, as text and as LaTeX.
//!
//! Run with `cargo run --release --example equations`.

use quasistatic::statics::equations::Names;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = quasistatic::model::load_file("models/three_wheels.ron")?;
    let equations = quasistatic::statics::Equations::new(&model);
    // Short names (`N_cf`) with a legend; `Names::Full` writes `N_contact_front`.
    println!("{}", equations.to_text(Names::Short));
    println!("{}", equations.to_latex(Names::Short));
    Ok(())
}
