//! End-to-end checks of `grade`: with motors strong enough, a driven rover holds an uphill
//! slope of exactly atan(mu); the slopes grow with mu; tip-over angles are symmetric for a
//! symmetric rover; bad input.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::Value;

mod common;
use common::{model, run};

fn grade(args: &[&str]) -> Value {
    common::json(args)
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
        let (code, stdout, _) = run(&["grade", &model("shrimp"), &format!("--mu={mu}")]);
        assert_eq!(code, Some(1), "{mu}");
        assert!(stdout.is_empty());
    }
}
