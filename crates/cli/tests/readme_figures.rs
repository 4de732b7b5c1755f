//! The README's figures are the tool's. Every number of the README that the tool computes
//! sits between markers, `<!-- fig:NAME -->0.59<!-- /fig -->` in the text and whole tables
//! between `<!-- table:NAME -->` and `<!-- /table -->`; this test runs the commands that give
//! them (the binary, from the repository's root, as the README's commands run) and compares.
//! `scripts/readme-figures.sh` writes them (`UPDATE_README=1`), so they cannot go stale.
//!
//! Timings are not among them: the README's speed figures are benchmark measurements
//! (`cargo bench`), given with the machine's load.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// The repository's root, where the README's commands run.
fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// Runs the binary from the repository's root with `--json` and parses its output.
fn json(args: &str) -> Value {
    let mut words: Vec<&str> = args.split_whitespace().collect();
    words.push("--json");
    let out = Command::new(env!("CARGO_BIN_EXE_quasistatic"))
        .args(&words)
        .current_dir(root())
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "quasistatic {args}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("quasistatic {args}: {e}"))
}

/// The number at a JSON pointer (`/summary/climb_mu/exact`).
fn number(v: &Value, pointer: &str) -> f64 {
    v.pointer(pointer)
        .and_then(Value::as_f64)
        .unwrap_or_else(|| panic!("no number at {pointer}"))
}

/// The commands behind the figures, run two at a time (the machine's cores).
fn runs() -> BTreeMap<&'static str, Value> {
    const ENVELOPE: &str =
        "--heights 0.5r:4r:0.5r --refine 5 --mu 0.5,0.8,1.0 --chains equal_torques,exact";
    let commands: Vec<(&str, String)> = vec![
        ("climb_shrimp", format!("climb models/shrimp.ron {ENVELOPE}")),
        ("climb_rocker", format!("climb models/rocker_bogie.ron {ENVELOPE}")),
        ("climb_three", format!("climb models/three_wheels.ron {ENVELOPE}")),
        ("grade_shrimp", "grade models/shrimp.ron --mu 0.5,1.0".into()),
        ("grade_rocker", "grade models/rocker_bogie.ron --mu 0.5,1.0".into()),
        (
            "step_shrimp",
            "traverse models/shrimp.ron --terrain step:at=0.5,height=0.1 --from 0 --to 1 --step 0.01 --chains exact".into(),
        ),
        (
            "stairs_shrimp",
            "traverse models/shrimp.ron --terrain models/terrain/stairs.ron --from 0 --to 2.2 --step 0.01 --chains exact".into(),
        ),
        (
            "step_rocker",
            "traverse models/rocker_bogie.ron --terrain step:at=0.5,height=0.1 --from 0 --to 1.1 --step 0.01 --chains exact".into(),
        ),
        (
            "ramp_shrimp",
            "place models/shrimp.ron --terrain models/terrain/ramp_20deg.ron --at 1.0 --chains exact".into(),
        ),
        (
            "ramp_rocker",
            "place models/rocker_bogie.ron --terrain models/terrain/ramp_20deg.ron --at 1.0 --chains exact".into(),
        ),
        (
            "ramp_three",
            "place models/three_wheels.ron --terrain models/terrain/ramp_20deg.ron --at 0.7 --chains exact".into(),
        ),
        (
            "corner_shrimp",
            "place models/shrimp.ron --terrain step:at=0.5,height=0.1 --at 0.2 --chains exact".into(),
        ),
        (
            "one_side_rocker",
            "place models/rocker_bogie.ron --terrain step:at=0.55,height=0.05,y_min=0,y_max=1 --at 0.08 --chains paper,exact".into(),
        ),
    ];
    let (a, b): (Vec<_>, Vec<_>) = commands
        .into_iter()
        .enumerate()
        .partition(|(k, _)| k % 2 == 0);
    let run_all = |list: Vec<(usize, (&'static str, String))>| {
        list.into_iter()
            .map(|(_, (name, args))| (name, json(&args)))
            .collect::<Vec<_>>()
    };
    std::thread::scope(|s| {
        let other = s.spawn(|| run_all(b));
        let mut all = run_all(a);
        all.extend(other.join().unwrap());
        all.into_iter().collect()
    })
}

