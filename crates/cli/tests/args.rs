//! The command line's arguments: negative numbers after a space are values, the words of
//! `--metric` and `--obstacle` are checked by clap with the list of possible values, and the
//! option groups several commands share keep each command's defaults.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{json, model, run};

/// No numeric option makes clap suggest `-- -0.5`: the value is taken.
fn no_tip(args: &[&str], stderr: &str) {
    assert!(
        !stderr.contains("tip:") && !stderr.contains("unexpected argument"),
        "{args:?}: {stderr}"
    );
}

#[test]
fn a_negative_value_after_a_space_is_accepted() {
    let m = model("three_wheels");
    let v = json(&[
        "traverse",
        &m,
        "--terrain",
        "flat",
        "--from",
        "-0.1",
        "--to",
        "0.1",
        "--step",
        "0.1",
        "--y",
        "-0.5",
        "--json",
    ]);
    let stations: Vec<f64> = v["positions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["s"].as_f64().unwrap())
        .collect();
    assert_eq!(stations, [-0.1, 0.0, 0.1]);
    let v = json(&["place", &m, "--terrain", "flat", "--at", "-1e-1", "--json"]);
    assert_eq!(v["s"].as_f64(), Some(-0.1));
    for args in [
        vec![
            "sweep",
            &m,
            "--param",
            "max_trq=2",
            "--metric",
            "traverse",
            "--terrain",
            "flat",
            "--from",
            "-0.1",
            "--to",
            "0",
            "--step",
            "0.1",
            "--json",
        ],
        vec![
            "compare",
            &m,
            &m,
            "--terrain",
            "flat",
            "--from",
            "-0.1",
            "--to",
            "0",
            "--step",
            "0.1",
            "--json",
        ],
    ] {
        let (code, _, stderr) = run(&args);
        assert_eq!(code, Some(0), "{args:?}: {stderr}");
    }
    // Values the commands refuse reach them, and are refused with their own reasons.
    for (args, reason) in [
        (
            vec![
                "traverse",
                &m,
                "--terrain",
                "flat",
                "--from",
                "0",
                "--to",
                "1",
                "--step",
                "-0.01",
            ],
            "step is -0.01",
        ),
        (
            vec!["climb", &m, "--spacing", "-1e-3", "--heights", "1r:1r:1r"],
            "-0.001",
        ),
        (vec!["climb", &m, "--mu", "-0.5,1"], "-0.5 is not positive"),
    ] {
        let (code, _, stderr) = run(&args);
        no_tip(&args, &stderr);
        assert_eq!(code, Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(reason), "{args:?}: {stderr}");
    }
    // A list of numbers may begin with a negative one.
    let dir = std::env::temp_dir().join(format!("qs-args-view-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let prefix = dir.join("path");
    let args = [
        "traverse",
        &m,
        "--terrain",
        "flat",
        "--from",
        "-0.1",
        "--to",
        "0.1",
        "--step",
        "0.05",
        "--plot",
        prefix.to_str().unwrap(),
        "--view",
        "-0.05,0.05",
    ];
    let (code, _, stderr) = run(&args);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(dir.join("path_view_-0.05.svg").is_file());
    std::fs::remove_dir_all(&dir).ok();
    // Integers too: clap's own message, not its tip.
    let args = ["bench", &m, "--repeat", "-1"];
    let (code, _, stderr) = run(&args);
    no_tip(&args, &stderr);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("invalid value '-1' for '--repeat"),
        "{stderr}"
    );
}

/// An option where a number option's value should be is a missing value, not a number.
#[test]
fn an_option_in_place_of_a_number_is_a_missing_value() {
    let m = model("three_wheels");
    let args = [
        "traverse",
        &m,
        "--terrain",
        "flat",
        "--from",
        "0",
        "--to",
        "1",
        "--step",
        "--force",
    ];
    let (code, stdout, stderr) = run(&args);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stdout.is_empty());
    assert!(
        stderr.contains("invalid value '--force' for '--step <STEP>'")
            && stderr.contains("the value is missing (`--force` is an option)"),
        "{stderr}"
    );
}

#[test]
fn a_bogus_metric_lists_the_possible_values() {
    let m = model("three_wheels");
    let (code, stdout, stderr) = run(&["sweep", &m, "--param", "max_trq=1", "--metric", "bogus"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stdout.is_empty());
    assert!(
        stderr.contains("invalid value 'bogus' for '--metric <METRIC>'")
            && stderr.contains("[possible values: climb, gradeability, traverse]"),
        "{stderr}"
    );
}

#[test]
fn a_bogus_obstacle_lists_the_possible_values() {
    let m = model("three_wheels");
    for (args, values) in [
        (
            vec!["climb", &m, "--obstacle", "bogus"],
            "[possible values: step, stairs]",
        ),
        // `compare` climbs a step only.
        (
            vec!["compare", &m, &m, "--obstacle", "bogus"],
            "[possible values: step]",
        ),
        (
            vec!["compare", &m, &m, "--obstacle", "stairs"],
            "[possible values: step]",
        ),
    ] {
        let (code, stdout, stderr) = run(&args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert!(stdout.is_empty(), "{args:?}");
        assert!(
            stderr.contains("for '--obstacle <OBSTACLE>'") && stderr.contains(values),
            "{args:?}: {stderr}"
        );
    }
}

/// The shared groups are adjusted per command: their defaults and what their files hold.
#[test]
fn shared_options_keep_each_commands_defaults_and_words() {
    let help = |command: &str| {
        let (code, stdout, stderr) = run(&[command, "-h"]);
        assert_eq!(code, Some(0), "{stderr}");
        stdout
    };
    for (command, shown) in [
        ("climb", "[default: equal_torques,paper,exact]"),
        ("traverse", "[default: equal_torques,paper,exact]"),
        ("compare", "[default: equal_torques,exact]"),
        ("sweep", "[default: equal_torques,exact]"),
        ("optimize", "(RON) [default: paper]"),
        ("bench", "(RON) [default: exact]"),
        ("compare", "between stations, m [default: 0.01]"),
        ("sweep", "Last station, m [default: 1]"),
        ("climb", "one row per height and strategy"),
        ("traverse", "one row per position"),
        ("compare", "one row per model"),
        ("sweep", "one row per design"),
        ("climb", "Also draw the envelope"),
        ("space", "Replace existing output files"),
    ] {
        let text = help(command);
        assert!(text.contains(shown), "{command}: `{shown}` not in\n{text}");
    }
    // The stations stay required where the path is the command's subject.
    assert!(help("traverse").contains("--from <FROM> --to <TO> --step <STEP>"));
}

/// A negative number left without its option (`--set pitch -0.1`, meant as `pitch=-0.1`) is a
/// usage error that says where the number goes, not clap's tip to write `-- -0`.
#[test]
fn a_stray_negative_number_is_explained_without_the_dash_dash_tip() {
    let m = model("three_wheels");
    for args in [
        vec!["optimize", m.as_str(), "--set", "pitch", "-0.1"],
        vec![
            "sweep",
            m.as_str(),
            "--param",
            "r",
            "-0.1",
            "--metric",
            "gradeability",
        ],
    ] {
        let (code, _, stderr) = run(&args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert!(!stderr.contains("'-- -0'"), "{args:?}: {stderr}");
        assert!(
            stderr.contains("unexpected value '-0.1'") && stderr.contains("--set pitch=-0.1"),
            "{args:?}: {stderr}"
        );
    }
    // Other usage errors keep clap's message.
    let (code, _, stderr) = run(&["optimize", &m, "--no-such-option"]);
    assert_eq!(code, Some(2));
    assert!(
        stderr.contains("unexpected argument '--no-such-option'"),
        "{stderr}"
    );
}
