//! The pictures of the shipped models read by their SVG geometry: the Shrimp on a step and on
//! a step under one side (outlines closed without reversals, wheels round, a front view, the
//! event lines at the step's edge) and a climbing envelope whose failing strategy is marked.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::svg::{Px, Svg, bounds, inside, turns};
use common::*;

const FRAME: &str = "#5A5A5A";
const PART: &str = "#282828";
const WHEEL: &str = "#1E5AA0";
const EVENT: &str = "#C83C3C";
const GROUND: &str = "#785A32";
const FAR_GROUND: &str = "#C8AF8C";

fn dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("qs-pictures-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Traverses `terrain` with the Shrimp, drawing the path and a view at 0.45.
fn shrimp_on(terrain: &str, dir: &std::path::Path) {
    let prefix = dir.join("shrimp");
    let (code, _, stderr) = run(&[
        "traverse",
        &model("shrimp"),
        "--terrain",
        terrain,
        "--from",
        "0.3",
        "--to",
        "0.6",
        "--step",
        "0.05",
        "--chains",
        "exact",
        "--plot",
        prefix.to_str().unwrap(),
        "--view",
        "0.45",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
}

/// The part outlines are closed and nowhere turn back; the wheels of the side view are
/// circles of one size (equal scales); every polyline is inside a frame.
fn assert_view_reads(svg: &Svg) {
    let frames = svg.frames(FRAME);
    assert_eq!(frames.len(), 2, "a side and a front view");
    for p in svg.all("polyline").map(|e| e.points()) {
        assert!(frames.iter().any(|f| inside(&p, *f, 6.0)), "outside: {p:?}");
    }
    let outlines = svg.polylines(PART);
    assert!(outlines.len() >= 5);
    for p in &outlines {
        assert_eq!(p.first(), p.last(), "not closed: {p:?}");
        let worst = turns(p).into_iter().fold(0.0, f64::max);
        assert!(worst < 90.0, "turns back by {worst} degrees: {p:?}");
    }
    let side = frames[0];
    let round: Vec<(f64, f64)> = svg
        .polylines(WHEEL)
        .iter()
        .filter(|p| inside(p, side, 1.0))
        .map(|p| bounds(p))
        .map(|b| (b.2 - b.0, b.3 - b.1))
        .collect();
    assert_eq!(round.len(), 6, "{round:?}");
    for (w, h) in &round {
        assert!(
            (w - h).abs() <= 2.0 && (w - round[0].0).abs() <= 2.0,
            "{round:?}"
        );
    }
}

/// The x of the steep jumps of a polyline (a step's face, between two samples of the
/// profile a few pixels apart).
fn jumps(p: &[Px]) -> Vec<f64> {
    p.windows(2)
        .filter(|w| (w[0].0 - w[1].0).abs() <= 3.0 && (w[0].1 - w[1].1).abs() > 5.0)
        .map(|w| 0.5 * (w[0].0 + w[1].0))
        .collect()
}

#[test]
fn shrimp_on_a_step_reads_correctly() {
    let d = dir("step");
    shrimp_on("step:at=0.5,height=0.1", &d);
    assert_view_reads(&Svg::read(&d.join("shrimp_view_0.45.svg")));
    // On the terrain panel, the event lines stand at the step's edge.
    let path = Svg::read(&d.join("shrimp.svg"));
    let frames = path.frames(FRAME);
    assert_eq!(frames.len(), 2);
    let lower = frames[1];
    let edge = path
        .polylines(GROUND)
        .iter()
        .filter(|p| inside(p, lower, 1.0))
        .flat_map(|p| jumps(p))
        .collect::<Vec<_>>();
    assert_eq!(edge.len(), 1, "{edge:?}");
    let events: Vec<f64> = path
        .polylines(EVENT)
        .iter()
        .filter(|p| inside(p, lower, 1.0))
        .map(|p| p[0].0)
        .collect();
    assert!(!events.is_empty());
    for x in events {
        assert!(
            (x - edge[0]).abs() <= 2.0,
            "an event at {x}, the edge at {}",
            edge[0]
        );
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn shrimp_on_a_step_under_one_side_shows_both_sides() {
    let d = dir("one-side");
    shrimp_on("step:at=0.5,height=0.1,y_min=0,y_max=1", &d);
    let view = Svg::read(&d.join("shrimp_view_0.45.svg"));
    assert_view_reads(&view);
    // The far (left) side's ground, with the step, behind the near side's flat ground.
    let frames = view.frames(FRAME);
    let far: Vec<Vec<Px>> = view
        .polylines(FAR_GROUND)
        .into_iter()
        .filter(|p| inside(p, frames[0], 1.0))
        .collect();
    assert!(far.iter().any(|p| !jumps(p).is_empty()), "{far:?}");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn climbing_envelope_marks_where_a_strategy_fails() {
    let d = dir("envelope");
    let prefix = d.join("envelope");
    let (code, _, stderr) = run(&[
        "climb",
        &model("rocker_bogie"),
        "--heights",
        "1r:2r:1r",
        "--chains",
        "exact,equal_torques",
        "--refine",
        "0",
        "--spacing",
        "0.01",
        "--plot",
        prefix.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let svg = Svg::read(&d.join("envelope.svg"));
    let texts = svg.texts();
    assert!(
        texts
            .iter()
            .any(|t| t.starts_with("equal_torques ends at 0.1")),
        "{texts:?}"
    );
    // The cross in the chart: two 3-pixel strokes inside the frame.
    let frame = svg.frames(FRAME)[0];
    let crosses = svg
        .all("polyline")
        .filter(|e| e.attr("stroke-width") == Some("3") && inside(&e.points(), frame, 6.0))
        .count();
    assert!(crosses >= 2, "{crosses}");
    std::fs::remove_dir_all(&d).ok();
}
