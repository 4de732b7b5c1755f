//! Guards the error paths: every malformed or inconsistent model, state, chain or torque
//! problem gives a clear error (kind, the offending name, the file location and a hint), never
//! a panic.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use miette::Diagnostic;
use quasistatic::Pipeline;
use quasistatic::model::{Location, Model, ModelError, load_str};
use quasistatic::optimize::{Chain, ChainStatus, OptimizeError};
use quasistatic::statics::ReductionPlan;

/// A valid planar model: a body and one driven wheel (the syntax of three_wheels.ron). The
/// body's centre of mass is above the axle, so it balances at the default state.
const BASE: &str = r#"// One wheel on a body.
Model(
    name: "OneWheel",
    space: Planar,
    gravity: [0, "-g"],
    parameters: {
        "g": 9.81,
        "r": 0.1,
        "m_body": 10.0,
    },
    state: {
        "pitch": (default: 0.0, unit: "rad"),
        "delta": (default: 0.0, unit: "rad"),
    },
    states: {
        "slope": { "pitch": 0.1, "delta": 0.1 },
    },
    attitude: [ (axis: [0, -1, 0], angle: "pitch") ],
    parts: [
        (name: "body", mass: "m_body", com: [0.0, 0.20]),
        (name: "wheel", mass: 0.5, com: [0.0, 0.1]),
    ],
    joints: [
        (name: "axle", parts: ("body", "wheel"), origin: [0.0, 0.1],
         dofs: Revolute(Y), motor: (limit: 2.0)),
    ],
    contacts: [
        (name: "contact", wheel: "wheel", radius: "r", angle: "delta"),
    ],
)
"#;

/// `BASE` with `from` replaced by `to` (which must occur exactly once).
fn defect(from: &str, to: &str) -> String {
    assert_eq!(
        BASE.matches(from).count(),
        1,
        "`{from}` occurs once in BASE"
    );
    BASE.replacen(from, to, 1)
}

/// Line, column (1-based, characters) and byte offset of the `nth` (0-based) occurrence of
/// `needle` in `text`, plus `shift` bytes.
fn position(text: &str, needle: &str, nth: usize, shift: usize) -> (usize, usize, usize) {
    let offset = text
        .match_indices(needle)
        .nth(nth)
        .unwrap_or_else(|| panic!("`{needle}` #{nth} not in the text"))
        .0
        + shift;
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[start..].chars().count() + 1, offset)
}

fn load_err(text: &str) -> ModelError {
    match load_str(text, "bad.ron") {
        Ok(model) => panic!("model `{}` loaded despite its defect", model.name()),
        Err(e) => e,
    }
}

fn help(e: &dyn Diagnostic) -> String {
    e.help().map(|h| h.to_string()).unwrap_or_default()
}

fn location(e: &ModelError) -> &Location {
    e.location()
        .unwrap_or_else(|| panic!("no location in `{e}`"))
}

/// Checks the location against the `nth` occurrence of `needle` (+ `shift` bytes), that the
/// message starts with it, and that miette renders the error with the file, message and help.
fn assert_at(e: &ModelError, text: &str, needle: &str, nth: usize, shift: usize) {
    let (line, column, offset) = position(text, needle, nth, shift);
    let loc = location(e);
    assert_eq!(loc.file, "bad.ron", "{e}");
    assert_eq!(
        (loc.line, loc.column, loc.offset),
        (line, column, offset),
        "location of `{e}` should be at `{needle}`"
    );
    assert!(
        e.to_string()
            .starts_with(&format!("bad.ron:{line}:{column}: ")),
        "the message starts with the location: {e}"
    );
    let mut rendered = String::new();
    miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
        .render_report(&mut rendered, e)
        .unwrap();
    assert!(rendered.contains("bad.ron"), "rendered: {rendered}");
    let h = help(e);
    assert!(
        !h.is_empty() && rendered.contains(h.split_whitespace().next().unwrap()),
        "rendered: {rendered}"
    );
}

fn assert_invalid(e: &ModelError) {
    assert!(
        matches!(e, ModelError::Invalid { .. }),
        "expected Invalid, got {e:?}"
    );
}

