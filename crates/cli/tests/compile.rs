//! `quasistatic compile` and `serve ROVER.qsc`: a compiled rover answers as the library
//! does (the same certified optimum, with rolling resistance too) and refuses what does not
//! apply to it.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic::Pipeline;
use quasistatic::optimize::{Chain, ChainStatus};
use serde_json::Value;
use std::path::PathBuf;
use std::process::Output;

mod common;
use common::model;

fn run(args: &[&str], input: &str) -> Output {
    common::run_with_input(args, input)
}

/// `serve ROVER.qsc` on `input`: its answers, one per line, and its standard error.
fn serve(qsc: &str, input: &str) -> (Vec<Value>, String) {
    common::serve_lines(&[qsc], input)
}

/// The Shrimp compiled into `dir`: the compiled rover's path and `compile`'s output.
fn compile_shrimp(dir: &std::path::Path) -> (String, Output) {
    let qsc = dir.join("shrimp.qsc").to_str().unwrap().to_string();
    let out = run(&["compile", &model("shrimp"), "-o", &qsc], "");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (qsc, out)
}

/// A fresh directory for this test's files.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("qs-compile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn a_compiled_rover_serves_the_certified_optimum_of_the_library() {
    let dir = scratch("serve");
    let (qsc, out) = compile_shrimp(&dir);
    let qsc = qsc.as_str();
    assert!(String::from_utf8_lossy(&out.stdout).contains("bytes of memory"));
    // Not written over without --force.
    let again = run(&["compile", &model("shrimp"), "-o", qsc], "");
    assert!(!again.status.success());
    let p = Pipeline::load(model("shrimp")).unwrap();
    let slope = p.state(Some("slope10"), &[]).unwrap();
    let values: Vec<String> = slope.values.iter().map(|v| format!("{v:e}")).collect();
    let input = format!(
        "{{\"id\": 1, \"values\": [{}]}}\n{{\"id\": 2, \"state\": {{\"pitch\": 0.05, \"bogie_left\": 0.1}}}}\nnot json\n{{\"from\": \"slope10\"}}\n{{\"state\": {{\"pich\": 1}}}}\n{{\"values\": [1, 2]}}\n",
        values.join(", ")
    );
    let (answers, stderr) = serve(qsc, &input);
    assert_eq!(answers.len(), 6);
    let desktop = p.optimize(&slope, &Chain::exact()).unwrap();
    assert_eq!(desktop.status, ChainStatus::Solved);
    let reference = desktop.reference.unwrap();
    let a = &answers[0];
    assert_eq!(a["id"], 1);
    assert_eq!(a["status"], "optimal");
    assert_eq!(a["certified"], true);
    let (lower, upper) = (a["lower"].as_f64().unwrap(), a["upper"].as_f64().unwrap());
    assert!(
        upper <= reference.upper + 1e-12 && lower <= reference.upper,
        "[{lower}, {upper}] against {reference:?}"
    );
    assert!(reference.lower <= upper);
    for (name, t) in &desktop.torques {
        let onboard = a["torques"][name].as_f64().unwrap();
        assert!(
            (onboard - t).abs() <= 1e-6 * (1.0 + t.abs()),
            "{name}: {onboard} against {t}"
        );
    }
    // A bogie angle given alone: its loop is closed from it before the step.
    assert_eq!(answers[1]["status"], "optimal", "{}", answers[1]);
    for (k, what) in [
        (2, "not JSON"),
        (3, "unknown field `from`"),
        (4, "no state variable `pich`"),
        (5, "`values` is an array of the 19"),
    ] {
        assert_eq!(answers[k]["line"], k + 1, "{}", answers[k]);
        assert!(
            answers[k]["error"].as_str().unwrap().contains(what),
            "{}",
            answers[k]
        );
    }
    assert!(
        stderr.contains("served 2 states (2 solved, 4 lines refused)"),
        "{stderr}"
    );
    // What does not apply to a compiled rover.
    let refused = run(&["serve", qsc, "--chain", "paper"], "");
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("do not apply to a compiled rover"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_compiled_rover_with_rolling_resistance_serves_the_library_optimum() {
    // The rocker-bogie's contacts carry Hertz-Foeppl data: the compiled rover linearises the
    // rolling torque at its answer's own normal forces, as the library does.
    let dir = scratch("rolling");
    let qsc = dir.join("rb.qsc");
    let qsc = qsc.to_str().unwrap();
    let out = run(&["compile", &model("rocker_bogie"), "-o", qsc], "");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let p = Pipeline::load(model("rocker_bogie")).unwrap();
    let slope = p.state(Some("slope10"), &[]).unwrap();
    let values: Vec<String> = slope.values.iter().map(|v| format!("{v:e}")).collect();
    let line = format!("{{\"id\": 1, \"values\": [{}]}}\n", values.join(", "));
    let (answers, stderr) = serve(qsc, &line);
    let a = &answers[0];
    assert_eq!(a["status"], "optimal", "{a} {stderr}");
    assert!(a["linearisations"].as_u64().unwrap() >= 2, "{a}");
    let mut chain = Chain::exact();
    chain.settings.rolling.tolerance = 1e-11;
    let desktop = p.optimize(&slope, &chain).unwrap();
    assert_eq!(desktop.status, ChainStatus::Solved);
    let reference = desktop.reference.unwrap();
    let (lower, upper) = (a["lower"].as_f64().unwrap(), a["upper"].as_f64().unwrap());
    assert!(
        upper <= reference.upper + 1e-9 && lower <= reference.upper && reference.lower <= upper,
        "[{lower}, {upper}] against {reference:?}"
    );
    for (name, t) in &desktop.torques {
        let onboard = a["torques"][name].as_f64().unwrap();
        assert!(
            (onboard - t).abs() <= 1e-6 * (1.0 + t.abs()),
            "{name}: {onboard} against {t}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_compiled_rover_served_what_it_senses_estimates_its_contact_angles() {
    let dir = scratch("sensed");
    let (qsc, _) = compile_shrimp(&dir);
    let qsc = qsc.as_str();
    let wheels = [
        "axle_front",
        "axle_rear",
        "axle_left_front",
        "axle_left_rear",
        "axle_right_front",
        "axle_right_rear",
    ];
    let line = |id: usize, turn: f64| {
        let encoders: Vec<String> = wheels.iter().map(|w| format!("\"{w}\": {turn}")).collect();
        format!(
            "{{\"id\": {id}, \"attitude\": {{\"pitch\": 0.0, \"roll\": 0.0}}, \"joints\": {{\"fork\": 0.0, {}}}}}\n",
            encoders.join(", ")
        )
    };
    // Standing, then every wheel turned 0.05 rad on flat ground, then standing again; then
    // what a sensed line may not say.
    let input = [
        line(1, 0.0),
        line(2, 0.05),
        line(3, 0.05),
        "{\"joints\": {\"fork\": 0.0}}\n".to_string(),
        "{\"joints\": {\"delta_front\": 0.1}}\n".to_string(),
        "{\"joints\": {}, \"state\": {\"pitch\": 0.1}}\n".to_string(),
        // A state line, then a sensed line: the estimate starts afresh.
        "{\"state\": {\"pitch\": 0.0}}\n".to_string(),
        line(7, 0.05),
        // The heading (`yaw`, not a state variable of the Shrimp) is taken: standing, turned.
        line(8, 0.05).replace("\"roll\": 0.0", "\"roll\": 0.0, \"yaw\": 0.3"),
    ]
    .concat();
    let (answers, _) = serve(qsc, &input);
    assert_eq!(answers.len(), 9);
    assert_eq!(answers[7]["estimate"], "undetermined", "{}", answers[7]);
    assert_eq!(answers[8]["estimate"], "standing", "{}", answers[8]);
    for (k, estimate) in [(0, "undetermined"), (1, "estimated"), (2, "standing")] {
        let a = &answers[k];
        assert_eq!(a["estimate"], estimate, "{a}");
        assert_eq!(a["status"], "optimal", "{a}");
        let angles = a["angles"].as_object().unwrap();
        assert_eq!(angles.len(), 6, "{a}");
        // Flat ground: every contact straight below its wheel.
        for (c, v) in angles {
            assert!(v.as_f64().unwrap().abs() < 1e-9, "{c}: {a}");
        }
    }
    assert!(
        answers[1]["wheels"]
            .as_object()
            .unwrap()
            .values()
            .all(|w| w == "estimated")
    );
    for (k, what) in [
        (3, "needs every wheel's encoder angle: missing axle_front"),
        (4, "`delta_front` is a contact angle"),
        (5, "not both"),
    ] {
        assert!(
            answers[k]["error"].as_str().unwrap().contains(what),
            "{}",
            answers[k]
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
