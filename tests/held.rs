//! Held joints: a fixed joint with an angle about a named axis (`dofs: Fixed, angle: "q",
//! angle_axis: Ry`) stands for a servo holding a joint where the state says. Its angle moves
//! the parts (kinematics), but it is no freedom (mobility and statics see a fixed joint), no
//! placement unknown, and not allowed on a loop, whose closure would have to move it.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic::Pipeline;
use quasistatic::optimize::{Chain, ChainStatus};
use quasistatic::placement::Rover;

fn text(name: &str) -> String {
    std::fs::read_to_string(format!("{}/models/{name}.ron", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// ThreeWheels with its fork held at the state's angle instead of sprung.
fn held_fork() -> String {
    let t = text("three_wheels");
    let sprung = r#"dofs: Revolute(Y), angle: "fork",
         spring: Torsion(stiffness: "k_fork", rest: 0, preload: "tau_fork")),"#;
    assert!(t.contains(sprung));
    t.replace(sprung, r#"dofs: Fixed, angle: "fork", angle_axis: Ry),"#)
}

#[test]
fn a_held_joint_moves_its_parts_but_is_no_freedom_and_no_placement_unknown() {
    let held = Pipeline::from_str(&held_fork(), "held.ron").unwrap();
    let fork = held
        .model()
        .joints()
        .iter()
        .find(|j| j.name == "fork_pivot")
        .unwrap();
    assert!(fork.coordinates[0].held && fork.dofs.count() == 0);
    // The same mechanism as a rigid fork: the rank analysis sees a fixed joint.
    let rigid_text = held_fork().replace(
        r#"dofs: Fixed, angle: "fork", angle_axis: Ry),"#,
        "dofs: Fixed),",
    );
    let rigid = Pipeline::from_str(&rigid_text, "rigid.ron").unwrap();
    let flat = held.state(Some("flat"), &[]).unwrap();
    let (a, b) = (
        held.mobility(&flat).unwrap(),
        rigid
            .mobility(&rigid.state(Some("flat"), &[]).unwrap())
            .unwrap(),
    );
    assert_eq!(
        (a.rank.mobility, a.rank.hyperstatism),
        (b.rank.mobility, b.rank.hyperstatism)
    );
    // The angle moves the front wheel: its contact point (the axle's pose) follows the state.
    let raised = held.state(Some("flat"), &[("fork", 0.3)]).unwrap();
    let evaluator = quasistatic::model::PoseEvaluator::new(held.model(), held.model().kinematics());
    let pose = |s| evaluator.pose(held.model(), s).unwrap();
    let axle = |p: &quasistatic::model::Pose| {
        let k = held
            .model()
            .joints()
            .iter()
            .position(|j| j.name == "axle_front")
            .unwrap();
        p.joint_origin[k]
    };
    let (low, high) = (axle(&pose(&flat)), axle(&pose(&raised)));
    assert!((high[2] - low[2]).abs() > 0.01, "{low:?} -> {high:?}");
    // Not a placement unknown: the rover has its height and pitch only, too few for three
    // wheels (a rigid planar rover does not follow uneven ground).
    let e = match Rover::new(held.model()) {
        Ok(_) => panic!("three wheels on a rigid planar rover are over-determined"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("pitch") && !e.contains("fork"), "{e}");
    // The statics at a held angle: solved and verified.
    let report = held.optimize(&raised, &Chain::exact()).unwrap();
    assert_eq!(report.status, ChainStatus::Solved, "{:?}", report.reason());
}

#[test]
fn a_held_joint_on_a_loop_is_refused_where_it_is() {
    let t = text("rocker_bogie").replace(
        r#"dofs: Revolute(Z), angle: "differential"),"#,
        r#"dofs: Fixed, angle: "differential", angle_axis: Rz),"#,
    );
    let e = quasistatic::model::load_str(&t, "held_loop.ron").unwrap_err();
    let text = format!("{e:?}");
    assert!(
        text.contains("held") && text.contains("differential_pivot"),
        "{text}"
    );
}