fn assert_syntax(e: &ModelError) {
    assert!(
        matches!(e, ModelError::Syntax { .. }),
        "expected Syntax, got {e:?}"
    );
}

fn assert_state(e: &ModelError) {
    assert!(
        matches!(e, ModelError::State { .. }),
        "expected State, got {e:?}"
    );
}

#[test]
fn the_base_model_is_valid() {
    let model = load_str(BASE, "bad.ron").unwrap();
    assert_eq!((model.parts().len(), model.joints().len()), (2, 2));
    let p = Pipeline::new(model);
    let reduced = p.reduce(&p.state(None, &[]).unwrap()).unwrap();
    let space = reduced
        .solution_space(&p.plan().equations().unknowns()[..p.plan().interest()])
        .unwrap();
    // N, T and the motor torque are determined: a 0-dimensional, consistent torque space.
    assert_eq!((reduced.rows(), reduced.cols()), (4, 3));
    assert_eq!(space.dimension, 0);
    assert!(space.consistent, "residual {}", space.residual);
    let r = p
        .optimize(&p.state(None, &[]).unwrap(), &Chain::exact())
        .unwrap();
    assert_eq!(r.status, ChainStatus::Solved, "{:?}", r.stages);
    assert!(
        r.max_ratio.abs() <= 1e-9,
        "balanced on flat ground: ratio {} (tolerance 1e-9)",
        r.max_ratio
    );
}

#[test]
fn paper_chain_handles_a_zero_dimensional_torque_space() {
    let p = Pipeline::new(load_str(BASE, "bad.ron").unwrap());
    let state = p.state(None, &[]).unwrap();
    let r = p.optimize(&state, &Chain::paper()).unwrap();
    assert_eq!(r.status, ChainStatus::Solved, "{:?}", r.stages);
    assert!(
        r.max_ratio.abs() <= 1e-9,
        "ratio {} (tolerance 1e-9)",
        r.max_ratio
    );
}

#[test]
fn inconsistent_equilibrium_is_not_reported_solved() {
    // Pitched with the contact right below the wheel centre, the single wheel cannot hold the
    // body: the traction must vanish (horizontal balance) but must also balance the motor
    // torque that holds the body's weight about the axle.
    let p = Pipeline::new(load_str(BASE, "bad.ron").unwrap());
    let state = p.state(None, &[("pitch", 0.1)]).unwrap();
    let reduced = p.reduce(&state).unwrap();
    let space = reduced
        .solution_space(&p.plan().equations().unknowns()[..p.plan().interest()])
        .unwrap();
    assert!(
        !space.consistent,
        "precondition: no equilibrium (residual {})",
        space.residual
    );
    match p.optimize(&state, &Chain::exact()) {
        Err(e) => assert!(
            e.to_string().contains("no torques balance the robot"),
            "{e}"
        ),
        Ok(r) => {
            let res = reduced.residual(&r.unknowns);
            assert_ne!(
                r.status,
                ChainStatus::Solved,
                "reported Solved with |M U - R| = {res:e}: {:?}",
                r.stages
            );
        }
    }
}

#[test]
fn unknown_part_in_a_joint_suggests_the_closest_name() {
    let text = defect(
        r#"parts: ("body", "wheel")"#,
        r#"parts: ("body", "wheeel")"#,
    );
    let e = load_err(&text);
    assert_invalid(&e);
    assert!(e.to_string().contains("unknown part `wheeel`"), "{e}");
    assert!(
        help(&e).contains("did you mean `wheel`?"),
        "help: {}",
        help(&e)
    );
    assert_at(&e, &text, "\"wheeel\"", 0, 1);
}

