//! Helpers shared by the command-line tests: paths of the shipped files and running the binary.

#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

pub mod svg;

use serde_json::Value;
use std::process::Command;

/// A shipped model file.
pub fn model(name: &str) -> String {
    format!("{}/../../models/{name}.ron", env!("CARGO_MANIFEST_DIR"))
}

/// A shipped terrain file.
pub fn terrain_file(name: &str) -> String {
    format!("{}/../../models/terrain/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// Runs the binary: exit code, stdout, stderr.
pub fn run(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_quasistatic"))
        .args(args)
        .output()
        .expect("the binary runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs the binary with `input` on its standard input: its whole output.
pub fn run_with_input(args: &[&str], input: &str) -> std::process::Output {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_quasistatic"))
        .args(args)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary runs");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

/// `serve` with `args` (its model or compiled rover and options) on `input`, which must
/// succeed: its answers, one JSON value per line, and its standard error.
pub fn serve_lines(args: &[&str], input: &str) -> (Vec<Value>, String) {
    let args: Vec<&str> = ["serve"].into_iter().chain(args.iter().copied()).collect();
    let out = run_with_input(&args, input);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let answers = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l}")))
        .collect();
    (answers, String::from_utf8(out.stderr).unwrap())
}

/// Runs the binary, which must succeed, and parses its JSON output.
pub fn json(args: &[&str]) -> Value {
    let (code, stdout, stderr) = run(args);
    assert_eq!(code, Some(0), "{args:?} failed: {stderr}");
    serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {stdout}"))
}

/// Every name in `dir`, sorted.
pub fn entries(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}