/// The climbing envelopes as the README's table: the largest height climbed per model,
/// strategy and friction coefficient (`0` below the first height, `(4r)` at the top).
fn climb_table(runs: &BTreeMap<&str, Value>) -> String {
    let mut rows = vec![
        "| model (wheel radius) | strategy | mu = 0.5 | mu = 0.8 | mu = 1.0 |".to_string(),
        "|---|---|---|---|---|".to_string(),
    ];
    for (run, label) in [
        ("climb_shrimp", "Shrimp"),
        ("climb_rocker", "rocker-bogie"),
        ("climb_three", "ThreeWheels"),
    ] {
        let v = &runs[run];
        let radius = number(v, "/radius");
        let top = 4.0 * radius;
        let cells = |chain: &str| -> Vec<String> {
            ["0.5", "0.8", "1"]
                .iter()
                .map(|mu| {
                    let h = number(v, &format!("/h_max/{mu}/{chain}"));
                    if h == 0.0 {
                        "0".to_string()
                    } else if h >= top * (1.0 - 1e-9) {
                        format!("{h:.2} (4r)")
                    } else {
                        format!("{h:.3}")
                    }
                })
                .collect()
        };
        let (equal, exact) = (cells("equal_torques"), cells("exact"));
        let first = format!("{label} ({radius:.2} m)");
        if equal == exact {
            rows.push(format!("| {first} | either | {} |", exact.join(" | ")));
        } else {
            rows.push(format!(
                "| {first} | equal torques | {} |",
                equal.join(" | ")
            ));
            rows.push(format!(
                "| {label} | exact optimum | {} |",
                exact.join(" | ")
            ));
        }
    }
    rows.join("\n")
}

/// The gradeability of the Shrimp and the rocker-bogie as the README's table.
fn grade_table(runs: &BTreeMap<&str, Value>) -> String {
    let mut rows = vec![
        "| model | mu | uphill | downhill | cross | tip-over up / down / across |".to_string(),
        "|---|---|---|---|---|---|".to_string(),
    ];
    for (run, label) in [("grade_shrimp", "Shrimp"), ("grade_rocker", "rocker-bogie")] {
        let v = &runs[run];
        let per = v["gradeability"].as_array().expect("gradeability");
        for (k, g) in per.iter().enumerate() {
            let deg = |dir: &str| number(g, &format!("/slopes/{dir}/degrees"));
            let tip = if k == 0 {
                format!(
                    " {:.1}° / {:.1}° / {:.1}° ",
                    number(v, "/tip_over/uphill"),
                    number(v, "/tip_over/downhill"),
                    number(v, "/tip_over/cross_left_down")
                        .min(number(v, "/tip_over/cross_right_down"))
                )
            } else {
                " ".to_string()
            };
            rows.push(format!(
                "| {label} | {:.1} | {:.1}° | {:.1}° | {:.1}° |{tip}|",
                number(g, "/mu"),
                deg("uphill"),
                deg("downhill"),
                deg("cross_left_down").min(deg("cross_right_down")),
            ));
        }
    }
    rows.join("\n")
}

/// Every figure by name, as the README prints it.
fn figures() -> BTreeMap<String, String> {
    let runs = runs();
    let mut f = BTreeMap::new();
    let mut put = |name: &str, text: String| {
        f.insert(name.to_string(), text);
    };
    put("climb-table", climb_table(&runs));
    put("grade-table", grade_table(&runs));
    let row = |run: &str, h_over_r: f64, chain: &str| {
        let heights = runs[run]["heights"].as_array().expect("heights");
        let row = heights
            .iter()
            .find(|r| (number(r, "/h_over_r") - h_over_r).abs() < 1e-9)
            .expect("the height is in the range");
        number(row, &format!("/required_mu/{chain}"))
    };
    put(
        "shrimp-1r-equal-mu",
        format!("{:.1}", row("climb_shrimp", 1.0, "equal_torques")),
    );
    put(
        "shrimp-1r-exact-mu",
        format!("{:.2}", row("climb_shrimp", 1.0, "exact")),
    );
    put(
        "shrimp-2r-exact-mu",
        format!("{:.4}", row("climb_shrimp", 2.0, "exact")),
    );
    put(
        "shrimp-step-mu",
        format!(
            "{:.2}",
            number(&runs["step_shrimp"], "/summary/climb_mu/exact")
        ),
    );
    put(
        "shrimp-stairs-mu",
        format!(
            "{:.2}",
            number(&runs["stairs_shrimp"], "/summary/climb_mu/exact")
        ),
    );
    put(
        "rocker-step-hold-mu",
        format!(
            "{:.2}",
            number(&runs["step_rocker"], "/summary/required_mu/exact")
        ),
    );
    put(
        "rocker-step-climb-mu",
        format!(
            "{:.2}",
            number(&runs["step_rocker"], "/summary/climb_mu/exact")
        ),
    );
    // Every rover wholly on the ramp needs tan 20 degrees; the README says so once.
    let ramp: Vec<f64> = ["ramp_shrimp", "ramp_rocker", "ramp_three"]
        .iter()
        .map(|r| number(&runs[r], "/strategies/exact/required_mu"))
        .collect();
    let tan = 20f64.to_radians().tan();
    assert!(
        ramp.iter().all(|m| (m - tan).abs() < 1e-6),
        "on the 20 degree ramp the rovers need {ramp:?}, not tan 20 deg = {tan}"
    );
    put("ramp-mu", format!("{:.3}", ramp[0]));
    let corner = &runs["corner_shrimp"];
    put(
        "corner-hold-mu",
        format!("{:.4}", number(corner, "/strategies/exact/required_mu")),
    );
    put(
        "corner-climb-mu",
        format!(
            "{:.4}",
            number(corner, "/strategies/exact/climb/required_mu")
        ),
    );
    let side = &runs["one_side_rocker"];
    put(
        "one-side-paper-ratio",
        format!("{:.3}", number(side, "/strategies/paper/max_ratio")),
    );
    put(
        "one-side-paper-mu",
        format!("{:.3}", number(side, "/strategies/paper/required_mu")),
    );
    put(
        "one-side-exact-mu",
        format!("{:.4}", number(side, "/strategies/exact/required_mu")),
    );
    f
}

