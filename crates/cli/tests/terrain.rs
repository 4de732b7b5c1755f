//! End-to-end checks of `place` and `traverse`: the JSON fields issue 8 names, planar and
//! spatial vectors, the summary, statuses, and bad arguments that are errors with nothing
//! printed as a result.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::*;

#[test]
fn place_json_is_one_position_with_the_named_fields() {
    let m = model("shrimp");
    let v = json(&["place", &m, "--terrain", "flat", "--at", "0.3", "--json"]);
    assert_eq!(v["s"], 0.3);
    assert_eq!(v["status"], "placed");
    for var in [
        "pitch",
        "roll",
        "fork",
        "bogie_left",
        "delta_front",
        "fork_lower",
    ] {
        assert!(
            v["state"][var].is_number(),
            "state lacks {var}: {}",
            v["state"]
        );
    }
    let body = &v["parts"]["body"];
    assert_eq!(body["rotation"].as_array().unwrap().len(), 3);
    assert_eq!(body["translation"].as_array().unwrap().len(), 3);
    assert!((body["translation"][0].as_f64().unwrap() - 0.3).abs() < 1e-12);
    assert_eq!(
        v["joints"]["fork_upper_pivot"]["origin"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
    let front = &v["contacts"]["contact_front"];
    for key in ["centre", "point"] {
        assert_eq!(front[key].as_array().unwrap().len(), 3, "{key}");
    }
    assert_eq!(front["lifted"], false);
    for chain in ["equal_torques", "paper", "exact"] {
        let s = &v["strategies"][chain];
        assert_eq!(s["status"], "solved", "{chain}: {s}");
        assert!(
            s["max_ratio"].as_f64().unwrap() < 1e-9,
            "{chain} on flat ground"
        );
        assert_eq!(s["torques"].as_object().unwrap().len(), 6);
        assert_eq!(s["normals"].as_object().unwrap().len(), 6);
    }
}

#[test]
fn planar_models_report_x_z_vectors() {
    let m = model("three_wheels");
    let v = json(&[
        "place",
        &m,
        "--terrain",
        "ramp:at=-1,length=4,rise=0.4",
        "--json",
    ]);
    assert_eq!(
        v["contacts"]["contact_rear"]["point"]
            .as_array()
            .unwrap()
            .len(),
        2
    );
    assert_eq!(
        v["parts"]["fork"]["translation"].as_array().unwrap().len(),
        2
    );
    let slope = (0.4f64 / 4.0).atan();
    assert!((v["state"]["pitch"].as_f64().unwrap() - slope).abs() < 1e-9);
}

#[test]
fn traverse_json_has_positions_and_the_required_friction() {
    let m = model("shrimp");
    let v = json(&[
        "traverse",
        &m,
        "--terrain",
        &terrain_file("step_10cm.ron"),
        "--from",
        "-0.2",
        "--to",
        "0.2",
        "--step",
        "0.05",
        "--chains",
        "paper,exact",
        "--json",
    ]);
    let positions = v["positions"].as_array().unwrap();
    // The 9 stations in path order; any other position was added at an event or a peak, and
    // says so.
    let on_grid = |s: f64| ((s + 0.2) / 0.05 - ((s + 0.2) / 0.05).round()).abs() < 1e-9;
    let stations: Vec<f64> = positions
        .iter()
        .map(|p| p["s"].as_f64().unwrap())
        .filter(|&s| on_grid(s))
        .collect();
    assert_eq!(stations.len(), 9, "{stations:?}");
    for (i, s) in stations.iter().enumerate() {
        assert!(
            (s - (-0.2 + 0.05 * i as f64)).abs() < 1e-12,
            "positions in path order"
        );
    }
    let mut worst: f64 = 0.0;
    let mut all = true;
    let mut last = f64::NEG_INFINITY;
    for p in positions {
        let s = p["s"].as_f64().unwrap();
        assert!(s >= last, "positions in path order");
        last = s;
        if !on_grid(s) {
            assert!(!p["events"].as_array().unwrap().is_empty(), "{p}");
        }
        assert!(p["strategies"]["paper"].is_object() || p["status"] != "placed");
        match p["strategies"]["exact"]["required_mu"].as_f64() {
            Some(r) => worst = worst.max(r),
            None => all = false,
        }
    }
    let required = &v["summary"]["required_mu"]["exact"];
    if all {
        assert!((required.as_f64().unwrap() - worst).abs() < 1e-12);
    } else {
        assert!(required.is_null());
    }
    assert!(
        v["summary"]["required_mu"]["paper"].is_number()
            || v["summary"]["required_mu"]["paper"].is_null()
    );
}

#[test]
fn bad_arguments_are_errors_with_nothing_printed() {
    let m = model("three_wheels");
    for args in [
        vec!["place", &m, "--terrain", "stepp:at=1,height=0.1"],
        vec!["place", &m, "--terrain", "step:at=1,height=0.1,widht=2"],
        vec!["place", &m, "--terrain", "flat", "--at", "nan"],
        vec!["place", &m, "--terrain", "flat", "--chains", "exakt"],
        vec!["place", &m, "--terrain", "flat", "--heading", "0.3"],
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
            "0",
        ],
        vec![
            "traverse",
            &m,
            "--terrain",
            "flat",
            "--from",
            "1",
            "--to",
            "0",
            "--step",
            "0.1",
        ],
        vec![
            "traverse",
            &m,
            "--terrain",
            "flat",
            "--from",
            "0",
            "--to",
            "1e9",
            "--step",
            "1e-3",
        ],
    ] {
        let (code, stdout, stderr) = run(&args);
        assert_eq!(code, Some(1), "{args:?}: {stderr}");
        assert!(stdout.is_empty(), "{args:?} printed a result: {stdout}");
        assert!(stderr.contains("Error"), "{args:?}: {stderr}");
    }
}

#[test]
fn a_station_off_a_profile_is_an_error() {
    let m = model("three_wheels");
    let profile = terrain_file("profile.ron");
    let (code, stdout, stderr) = run(&["place", &m, "--terrain", &profile, "--at", "100"]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stdout.is_empty());
    assert!(
        stderr.contains("off") || stderr.contains("outside"),
        "{stderr}"
    );
}

#[test]
fn the_progress_bar_stays_off_a_pipe() {
    let m = model("three_wheels");
    let (code, _, stderr) = run(&[
        "traverse",
        &m,
        "--terrain",
        "flat",
        "--from",
        "0",
        "--to",
        "0.5",
        "--step",
        "0.01",
        "--chains",
        "exact",
    ]);
    assert_eq!(code, Some(0));
    assert!(
        stderr.is_empty(),
        "stderr is not a terminal, yet: {stderr:?}"
    );
}

#[test]
fn a_rover_wider_than_the_height_map_is_an_error_naming_the_wheel() {
    let m = model("shrimp");
    let map = terrain_file("mound.ron");
    let (code, stdout, stderr) =
        run(&["place", &m, "--terrain", &map, "--at", "1.9", "--y", "0.9"]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stdout.is_empty());
    assert!(
        stderr.contains("contact_left") && stderr.contains("off the terrain"),
        "{stderr}"
    );
    // Inside the map the rover stands on the mound, rolled and pitched.
    let v = json(&[
        "place",
        &m,
        "--terrain",
        &map,
        "--at",
        "1.9",
        "--y",
        "0.3",
        "--json",
    ]);
    assert_eq!(v["status"], "placed");
    assert!(v["state"]["roll"].as_f64().unwrap().abs() > 0.01);
    assert!(v["closure_residual"].as_f64().unwrap() < 1e-10);
}

#[test]
fn a_hyperstatic_rover_cannot_be_placed_and_says_why() {
    let m = model("shrimp_rigid");
    let (code, stdout, stderr) = run(&["place", &m, "--terrain", "flat"]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stdout.is_empty());
    assert!(
        stderr.contains("over-determined") && stderr.contains("6 wheels"),
        "{stderr}"
    );
}

#[test]
fn traverse_csv_is_one_row_per_position() {
    let dir = std::env::temp_dir().join(format!("qs-trav-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("path.csv");
    let (code, _, stderr) = run(&[
        "traverse",
        &model("shrimp"),
        "--terrain",
        "step:at=0.5,height=0.05",
        "--from",
        "0",
        "--to",
        "0.4",
        "--step",
        "0.1",
        "--chains",
        "exact",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 6, "{text}");
    let header: Vec<&str> = lines[0].split(',').collect();
    for col in [
        "s",
        "status",
        "static_margin",
        "pitch",
        "fork",
        "exact_max_ratio",
    ] {
        assert!(header.contains(&col), "{col} missing: {}", lines[0]);
    }
    assert!(
        lines
            .iter()
            .skip(1)
            .all(|l| l.split(',').count() == header.len())
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn traverse_plot_writes_the_required_friction_along_the_path() {
    let dir = std::env::temp_dir().join(format!("qs-trav-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let prefix = dir.join("mu");
    let (code, _, stderr) = run(&[
        "traverse",
        &model("shrimp"),
        "--terrain",
        "step:at=0.5,height=0.1",
        "--from",
        "0",
        "--to",
        "0.4",
        "--step",
        "0.05",
        "--chains",
        "equal_torques,exact",
        "--plot",
        prefix.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let svg = std::fs::read_to_string(prefix.with_extension("svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("required friction"));
    let png = std::fs::read(prefix.with_extension("png")).unwrap();
    assert_eq!(&png[..4], b"\x89PNG");
    let stability = std::fs::read_to_string(dir.join("mu_stability.svg")).unwrap();
    assert!(stability.contains("static stability margin"));
    // Again without --force: refused, files kept.
    let (code, _, _) = run(&[
        "traverse",
        &model("shrimp"),
        "--terrain",
        "flat",
        "--from",
        "0",
        "--to",
        "0.1",
        "--step",
        "0.05",
        "--plot",
        prefix.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(1));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn side_views_and_an_animation_of_a_traversal_are_written() {
    let dir = std::env::temp_dir().join(format!("qs-trav-view-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let prefix = dir.join("walk");
    let gif = dir.join("walk.gif");
    let (code, _, stderr) = run(&[
        "traverse",
        &model("rocker_bogie"),
        "--terrain",
        "step:at=0.8,height=0.1",
        "--from",
        "0",
        "--to",
        "0.3",
        "--step",
        "0.1",
        "--chains",
        "exact",
        "--plot",
        prefix.to_str().unwrap(),
        "--view",
        "0.1,0.25",
        "--animate",
        gif.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    for name in [
        "walk_view_0.1.svg",
        "walk_view_0.1.png",
        "walk_view_0.25.svg",
    ] {
        assert!(dir.join(name).exists(), "{name} missing");
    }
    let svg = std::fs::read_to_string(dir.join("walk_view_0.1.svg")).unwrap();
    assert!(svg.contains("RockerBogie at s = 0.100 m"));
    let bytes = std::fs::read(&gif).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
    std::fs::remove_dir_all(&dir).ok();
}
