//! `quasistatic serve`: a line answered per line, in order, with the library's certified
//! optimum; bad lines answered with their line number while the service goes on; the
//! statistics at the end; a reader that goes away ends it cleanly.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic::Pipeline;
use quasistatic::optimize::{Chain, ChainStatus};
use serde_json::Value;
use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};

mod common;
use common::model;

/// Runs `serve` on model `name` with `input`: the answers and standard error.
fn serve(name: &str, input: &str) -> (Vec<Value>, String) {
    common::serve_lines(&[&model(name)], input)
}

#[test]
fn every_state_line_gets_the_certified_optimum_of_the_library() {
    let input = concat!(
        "{\"id\": 1}\n",
        "{\"id\": \"two\", \"from\": \"slope10\"}\n",
        "\n",
        "{\"id\": 3, \"from\": \"slope10\", \"state\": {\"pitch\": 0.05, \"roll\": 0.03}}\n",
    );
    let (answers, stderr) = serve("rocker_bogie", input);
    assert_eq!(answers.len(), 3, "a blank line is skipped");
    let p = Pipeline::load(model("rocker_bogie")).unwrap();
    let chain = Chain::exact();
    let states = [
        p.state(None, &[]).unwrap(),
        p.state(Some("slope10"), &[]).unwrap(),
        p.state(Some("slope10"), &[("pitch", 0.05), ("roll", 0.03)])
            .unwrap(),
    ];
    let ids = [Value::from(1), Value::from("two"), Value::from(3)];
    for ((a, state), id) in answers.iter().zip(&states).zip(&ids) {
        assert_eq!(&a["id"], id);
        let r = p.optimize(state, &chain).unwrap();
        assert_eq!(r.status, ChainStatus::Solved);
        assert_eq!(a["status"], "solved");
        assert_eq!(a["certified"], true, "{a}");
        let (lower, upper) = (a["lower"].as_f64().unwrap(), a["upper"].as_f64().unwrap());
        let ratio = a["max_ratio"].as_f64().unwrap();
        assert!(lower <= ratio && ratio <= upper * (1.0 + 1e-12), "{a}");
        assert!(
            (ratio - r.max_ratio).abs() <= 1e-12 * (1.0 + r.max_ratio),
            "{a}"
        );
        for (motor, torque) in &r.torques {
            let served = a["torques"][motor].as_f64().unwrap();
            assert!(
                (served - torque).abs() <= 1e-9 * (1.0 + torque.abs()),
                "{motor}"
            );
        }
        assert!(a["micros"].as_f64().unwrap() > 0.0);
    }
    // On flat ground the normal forces carry the weight.
    let weight: f64 = p
        .model()
        .parts()
        .iter()
        .map(|part| p.model().value_at(part.mass, &states[0]))
        .sum::<f64>()
        * p.model()
            .gravity()
            .iter()
            .map(|&g| p.model().value_at(g, &states[0]).powi(2))
            .sum::<f64>()
            .sqrt();
    let normals: f64 = answers[0]["normals"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_f64().unwrap())
        .sum();
    assert!(
        (normals - weight).abs() <= 1e-9 * weight,
        "{normals} against {weight}"
    );
    assert!(
        stderr.contains("served 3 states (3 solved, 0 lines refused)"),
        "{stderr}"
    );
    assert!(stderr.contains("p99.99"), "{stderr}");
}

#[test]
fn a_bad_line_is_answered_with_its_line_and_the_service_goes_on() {
    let input = concat!(
        "not json\n",
        "[1, 2]\n",
        "{\"id\": 5, \"stat\": {}}\n",
        "{\"id\": 6, \"state\": {\"no_such_angle\": 0.1}}\n",
        "{\"id\": 7, \"state\": {\"pitch\": \"steep\"}}\n",
        "{\"id\": 8, \"from\": \"no_such_state\"}\n",
        "{\"id\": 9, \"from\": \"slope10\"}\n",
    );
    let (answers, stderr) = serve("rocker_bogie", input);
    assert_eq!(answers.len(), 7);
    let expect = [
        (1, "not JSON"),
        (2, "a JSON object"),
        (3, "unknown field `stat`"),
        (4, "no_such_angle"),
        (5, "`pitch` is not a number"),
        (6, "no_such_state"),
    ];
    for (a, (line, text)) in answers.iter().zip(expect) {
        assert_eq!(a["line"], line, "{a}");
        let error = a["error"].as_str().unwrap();
        assert!(error.contains(text), "line {line}: {error}");
    }
    assert_eq!(answers[2]["id"], 5, "the id of a refused line is echoed");
    assert_eq!(answers[6]["status"], "solved");
    assert_eq!(answers[6]["id"], 9);
    assert!(
        stderr.contains("served 1 states (1 solved, 6 lines refused)"),
        "{stderr}"
    );
}

#[test]
fn a_reader_that_goes_away_ends_the_service_cleanly() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_quasistatic"))
        .args(["serve", &model("three_wheels")])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let mut stdin = child.stdin.take().unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    stdin.write_all(b"{\"id\": 1}\n").unwrap();
    let mut first = String::new();
    stdout.read_line(&mut first).unwrap();
    let v: Value = serde_json::from_str(&first).unwrap();
    assert_eq!(v["id"], 1, "answered before the input ends: {first}");
    drop(stdout);
    // Lines after the reader left: the service stops at the first answer it cannot write.
    for _ in 0..200 {
        if stdin.write_all(b"{}\n").is_err() {
            break;
        }
    }
    drop(stdin);
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
}