/// `bogy` is one edit from `body` and two from `bogie`; the joint that misspells it leaves
/// `bogie` connected by no joint, so `bogie` is suggested first, `body` beside it.
#[test]
fn unknown_part_suggests_the_part_no_joint_connects_before_a_nearer_name() {
    let text = defect(
        r#"(name: "wheel", mass: 0.5, com: [0.0, 0.1]),"#,
        r#"(name: "wheel", mass: 0.5, com: [0.0, 0.1]),
        (name: "bogie", mass: 1.0, com: [0.0, 0.2]),"#,
    )
    .replacen(
        r#"    ],
    contacts"#,
        r#"        (name: "pivot", parts: ("body", "bogy"), origin: [0.0, 0.2], dofs: Revolute(Y)),
    ],
    contacts"#,
        1,
    );
    let e = load_err(&text);
    assert!(e.to_string().contains("unknown part `bogy`"), "{e}");
    assert_eq!(
        help(&e),
        "did you mean `bogie`? no joint connects it yet (`body` is also close)"
    );
    assert_at(&e, &text, "\"bogy\"", 0, 1);
}

#[test]
fn duplicate_part_name_points_at_the_second() {
    let line = r#"        (name: "wheel", mass: 0.5, com: [0.0, 0.1]),"#;
    let text = defect(line, &format!("{line}\n{line}"));
    let e = load_err(&text);
    assert_invalid(&e);
    assert!(e.to_string().contains("duplicate part name `wheel`"), "{e}");
    assert!(help(&e).contains("own name"), "help: {}", help(&e));
    assert_at(&e, &text, "(name: \"wheel\"", 1, "(name: \"".len());
}

