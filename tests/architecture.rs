//! ARCHITECTURE.md's list of crate dependencies is the workspace's, as `cargo metadata` has it:
//! the document stays true when a dependency is added or dropped.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;

/// The list in ARCHITECTURE.md: `- \`crate\`: dep, dep` (short names without the prefix).
fn documented() -> BTreeMap<String, Vec<String>> {
    let text = std::fs::read_to_string("ARCHITECTURE.md").unwrap();
    let mut out = BTreeMap::new();
    for line in text.lines() {
        let Some(rest) = line.strip_prefix("- `quasistatic") else {
            continue;
        };
        let Some((name, deps)) = rest.split_once("`: ") else {
            continue;
        };
        let mut deps: Vec<String> = if deps.trim() == "none" {
            Vec::new()
        } else {
            deps.split(',')
                .map(|d| match d.trim() {
                    "quasistatic" => "quasistatic".to_string(),
                    short => format!("quasistatic-{short}"),
                })
                .collect()
        };
        deps.sort();
        out.insert(format!("quasistatic{name}"), deps);
    }
    out
}

/// The workspace's own dependencies between its crates (normal dependencies only).
fn actual() -> BTreeMap<String, Vec<String>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let output = std::process::Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let mut out = BTreeMap::new();
    for p in v["packages"].as_array().unwrap() {
        let mut deps: Vec<String> = p["dependencies"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|d| d["kind"].is_null())
            .map(|d| d["name"].as_str().unwrap().to_string())
            .filter(|n| n.starts_with("quasistatic"))
            .collect();
        deps.sort();
        out.insert(p["name"].as_str().unwrap().to_string(), deps);
    }
    out
}

#[test]
fn the_architecture_document_lists_the_crate_dependencies_cargo_has() {
    let documented = documented();
    assert!(documented.len() >= 10, "{documented:?}");
    assert_eq!(documented, actual());
}
