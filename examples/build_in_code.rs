//! Builds a small planar rover in code, analyses it, and writes it back as a RON model file
//! that loads to the same model.
//!
//! Run with `cargo run --release --example build_in_code`.

use quasistatic::model::schema::{Axis, DofSpec, ExprSrc};
use quasistatic::model::{ModelBuilder, Space};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n = |v: f64| ExprSrc::Number(v);
    let model = ModelBuilder::new("two wheels and a tail", Space::Planar)
        .parameter("r", 0.1)
        .state("pitch", 0.0)
        .state("delta_front", 0.0)
        .state("delta_rear", 0.0)
        .attitude([0.0, -1.0, 0.0], "pitch")
        .part("body", 4.0, &[n(0.2), n(0.2)])
        .part("wheel_front", 0.3, &[n(0.4), "r".into()])
        .part("wheel_rear", 0.3, &[n(0.0), "r".into()])
        .joint(
            "axle_front",
            "body",
            "wheel_front",
            &[n(0.4), "r".into()],
            DofSpec::Revolute(Axis::Y),
        )
        .motor("axle_front", 1.0)
        .joint(
            "axle_rear",
            "body",
            "wheel_rear",
            &[n(0.0), "r".into()],
            DofSpec::Revolute(Axis::Y),
        )
        .motor("axle_rear", 1.0)
        .contact("contact_front", "wheel_front", "r", "delta_front", false)
        .contact("contact_rear", "wheel_rear", "r", "delta_rear", false)
        .scenario(
            "slope",
            &[("pitch", 0.1), ("delta_front", 0.1), ("delta_rear", 0.1)],
        )
        .build()?;
    let text = model.spec().to_ron()?;
    let again = quasistatic::model::load_str(&text, "two_wheels.ron")?;
    let pipeline = quasistatic::Pipeline::new(again);
    let state = pipeline.state(Some("slope"), &[])?;
    println!("{}", pipeline.mobility(&state)?.grubler.formula);
    let reduced = pipeline.reduce(&state)?;
    println!("reduced system {}x{}", reduced.rows(), reduced.cols());
    println!("--- the model as RON ---\n{text}");
    Ok(())
}
