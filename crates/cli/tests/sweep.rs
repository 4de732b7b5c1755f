//! End-to-end checks of `sweep`: one row per design of the grid (JSON and CSV), and the errors
//! for a bad grid or metric.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::Value;

mod common;
use common::*;

#[test]
fn a_sweep_gives_one_row_per_design_in_json_and_csv() {
    let dir = std::env::temp_dir().join(format!("qs-sweep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("grid.csv");
    let (code, stdout, stderr) = run(&[
        "sweep",
        &model("three_wheels"),
        "--param",
        "max_trq=1:3:1",
        "--param",
        "m_body=8:10:2",
        "--metric",
        "gradeability",
        "--mu",
        "0.5",
        "--csv",
        csv.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let v: Value = serde_json::from_str(&stdout).unwrap();
    let designs = v["designs"].as_array().unwrap();
    assert_eq!(designs.len(), 6);
    assert_eq!(designs[0]["parameters"]["max_trq"], 1.0);
    assert_eq!(designs[5]["parameters"]["m_body"], 10.0);
    // Stronger motors never hold a smaller uphill slope.
    let up = |d: &Value| d["metrics"]["uphill_mu0.5"].as_f64().unwrap();
    assert!(up(&designs[0]) <= up(&designs[4]) + 1e-9);
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 7);
    assert!(lines[0].starts_with("max_trq,m_body,"), "{}", lines[0]);
    assert!(lines[1].starts_with("1,8,"), "{}", lines[1]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_sweeps_are_errors() {
    let m = model("three_wheels");
    for args in [
        vec![
            "sweep",
            &m,
            "--param",
            "max_trq=3:1:1",
            "--metric",
            "gradeability",
        ],
        vec![
            "sweep",
            &m,
            "--param",
            "max_trq=1:3:0",
            "--metric",
            "gradeability",
        ],
        vec![
            "sweep",
            &m,
            "--param",
            "no_such=1:3:1",
            "--metric",
            "gradeability",
        ],
        vec![
            "sweep",
            &m,
            "--param",
            "max_trq=1:100:0.01",
            "--metric",
            "gradeability",
        ],
        vec![
            "sweep",
            &m,
            "--param",
            "max_trq=1:3:1",
            "--metric",
            "traverse",
        ],
    ] {
        let (code, stdout, stderr) = run(&args);
        assert_eq!(code, Some(1), "{args:?}: {stderr}");
        assert!(stdout.is_empty(), "{args:?}");
        assert!(stderr.contains("Error"), "{args:?}: {stderr}");
    }
}

#[test]
fn bench_reports_microseconds_per_state() {
    let v = json(&[
        "bench",
        &model("three_wheels"),
        "--state",
        "slope10",
        "--repeat",
        "5",
        "--json",
    ]);
    assert_eq!(v["repeat"], 5);
    assert_eq!(v["status"], "solved");
    assert!(v["reduce_us"].as_f64().unwrap() > 0.0);
    assert!(v["optimize_us"].as_f64().unwrap() >= v["reduce_us"].as_f64().unwrap() * 0.5);
    assert!((v["max_ratio"].as_f64().unwrap() - 0.1745f64.tan()).abs() < 1e-3);
    let (code, stdout, _) = run(&["bench", &model("three_wheels"), "--repeat", "0"]);
    assert_eq!(code, Some(1));
    assert!(stdout.is_empty());
}

/// A sweep none of whose designs can be evaluated is an error naming the first design's
/// reason (it was exit 0 with the same error in every row).
#[test]
fn a_sweep_whose_every_design_fails_is_an_error() {
    let (code, stdout, stderr) = run(&[
        "sweep",
        &model("shrimp"),
        "--param",
        "k_fork=0.1:0.2:0.1",
        "--metric",
        "climb",
        "--heights",
        "3r:1r:1r",
        "--chains",
        "exact",
    ]);
    assert_eq!(code, Some(1), "{stdout}{stderr}");
    assert!(stderr.contains("none of the 2 designs"), "{stderr}");
    assert!(stderr.contains("reversed"), "{stderr}");
}
