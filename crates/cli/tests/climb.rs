//! End-to-end checks of `climb`: the JSON fields issue 9 names, the ordering of the strategies
//! (the exact optimum never needs more friction than a heuristic), `h_max` monotone in the
//! friction coefficient, and bad ranges.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::Value;

mod common;
use common::*;

#[test]
fn climb_json_has_heights_and_h_max_and_the_strategies_are_ordered() {
    let (code, stdout, stderr) = run(&[
        "climb",
        &model("shrimp"),
        "--heights",
        "1r:3r:1r",
        "--mu",
        "0.5,0.8,1.0",
        "--spacing",
        "0.01",
        "--refine",
        "2",
        "--json",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let v: Value = serde_json::from_str(&stdout).unwrap();
    let heights = v["heights"].as_array().unwrap();
    assert_eq!(heights.len(), 3);
    for (k, row) in heights.iter().enumerate() {
        assert!((row["h_over_r"].as_f64().unwrap() - (k + 1) as f64).abs() < 1e-9);
        assert!((row["height"].as_f64().unwrap() - 0.05 * (k + 1) as f64).abs() < 1e-9);
        let exact = row["required_mu"]["exact"].as_f64();
        for other in ["equal_torques", "paper"] {
            let (mu, failure) = (&row["required_mu"][other], &row["failure"][other]);
            assert!(
                mu.is_null() != failure.is_null(),
                "{other}: a value or a reason"
            );
            if let (Some(h), Some(e)) = (mu.as_f64(), exact) {
                assert!(h >= e - 1e-9, "{other} {h} below the exact optimum {e}");
            }
        }
    }
    // The Shrimp climbs one wheel diameter with the exact optimum at mu < 1.
    assert!(heights[1]["required_mu"]["exact"].as_f64().unwrap() < 1.0);
    let h_max = &v["h_max"];
    for strategy in ["equal_torques", "paper", "exact"] {
        let at = |mu: &str| h_max[mu][strategy].as_f64().unwrap();
        assert!(
            at("0.5") <= at("0.8") && at("0.8") <= at("1"),
            "{strategy}: {h_max}"
        );
    }
    assert!(h_max["1"]["exact"].as_f64().unwrap() >= h_max["1"]["equal_torques"].as_f64().unwrap());
}

#[test]
fn bad_climb_arguments_are_errors() {
    let m = model("shrimp");
    for args in [
        vec!["climb", &m, "--heights", "0.2:0.1:0.05"],
        vec!["climb", &m, "--heights", "0.1:0.2:0"],
        vec!["climb", &m, "--heights", "0.1:0.2"],
        vec!["climb", &m, "--heights", "0:0.2:0.1"],
        vec!["climb", &m, "--heights", "1e-4:10:1e-4"],
        vec!["climb", &m, "--mu", "0.5,-1"],
        vec!["climb", &m, "--obstacle", "stairs", "--count", "0"],
    ] {
        let (code, stdout, stderr) = run(&args);
        assert_eq!(code, Some(1), "{args:?}: {stderr}");
        assert!(stdout.is_empty(), "{args:?}");
        assert!(stderr.contains("Error"), "{args:?}: {stderr}");
    }
}

#[test]
fn climb_csv_is_one_row_per_height_and_strategy() {
    let dir = std::env::temp_dir().join(format!("qs-climb-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("envelope.csv");
    let (code, _, stderr) = run(&[
        "climb",
        &model("shrimp"),
        "--heights",
        "1r:2r:1r",
        "--chains",
        "equal_torques,exact",
        "--refine",
        "0",
        "--spacing",
        "0.01",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "height,h_over_r,strategy,required_mu,failure");
    assert_eq!(lines.len(), 5, "{text}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn compare_puts_models_side_by_side() {
    let (code, stdout, stderr) = run(&[
        "compare",
        &model("shrimp"),
        &model("rocker_bogie"),
        "--terrain",
        "ramp:at=-3,length=6,rise=1",
        "--from",
        "0",
        "--to",
        "0.1",
        "--step",
        "0.05",
        "--chains",
        "exact",
        "--json",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let v: Value = serde_json::from_str(&stdout).unwrap();
    let models = v["models"].as_array().unwrap();
    assert_eq!(models.len(), 2);
    let slope = (1.0f64 / 6.0).atan().tan();
    for m in models {
        let mu = m["metrics"]["required_mu_exact"].as_f64().unwrap();
        assert!(
            (mu - slope).abs() < 1e-6,
            "{}: {mu} vs tan(a) = {slope}",
            m["model"]
        );
    }
    let dir = std::env::temp_dir().join(format!("qs-compare-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let prefix = dir.join("both");
    let (code, _, stderr) = run(&[
        "compare",
        &model("shrimp"),
        &model("rocker_bogie"),
        "--heights",
        "1r:2r:1r",
        "--chains",
        "exact",
        "--mu",
        "1",
        "--plot",
        prefix.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let svg = std::fs::read_to_string(dir.join("both.svg")).unwrap();
    assert!(svg.contains("Shrimp") && svg.contains("RockerBogie"));
    std::fs::remove_dir_all(&dir).ok();
    let (code, stdout, stderr) = run(&[
        "compare",
        &model("shrimp"),
        &model("rocker_bogie"),
        "--param",
        "no_such=1",
        "--terrain",
        "flat",
    ]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stdout.is_empty() && stderr.contains("no_such"), "{stderr}");
    let (code, _, _) = run(&["compare", &model("shrimp")]);
    assert_eq!(code, Some(2), "one model is a usage error");
}

#[test]
fn climb_plot_draws_the_envelope() {
    let dir = std::env::temp_dir().join(format!("qs-climb-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let prefix = dir.join("envelope");
    let (code, _, stderr) = run(&[
        "climb",
        &model("shrimp"),
        "--heights",
        "1r:2r:1r",
        "--chains",
        "exact",
        "--refine",
        "0",
        "--spacing",
        "0.01",
        "--plot",
        prefix.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let svg = std::fs::read_to_string(dir.join("envelope.svg")).unwrap();
    assert!(svg.contains("climbing envelope") && svg.contains("obstacle height"));
    assert_eq!(
        &std::fs::read(dir.join("envelope.png")).unwrap()[..4],
        b"\x89PNG"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The friction to drive a path is its supremum: just after a wheel meets an edge (where it
/// peaks) no position needs more than the sweep reports, however close to the event it is
/// placed. Sampled 2^-12 of the spacing after the event, ThreeWheels' sweep missed the peak
/// by 5e-5 relative. At the event the wheel is in the corner, and the figure to drive on is
/// the climbing one (the ground contact released); holding still there needs less.
#[test]
fn the_required_friction_of_a_path_is_its_supremum_at_the_events() {
    let terrain = "step:at=0.8,height=0.02";
    let three_wheels = model("three_wheels");
    let (code, stdout, stderr) = run(&[
        "traverse",
        &three_wheels,
        "--terrain",
        terrain,
        "--from",
        "0",
        "--to",
        "0.9",
        "--step",
        "0.01",
        "--chains",
        "exact",
        "--json",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let v: Value = serde_json::from_str(&stdout).unwrap();
    let required = v["summary"]["climb_mu"]["exact"].as_f64().unwrap();
    let holding = v["summary"]["required_mu"]["exact"].as_f64().unwrap();
    assert!(
        holding <= required,
        "{holding} to hold, {required} to drive"
    );
    let events: Vec<f64> = v["positions"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| {
            p["events"]
                .as_array()
                .unwrap()
                .iter()
                .any(|e| e.as_str().unwrap().contains("jumps just before"))
        })
        .map(|p| p["s"].as_f64().unwrap())
        .collect();
    assert!(events.len() >= 3, "one event per wheel: {events:?}");
    for s in events {
        for offset in [1e-9, 1e-7, 1e-5] {
            let at = format!("{}", s + offset);
            let (code, stdout, stderr) = run(&[
                "place",
                &three_wheels,
                "--terrain",
                terrain,
                "--at",
                &at,
                "--chains",
                "exact",
                "--json",
            ]);
            assert_eq!(code, Some(0), "{stderr}");
            let p: Value = serde_json::from_str(&stdout).unwrap();
            let exact = &p["strategies"]["exact"];
            let passing = if exact["climb"].is_object() {
                &exact["climb"]["required_mu"]
            } else {
                &exact["required_mu"]
            };
            if let Some(mu) = passing.as_f64() {
                assert!(
                    mu <= required * (1.0 + 1e-9),
                    "at s = {at} the rover needs {mu}, above the path's {required}"
                );
            }
        }
    }
}

/// A range of 1e18 positions is refused with the bound named, as `traverse` does (`compare`
/// aborted with a capacity overflow).
#[test]
fn compare_refuses_a_path_of_too_many_positions() {
    let (code, _, stderr) = run(&[
        "compare",
        &model("three_wheels"),
        &model("shrimp"),
        "--terrain",
        "flat",
        "--from",
        "0",
        "--to",
        "1e12",
        "--step",
        "1e-6",
    ]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("more than 1000000"), "{stderr}");
}

/// A repeated `--param` is an error naming both values (the last was kept silently).
#[test]
fn a_repeated_param_is_an_error() {
    let (code, _, stderr) = run(&[
        "optimize",
        &model("three_wheels"),
        "--param",
        "max_trq=1.5",
        "--param",
        "max_trq=2",
    ]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("given twice (1.5 and 2)"), "{stderr}");
}

/// `--view` takes stations of the path: NaN, an infinity or a station far off the path is an
/// error, and no picture is written for it.
#[test]
fn views_off_the_path_are_errors() {
    let dir = std::env::temp_dir().join(format!("qs-view-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let prefix = dir.join("run");
    for bad in ["nan", "inf", "1e9"] {
        let (code, _, stderr) = run(&[
            "traverse",
            &model("three_wheels"),
            "--terrain",
            "flat",
            "--from",
            "0",
            "--to",
            "0.1",
            "--step",
            "0.05",
            "--chains",
            "exact",
            "--plot",
            prefix.to_str().unwrap(),
            "--view",
            bad,
            "--force",
        ]);
        assert_eq!(code, Some(1), "--view {bad}: {stderr}");
        assert!(stderr.contains("--view"), "{stderr}");
        let views = std::fs::read_dir(&dir)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .is_ok_and(|e| e.file_name().to_string_lossy().contains("_view_"))
            })
            .count();
        assert_eq!(views, 0, "--view {bad} wrote a view");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// `grade` names the binding limit: the Shrimp uphill at mu = 0.8 stops at its motor limit
/// (it said `friction`), and with ten times the torque it holds up to atan(0.8), then friction.
#[test]
fn grade_names_the_motor_limit_when_it_binds() {
    let uphill = |extra: &[&str]| {
        let shrimp = model("shrimp");
        let mut args = vec!["grade", shrimp.as_str(), "--mu", "0.8", "--json"];
        args.extend_from_slice(extra);
        let (code, stdout, stderr) = run(&args);
        assert_eq!(code, Some(0), "{stderr}");
        let v: Value = serde_json::from_str(&stdout).unwrap();
        let s = &v["gradeability"][0]["slopes"]["uphill"];
        (
            s["degrees"].as_f64().unwrap(),
            s["limited_by"].as_str().unwrap().to_string(),
        )
    };
    let (limited, why) = uphill(&[]);
    assert_eq!(why, "motor torque limit");
    let (free, why) = uphill(&["--param", "max_trq=50"]);
    assert_eq!(why, "friction");
    assert!((free - 0.8f64.atan().to_degrees()).abs() < 0.01, "{free}");
    assert!(limited < free, "{limited} {free}");
}

/// A station spacing that steps over the contact events is refused with the bound named (at
/// 0.3 m the Shrimp's envelope was 0 everywhere, exit 0), and so is one that would allocate
/// hundreds of millions of positions (1e-9 m allocated 16 GB and aborted).
#[test]
fn a_climb_refuses_a_spacing_too_coarse_or_too_fine() {
    for (spacing, says) in [("0.3", "at most 0.025 m"), ("1e-9", "more than 1000000")] {
        let (code, stdout, stderr) = run(&[
            "climb",
            &model("shrimp"),
            "--heights",
            "1r:1r:1r",
            "--chains",
            "exact",
            "--spacing",
            spacing,
        ]);
        assert_eq!(code, Some(1), "{spacing}: {stdout}{stderr}");
        assert!(stderr.contains(says), "{spacing}: {stderr}");
    }
}

/// The friction to climb does not depend on where the stations fall: at the coarsest spacing
/// allowed and at a fifth of it the Shrimp's requirement over a step of two wheel radii agrees
/// to 1e-3 (a quarter-radius spacing missed the peak by 3.5%, the default one by 6%).
#[test]
fn the_friction_to_climb_does_not_depend_on_the_spacing() {
    let mu = |spacing: &str| {
        let (code, stdout, stderr) = run(&[
            "climb",
            &model("shrimp"),
            "--heights",
            "2r:2r:1r",
            "--chains",
            "exact",
            "--refine",
            "0",
            "--spacing",
            spacing,
            "--json",
        ]);
        assert_eq!(code, Some(0), "{stderr}");
        let v: Value = serde_json::from_str(&stdout).unwrap();
        v["heights"][0]["required_mu"]["exact"].as_f64().unwrap()
    };
    let (coarse, fine) = (mu("0.025"), mu("0.005"));
    assert!(
        (coarse - fine).abs() <= 1e-3 * fine,
        "{coarse} against {fine}"
    );
    assert!(
        fine > 0.58,
        "the peak before the rear wheel tops the step: {fine}"
    );
}
