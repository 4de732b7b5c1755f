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

/// The modules of a crate's `src`, by path (`stages::level`; the root is ``), with their
/// text up to the first `#[cfg(test)]` and without comment lines.
fn modules(src: &std::path::Path) -> BTreeMap<String, String> {
    fn walk(dir: &std::path::Path, prefix: &[String], out: &mut BTreeMap<String, String>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let stem = path.file_stem().unwrap().to_string_lossy().to_string();
            if path.is_dir() {
                let mut p = prefix.to_vec();
                p.push(stem);
                walk(&path, &p, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let mut p = prefix.to_vec();
                if stem != "mod" && stem != "lib" {
                    p.push(stem);
                }
                let text = std::fs::read_to_string(&path).unwrap();
                let text = text.split("#[cfg(test)]").next().unwrap_or_default();
                let code: Vec<&str> = text
                    .lines()
                    .filter(|l| !l.trim_start().starts_with("//"))
                    .collect();
                out.insert(p.join("::"), code.join("\n"));
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(src, &[], &mut out);
    out
}

/// The modules each module refers to by `crate::` or `super::` paths (the longest prefix of
/// the path that is a module), the root excluded.
fn module_edges(
    mods: &BTreeMap<String, String>,
) -> BTreeMap<String, std::collections::BTreeSet<String>> {
    let ident = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == ':';
    let mut edges = BTreeMap::new();
    for (m, text) in mods {
        let parts: Vec<&str> = m.split("::").filter(|s| !s.is_empty()).collect();
        let mut out = std::collections::BTreeSet::new();
        for (base, start) in [("crate::", true), ("super::", false)] {
            for (i, _) in text.match_indices(base) {
                if text[..i].ends_with(|c: char| c.is_ascii_alphanumeric() || c == '_') {
                    continue;
                }
                let rest = &text[i + base.len()..];
                let path: String = rest.chars().take_while(|&c| ident(c)).collect();
                let segs: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
                let cur: Vec<&str> = if start {
                    Vec::new()
                } else {
                    parts[..parts.len().saturating_sub(1)].to_vec()
                };
                let target = (1..=segs.len()).rev().find_map(|k| {
                    let cand = [cur.clone(), segs[..k].to_vec()].concat().join("::");
                    mods.contains_key(&cand).then_some(cand)
                });
                if let Some(t) = target.filter(|t| t != m && !t.is_empty()) {
                    out.insert(t);
                }
            }
        }
        edges.insert(m.clone(), out);
    }
    edges
}

/// What two modules of a crate share lives in a third that both import: no crate's modules
/// refer to each other in a cycle (they did: `dofs` and `schema`, `stages::level` and
/// `stages::simplex`, `lift` and `traverse`, `build`, `shorthand` and `terrain`, and once
/// `shape`, `blocks`, `contact` and `terrain`).
#[test]
fn no_crate_has_a_cycle_of_modules() {
    let mut cycles = Vec::new();
    let mut crates: Vec<std::path::PathBuf> = std::fs::read_dir("crates")
        .unwrap()
        .map(|e| e.unwrap().path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    crates.push("src".into());
    for src in crates {
        let edges = module_edges(&modules(&src));
        // A module is on a cycle when it reaches itself.
        for start in edges.keys() {
            let mut seen = std::collections::BTreeSet::new();
            let mut todo: Vec<&String> = edges[start].iter().collect();
            while let Some(m) = todo.pop() {
                if m == start {
                    cycles.push(format!("{}: {start}", src.display()));
                    break;
                }
                if seen.insert(m.clone()) {
                    todo.extend(edges.get(m).into_iter().flatten());
                }
            }
        }
    }
    assert!(cycles.is_empty(), "modules on a cycle: {cycles:#?}");
}

/// A reader holds a file in mind: no source file is longer than 800 lines.
#[test]
fn no_source_file_is_longer_than_800_lines() {
    fn walk(dir: &std::path::Path, long: &mut Vec<String>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, long);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let lines = std::fs::read_to_string(&path).unwrap().lines().count();
                if lines > 800 {
                    long.push(format!("{}: {lines} lines", path.display()));
                }
            }
        }
    }
    let mut long = Vec::new();
    for dir in ["crates", "src", "tests", "examples", "benches"] {
        walk(std::path::Path::new(dir), &mut long);
    }
    assert!(long.is_empty(), "split these by responsibility: {long:#?}");
}