/// `readme` with every marked figure replaced by its value; every marker must name a figure
/// and every figure must be marked.
fn render(readme: &str, figures: &BTreeMap<String, String>) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = readme;
    let mut seen = Vec::new();
    while let Some(start) = rest.find("<!-- ") {
        let after = &rest[start + 5..];
        let (kind, close) = if after.starts_with("fig:") {
            ("fig:", "<!-- /fig -->")
        } else if after.starts_with("table:") {
            ("table:", "<!-- /table -->")
        } else {
            out.push_str(&rest[..start + 5]);
            rest = after;
            continue;
        };
        let name_end = after.find(" -->").ok_or("an unclosed marker")?;
        let name = &after[kind.len()..name_end];
        let body_start = start + 5 + name_end + 4;
        let body_len = rest[body_start..]
            .find(close)
            .ok_or_else(|| format!("marker `{name}` has no `{close}`"))?;
        let value = figures
            .get(name)
            .ok_or_else(|| format!("the README marks `{name}`, which is no figure of this test"))?;
        out.push_str(&rest[..body_start]);
        if kind == "table:" {
            out.push('\n');
            out.push_str(value);
            out.push('\n');
        } else {
            out.push_str(value);
        }
        out.push_str(close);
        rest = &rest[body_start + body_len + close.len()..];
        seen.push(name.to_string());
    }
    out.push_str(rest);
    if let Some(missing) = figures.keys().find(|k| !seen.contains(k)) {
        return Err(format!(
            "the figure `{missing}` is not marked in the README"
        ));
    }
    Ok(out)
}

#[test]
fn every_figure_in_the_readme_is_what_the_tool_prints() {
    let path = root().join("README.md");
    let readme = std::fs::read_to_string(&path).unwrap();
    let figures = figures();
    let rendered = render(&readme, &figures).unwrap_or_else(|e| panic!("{e}"));
    if std::env::var_os("UPDATE_README").is_some() {
        std::fs::write(&path, &rendered).unwrap();
        return;
    }
    let stale: Vec<String> = readme
        .lines()
        .zip(rendered.lines())
        .filter(|(a, b)| a != b)
        .map(|(a, b)| format!("  README: {a}\n  tool:   {b}"))
        .collect();
    assert!(
        stale.is_empty() && readme == rendered,
        "the README's figures are stale (run scripts/readme-figures.sh):\n{}",
        stale.join("\n")
    );
}

#[test]
fn markers_are_replaced_and_checked() {
    let figures: BTreeMap<String, String> = [("a".to_string(), "1.5".to_string())].into();
    let text = "x <!-- fig:a -->0.9<!-- /fig --> y <!-- other --> z";
    assert_eq!(
        render(text, &figures).unwrap(),
        "x <!-- fig:a -->1.5<!-- /fig --> y <!-- other --> z"
    );
    assert!(render("<!-- fig:b -->1<!-- /fig -->", &figures).is_err());
    assert!(render("no markers", &figures).is_err());
}
