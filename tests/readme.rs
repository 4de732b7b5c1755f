//! The README's examples work: its annotated model file loads and its chain file parses.

#![allow(clippy::unwrap_used, clippy::expect_used)]

fn readme_blocks(lang: &str) -> Vec<String> {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let fence = format!("```{lang}\n");
    text.split(&fence)
        .skip(1)
        .map(|rest| rest.split("```").next().unwrap_or("").to_string())
        .collect()
}

#[test]
fn readme_model_example_loads_and_reduces() {
    let block = readme_blocks("ron")
        .into_iter()
        .find(|b| b.contains("name: \"ThreeWheels\""))
        .expect("a model example");
    let model =
        quasistatic::model::load_str(&block, "README.md").unwrap_or_else(|e| panic!("{e:?}"));
    assert_eq!(model.name(), "ThreeWheels");
    let p = quasistatic::Pipeline::new(model);
    let state = p.state(Some("slope10"), &[]).unwrap();
    let mobility = p.mobility(&state).unwrap();
    assert_eq!(mobility.grubler.parts, 3);
    p.reduce(&state).unwrap();
}

#[test]
fn readme_chain_example_parses() {
    let block = readme_blocks("ron")
        .into_iter()
        .find(|b| b.trim_start().starts_with("Chain("))
        .expect("a chain example");
    let chain = quasistatic::optimize::Chain::from_ron(&block, "README.md")
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(chain.stage_names().len(), 5);
}

/// The README's four-bar example (the model format's closed loops): it loads with its loop
/// and the declared independent angle, is isostatic (mobility 1, no redundant constraint, as
/// the README says), closes at a moved suspension, and climbs a 5 cm step with every wheel
/// down and the exact chain solved at every position.
#[test]
fn readme_four_bar_example_is_isostatic_and_climbs_a_step() {
    let block = readme_blocks("ron")
        .into_iter()
        .find(|b| b.contains("name: \"FourBarRover\""))
        .expect("the four-bar example");
    let model =
        quasistatic::model::load_str(&block, "README.md").unwrap_or_else(|e| panic!("{e:?}"));
    let p = quasistatic::Pipeline::new(model);
    let state = p.state(None, &[("a", 0.1)]).unwrap();
    let m = p.mobility(&state).unwrap();
    assert_eq!(m.grubler.mobility, 1);
    assert_eq!((m.rank.mobility, m.rank.hyperstatism), (1, 0));
    let step =
        quasistatic::Terrain::parse_arg("step:at=0.9,height=0.05", std::path::Path::new("."))
            .unwrap();
    let path = quasistatic::Path::new(0.0, 1.0, 0.02).unwrap();
    let report = p
        .traverse(
            &step,
            &path,
            &[quasistatic::NamedChain::exact()],
            &Default::default(),
        )
        .unwrap();
    for q in &report.positions {
        assert_eq!(
            q.status,
            quasistatic::placement::PositionStatus::Placed,
            "s = {}",
            q.s
        );
    }
    assert!(report.summary.climb_mu["exact"].is_some_and(|mu| mu > 0.0 && mu < 1.0));
}