#[test]
fn duplicate_joint_name_points_at_the_second() {
    let joint = r#"        (name: "axle", parts: ("body", "wheel"), origin: [0.0, 0.1], dofs: Revolute(Y)),"#;
    let text = defect(
        "    ],\n    contacts:",
        &format!("{joint}\n    ],\n    contacts:"),
    );
    let e = load_err(&text);
    assert_invalid(&e);
    assert!(
        e.to_string()
            .contains("duplicate joint or contact name `axle`"),
        "{e}"
    );
    assert!(help(&e).contains("own name"), "help: {}", help(&e));
    assert_at(&e, &text, "\"axle\"", 1, 1);
    // Joints and contacts share one namespace.
    let text = defect(r#"(name: "contact""#, r#"(name: "axle""#);
    let e = load_err(&text);
    assert_invalid(&e);
    assert!(e.to_string().contains("`axle`"), "{e}");
    assert!(help(&e).contains("namespace"), "help: {}", help(&e));
    assert_at(&e, &text, "\"axle\"", 1, 1);
}

#[test]
fn joint_from_a_part_to_itself() {
    let text = defect(
        r#"parts: ("body", "wheel")"#,
        r#"parts: ("wheel", "wheel")"#,
    );
    let e = load_err(&text);
    assert_invalid(&e);
    let msg = e.to_string();
    assert!(
        msg.contains("joint `axle`") && msg.contains("itself") && msg.contains("`wheel`"),
        "{msg}"
    );
    assert!(
        help(&e).contains("two different parts"),
        "help: {}",
        help(&e)
    );
    assert_at(&e, &text, "parts: (\"wheel\"", 0, 0);
}

#[test]
fn unknown_dof_name_is_a_syntax_error_with_its_line() {
    let text = defect("dofs: Revolute(Y)", "dofs: Dofs([Rq])");
    let e = load_err(&text);
    assert_syntax(&e);
    assert!(e.to_string().contains("`Rq`"), "{e}");
    assert!(help(&e).contains("Tx Ty Tz Rx Ry Rz"), "help: {}", help(&e));
    assert_at(&e, &text, "Rq", 0, 0);
}

#[test]
fn misspelt_optional_field_is_an_error() {
    let text = defect("motor: (limit: 2.0)", "motr: (limit: 2.0)");
    let e = load_err(&text);
    assert_syntax(&e);
    let msg = e.to_string();
    assert!(
        msg.contains("`motr`") && msg.contains("`motor`"),
        "names the typo and the field: {msg}"
    );
    assert!(help(&e).contains("spelling"), "help: {}", help(&e));
    assert_at(&e, &text, "motr", 0, 0);
}

#[test]
fn motor_on_a_constrained_axis() {
    let text = defect("motor: (limit: 2.0)", "motor: (axis: Tx, limit: 1.0)");
    let e = load_err(&text);
    assert_invalid(&e);
    let msg = e.to_string();
    assert!(
        msg.contains("joint `axle`") && msg.contains("Tx") && msg.contains("constrains"),
        "{msg}"
    );
    assert!(
        help(&e).contains("Ry"),
        "the help names the free axis: {}",
        help(&e)
    );
    assert_at(&e, &text, "motor:", 0, 0);
}

#[test]
fn part_connected_to_nothing() {
    let line = r#"        (name: "wheel", mass: 0.5, com: [0.0, 0.1]),"#;
    let text = defect(
        line,
        &format!("{line}\n        (name: \"lost\", mass: 1.0, com: [0.0, 0.3]),"),
    );
    let e = load_err(&text);
    assert_invalid(&e);
    assert!(
        e.to_string()
            .contains("part `lost` is connected to nothing"),
        "{e}"
    );
    assert!(help(&e).contains("add a joint"), "help: {}", help(&e));
    assert_at(&e, &text, "\"lost\"", 0, 1);
}

#[test]
fn negative_mass() {
    let text = defect("mass: 0.5", "mass: -0.5");
    let e = load_err(&text);
    assert_invalid(&e);
    let msg = e.to_string();
    assert!(
        msg.contains("part `wheel`") && msg.contains("-0.5"),
        "{msg}"
    );
    assert!(help(&e).contains("zero or more"), "help: {}", help(&e));
    assert_at(&e, &text, "mass: -0.5", 0, 0);
}

#[test]
fn non_finite_mass() {
    let text = defect("mass: 0.5", r#"mass: "1/0""#);
    let e = load_err(&text);
    assert_invalid(&e);
    let msg = e.to_string();
    assert!(msg.contains("part `wheel`") && msg.contains("inf"), "{msg}");
    assert!(help(&e).contains("finite"), "help: {}", help(&e));
    assert_at(&e, &text, r#"mass: "1/0""#, 0, 0);
}

#[test]
fn expression_syntax_error_points_into_the_string() {
    let text = defect("com: [0.0, 0.20]", r#"com: ["0.25 +", 0.20]"#);
    let e = load_err(&text);
    assert_invalid(&e);
    let msg = e.to_string();
    assert!(
        msg.contains("part `body`") && msg.contains("`0.25 +`"),
        "{msg}"
    );
    assert!(help(&e).contains("incomplete"), "help: {}", help(&e));
    // Inside the string `0.25 +`, at its end where an operand is missing.
    let (line, start_col, start) = position(&text, "\"0.25 +\"", 0, 1);
    let loc = location(&e);
    assert_eq!(loc.line, line, "{e}");
    assert!(
        loc.offset >= start && loc.offset <= start + "0.25 +".len(),
        "{e}: offset {} outside the string at {start}",
        loc.offset
    );
    assert!(
        loc.column >= start_col && loc.column <= start_col + 6,
        "{e}"
    );
}

#[test]
fn unknown_symbol_in_an_expression_suggests_the_closest_name() {
    let text = defect(r#"mass: "m_body""#, r#"mass: "m_bdy""#);
    let e = load_err(&text);
    assert_invalid(&e);
    let msg = e.to_string();
    assert!(
        msg.contains("part `body`") && msg.contains("unknown name `m_bdy`"),
        "{msg}"
    );
    assert!(
        help(&e).contains("did you mean `m_body`?"),
        "help: {}",
        help(&e)
    );
    assert_at(&e, &text, "m_bdy", 0, 0);
}

#[test]
fn named_state_setting_an_unknown_variable() {
    let text = defect(r#""delta": 0.1 }"#, r#""delt": 0.1 }"#);
    let e = load_err(&text);
    assert_invalid(&e);
    let msg = e.to_string();
    assert!(
        msg.contains("state `slope`") && msg.contains("`delt`"),
        "{msg}"
    );
    assert!(
        help(&e).contains("did you mean `delta`?"),
        "help: {}",
        help(&e)
    );
    assert_at(&e, &text, "\"delt\"", 0, 1);
}

#[test]
fn assignments_check_the_variable_and_the_value() {
    let model = load_str(BASE, "bad.ron").unwrap();
    let mut state = model.default_state();
    let cases: [(&str, &str, &str); 5] = [
        ("pich=0.1", "`pich`", "did you mean `pitch`?"),
        ("pitch=abc", "`abc`", "decimal number"),
        ("pitch=NaN", "`pitch`", "finite"),
        ("pitch", "`pitch`", "VAR=VALUE"),
        ("g=3", "`g`", "parameter"),
    ];
    for (assignment, names, hint) in cases {
        let e = model.assign(&mut state, assignment).unwrap_err();
        assert_state(&e);
        assert!(e.to_string().contains(names), "{assignment}: {e}");
        assert!(help(&e).contains(hint), "{assignment}: help {}", help(&e));
        assert!(
            e.location().is_none(),
            "{assignment}: a state error has no file location"
        );
    }
    assert_eq!(
        state,
        model.default_state(),
        "failed assignments leave the state alone"
    );
    let e = model.set(&mut state, "delta", f64::INFINITY).unwrap_err();
    assert_state(&e);
    assert!(e.to_string().contains("`delta`"), "{e}");
    let e = model.state(Some("slop")).unwrap_err();
    assert_state(&e);
    assert!(
        help(&e).contains("did you mean `slope`?"),
        "help: {}",
        help(&e)
    );
}

#[test]
fn nan_state_is_an_error_in_every_stage() {
    let p = Pipeline::new(load_str(BASE, "bad.ron").unwrap());
    let mut state = p.model().default_state();
    state.values[1] = f64::NAN;
    let e = p.plan().reduce(p.model(), &state).unwrap_err();
    assert!(e.to_string().contains("`delta`"), "reduce: {e}");
    let e = p.mobility(&state).unwrap_err();
    assert!(e.to_string().contains("`delta`"), "mobility: {e}");
    let e = p.optimize(&state, &Chain::paper()).unwrap_err();
    assert!(
        matches!(e, quasistatic::Error::Optimize(OptimizeError::Statics(_))),
        "optimize: {e:?}"
    );
    assert!(e.to_string().contains("`delta`"), "optimize: {e}");
    // A state of the wrong length is an error too.
    let short = quasistatic::model::State::from_values(vec![0.0]);
    let e = p.plan().reduce(p.model(), &short).unwrap_err();
    assert!(e.to_string().contains("state"), "reduce: {e}");
}

fn shrimp() -> Model {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/shrimp.ron");
    quasistatic::model::load_file(path).unwrap()
}

#[test]
fn degenerate_state_names_a_contact() {
    let model = shrimp();
    let plan = ReductionPlan::new(&model);
    let mut state = model.default_state();
    model.assign(&mut state, "roll=1.5707963267948966").unwrap();
    let e = plan
        .reduce(&model, &state)
        .map(|r| (r.rows(), r.cols()))
        .expect_err("a vertical wheel axis has no contact frame");
    let msg = e.to_string();
    assert!(msg.contains("contact `"), "names a contact: {msg}");
}

#[test]
fn degenerate_state_never_panics() {
    // Whatever the outcome at and around the degenerate roll, no stage panics.
    let p = Pipeline::new(shrimp());
    for roll in [
        std::f64::consts::FRAC_PI_2,
        -std::f64::consts::FRAC_PI_2,
        std::f64::consts::FRAC_PI_2 - 1e-7,
        std::f64::consts::PI,
    ] {
        let state = p.state(None, &[("roll", roll)]).unwrap();
        let _ = p.reduce(&state);
        let _ = p.mobility(&state);
        let _ = p.optimize(&state, &Chain::paper());
    }
}

#[test]
fn chain_file_with_an_unknown_stage() {
    let e = Chain::from_ron("Chain(stages: [(stage: Bogus(()))])", "bad_chain.ron").unwrap_err();
    let OptimizeError::ChainFile {
        file,
        line,
        column,
        message,
        ..
    } = &e
    else {
        panic!("expected ChainFile, got {e:?}");
    };
    assert_eq!(file, "bad_chain.ron");
    assert_eq!((*line, *column), (1, 24), "at `Bogus`: {e}");
    assert!(message.contains("`Bogus`"), "{message}");
    assert!(
        message.contains("EqualTorques") && message.contains("Exact"),
        "lists the stages: {message}"
    );
    assert!(e.to_string().starts_with("bad_chain.ron:1:24: "), "{e}");
    // Rendered as model errors are: the file's excerpt with the offending token marked.
    use miette::Diagnostic;
    assert!(e.source_code().is_some(), "an excerpt");
    let marked = e.labels().and_then(|mut l| l.next()).expect("a label");
    let rendered = format!("{:?}", miette::Report::new(e));
    assert!(
        rendered.contains("[(stage: Bogus"),
        "the excerpt: {rendered}"
    );
    assert_eq!(marked.len(), 1);
}

#[test]
fn chain_file_with_a_bad_setting() {
    let e = Chain::from_ron(
        "Chain(stages: [(stage: Exact(()))], settings: (n_min: -1.0))",
        "bad_chain.ron",
    )
    .unwrap_err();
    // The error names the file and points at the settings.
    assert!(
        matches!(
            e,
            OptimizeError::ChainFile {
                line: 1,
                column: 37,
                ..
            }
        ),
        "{e:?}"
    );
    let msg = e.to_string();
    assert!(
        msg.starts_with("bad_chain.ron:1:37: ")
            && msg.contains("n_min")
            && msg.contains("-1")
            && msg.contains("positive"),
        "{msg}"
    );
    // An empty chain and a misspelt setting are errors too.
    let e = Chain::from_ron("Chain(stages: [])", "bad_chain.ron").unwrap_err();
    assert!(
        matches!(e, OptimizeError::ChainFile { .. }) && e.to_string().contains("no stages"),
        "{e}"
    );
    let e = Chain::from_ron(
        "Chain(stages: [(stage: Exact(()))], settings: (nmin: 1.0))",
        "bad_chain.ron",
    )
    .unwrap_err();
    assert!(
        matches!(e, OptimizeError::ChainFile { .. }) && e.to_string().contains("nmin"),
        "{e}"
    );
}

#[test]
fn model_without_motors() {
    let text = defect(", motor: (limit: 2.0)", "");
    let p = Pipeline::new(load_str(&text, "bad.ron").unwrap());
    let state = p.state(None, &[]).unwrap();
    for chain in [Chain::paper(), Chain::exact()] {
        let e = quasistatic::optimize::optimize(p.model(), p.plan(), &state, &chain).unwrap_err();
        assert!(
            matches!(&e, OptimizeError::NoMotors(name) if name == "OneWheel"),
            "{e:?}"
        );
        assert!(e.to_string().contains("no motors"), "{e}");
    }
}

#[test]
fn infeasible_torque_limits_are_a_result() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/three_wheels.ron");
    let text = std::fs::read_to_string(path).unwrap();
    assert_eq!(text.matches(r#""max_trq": 2.0"#).count(), 1);
    let text = text.replace(r#""max_trq": 2.0"#, r#""max_trq": 0.01"#);
    let p = Pipeline::new(load_str(&text, "weak.ron").unwrap());
    let state = p.state(Some("slope10"), &[]).unwrap();
    for (label, chain) in [("paper", Chain::paper()), ("exact", Chain::exact())] {
        let r = p.optimize(&state, &chain).unwrap();
        assert_eq!(r.status, ChainStatus::Infeasible, "{label}: {:?}", r.stages);
        let inf = r
            .infeasibility
            .as_ref()
            .expect("an infeasible report says why");
        assert!(!inf.binding.is_empty(), "{label}: binding constraints");
        assert!(
            inf.binding.iter().any(|b| b.starts_with("m_axle_")),
            "{label}: the torque limits bind: {:?}",
            inf.binding
        );
        assert!(
            inf.least_violation > 0.0 && inf.least_violation.is_finite(),
            "{label}: least violation {}",
            inf.least_violation
        );
        assert_eq!(
            inf.torques.len(),
            3,
            "{label}: torques at the least violation"
        );
        assert!(
            r.reference.is_none(),
            "{label}: no certificate without a solution"
        );
    }
}

#[test]
fn chain_file_with_a_bad_stage_setting_is_rejected_at_load() {
    let text = "Chain(stages: [(stage: EqualTorques(())), (stage: FixedPoint((iterations: 0)))])";
    let err = Chain::from_ron(text, "bad_chain.ron").unwrap_err();
    let message = err.to_string();
    assert!(
        message.contains("FixedPoint") && message.contains("iterations"),
        "{message}"
    );
    let text = "Chain(stages: [(stage: SlipMargin((mu: -0.5)))])";
    let message = Chain::from_ron(text, "bad_chain.ron")
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("SlipMargin") && message.contains("mu"),
        "{message}"
    );
}

/// A chain file is read with the same bounds as a model or terrain file: a FIFO (which
/// blocked forever), a device (`/dev/zero` grew to 13 GB) or a directory is refused before it
/// is read, with the file named.
#[test]
fn a_chain_file_that_is_not_a_regular_file_is_refused_before_it_is_read() {
    let dir = std::env::temp_dir().join(format!("qs_chain_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut targets = vec![dir.clone()];
    if cfg!(unix) {
        targets.push("/dev/zero".into());
        let fifo = dir.join("chain.ron");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            targets.push(fifo);
        }
    }
    for target in &targets {
        let started = std::time::Instant::now();
        let e = Chain::load_file(target).err().unwrap();
        assert!(matches!(e, OptimizeError::ChainRead { .. }), "{e}");
        let message = e.to_string();
        assert!(message.contains("not a regular file"), "{message}");
        assert!(message.contains(&target.display().to_string()), "{message}");
        assert!(started.elapsed().as_secs() < 5, "{message}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// An error on a line of millions of values quotes a bounded excerpt around its span, with
/// the true line and column in the message (the excerpt was the whole 20 MB line, and
/// printing it took minutes).
#[test]
fn an_error_on_a_huge_line_quotes_a_bounded_excerpt() {
    let text = std::fs::read_to_string("models/three_wheels.ron").unwrap();
    let values = vec!["1"; 1_000_000].join(",");
    let bad = text.replace(
        "gravity: [0, \"-g\"]",
        &format!("gravity: [0, \"-g\", {values}, oops]"),
    );
    assert_ne!(bad, text, "the edit applies");
    let Err(ModelError::Syntax {
        location,
        src,
        span,
        ..
    }) = load_str(&bad, "huge.ron")
    else {
        panic!("a syntax error");
    };
    let excerpt = src.inner();
    assert!(excerpt.len() < 20_000, "{} bytes quoted", excerpt.len());
    assert!(location.column > 2_000_000, "{location:?}");
    let at = span.offset();
    let near = &excerpt[at.saturating_sub(10)..(at + 10).min(excerpt.len())];
    assert!(near.contains("oops"), "the span is at the error: {near}");
    assert_eq!(
        excerpt.lines().count(),
        bad.lines().count(),
        "line numbers kept"
    );
}

/// A `range` bounds a joint's one `angle`: on a joint without one, or with its ends the wrong
/// way round, it is an error at the range.
#[test]
fn a_joint_range_without_an_angle_or_reversed_is_an_error_at_the_range() {
    let text = defect(
        r#"dofs: Revolute(Y), motor: (limit: 2.0)),"#,
        r#"dofs: Revolute(Y), motor: (limit: 2.0), range: (0, 1)),"#,
    );
    let e = load_err(&text);
    assert!(
        e.to_string()
            .contains("joint `axle` has a `range` but not one `angle`"),
        "{e}"
    );
    assert_at(&e, &text, "range", 0, 0);
    let text = defect(
        r#"dofs: Revolute(Y), motor: (limit: 2.0)),"#,
        r#"dofs: Revolute(Y), motor: (limit: 2.0), angle: "delta", range: (0.5, -0.5)),"#,
    );
    let e = load_err(&text);
    assert!(
        e.to_string()
            .contains("its lower end is not below its upper end"),
        "{e}"
    );
}
