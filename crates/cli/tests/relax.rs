//! End-to-end checks of `relax`: the JSON fields issue 11 names, writing the relaxed model and
//! checking it, the check's exit status, and bad arguments.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::Value;

mod common;
use common::*;

#[test]
fn relax_json_has_suggestions_with_changes_and_the_counts() {
    let (code, stdout, stderr) = run(&["relax", &model("shrimp_rigid"), "--json"]);
    assert_eq!(code, Some(0), "{stderr}");
    let v: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["hyperstatism"], 21);
    assert_eq!(v["mobility"], 1);
    assert!(v["rules"].as_str().unwrap().contains("fewest joints"));
    let suggestions = v["suggestions"].as_array().unwrap();
    assert!(!suggestions.is_empty());
    for s in suggestions {
        assert_eq!(
            (s["mobility"].as_u64(), s["hyperstatism"].as_u64()),
            (Some(1), Some(0))
        );
        for c in s["changes"].as_array().unwrap() {
            assert!(c["joint"].is_string());
            let (from, to) = (c["from"].as_array().unwrap(), c["to"].as_array().unwrap());
            assert!(to.len() > from.len() && from.iter().all(|d| to.contains(d)));
            assert!(!c["explanation"].as_str().unwrap().is_empty());
        }
    }
}

#[test]
fn the_written_model_passes_the_check_and_the_rigid_one_fails_it() {
    let dir = std::env::temp_dir().join(format!("qs-relax-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("relaxed.ron");
    let out_s = out.to_str().unwrap();
    let (code, _, stderr) = run(&["relax", &model("shrimp_rigid"), "--write", out_s]);
    assert_eq!(code, Some(0), "{stderr}");
    let (code, stdout, stderr) = run(&["relax", "--check", out_s]);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    assert!(
        stdout.contains("valid: isostatic with mobility 1"),
        "{stdout}"
    );
    // Writing again without --force is refused; nothing is replaced.
    let before = std::fs::read_to_string(&out).unwrap();
    let (code, _, stderr) = run(&[
        "relax",
        &model("shrimp_rigid"),
        "--write",
        out_s,
        "--pick",
        "2",
    ]);
    assert_eq!(code, Some(1), "{stderr}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), before);
    let (code, stdout, _) = run(&["relax", "--check", &model("shrimp_rigid")]);
    assert_eq!(code, Some(4));
    assert!(stdout.contains("hyperstatic"), "{stdout}");
    let (code, stdout, _) = run(&["relax", "--check", &model("shrimp"), "--json"]);
    assert_eq!(code, Some(0));
    let v: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["formula"], "MO = 6*18 - 5*14 - 4*1 - 3*7 - 2*6 = 1");
    assert_eq!(v["valid"], true);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_isostatic_model_has_nothing_to_relax_and_bad_arguments_are_errors() {
    let (code, stdout, _) = run(&["relax", &model("shrimp")]);
    assert_eq!(code, Some(0));
    assert!(stdout.contains("nothing to relax"), "{stdout}");
    for args in [
        vec!["relax", &model("shrimp_rigid"), "--max", "0"],
        vec![
            "relax",
            &model("shrimp_rigid"),
            "--write",
            "/tmp/never.ron",
            "--pick",
            "99",
        ],
    ] {
        let (code, stdout, stderr) = run(&args);
        assert_eq!(code, Some(1), "{args:?}: {stderr}");
        assert!(stdout.is_empty());
    }
    assert!(!std::path::Path::new("/tmp/never.ron").exists());
}

/// `relax --write` without a file edits the model file itself: only the changed `dofs:` and
/// `lateral:` values are replaced, each marked with a comment; every other line (comments,
/// name, description, layout) is kept, and the result is isostatic.
#[test]
fn writing_in_place_keeps_the_file_and_marks_each_change() {
    let dir = std::env::temp_dir().join(format!("qs-relax-in-place-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("rigid.ron");
    let original = std::fs::read_to_string(model("shrimp_rigid")).unwrap();
    std::fs::write(&path, &original).unwrap();
    let p = path.to_str().unwrap();
    let (code, stdout, stderr) = run(&["relax", p, "--write"]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stdout.contains("wrote suggestion 1 into"), "{stdout}");
    let edited = std::fs::read_to_string(&path).unwrap();
    let (old, new): (Vec<&str>, Vec<&str>) = original
        .lines()
        .zip(edited.lines())
        .filter(|(a, b)| a != b)
        .unzip();
    assert_eq!(original.lines().count(), edited.lines().count());
    assert!(!old.is_empty());
    for (a, b) in old.iter().zip(&new) {
        assert!(b.contains("/* relaxed by quasistatic relax: was "), "{b}");
        assert!(
            a.contains("dofs:") || a.contains("lateral:"),
            "an unrelated line changed: {a}"
        );
    }
    // The comments at the top and the name are the designer's still.
    assert_eq!(original.lines().next(), edited.lines().next());
    assert!(edited.contains("name: \"ShrimpRigid\""));
    let (code, stdout, stderr) = run(&["relax", "--check", p]);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The human output states each loop's redundancy once, numbered, and the changes refer to
/// it.
#[test]
fn each_cause_is_stated_once() {
    let (code, stdout, _) = run(&["relax", &model("shrimp_rigid"), "--max", "3"]);
    assert_eq!(code, Some(0));
    let why = stdout.split("why:\n").nth(1).expect("a why section");
    let causes: Vec<&str> = why.lines().take_while(|l| l.starts_with("  [")).collect();
    assert!(causes.len() >= 3, "{stdout}");
    for c in &causes {
        let sentence = c.split("] ").nth(1).unwrap();
        assert_eq!(
            stdout.matches(sentence).count(),
            1,
            "{sentence} is repeated"
        );
    }
    assert!(stdout.contains("frees Rx, Rz [1]"), "{stdout}");
}
