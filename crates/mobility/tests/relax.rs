//! The isostatic design assistant on the shipped models and on a planar double parallelogram:
//! every suggestion is isostatic with the mobility unchanged at random states, a model that is
//! isostatic needs nothing, and the paper's Shrimp passes the check.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic_mobility::relax::{RelaxSettings, check, random_states, suggest};
use quasistatic_mobility::{MobilitySettings, analyse};

fn load(name: &str) -> quasistatic_model::Model {
    quasistatic_model::load_file(format!(
        "{}/../../models/{name}.ron",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// Applies a suggestion and loads the relaxed model.
fn apply(
    model: &quasistatic_model::Model,
    s: &quasistatic_mobility::relax::Suggestion,
) -> quasistatic_model::Model {
    quasistatic_model::from_spec(&quasistatic_mobility::relax::apply(model, s)).unwrap()
}

#[test]
fn rigid_shrimp_suggestions_are_isostatic_with_mobility_one() {
    let model = load("shrimp_rigid");
    let r = suggest(&model, &model.default_state(), &RelaxSettings::default()).unwrap();
    assert_eq!(r.hyperstatism, 21);
    assert_eq!(r.mobility, 1);
    assert!(!r.suggestions.is_empty(), "{}", r.note);
    for s in &r.suggestions {
        let added: usize = s.changes.iter().map(|c| c.to.len() - c.from.len()).sum();
        assert_eq!(added, 21, "one freedom per redundancy");
        let relaxed = apply(&model, s);
        for st in random_states(&relaxed, 6, 99) {
            let a = analyse(&relaxed, &st, &MobilitySettings::default()).unwrap();
            assert_eq!((a.rank.mobility, a.rank.hyperstatism), (1, 0));
        }
        for c in &s.changes {
            let j = model.joint_id(&c.joint).unwrap();
            let joint = model.joint(j);
            assert!(
                joint.motor.is_none() && joint.spring.is_none(),
                "{} carries a motor or spring",
                c.joint
            );
            assert!(!c.explanation.is_empty());
        }
        println!(
            "{:?}",
            s.changes
                .iter()
                .map(|c| (&c.joint, &c.to))
                .collect::<Vec<_>>()
        );
    }
}

#[test]
fn an_isostatic_model_needs_nothing_and_passes_the_check() {
    for name in ["shrimp", "rocker_bogie", "three_wheels"] {
        let model = load(name);
        let r = suggest(&model, &model.default_state(), &RelaxSettings::default()).unwrap();
        assert!(r.suggestions.is_empty());
        assert!(r.note.starts_with("nothing to relax"), "{name}: {}", r.note);
        let c = check(&model, 1, 4, &MobilitySettings::default()).unwrap();
        assert!(c.valid, "{name}: {}", c.reason);
    }
    let shrimp = load("shrimp");
    let c = check(&shrimp, 1, 4, &MobilitySettings::default()).unwrap();
    assert_eq!(c.formula, "MO = 6*18 - 5*14 - 4*1 - 3*7 - 2*6 = 1");
    let rigid = load("shrimp_rigid");
    let c = check(&rigid, 1, 2, &MobilitySettings::default()).unwrap();
    assert!(!c.valid && c.reason.contains("hyperstatic"), "{}", c.reason);
}

#[test]
fn a_planar_double_parallelogram_needs_one_in_plane_freedom() {
    use quasistatic_model::schema::{Axis, DofSpec};
    use quasistatic_model::{ModelBuilder, Space};
    let pin = || DofSpec::Revolute(Axis::Y);
    let mut b = ModelBuilder::new("double parallelogram", Space::Planar)
        .part("crank_a", 1.0, &[0.0.into(), 0.5.into()])
        .part("crank_b", 1.0, &[1.0.into(), 0.5.into()])
        .part("coupler", 1.0, &[0.5.into(), 1.0.into()])
        .part("crank_c", 1.0, &[2.0.into(), 0.5.into()]);
    for (name, x) in [("a", 0.0), ("b", 1.0), ("c", 2.0)] {
        b = b
            .joint(
                &format!("ground_{name}"),
                "ground",
                &format!("crank_{name}"),
                &[x.into(), 0.0.into()],
                pin(),
            )
            .joint(
                &format!("top_{name}"),
                &format!("crank_{name}"),
                "coupler",
                &[x.into(), 1.0.into()],
                pin(),
            );
    }
    let model = b.build().unwrap();
    let r = suggest(&model, &model.default_state(), &RelaxSettings::default()).unwrap();
    assert_eq!((r.mobility, r.hyperstatism), (1, 1));
    let s = &r.suggestions[0];
    assert_eq!(s.changes.len(), 1);
    let added: Vec<_> = s.changes[0]
        .to
        .iter()
        .filter(|d| !s.changes[0].from.contains(d))
        .collect();
    assert_eq!(added.len(), 1);
    assert!(
        !added[0].is_rotation(),
        "in a plane only a slider can free the parallelogram"
    );
    let relaxed = apply(&model, s);
    let a = analyse(
        &relaxed,
        &relaxed.default_state(),
        &MobilitySettings::default(),
    )
    .unwrap();
    assert_eq!((a.rank.mobility, a.rank.hyperstatism), (1, 0));
}

#[test]
fn a_rocker_bogie_with_lateral_force_on_every_wheel_is_told_which_to_free() {
    let model = load("rocker_bogie");
    let mut spec = model.spec().clone();
    for c in &mut spec.contacts {
        c.lateral = true;
    }
    let stiff = quasistatic_model::from_spec(&spec).unwrap();
    let r = suggest(&stiff, &stiff.default_state(), &RelaxSettings::default()).unwrap();
    assert_eq!(r.mobility, 1);
    assert_eq!(r.hyperstatism, 4);
    assert!(!r.suggestions.is_empty(), "{}", r.note);
    for s in &r.suggestions {
        let relaxed = apply(&stiff, s);
        for st in random_states(&relaxed, 4, 7) {
            let a = analyse(&relaxed, &st, &MobilitySettings::default()).unwrap();
            assert_eq!(
                (a.rank.mobility, a.rank.hyperstatism),
                (1, 0),
                "{:?}",
                s.changes
            );
        }
    }
}

#[test]
fn a_model_with_an_idle_motion_is_told_which_parts_move() {
    let model = load("three_wheels");
    let mut spec = model.spec().clone();
    let fork = spec
        .joints
        .iter_mut()
        .find(|j| j.name == "fork_pivot")
        .unwrap();
    // A slider on the fork's pivot: the fork can slide along x with nothing to stop it.
    fork.dofs = quasistatic_model::schema::DofSpec::Dofs(vec![
        quasistatic_model::Dof::Ry,
        quasistatic_model::Dof::Tx,
    ]);
    fork.angle_axis = Some(quasistatic_model::Dof::Ry);
    let loose = quasistatic_model::from_spec(&spec).unwrap();
    let c = check(&loose, 1, 2, &MobilitySettings::default()).unwrap();
    assert!(!c.valid);
    assert!(
        c.reason.contains("idle motion") && c.reason.contains("fork"),
        "{}",
        c.reason
    );
}
