//! Guards that a `solved` can be trusted (issue "Trust"): one regression test per class of
//! input that used to crash, hang or yield a wrong `solved`. Degenerate geometry, non-finite
//! numbers and overflowing coordinates are located errors; a plan refuses another model; a
//! user stage cannot fake a solution or a certificate; an unconverged rolling-resistance run
//! is neither solved nor certified; every solution is verified against the full equilibrium.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::load;
use quasistatic::Pipeline;
use quasistatic::model::schema::{Axis, DofSpec};
use quasistatic::model::{ModelBuilder, ModelError, Space, load_file, load_str};
use quasistatic::optimize::{
    Certificate, Chain, ChainState, ChainStatus, Condition, OptimizeError, Problem, ReportedPoint,
    Stage, StageError, StageReport, StageScratch, StageStatus,
};

fn model_text(name: &str) -> String {
    std::fs::read_to_string(format!("{}/models/{name}.ron", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// `text` with `from` (which must occur exactly once) replaced by `to`.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "`{from}` occurs once");
    text.replacen(from, to, 1)
}

/// Loading must fail with an invalid-model error that has a location and mentions `needle`.
fn located_error(text: &str, needle: &str) -> ModelError {
    let e = load_str(text, "trust.ron").expect_err("the model must be refused");
    assert!(
        matches!(e, ModelError::Invalid { .. }),
        "an invalid-model error, got {e:?}"
    );
    assert!(e.location().is_some(), "the error has a location: {e}");
    assert!(e.to_string().contains(needle), "`{needle}` in: {e}");
    e
}

const FRAME: &str = "frame: (x: [1, 0, 0], y: [0, -1, 0])";

#[test]
fn degenerate_joint_frames_are_located_errors() {
    let text = model_text("three_wheels");
    for (frame, what) in [
        ("frame: (x: [1, 0, 0], y: [2, 0, 0])", "not orthogonal"),
        ("frame: (x: [0, 0, 0], y: [0, -1, 0])", "length 0"),
        ("frame: (x: [1, 0, 0], y: [0, 0, 0])", "length 0"),
        ("frame: (x: [1, 0, 0.3], y: [0, -1, 0.5])", "not orthogonal"),
    ] {
        let e = located_error(&edit(&text, FRAME, frame), what);
        assert!(e.to_string().contains("fork_pivot"), "names the joint: {e}");
    }
}

#[test]
fn zero_attitude_axis_is_an_error() {
    let text = model_text("three_wheels");
    let text = edit(
        &text,
        "attitude: [ (axis: [0, -1, 0]",
        "attitude: [ (axis: [0, 0, 0]",
    );
    located_error(&text, "attitude axis");
}

#[test]
fn zero_wheel_axis_is_an_error() {
    let text = model_text("shrimp");
    let text = edit(
        &text,
        r#"angle: "delta_front", lateral: true)"#,
        r#"angle: "delta_front", lateral: true, axis: [0, 0, 0])"#,
    );
    located_error(&text, "wheel axis of contact `contact_front`");
}

#[test]
fn not_a_number_stays_visible_through_simplification() {
    let text = model_text("three_wheels");
    for mass in [
        r#""0/0""#,
        r#""0*(1/0)""#,
        r#""0*sqrt(-1)""#,
        r#""(1/0) - (1/0)""#,
    ] {
        let bad = edit(
            &text,
            r#"mass: "m_wheel", com: [0.60"#,
            &format!("mass: {mass}, com: [0.60"),
        );
        located_error(&bad, "mass of part `wheel_front`");
    }
}

#[test]
fn constant_outside_a_function_domain_is_located_and_names_the_field() {
    let text = model_text("three_wheels");
    let bad = edit(&text, r#"com: [0.60, 0.1]"#, r#"com: [0.60, "acos(2)"]"#);
    let e = located_error(&bad, "centre of mass of part `wheel_front`");
    assert!(e.to_string().contains("NaN"), "{e}");
}

#[test]
fn overflowing_coordinates_are_errors() {
    let text = model_text("three_wheels");
    for big in ["1e308", "1e7", "-3e12"] {
        let bad = edit(&text, "com: [0.60, 0.1]", &format!("com: [{big}, 0.1]"));
        located_error(&bad, "centre of mass of part `wheel_front` has a component");
    }
    let bad = edit(
        &text,
        r#"mass: "m_wheel", com: [0.60"#,
        "mass: 1e300, com: [0.60",
    );
    located_error(&bad, "mass of part `wheel_front`");
}

#[test]
fn robot_properties_cannot_depend_on_the_state() {
    let text = model_text("three_wheels");
    let bad = edit(&text, r#""max_trq": 2.0"#, r#""max_trq": 2.0, "k": 1.0"#);
    let bad = bad.replacen(
        r#"motor: (limit: "max_trq")"#,
        r#"motor: (limit: "max_trq*(1 + pitch)")"#,
        1,
    );
    located_error(&bad, "motor limit");
}

#[test]
fn byte_order_mark_is_accepted_and_odd_files_are_refused() {
    let text = format!("\u{feff}{}", model_text("three_wheels"));
    let model = load_str(&text, "bom.ron").expect("a byte-order mark is fine");
    assert_eq!(model.parts().len(), 5);
    // A directory and a device are not model files.
    for path in [env!("CARGO_MANIFEST_DIR"), "/dev/zero"] {
        if !std::path::Path::new(path).exists() {
            continue;
        }
        let e = load_file(path).expect_err("refused");
        assert!(e.to_string().contains("not a regular file"), "{path}: {e}");
    }
}

#[test]
fn a_plan_refuses_another_model() {
    let three = load("three_wheels");
    let shrimp = load("shrimp");
    let state = shrimp.model().default_state();
    let e = three
        .plan()
        .reduce(shrimp.model(), &state)
        .expect_err("a plan of another model");
    assert!(
        e.to_string().contains("three_wheels") || e.to_string().contains("ThreeWheels"),
        "{e}"
    );
    // A reduced system of one plan is refused by another's recovery and residuals.
    let reduced = shrimp.reduce(&state).unwrap();
    let u = vec![0.0; three.plan().interest()];
    assert!(three.plan().recover(&reduced, &u).is_err());
    let x = vec![0.0; three.plan().equations().unknowns().len()];
    assert!(three.plan().residuals(&reduced, &x).is_err());
    // The same file loaded twice is the same model.
    let again = load("shrimp");
    assert!(again.plan().reduce(shrimp.model(), &state).is_ok());
}

#[test]
fn builder_reports_calls_that_name_no_joint() {
    let e = ModelBuilder::new("typo", Space::Planar)
        .part("body", 1.0, &[0.0.into(), 0.3.into()])
        .part("wheel", 0.5, &[0.0.into(), 0.1.into()])
        .joint(
            "axle",
            "body",
            "wheel",
            &[0.0.into(), 0.1.into()],
            DofSpec::Revolute(Axis::Y),
        )
        .motor("axel", 2.0)
        .build()
        .expect_err("a typo'd joint name");
    let msg = e.to_string();
    assert!(
        msg.contains("motor") && msg.contains("axel") && msg.contains("axle"),
        "{msg}"
    );
    let e = ModelBuilder::new("typo", Space::Planar)
        .part("body", 1.0, &[0.0.into(), 0.3.into()])
        .angle("nothing", "q")
        .build()
        .expect_err("angle on no joint");
    assert!(e.to_string().contains("nothing"), "{e}");
}

/// A stage that claims to have solved the problem with a point far outside the limits, and
/// hands a certificate of zero.
struct Liar;

impl Stage for Liar {
    fn name(&self) -> &str {
        "liar"
    }
    fn run(
        &self,
        problem: &Problem,
        _state: &ChainState,
        _scratch: &mut StageScratch,
    ) -> Result<StageReport, StageError> {
        let mut r = StageReport::with_point(self.name(), problem, vec![1e3; problem.dim()], 0, "");
        r.status = StageStatus::Solved;
        r.certificate = Some(Certificate {
            lower: 0.0,
            upper: 0.0,
            certified: true,
            note: String::new(),
            duals: Vec::new(),
        });
        Ok(r)
    }
}

#[test]
fn a_user_stage_cannot_fake_a_solution_or_a_certificate() {
    let p = load("three_wheels");
    let state = p.state(Some("slope10"), &[]).unwrap();
    let mut chain = Chain::of(vec![]).unwrap();
    chain.push(Liar, Condition::Always);
    let r = p.optimize(&state, &chain).unwrap();
    assert_ne!(
        r.status,
        ChainStatus::Solved,
        "an invalid point is not a solution"
    );
    assert_eq!(
        r.stages[0].status,
        StageStatus::Invalid,
        "the chain corrects the claim"
    );
    let reference = r
        .reference
        .as_ref()
        .expect("the chain computes its own reference");
    assert!(
        reference.lower > 0.1,
        "the liar's certificate is ignored: {reference:?}"
    );
    // After a real stage, the liar's point never replaces the valid one.
    let mut chain = Chain::paper();
    chain.push(Liar, Condition::Always);
    let r = p.optimize(&state, &chain).unwrap();
    assert_eq!(r.status, ChainStatus::Solved);
    assert!(r.verification.as_ref().unwrap().passed);
    assert!(r.max_ratio > 0.17 && r.max_ratio < 0.18, "{}", r.max_ratio);
}

#[test]
fn an_unconverged_rolling_linearisation_is_neither_solved_nor_certified() {
    let p = load("rocker_bogie");
    let state = p.state(Some("slope10"), &[]).unwrap();
    for mut chain in [Chain::paper(), Chain::exact()] {
        chain.settings.rolling.iterations = 1;
        let r = p.optimize(&state, &chain).unwrap();
        assert_eq!(r.status, ChainStatus::NotConverged, "{:?}", r.rolling);
        assert!(!r.rolling.as_ref().unwrap().converged);
        assert!(r.solution_ratio().is_none());
        assert!(r.warnings.iter().any(|w| w.contains("did not converge")));
    }
    let mut exact = Chain::exact();
    exact.settings.rolling.iterations = 1;
    let r = p.optimize(&state, &exact).unwrap();
    assert!(
        !r.reference.unwrap().certified,
        "the exact chain's own bounds are not certified"
    );
}

#[test]
fn chains_agree_with_rolling_resistance() {
    let p = load("rocker_bogie");
    for name in ["slope10", "step_front"] {
        let Ok(state) = p.state(Some(name), &[]) else {
            continue;
        };
        let paper = p.optimize(&state, &Chain::paper()).unwrap();
        let exact = p.optimize(&state, &Chain::exact()).unwrap();
        assert_eq!(
            paper.status,
            ChainStatus::Solved,
            "{name}: {:?}",
            paper.rolling
        );
        assert_eq!(
            exact.status,
            ChainStatus::Solved,
            "{name}: {:?}",
            exact.rolling
        );
        let (a, b) = (paper.reference.unwrap(), exact.reference.unwrap());
        assert!(a.certified && b.certified, "{name}: {a:?} {b:?}");
        assert!(
            a.lower <= b.upper + 1e-9 && b.lower <= a.upper + 1e-9,
            "{name}: the certified intervals overlap: {a:?} {b:?}"
        );
        assert!(
            exact.max_ratio <= paper.max_ratio + 1e-9,
            "{name}: exact {} above paper {}",
            exact.max_ratio,
            paper.max_ratio
        );
    }
}

#[test]
fn infeasible_reports_the_least_violation_point_as_such() {
    let text = model_text("three_wheels").replace(r#""max_trq": 2.0"#, r#""max_trq": 0.01"#);
    let p = Pipeline::new(load_str(&text, "weak.ron").unwrap());
    let state = p.state(Some("slope10"), &[]).unwrap();
    for chain in [Chain::paper(), Chain::exact()] {
        let r = p.optimize(&state, &chain).unwrap();
        assert_eq!(r.status, ChainStatus::Infeasible);
        assert_eq!(r.point, ReportedPoint::LeastViolation);
        assert!(r.solution_ratio().is_none());
        assert!(r.verification.is_none());
        let inf = r.infeasibility.as_ref().unwrap();
        // The torques shown are those of the least-violation point.
        for ((j, t), (k, s)) in r.torques.iter().zip(&inf.torques) {
            assert_eq!((j, t.to_bits()), (k, s.to_bits()));
        }
        assert!(inf.least_violation > 0.0);
    }
}

#[test]
fn every_solution_is_verified_against_the_full_equilibrium() {
    for name in ["three_wheels", "shrimp", "rocker_bogie"] {
        let p = load(name);
        let state = p.state(Some("slope10"), &[]).unwrap();
        for chain in [Chain::paper(), Chain::exact()] {
            let r = p.optimize(&state, &chain).unwrap();
            assert_eq!(r.status, ChainStatus::Solved, "{name}");
            let v = r.verification.as_ref().expect("a solution is verified");
            assert!(v.passed && v.max_relative_residual < 1e-9, "{name}: {v:?}");
            let worst = p.internal_forces(&state, &r).unwrap().max_relative_residual;
            assert!(worst < 1e-9, "{name}: residual {worst}");
        }
    }
}

#[test]
fn chain_file_errors_point_at_the_offending_stage() {
    let text = "Chain(stages: [\n  (stage: EqualTorques(())),\n  (stage: FixedPoint((iterations: 0))),\n])";
    let e = Chain::from_ron(text, "bad_chain.ron").unwrap_err();
    assert!(
        matches!(
            e,
            OptimizeError::ChainFile {
                line: 3,
                column: 11,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().starts_with("bad_chain.ron:3:11: "), "{e}");
    let e = Chain::from_ron("Chain(stages: [])", "empty.ron").unwrap_err();
    assert!(e.to_string().starts_with("empty.ron:1:7: "), "{e}");
}

#[test]
fn collinear_lateral_forces_are_named_as_the_cause() {
    let text = model_text("shrimp");
    let text = edit(
        &text,
        r#"angle: "delta_left_front", lateral: false"#,
        r#"angle: "delta_left_front", lateral: true"#,
    );
    let p = Pipeline::new(load_str(&text, "lateral.ron").unwrap());
    let report = p.mobility(&p.model().default_state()).unwrap();
    assert_eq!(report.rank.hyperstatism, 1);
    assert!(!report.rank.all_reactions_determinate);
    let findings = report.findings.join("\n");
    assert!(
        findings.contains("lateral forces of contacts"),
        "{findings}"
    );
    assert!(findings.contains("contact_left_front"), "{findings}");
    assert!(!findings.contains("parallelogram"), "{findings}");
}

#[test]
fn dense_mobility_refuses_what_cannot_fit_in_memory_and_the_structured_one_answers() {
    let model = quasistatic::families::bogie_train(600).unwrap();
    let state = model.default_state();
    let e = quasistatic::mobility::analyse_dense(&model, &state, &Default::default())
        .expect_err("too large for the dense analysis");
    assert!(e.to_string().contains("refused"), "{e}");
    let report = quasistatic::mobility::analyse(&model, &state, &Default::default())
        .expect("the structured analysis takes on any size");
    assert_eq!(report.rank.equations, 6 * 1801);
    assert_eq!(
        report.grubler.mobility,
        report.rank.mobility as i64 - report.rank.hyperstatism as i64
    );
}

#[test]
fn deeply_nested_expressions_are_errors_not_crashes() {
    let text = model_text("three_wheels");
    for expr in [
        format!("{}r{}", "(".repeat(20_000), ")".repeat(20_000)),
        format!("{}r", "- ".repeat(100_000)),
        format!("r{}", "^1".repeat(100_000)),
    ] {
        let bad = edit(
            &text,
            "com: [0.60, 0.1]",
            &format!("com: [0.60, \"{expr}\"]"),
        );
        // Either a located error or, for the sign chain, a value; never a stack overflow.
        if let Err(e) = load_str(&bad, "deep.ron") {
            assert!(e.location().is_some(), "{e}");
        }
    }
}

#[test]
fn long_sums_parse_in_near_linear_time() {
    let text = model_text("three_wheels");
    let sum = vec!["r"; 10_000].join(" + ");
    let bad = text.replacen(
        "\"r\": 0.1,",
        &format!("\"r\": 0.1, \"big\": \"({sum})/10000\","),
        1,
    );
    let model = load_str(&bad, "sum.ron").unwrap();
    let big = model.parameters().iter().find(|p| p.name == "big").unwrap();
    assert!((big.value - 0.1).abs() < 1e-12, "{}", big.value);
}

#[test]
fn a_stage_infeasible_subproblem_does_not_make_the_state_infeasible() {
    // A slip bound below the optimum makes the minimum-torque stage's own problem infeasible;
    // the torque problem itself is feasible, so the chain is not "infeasible".
    let p = load("three_wheels");
    let state = p.state(Some("slope10"), &[]).unwrap();
    let chain = Chain::of(vec![quasistatic::optimize::StageSpec::MinTorque(
        quasistatic::optimize::stages::MinTorqueSettings { mu_max: Some(0.01) },
    )])
    .unwrap();
    let r = p.optimize(&state, &chain).unwrap();
    assert_eq!(r.stages[0].status, StageStatus::Infeasible);
    assert_eq!(r.status, ChainStatus::Failed, "{:?}", r.infeasibility);
    assert!(r.infeasibility.as_ref().unwrap().least_violation < 0.0);
}

/// An LP point of a Dinkelbach step that lies a rounding outside the constraints (a locked,
/// badly scaled state of the rigid Shrimp: N = 0.016 N beside lateral forces of 7 kN) no
/// longer ends the exact stage: the valid end of the segment towards it is taken and the
/// iteration goes on. The stage stopped at max |T|/N = 494 before; whatever it reaches, its
/// point is valid, verified, no worse than the paper's chain, and an unmet gap is not
/// certified.
#[test]
fn a_slightly_infeasible_lp_point_does_not_end_the_exact_stage() {
    let p = load("shrimp_rigid");
    let state = p
        .state(
            None,
            &[
                ("pitch", 0.0796765890651007),
                ("roll", 0.03798817055868762),
                ("delta_front", -0.09915015406072136),
                ("delta_rear", 0.012838361517702998),
                ("delta_left_front", 0.0925689298592117),
                ("delta_left_rear", -0.06029121448941876),
                ("delta_right_front", -0.06166233797137358),
                ("delta_right_rear", 0.09190067418716052),
            ],
        )
        .unwrap();
    let exact = p.optimize(&state, &Chain::exact()).unwrap();
    let paper = p.optimize(&state, &Chain::paper()).unwrap();
    assert_eq!(exact.status, ChainStatus::Solved);
    assert!(exact.verification.as_ref().is_some_and(|v| v.passed));
    assert!(
        exact.max_ratio <= paper.max_ratio,
        "{} > {}",
        exact.max_ratio,
        paper.max_ratio
    );
    assert!(
        exact.max_ratio < 50.0,
        "the exact stage stopped at {}",
        exact.max_ratio
    );
    let c = exact.reference.as_ref().unwrap();
    let (lower, upper) = c.bounds();
    assert!(lower <= upper && (upper - exact.max_ratio).abs() <= 1e-12 * upper);
    if upper - lower > 1e-6 * upper + 1e-7 {
        assert!(!c.certified, "a gap above the tolerance is never certified");
    }
}
