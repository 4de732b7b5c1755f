//! End-to-end checks that the `quasistatic` binary can be trusted in scripts: no panic on a
//! closed or full standard output, documented exit statuses, honest output when there are no
//! valid torques, the friction-cone column, the structural warnings, and `space` writing its
//! pictures all or nothing, never over an existing file without `--force` nor through a link.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::entries;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn model(name: &str) -> String {
    format!("{}/../../models/{name}.ron", env!("CARGO_MANIFEST_DIR"))
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_quasistatic"))
}

/// Runs the binary: (exit code, stdout, stderr).
fn run(args: &[&str]) -> (i32, String, String) {
    let out = bin().args(args).output().expect("the binary runs");
    decode(&out)
}

fn decode(out: &Output) -> (i32, String, String) {
    (
        out.status.code().expect("exited, not killed by a signal"),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json_of(args: &[&str], code: i32) -> Value {
    let (c, stdout, stderr) = run(args);
    assert_eq!(c, code, "{args:?}: {stderr}");
    serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {stdout}"))
}

/// A fresh, empty directory of its own for a test, deleted when the test ends.
struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn fresh_dir(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!(
        "quasistatic_cli_{name}_{}_{}",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

/// `models/three_wheels.ron` with motor limits so small that no torques climb `slope10`.
fn weak_three_wheels(dir: &Path) -> String {
    let text = std::fs::read_to_string(model("three_wheels")).unwrap();
    let weak = text.replace("\"max_trq\": 2.0", "\"max_trq\": 0.001");
    assert_ne!(weak, text, "the parameter max_trq is in the model");
    let path = dir.join("weak.ron");
    std::fs::write(&path, weak).unwrap();
    path.to_str().unwrap().to_string()
}

// ---------------------------------------------------------------------------------------------
// 1. Output that cannot crash
// ---------------------------------------------------------------------------------------------

/// Runs with standard output a pipe whose read end is closed at once.
fn run_with_closed_pipe(args: &[&str]) -> (i32, String) {
    let mut child = bin()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let (code, _, stderr) = decode(&out);
    (code, stderr)
}

#[test]
fn a_closed_pipe_ends_quietly_with_the_commands_status() {
    for args in [
        vec!["mobility", &model("shrimp")],
        vec!["reduce", &model("shrimp"), "--json"],
        vec!["optimize", &model("three_wheels"), "--state", "slope10"],
    ] {
        let (code, stderr) = run_with_closed_pipe(&args);
        assert_eq!(code, 0, "{args:?}: {stderr}");
        assert!(
            !stderr.contains("panicked") && stderr.is_empty(),
            "{args:?}: {stderr}"
        );
    }
    // The status is the result's, not the pipe's: an infeasible problem stays 3.
    let dir = fresh_dir("pipe");
    let weak = weak_three_wheels(&dir);
    let (code, stderr) = run_with_closed_pipe(&["optimize", &weak, "--state", "slope10"]);
    assert_eq!(code, 3, "{stderr}");
    assert!(stderr.is_empty(), "{stderr}");
}

#[test]
fn reading_one_line_then_closing_is_fine() {
    use std::io::BufRead;
    let mut child = bin()
        .args(["mobility", &model("shrimp")])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert_eq!(first, "model Shrimp\n");
    let (code, _, stderr) = decode(&child.wait_with_output().unwrap());
    assert_eq!(code, 0, "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn a_full_disk_is_one_clean_error() {
    let full = Path::new("/dev/full");
    if !full.exists() {
        return;
    }
    let sink = std::fs::OpenOptions::new().write(true).open(full).unwrap();
    let out = bin()
        .args(["mobility", &model("shrimp")])
        .stdout(Stdio::from(sink))
        .output()
        .unwrap();
    let (code, _, stderr) = decode(&out);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.starts_with("cannot write to standard output: ")
            && stderr.lines().count() == 1
            && !stderr.contains("panicked"),
        "{stderr}"
    );
}

// ---------------------------------------------------------------------------------------------
// 2. Exit statuses
// ---------------------------------------------------------------------------------------------

#[test]
fn exit_statuses_are_documented_and_returned() {
    let (code, help, _) = run(&["--help"]);
    assert_eq!(code, 0);
    assert!(help.contains("Exit status:"), "{help}");
    for line in [
        "  0  success",
        "  1  error",
        "  2  usage",
        "  3  `optimize`: infeasible",
        "  4  `optimize`",
    ] {
        assert!(help.contains(line), "{line:?} in {help}");
    }
    let (_, help, _) = run(&["optimize", "--help"]);
    assert!(
        help.contains("Exit status:") && help.contains("--measure"),
        "{help}"
    );

    let (code, _, _) = run(&["optimize"]);
    assert_eq!(code, 2, "usage error");
    let (code, _, stderr) = run(&["optimize", "no_such_model.ron"]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.starts_with("Error: ") && stderr.contains("no_such_model.ron"),
        "{stderr}"
    );
    let (code, _, _) = run(&["optimize", &model("three_wheels"), "--state", "slope10"]);
    assert_eq!(code, 0, "solved");
    let dir = fresh_dir("codes");
    let weak = weak_three_wheels(&dir);
    let (code, _, _) = run(&["optimize", &weak, "--state", "slope10"]);
    assert_eq!(code, 3, "infeasible");
    // A chain that stops at an invalid start although valid torques exist: failed.
    let chain = dir.join("equal_only.ron");
    std::fs::write(
        &chain,
        "Chain(stages: [(stage: EqualTorques(()))], settings: (reference: false))\n",
    )
    .unwrap();
    // (An isostatic model: on a hyperstatic one the contact forces the equal torques leave
    // free are chosen for a valid point.)
    let args = [
        "optimize",
        &model("three_wheels"),
        "--state",
        "step_front",
        "--chain",
        chain.to_str().unwrap(),
    ];
    let (code, stdout, stderr) = run(&args);
    assert_eq!(code, 4, "failed: {stdout}{stderr}");
    assert!(stdout.starts_with("status: failed\n"), "{stdout}");
    assert!(stdout.contains("no valid torques: "), "{stdout}");
    let mut json_args = args.to_vec();
    json_args.push("--json");
    let v = json_of(&json_args, 4);
    assert_eq!(
        (v["status"].as_str(), v["exit_code"].as_u64()),
        (Some("failed"), Some(4))
    );
    assert!(v["max_ratio"].is_null());
}

// ---------------------------------------------------------------------------------------------
// 3. No valid torques
// ---------------------------------------------------------------------------------------------

#[test]
fn infeasible_torques_are_not_shown_as_a_result() {
    let dir = fresh_dir("infeasible");
    let weak = weak_three_wheels(&dir);
    let (code, stdout, stderr) = run(&["optimize", &weak, "--state", "slope10"]);
    assert_eq!(code, 3, "{stderr}");
    assert!(stdout.starts_with("status: infeasible\n"), "{stdout}");
    assert!(!stdout.contains("max |T|/N"), "{stdout}");
    assert!(
        !stdout.contains("inf ") && !stdout.contains(" inf\n"),
        "{stdout}"
    );
    assert!(
        stdout.contains("no valid torques: no torques satisfy the motor limits"),
        "{stdout}"
    );
    assert!(
        stdout.contains("least-violation point (violates: ")
            && stdout.contains("m_axle_rear <= 0.001"),
        "{stdout}"
    );
    let v = json_of(&["optimize", &weak, "--state", "slope10", "--json"], 3);
    assert_eq!(v["status"], "infeasible");
    assert_eq!(v["exit_code"], 3);
    assert!(v["max_ratio"].is_null(), "{}", v["max_ratio"]);
    assert!(v["infeasibility"]["least_violation"].as_f64().unwrap() > 1.0);
    // A solved run keeps its number.
    let v = json_of(
        &[
            "optimize",
            &model("three_wheels"),
            "--state",
            "slope10",
            "--json",
        ],
        0,
    );
    assert!(v["max_ratio"].as_f64().is_some() && v["exit_code"] == 0);
    assert!(
        v["warnings"].as_array().unwrap().is_empty(),
        "{}",
        v["warnings"]
    );
}

// ---------------------------------------------------------------------------------------------
// 4. The friction cone
// ---------------------------------------------------------------------------------------------

#[test]
fn lateral_contacts_show_the_cone_ratio() {
    let args = ["optimize", &model("shrimp"), "--state", "step_front"];
    let mut json_args = args.to_vec();
    json_args.push("--json");
    let v = json_of(&json_args, 0);
    assert_eq!(v["measure"], "paper");
    let contacts = v["contacts"].as_object().unwrap();
    let mut lateral = 0;
    for (wheel, c) in contacts {
        if c.get("lateral").is_some() {
            lateral += 1;
            let (cone, ratio) = (
                c["cone_ratio"].as_f64().unwrap(),
                c["ratio"].as_f64().unwrap(),
            );
            assert!(cone >= ratio - 1e-12, "{wheel}: {cone} < {ratio}");
        } else {
            assert!(c.get("cone_ratio").is_none(), "{wheel}: {c}");
        }
    }
    assert!(
        lateral > 0,
        "shrimp's front and rear contacts carry a lateral force"
    );
    let (code, stdout, _) = run(&args);
    assert_eq!(code, 0);
    assert!(stdout.contains("√(T²+L²)/N"), "{stdout}");

    let mut cone_args = json_args.clone();
    cone_args.extend(["--measure", "cone"]);
    let v = json_of(&cone_args, 0);
    assert_eq!(
        (v["measure"].as_str(), v["status"].as_str()),
        (Some("cone"), Some("solved"))
    );
    for c in v["contacts"].as_object().unwrap().values() {
        if let Some(cone) = c["cone_ratio"].as_f64() {
            assert!((cone - c["ratio"].as_f64().unwrap()).abs() < 1e-9, "{c}");
        }
    }
    let (code, _, stderr) = run(&["optimize", &model("shrimp"), "--measure", "round"]);
    assert_eq!(code, 2, "{stderr}");
}

// ---------------------------------------------------------------------------------------------
// 5. `space` writes all or nothing
// ---------------------------------------------------------------------------------------------

const PICTURES: [&str; 4] = [
    "fig6.png",
    "fig6.svg",
    "fig6_section.png",
    "fig6_section.svg",
];

fn space(prefix: &Path, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        "space".to_string(),
        model("three_wheels"),
        "--state".into(),
        "slope10".into(),
        "--resolution".into(),
        "21".into(),
        "--output".into(),
        prefix.to_str().unwrap().into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    run(&refs)
}

fn no_temporaries(dir: &Path) {
    let names = entries(dir);
    assert!(
        names.iter().all(|n| !n.contains(".tmp-")),
        "temporary files left: {names:?}"
    );
}

#[test]
fn space_resolution_is_bounded() {
    for bad in ["2", "2001", "100000000000"] {
        let (code, _, stderr) = run(&["space", &model("three_wheels"), "--resolution", bad]);
        assert_eq!(code, 2, "{bad}: {stderr}");
        assert!(stderr.contains("--resolution"), "{stderr}");
    }
    let (_, _, stderr) = run(&["space", &model("three_wheels"), "--resolution", "2001"]);
    assert!(stderr.contains("3..=2000"), "the bound is named: {stderr}");
}

#[test]
fn space_output_needs_a_file_name() {
    let dir = fresh_dir("prefix");
    let with_slash = format!("{}/", dir.display());
    for prefix in ["/", with_slash.as_str(), "."] {
        let (code, _, stderr) = run(&["space", &model("three_wheels"), "--output", prefix]);
        assert_eq!(code, 1, "{prefix:?}: {stderr}");
        assert!(
            stderr.contains("--output needs a file name prefix, for example --output fig6"),
            "{prefix:?}: {stderr}"
        );
    }
    assert!(entries(&dir).is_empty());
    let (code, _, stderr) = space(&dir.join("missing").join("fig6"), &[]);
    assert_eq!(code, 1);
    assert_eq!(
        stderr.matches("cannot write").count(),
        1,
        "said once: {stderr}"
    );
    assert!(stderr.contains("does not exist"), "{stderr}");
}

#[test]
fn space_refuses_to_overwrite_without_force() {
    let dir = fresh_dir("force");
    let prefix = dir.join("fig6");
    let (code, stdout, stderr) = space(&prefix, &[]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(stdout.matches("wrote ").count(), 4, "{stdout}");
    assert_eq!(entries(&dir), PICTURES);
    std::fs::write(dir.join("fig6_section.png"), "mine").unwrap();
    let (code, _, stderr) = space(&prefix, &[]);
    assert_eq!(code, 1);
    assert!(
        stderr.contains("fig6.svg exists: pass --force to overwrite it"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("fig6_section.png")).unwrap(),
        "mine",
        "nothing overwritten"
    );
    no_temporaries(&dir);
    let (code, _, stderr) = space(&prefix, &["--force"]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(entries(&dir), PICTURES);
    let png = std::fs::read(dir.join("fig6_section.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"), "replaced by the picture");
}

#[cfg(unix)]
#[test]
fn space_never_writes_through_a_symbolic_link() {
    let dir = fresh_dir("symlink");
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "keep me").unwrap();
    std::os::unix::fs::symlink(&victim, dir.join("fig6_section.svg")).unwrap();
    for extra in [&[][..], &["--force"][..]] {
        let (code, _, stderr) = space(&dir.join("fig6"), extra);
        assert_eq!(code, 1, "{extra:?}: {stderr}");
        assert!(
            stderr.contains("fig6_section.svg is a symbolic link: refusing to write through it"),
            "{stderr}"
        );
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me");
        assert_eq!(
            entries(&dir),
            ["fig6_section.svg", "victim.txt"],
            "no partial output"
        );
    }
}

#[test]
fn space_writes_no_temporaries() {
    let dir = fresh_dir("temporaries");
    let (code, _, stderr) = space(&dir.join("fig6"), &["--json"]);
    assert_eq!(code, 0, "{stderr}");
    no_temporaries(&dir);
    assert_eq!(entries(&dir), PICTURES);
}

// ---------------------------------------------------------------------------------------------
// 6. Structural warnings
// ---------------------------------------------------------------------------------------------

#[test]
fn optimize_warns_about_a_hyperstatic_model() {
    let v = json_of(
        &[
            "optimize",
            &model("shrimp_rigid"),
            "--state",
            "step_front",
            "--json",
        ],
        0,
    );
    let warnings: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0].starts_with(
            "the model is hyperstatic at this state (hyperstatism 21): the reactions of "
        ) && warnings[0].contains("axle_rear")
            && warnings[0].ends_with(
                "the torques are optimised over forces that the model cannot fully determine"
            ),
        "{}",
        warnings[0]
    );
    let (code, stdout, _) = run(&["optimize", &model("shrimp_rigid"), "--state", "step_front"]);
    assert_eq!(code, 0);
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(lines[0] == "status: solved", "{stdout}");
    assert!(
        lines[..4]
            .iter()
            .any(|l| l.starts_with("warning: the model is hyperstatic")),
        "near the top: {stdout}"
    );
    let v = json_of(
        &[
            "optimize",
            &model("shrimp"),
            "--state",
            "step_front",
            "--json",
        ],
        0,
    );
    assert_eq!(v["warnings"], Value::Array(vec![]), "shrimp is isostatic");
}

#[test]
fn param_overrides_a_model_parameter() {
    // Weak motors make the slope infeasible: exit 3, without editing the file.
    let (code, stdout, _) = run(&[
        "optimize",
        &model("three_wheels"),
        "--state",
        "slope10",
        "--param",
        "max_trq=0.01",
    ]);
    assert_eq!(code, 3, "{stdout}");
    assert!(stdout.starts_with("status: infeasible"), "{stdout}");
    // A typo is an error that suggests the name.
    let (code, _, stderr) = run(&["reduce", &model("three_wheels"), "--param", "max_tq=1"]);
    assert_eq!(code, 1);
    assert!(
        stderr.contains("max_tq") && stderr.contains("max_trq"),
        "{stderr}"
    );
    let (code, _, stderr) = run(&["reduce", &model("three_wheels"), "--param", "max_trq"]);
    assert_eq!(code, 1);
    assert!(stderr.contains("NAME=VALUE"), "{stderr}");
}

/// With standard output closed the report cannot be given: an error, not exit 0 with the
/// report lost (Rust's runtime puts `/dev/null` there, where writes succeed); a standard
/// output sent to `/dev/null` on purpose is fine.
#[test]
fn a_closed_standard_output_is_an_error_and_dev_null_is_not() {
    let args = format!(
        "exec \"$0\" traverse {} --terrain flat --from 0 --to 0.1 --step 0.1",
        model("three_wheels")
    );
    let exe = env!("CARGO_BIN_EXE_quasistatic");
    for (redirect, ok) in [(">&-", false), (">/dev/null", true)] {
        let out = Command::new("sh")
            .arg("-c")
            .arg(format!("{args} {redirect}"))
            .arg(exe)
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.success(), ok, "{redirect}: {stderr}");
        if !ok {
            assert!(stderr.contains("standard output is closed"), "{stderr}");
        }
    }
}

/// `--set` of a loop's dependent angle is not silently ignored: the closure moves it, and a
/// warning says so (the value only picks the assembly branch); an independent angle is set
/// without one.
#[test]
fn setting_a_dependent_loop_angle_warns_that_the_loop_decides_it() {
    let shrimp = model("shrimp");
    let (code, _, stderr) = run(&["optimize", &shrimp, "--set", "fork_lower=0.3"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stderr.contains("`fork_lower` follows from its kinematic loop"),
        "{stderr}"
    );
    let (code, _, stderr) = run(&["optimize", &shrimp, "--set", "fork=0.1"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(!stderr.contains("warning"), "{stderr}");
}

/// A driven wheel whose contact is missing is named: every command that loads the model warns
/// that the part touches nothing, before its own answer (here, no equilibrium).
#[test]
fn a_driven_wheel_without_a_contact_is_named() {
    let text = std::fs::read_to_string(model("three_wheels")).unwrap();
    let text: String = text
        .lines()
        .filter(|l| {
            !l.contains("(name: \"contact_front\"") && !l.contains("\"delta_front\": (default")
        })
        .map(|l| {
            format!(
                "{}\n",
                l.replace(", \"delta_front\": 0.9", "")
                    .replace("\"delta_front\": 0.1745, ", "")
            )
        })
        .collect();
    let dir = fresh_dir("no_contact");
    let file = dir.0.join("no_front_contact.ron");
    std::fs::write(&file, text).unwrap();
    let file = file.to_string_lossy().to_string();
    for command in ["mobility", "optimize"] {
        let (_, _, stderr) = run(&[command, &file]);
        assert!(
            stderr.contains("part `wheel_front` is driven by `axle_front` but has no contact"),
            "{command}: {stderr}"
        );
    }
    let (_, _, stderr) = run(&["mobility", &model("three_wheels")]);
    assert!(!stderr.contains("warning"), "{stderr}");
}
