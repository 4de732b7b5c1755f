//! `sweep_with_events`: over a step the sweep adds the positions where each wheel meets the
//! edge, keeps every station and the path order, and every solved position loads each of
//! its contacts with at least the lift-off `n_min`.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic_capability::sweep_with_events;
use quasistatic_model::Model;
use quasistatic_placement::{
    LiftCache, NamedChain, Path, PositionReport, Rover, StrategyReport, StrategyStatus, Traversal,
    TraverseReport,
};
use quasistatic_statics::ReductionPlan;
use quasistatic_terrain::Terrain;

fn model(name: &str) -> Model {
    let path = format!("{}/../../models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
    quasistatic_model::load_file(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The exact and the paper's chains, as the sweeps run them.
fn chains() -> Vec<NamedChain> {
    vec![NamedChain::exact(), NamedChain::paper()]
}

/// The sweep of `name` over a step of `height` at x = 0 along `path`, with events; also the
/// lift-off `n_min` of the traversal.
fn sweep(name: &str, height: f64, path: Path) -> (TraverseReport, f64, Vec<f64>) {
    let m = model(name);
    let plan = ReductionPlan::new(&m);
    let rover = Rover::new(&m).unwrap();
    let terrain = Terrain::step(0.0, height).unwrap();
    let chains = chains();
    let lifts = LiftCache::new();
    let t = Traversal::new(
        &m,
        &plan,
        &rover,
        &terrain,
        &chains,
        &lifts,
        Default::default(),
    );
    let stations = path.stations();
    let report = sweep_with_events(&t, &stations, &|| {}).unwrap();
    (
        report,
        t.lift_n_min(),
        stations.iter().map(|s| s.x).collect(),
    )
}

fn is_station(xs: &[f64], s: f64) -> bool {
    xs.contains(&s)
}

/// ThreeWheels (planar, radius r = 0.1 m) over a step of h = 0.025 m, stations every 0.01 m.
/// A wheel meets the edge when it touches the ground and the edge at once, its centre at
/// `x = -sqrt(2 r h - h^2)`, 0.0661 m before the face: between stations for all three wheels.
/// The sweep keeps every station, sorted by s, and adds for each wheel the position just
/// after its contact point jumps to the edge: the contact point at the edge (0, h) within
/// 1e-9 m, the centre one radius from the ground and from the edge within 1e-6 m.
#[test]
fn sweep_with_events_adds_the_position_where_each_wheel_meets_the_edge() {
    let (r, h) = (0.1, 0.025);
    let (report, _, xs) = sweep("three_wheels", h, Path::new(-0.8, 0.2, 0.01).unwrap());
    assert_eq!(xs.len(), 101);
    assert!(
        report.positions.len() > xs.len(),
        "{} positions for {} stations",
        report.positions.len(),
        xs.len()
    );
    for w in report.positions.windows(2) {
        assert!(w[0].s <= w[1].s, "not sorted: {} before {}", w[0].s, w[1].s);
    }
    for x in &xs {
        assert!(
            report.positions.iter().any(|p| p.s == *x),
            "station {x} missing"
        );
    }
    let centre_x = -(2.0 * r * h - h * h).sqrt();
    for wheel in ["contact_front", "contact_middle", "contact_rear"] {
        let at_edge = |p: &&PositionReport| {
            let c = &p.contacts[wheel];
            (c.point[0]).abs() < 1e-9 && (c.point[1] - h).abs() < 1e-9
        };
        let added: Vec<&PositionReport> = report
            .positions
            .iter()
            .filter(|p| !is_station(&xs, p.s))
            .filter(|p| p.events.iter().any(|e| e.contains("jumps just before")))
            .filter(at_edge)
            .collect();
        let first = added
            .first()
            .unwrap_or_else(|| panic!("{wheel}: no added position at the edge"));
        let c = &first.contacts[wheel];
        assert!(
            (c.centre[0] - centre_x).abs() < 1e-6 && (c.centre[1] - r).abs() < 1e-6,
            "{wheel} at s = {}: centre {:?}, expected [{centre_x}, {r}]",
            first.s,
            c.centre
        );
        // It lies between two stations, the earlier of which has the wheel on the ground.
        let before = xs.iter().rev().find(|x| **x < first.s).unwrap();
        let p = report.positions.iter().find(|p| p.s == *before).unwrap();
        assert!(
            p.contacts[wheel].point[1].abs() < 1e-9,
            "{wheel} at the station {before} before the event is not on the ground"
        );
    }
}

/// Normal forces of a solved strategy report: every contact of the position that carries
/// the rover appears, no lifted one, and each is at least `n_min` (relative slack 1e-6).
fn check_normals(p: &PositionReport, name: &str, s: &StrategyReport, n_min: f64) {
    for (contact, pose) in &p.contacts {
        assert_eq!(
            s.normals.contains_key(contact),
            !pose.lifted,
            "s = {}, {name}: {contact} (lifted: {})",
            p.s,
            pose.lifted
        );
    }
    for (contact, n) in &s.normals {
        assert!(
            *n >= n_min * (1.0 - 1e-6),
            "s = {}, {name}: N at {contact} = {n} < n_min {n_min}",
            p.s
        );
    }
}

/// Over a step of one wheel radius the Shrimp's wheels meet the face, sit in the corner and
/// roll onto the top; at every position where a strategy is solved, holding still or in the
/// climbing configuration, every contact carries at least the traversal's lift-off `n_min`
/// (the smallest of the chains', 0.01 N).
#[test]
fn every_solved_position_of_an_event_sweep_loads_each_contact_with_at_least_n_min() {
    let (report, n_min, xs) = sweep("shrimp", 0.05, Path::new(-0.35, 0.35, 0.02).unwrap());
    assert_eq!(n_min, 0.01);
    assert!(report.positions.len() > xs.len());
    let (mut solved, mut climbing) = (0, 0);
    for p in &report.positions {
        for (name, s) in &p.strategies {
            if s.status == StrategyStatus::Solved {
                check_normals(p, name, s, n_min);
                solved += 1;
            }
            if let Some(c) = &s.climb
                && c.status == StrategyStatus::Solved
            {
                for (contact, n) in &c.normals {
                    assert!(
                        *n >= n_min * (1.0 - 1e-6),
                        "s = {}, {name} climbing: N at {contact} = {n} < n_min {n_min}",
                        p.s
                    );
                }
                climbing += 1;
            }
        }
    }
    assert!(
        solved >= report.positions.len(),
        "only {solved} solved strategy reports over {} positions",
        report.positions.len()
    );
    assert!(climbing > 0, "no wheel was ever in the corner");
}

/// The exact chain minimises the required friction over every admissible set of torques, so
/// wherever the paper's chain is solved at a position of the sweep (holding still, or in the
/// climbing configuration), the exact chain is solved too and needs no more friction
/// (relative slack 1e-9). Regression: at the event position s = 0.05182458... (both rear
/// bogie wheels just touching the edge, at two points each) the exact stage started from a
/// simplex vertex the LP called optimal but that violated the constraints, and ended
/// `failed` at 1000 where the paper's chain needs 0.994.
#[test]
fn exact_chain_is_solved_wherever_the_paper_chain_is_along_an_event_sweep() {
    let (report, _, _) = sweep("shrimp", 0.05, Path::new(-0.35, 0.35, 0.02).unwrap());
    let mut failures = Vec::new();
    for p in &report.positions {
        let (exact, paper) = (&p.strategies["exact"], &p.strategies["paper"]);
        let mut figures = vec![("holding", exact, paper)];
        if let (Some(e), Some(q)) = (&exact.climb, &paper.climb) {
            figures.push(("climbing", e, q));
        }
        for (what, e, q) in figures {
            let Some(heuristic) = q.required_mu else {
                continue;
            };
            match e.required_mu {
                Some(m) if m <= heuristic * (1.0 + 1e-9) => {}
                other => failures.push(format!(
                    "s = {:?} {what}: exact {:?} ({other:?}), paper {heuristic}",
                    p.s, e.status
                )),
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(report.summary.required_mu["exact"].is_some());
}

/// A symmetric rover meets a step square-on: the wheels of each left/right pair reach their
/// corners at the same station, so the position just after the event has both in the corner
/// (the bisection stops where the first enters the touching band, at its edge; the position
/// is placed half a band further, inside it for both). Before, one of a pair was in the
/// corner and its twin on the ground by rounding, and the rocker-bogie's climbing figure at
/// its rear wheels' corner went from 0.93 to 0.66 with the station spacing.
#[test]
fn the_wheels_of_a_symmetric_pair_reach_their_corners_together() {
    for (name, from, to, spacing) in [
        ("rocker_bogie", -1.2, 0.6, 0.01),
        ("rocker_bogie", -1.2, 0.6, 0.013),
        ("shrimp", -0.4, 0.4, 0.005),
    ] {
        let (report, _, _) = sweep(name, 0.1, Path::new(from, to, spacing).unwrap());
        let mut corners = 0;
        for p in &report.positions {
            let Some(climb) = &p.climb else { continue };
            corners += 1;
            for c in &climb.corners {
                let twin = if let Some(side) = c.strip_prefix("contact_left_") {
                    format!("contact_right_{side}")
                } else if let Some(side) = c.strip_prefix("contact_right_") {
                    format!("contact_left_{side}")
                } else {
                    continue;
                };
                assert!(
                    climb.corners.contains(&twin),
                    "{name} (spacing {spacing}) at s = {}: {c} in its corner without {twin}: {:?}",
                    p.s,
                    climb.corners
                );
            }
        }
        assert!(corners > 0, "{name}: no corner position");
    }
}
