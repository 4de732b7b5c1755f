//! The command line's arguments: the words of `--metric` and `--obstacle` are checked by clap
//! with the list of possible values, and the option groups several commands share keep each
//! command's defaults.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{model, run};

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
