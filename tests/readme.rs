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
        .find(|b| b.trim_start().starts_with("Model("))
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
