//! End-to-end checks of `grade`: with motors strong enough, a driven rover holds an uphill
//! slope of exactly atan(mu); the slopes grow with mu; tip-over angles are symmetric for a
//! symmetric rover; bad input.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::Value;
use std::process::Command;

fn model(name: &str) -> String {
    format!("{}/../../models/{name}.ron", env!("CARGO_MANIFEST_DIR"))
}

fn grade(args: &[&str]) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_quasistatic"))
        .args(args)
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn an_uphill_slope_is_held_up_to_atan_mu_when_no_limit_binds() {
    let v = grade(&[
        "grade",
        &model("three_wheels"),
        "--mu",
        "0.3,0.5",
        "--param",
        "max_trq=1000",
        "--json",
    ]);
    for g in v["gradeability"].as_array().unwrap() {
        let mu = g["mu"].as_f64().unwrap();
        let up = g["slopes"]["uphill"]["degrees"].as_f64().unwrap();
        assert!((up - mu.atan().to_degrees()).abs() < 0.01, "mu {mu}: {up}");
        assert_eq!(g["slopes"]["uphill"]["limited_by"], "friction");
        assert!(
            g["slopes"].get("cross_left_down").is_none(),
            "a planar model has no roll"
        );
    }
}

#[test]
fn slopes_grow_with_mu_and_a_symmetric_rover_tips_symmetrically() {
    let v = grade(&["grade", &model("shrimp"), "--mu", "0.5,1", "--json"]);
    let tip = &v["tip_over"];
    let (l, r) = (
        tip["cross_left_down"].as_f64().unwrap(),
        tip["cross_right_down"].as_f64().unwrap(),
    );
    assert!((l - r).abs() < 1e-9, "{l} vs {r}");
    let g = v["gradeability"].as_array().unwrap();
    for dir in ["uphill", "downhill", "cross_left_down", "cross_right_down"] {
        let a = g[0]["slopes"][dir]["degrees"].as_f64().unwrap();
        let b = g[1]["slopes"][dir]["degrees"].as_f64().unwrap();
        assert!(a <= b + 1e-9, "{dir}: {a} at mu 0.5, {b} at mu 1");
        assert!(
            b <= tip[dir].as_f64().unwrap() + 1e-9,
            "{dir}: held beyond tip-over"
        );
    }
}

#[test]
fn bad_friction_coefficients_are_errors() {
    for mu in ["-1", "abc", "0", "0.5,nan"] {
        let out = Command::new(env!("CARGO_BIN_EXE_quasistatic"))
            .args(["grade", &model("shrimp"), &format!("--mu={mu}")])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{mu}");
        assert!(out.stdout.is_empty());
    }
}
