//! A wheel in a step's corner (issue 20, part 3): it touches the ground and the face at once,
//! both points enter the statics (holding still), and the climbing figure releases the ground
//! contact. Placement kept only the face and so assumed the ground's normal force zero, the
//! moment of lift-off: the rover then held only under the climbing torques.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use quasistatic::optimize::{Chain, ChainStatus};
use quasistatic::placement::{
    LiftCache, PositionReport, PositionStatus, Rover, Station, StrategyStatus, Traversal,
    TraverseReport, place,
};
use quasistatic::terrain::Terrain;
use quasistatic::{NamedChain, Pipeline};
use std::path::Path;

const SHRIMP_STEP: &str = "step:at=0.5,height=0.1";

fn pipeline(name: &str) -> Pipeline {
    Pipeline::load(format!("models/{name}.ron")).unwrap()
}

fn terrain(arg: &str) -> Terrain {
    Terrain::parse_arg(arg, Path::new(".")).unwrap()
}

/// The exact chain (minimising the friction cone, as the command line's) and the paper's at
/// `xs` along `ground`.
fn sweep(p: &Pipeline, ground: &Terrain, xs: &[f64]) -> TraverseReport {
    let chains = [NamedChain::exact(), NamedChain::paper()];
    common::sweep_chains(p, ground, &chains, xs.iter().copied())
}

fn shrimp_in_the_corner() -> (Pipeline, PositionReport) {
    let p = pipeline("shrimp");
    let report = sweep(&p, &terrain(SHRIMP_STEP), &[0.2]);
    let position = report.positions.into_iter().next().unwrap();
    (p, position)
}

/// The Shrimp's front wheel at the foot of a step touches the face and the ground: the
/// position has both points, the face as the wheel's contact and the ground as its second
/// point, and two figures per chain, the one to hold still no larger than the one to climb.
#[test]
fn a_wheel_in_a_corner_has_both_points_and_two_figures() {
    let (_, position) = shrimp_in_the_corner();
    assert_eq!(
        position.status,
        PositionStatus::Placed,
        "{:?}",
        position.message
    );
    let climb = position.climb.as_ref().expect("a climbing configuration");
    assert_eq!(climb.corners, ["contact_front"]);
    assert!(climb.lifted.is_empty(), "{:?}", climb.lifted);
    let front = &position.contacts["contact_front"];
    let behind = front.behind.as_ref().expect("the second point");
    assert!(
        (front.angle - std::f64::consts::FRAC_PI_2).abs() < 1e-6,
        "the face ahead"
    );
    assert!(behind.angle.abs() < 1e-6, "the ground below");
    assert_eq!(behind.contact.as_deref(), Some("contact_front_behind"));
    for (name, s) in &position.strategies {
        assert_eq!(s.status, StrategyStatus::Solved, "{name}: {:?}", s.message);
        assert!(s.normals.contains_key("contact_front_behind"), "{name}");
        let c = s.climb.as_ref().expect("the climbing figure");
        assert_eq!(c.status, StrategyStatus::Solved, "{name}: {:?}", c.message);
        assert!(!c.normals.contains_key("contact_front_behind"), "{name}");
        let (hold, to_climb) = (s.required_mu.unwrap(), c.required_mu.unwrap());
        assert!(hold.is_finite() && to_climb.is_finite());
        if name == "exact" {
            // Holding may use the ground as climbing cannot (up to the n_min the ground
            // contact must carry).
            assert!(
                hold <= to_climb * (1.0 + 1e-3),
                "{name}: {hold} to hold, {to_climb} to climb"
            );
            // The face alone lifts the wheel: it carries the wheel's share of the weight.
            assert!(c.normals["contact_front"] > 1.0, "{:?}", c.normals);
        }
        assert_eq!(s.passing_mu(), Some(to_climb));
    }
}

/// Holding still on both points is a verified equilibrium of the model with the second
/// contact: the full per-part residual with the internal forces recovered, the limits and
/// `N_i >= n_min`; the traversal's numbers are those of that model's own optimisation.
#[test]
fn holding_still_in_a_corner_is_an_equilibrium_of_both_contacts() {
    let (p, position) = shrimp_in_the_corner();
    let rover = Rover::new(p.model()).unwrap();
    let ground = terrain(SHRIMP_STEP);
    let placed = place(
        p.model(),
        &rover,
        &ground,
        Station {
            x: 0.2,
            ..Default::default()
        },
        None,
    )
    .unwrap();
    let lifts = LiftCache::new();
    let sub = lifts
        .get(p.model(), &[], &["contact_front".to_string()])
        .unwrap();
    let two = Pipeline::new(sub.model.clone());
    let state = sub.state(&placed);
    let chain = NamedChain::exact().chain;
    let report = two.optimize(&state, &chain).unwrap();
    assert_eq!(report.status, ChainStatus::Solved);
    let defects = common::solved_defects(
        &two,
        &state,
        &report,
        two.plan().motor_limits(),
        chain.settings.n_min,
    );
    assert!(defects.is_empty(), "{defects:?}");
    let exact = &position.strategies["exact"];
    for c in &report.contacts {
        let n = exact.normals[&c.contact];
        assert!(
            (n - c.normal).abs() <= 1e-9 * n.abs().max(1.0),
            "{}: {n} against {}",
            c.contact,
            c.normal
        );
    }
}

/// Along a path the friction to drive it (climbing at every corner) is at least the friction
/// to hold still anywhere on it, and it is the largest climbing figure: the summary agrees
/// with its positions.
#[test]
fn the_friction_to_drive_a_path_is_the_climbing_figure_at_its_corners() {
    let p = pipeline("three_wheels");
    let xs: Vec<f64> = (0..=45).map(|i| 0.02 * i as f64).collect();
    let report = quasistatic::capability::sweep_with_events(
        &Traversal::new(
            p.model(),
            p.plan(),
            &Rover::new(p.model()).unwrap(),
            &terrain("step:at=0.8,height=0.02"),
            &[NamedChain::new("exact", Chain::exact())],
            &LiftCache::new(),
            Default::default(),
        ),
        &xs.iter()
            .map(|&x| Station {
                x,
                ..Default::default()
            })
            .collect::<Vec<_>>(),
        &|| {},
    )
    .unwrap();
    let corners: Vec<&PositionReport> = report
        .positions
        .iter()
        .filter(|q| q.climb.is_some())
        .collect();
    assert!(corners.len() >= 3, "each wheel meets the step's corner");
    let hold = report.summary.required_mu["exact"].unwrap();
    let drive = report.summary.climb_mu["exact"].unwrap();
    assert!(hold <= drive, "{hold} to hold, {drive} to drive");
    let largest = report
        .positions
        .iter()
        .filter_map(|q| q.strategies["exact"].passing_mu())
        .fold(0.0, f64::max);
    assert_eq!(largest, drive);
    for q in corners {
        let s = &q.strategies["exact"];
        let (h, c) = (
            s.required_mu.unwrap(),
            s.climb.as_ref().unwrap().required_mu,
        );
        assert!(
            c.is_none_or(|c| h <= c * (1.0 + 1e-9)),
            "s = {}: {h} > {c:?}",
            q.s
        );
    }
}

/// A model with a second contact refuses a contact it does not have, by name.
#[test]
fn a_second_contact_of_an_unknown_wheel_is_refused_by_name() {
    let p = pipeline("shrimp");
    let err = LiftCache::new()
        .get(p.model(), &[], &["contact_nowhere".to_string()])
        .err()
        .unwrap();
    assert!(err.contains("contact_nowhere"), "{err}");
}
