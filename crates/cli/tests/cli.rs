//! End-to-end checks of the `quasistatic` binary: the JSON fields the issues name, the
//! pictures of `space`, and errors that point at the file, line and column.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;

fn model(name: &str) -> String {
    format!("{}/../../models/{name}.ron", env!("CARGO_MANIFEST_DIR"))
}

fn run(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_quasistatic"))
        .args(args)
        .output()
        .expect("the binary runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json(args: &[&str]) -> Value {
    let (ok, stdout, stderr) = run(args);
    assert!(ok, "{args:?} failed: {stderr}");
    serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {stdout}"))
}

#[test]
fn mobility_json_has_the_named_fields() {
    let v = json(&["mobility", &model("shrimp"), "--json"]);
    assert_eq!(v["grubler"]["mobility"], 1);
    assert_eq!(v["grubler"]["parts"], 18);
    assert_eq!(v["grubler"]["joints_by_dof"]["1"], 14);
    assert_eq!(v["grubler"]["joints_by_dof"]["4"], 6);
    assert_eq!(
        v["grubler"]["formula"],
        "MO = 6*18 - 5*14 - 4*1 - 3*7 - 2*6 = 1"
    );
    assert_eq!(v["rank"]["mobility"], 1);
    assert_eq!(v["rank"]["hyperstatism"], 0);
    assert_eq!(v["equations"], 108);
    assert_eq!(
        (
            v["unknowns"]["external"].as_u64(),
            v["unknowns"]["actuators"].as_u64(),
            v["unknowns"]["internal"].as_u64()
        ),
        (Some(14), Some(6), Some(93))
    );
}

#[test]
fn reduce_json_has_the_matrix_and_its_columns() {
    let v = json(&[
        "reduce",
        &model("three_wheels"),
        "--state",
        "slope10",
        "--set",
        "fork=0.05",
        "--json",
    ]);
    assert_eq!(
        (
            v["rows"].as_u64(),
            v["cols"].as_u64(),
            v["rank"].as_u64(),
            v["solution_dim"].as_u64()
        ),
        (Some(7), Some(9), Some(7), Some(2))
    );
    let unknowns = v["unknowns"].as_array().unwrap();
    assert_eq!(unknowns.len(), 9);
    assert_eq!(unknowns[0]["kind"], "normal");
    assert_eq!(unknowns[0]["part"], "wheel_front");
    assert_eq!(unknowns[0]["joint"], "contact_front");
    assert!(unknowns.iter().filter(|u| u["kind"] == "torque").count() == 3);
    let m = v["M"].as_array().unwrap();
    assert_eq!(m.len(), 7);
    assert!(m.iter().all(|row| row.as_array().unwrap().len() == 9));
    assert_eq!(v["R"].as_array().unwrap().len(), 7);
}

#[test]
fn optimize_json_has_status_torques_contacts_and_stages() {
    let v = json(&[
        "optimize",
        &model("three_wheels"),
        "--state",
        "slope10",
        "--json",
        "--internal",
    ]);
    assert_eq!(v["status"], "solved");
    let f = v["max_ratio"].as_f64().unwrap();
    assert!(
        (f - 0.1745f64.tan()).abs() < 1e-3,
        "slope optimum near tan(slope): {f}"
    );
    for joint in ["axle_rear", "axle_middle", "axle_front"] {
        assert!(
            v["torques"][joint].as_f64().unwrap().abs() <= 2.0 + 1e-9,
            "{joint} within its limit"
        );
    }
    for wheel in ["wheel_front", "wheel_middle", "wheel_rear"] {
        let c = &v["contacts"][wheel];
        assert!(
            c["normal"].as_f64().unwrap() > 0.0
                && c["ratio"].as_f64().is_some()
                && c["tangential"].as_f64().is_some(),
            "{wheel}: {c}"
        );
    }
    let stages = v["stages"].as_array().unwrap();
    let names: Vec<&str> = stages.iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(
        &names[..4],
        ["equal_torques", "fixed_point", "simplex", "gradient"]
    );
    for s in stages {
        assert!(
            s["status"].is_string() && s["iterations"].is_u64() && s["micros"].is_f64(),
            "{s}"
        );
    }
    assert!(
        v["max_relative_residual"].as_f64().unwrap() <= 1e-9,
        "full equilibrium with internal forces"
    );
}

#[test]
fn space_writes_both_pictures_in_both_formats() {
    let dir = std::env::temp_dir().join(format!("quasistatic_cli_space_{}", std::process::id()));
    // `space` does not overwrite pictures without --force: start from an empty directory.
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let prefix = dir.join("fig6");
    let v = json(&[
        "space",
        &model("three_wheels"),
        "--state",
        "slope10",
        "--resolution",
        "41",
        "--output",
        prefix.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(v["x"], "m_axle_middle");
    assert_eq!(v["y"], "m_axle_front");
    for suffix in [
        "fig6.svg",
        "fig6.png",
        "fig6_section.svg",
        "fig6_section.png",
    ] {
        let path: PathBuf = dir.join(suffix);
        let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        assert!(size > 1000, "{} written ({size} bytes)", path.display());
    }
    let (ok, _, stderr) = run(&["space", &model("shrimp")]);
    assert!(
        !ok && stderr.contains("dimension 5"),
        "a 5-dimensional space is refused clearly: {stderr}"
    );
}

#[test]
fn errors_name_the_file_line_and_fix() {
    let dir = std::env::temp_dir().join(format!("quasistatic_cli_bad_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(model("three_wheels"))
        .unwrap()
        .replace("(\"body\", \"wheel_rear\")", "(\"body\", \"wheel_raer\")");
    let bad = dir.join("bad.ron");
    std::fs::write(&bad, text).unwrap();
    let (ok, _, stderr) = run(&["mobility", bad.to_str().unwrap()]);
    assert!(!ok, "a bad model fails");
    assert!(
        stderr.contains("bad.ron:")
            && stderr.contains("unknown part `wheel_raer`")
            && stderr.contains("did you mean `wheel_rear`?"),
        "{stderr}"
    );
    let (ok, _, stderr) = run(&["reduce", &model("three_wheels"), "--set", "pich=0.1"]);
    assert!(!ok && stderr.contains("did you mean `pitch`?"), "{stderr}");
    let (ok, _, stderr) = run(&[
        "optimize",
        &model("three_wheels"),
        "--chain",
        "no_such_chain.ron",
    ]);
    assert!(!ok && stderr.contains("no_such_chain.ron"), "{stderr}");
}

#[test]
fn equations_json_gives_each_coefficient_as_text_and_value() {
    let v = json(&[
        "equations",
        &model("three_wheels"),
        "--state",
        "slope10",
        "--json",
    ]);
    let eqs = v["equations"].as_array().unwrap();
    assert_eq!(eqs.len(), 15);
    let my = eqs
        .iter()
        .find(|e| e["name"] == "wheel_front.My")
        .expect("wheel_front.My");
    assert_eq!(my["text"], "-r*T_cf + m_af = 0");
    let t = my["terms"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["unknown"] == "T_contact_front")
        .unwrap();
    assert_eq!(t["coefficient"], "-r");
    assert_eq!(t["value"].as_f64(), Some(-0.1));
    // At slope10 the body's weight along its x axis is -m g sin(pitch).
    let fx = eqs.iter().find(|e| e["name"] == "body.Fx").unwrap();
    let expected = -10.0 * 9.81 * 0.1745f64.sin();
    assert!((fx["constant_value"].as_f64().unwrap() - expected).abs() < 1e-12);
    assert!(
        eqs.iter()
            .all(|e| e["axes"] == "body" || e["axes"] == "own")
    );
    assert_eq!(v["known"][0]["name"], "s_fp");
}

#[test]
fn equations_print_as_text_full_names_and_latex() {
    let (ok, text, _) = run(&["equations", &model("three_wheels")]);
    assert!(ok && text.contains("  My: -r*T_cf + m_af = 0"), "{text}");
    assert!(text.contains("N_cf, T_cf"), "the legend: {text}");
    let (ok, full, _) = run(&["equations", &model("three_wheels"), "--full-names"]);
    assert!(
        ok && full.contains("-r*T_contact_front + m_axle_front = 0"),
        "{full}"
    );
    let (ok, latex, _) = run(&["equations", &model("shrimp"), "--latex"]);
    assert!(ok && latex.starts_with("\\documentclass"), "{latex}");
    assert!(latex.contains("\\begin{aligned}") && latex.contains("N_{\\mathrm{cf}}"));
}
