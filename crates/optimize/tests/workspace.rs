//! A [`Workspace`] reused across design variants builds each variant's own problem: the same
//! constraints, names and limits as a problem built fresh.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic_optimize::{ChainSettings, Workspace};
use quasistatic_statics::ReductionPlan;

#[test]
fn a_reused_workspace_names_each_design_variants_own_limits() {
    let path = format!(
        "{}/../../models/three_wheels.ron",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut workspace = Workspace::new();
    let settings = ChainSettings::default();
    for limit in [2.0, 1.5, 2.0] {
        let model =
            quasistatic_model::load_file_with(&path, &[("max_trq".to_string(), limit)]).unwrap();
        let plan = ReductionPlan::new(&model);
        let state = model.state(Some("slope10")).unwrap();
        let problem = workspace
            .problem_at(&model, &plan, &state, &[], &settings)
            .unwrap();
        let fresh =
            quasistatic_optimize::problem_at(&model, &plan, &state, &[], &settings).unwrap();
        let names: Vec<&str> = problem
            .constraints()
            .iter()
            .map(|c| c.name.as_str())
            .collect();
        let expected: Vec<&str> = fresh
            .constraints()
            .iter()
            .map(|c| c.name.as_str())
            .collect();
        assert_eq!(names, expected);
        assert!(
            names.iter().any(|n| n.ends_with(&format!("<= {limit}"))),
            "{names:?}"
        );
        for (a, b) in problem.constraints().iter().zip(fresh.constraints()) {
            assert_eq!((&a.a, a.b, a.scale), (&b.a, b.b, b.scale));
        }
    }
}
