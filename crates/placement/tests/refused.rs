//! Input the placement refuses with an error rather than a panic or a wrong answer: a
//! station off the terrain's extent, and paths whose range, step or offsets are not usable.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic_model::Model;
use quasistatic_placement::{
    LiftCache, NamedChain, Path, PathError, PlaceFailure, Rover, Station, Traversal, place,
};
use quasistatic_statics::ReductionPlan;
use quasistatic_terrain::{Pair, Terrain, TerrainKind};

fn model(name: &str) -> Model {
    let path = format!("{}/../../models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
    quasistatic_model::load_file(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A level profile defined only for x in [-1, 1].
fn short_profile() -> Terrain {
    let kind = TerrainKind::Profile {
        points: Some(vec![Pair([-1.0, 0.0]), Pair([1.0, 0.0])]),
        file: None,
    };
    Terrain::from_kind(&kind, std::path::Path::new(".")).unwrap()
}

/// On a profile that ends at x = 1, a station at x = 5 puts the wheels off the terrain:
/// `place` returns a terrain error, and a traversal through it is an error naming the
/// station, not a position nor a panic. A station inside the extent is placed.
#[test]
fn a_station_off_the_terrain_is_an_error_not_a_panic() {
    let m = model("three_wheels");
    let plan = ReductionPlan::new(&m);
    let rover = Rover::new(&m).unwrap();
    let terrain = short_profile();
    let at = |x: f64| Station {
        x,
        ..Default::default()
    };
    place(&m, &rover, &terrain, at(0.0), None).unwrap();
    for x in [5.0, -3.0] {
        match place(&m, &rover, &terrain, at(x), None) {
            Err(e @ PlaceFailure::Terrain { .. }) => assert!(!e.to_string().is_empty(), "{x}"),
            other => panic!("station {x}: {other:?}"),
        }
    }
    let chains = vec![NamedChain::exact()];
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
    match t.run(&[at(0.0), at(5.0)], &|| {}) {
        Err(e @ PlaceFailure::Terrain { .. }) => {
            let message = e.to_string();
            assert!(message.contains("s = 5"), "{message}")
        }
        Err(e) => panic!("not a terrain error: {e}"),
        Ok(r) => panic!(
            "accepted: {:?}",
            r.positions.iter().map(|p| p.status).collect::<Vec<_>>()
        ),
    }
    // The spatial Shrimp too (its wheels query the terrain off the x axis).
    let shrimp = model("shrimp");
    let rover = Rover::new(&shrimp).unwrap();
    assert!(matches!(
        place(&shrimp, &rover, &terrain, at(5.0), None),
        Err(PlaceFailure::Terrain { .. })
    ));
}

fn refused(result: Result<Path, PathError>, what: &str) {
    match result {
        Err(e) => {
            assert!(!e.to_string().is_empty(), "{what}: no message");
            assert!(!e.help().is_empty(), "{what}: no help");
        }
        Ok(p) => panic!("{what}: accepted, {} stations", p.stations().len()),
    }
}

/// `Path::new` refuses a step of 0, a negative or NaN step, non-finite ends, a reversed range
/// and more stations than `MAX_STATIONS`, each with a message and a hint; offsets that are
/// not finite are refused too.
#[test]
fn path_new_refuses_a_zero_nan_or_reversed_range() {
    for (from, to, step) in [
        (0.0, 1.0, 0.0),
        (0.0, 1.0, -0.1),
        (0.0, 1.0, f64::NAN),
        (0.0, 1.0, f64::INFINITY),
        (f64::NAN, 1.0, 0.1),
        (0.0, f64::NAN, 0.1),
        (f64::NEG_INFINITY, 1.0, 0.1),
        (0.0, f64::INFINITY, 0.1),
        (1.0, 0.0, 0.1),
        (0.0, -1e-9, 0.1),
        (0.0, 1e12, 1e-6),
    ] {
        refused(
            Path::new(from, to, step),
            &format!("from {from} to {to} step {step}"),
        );
    }
    refused(Path::at(f64::NAN), "at NaN");
    let p = Path::new(0.0, 1.0, 0.5).unwrap();
    refused(p.with_y(f64::NAN), "y NaN");
    refused(p.with_heading(f64::INFINITY), "heading inf");
    let e = Path::new(1.0, 0.0, 0.1).unwrap_err();
    assert!(matches!(e, PathError::Reversed { .. }), "{e}");
    assert!(e.to_string().contains("before"), "{e}");
    let e = Path::new(0.0, 1.0, 0.0).unwrap_err();
    assert!(matches!(e, PathError::StepNotPositive { .. }), "{e}");
    let e = Path::new(0.0, 1e12, 1e-6).unwrap_err();
    assert!(matches!(e, PathError::TooManyStations { .. }), "{e}");
}

/// The paths that are accepted give their stations from `from` to `to`, both included, every
/// `step`, at the path's lateral offset and heading.
#[test]
fn path_new_gives_both_ends_and_every_step_between() {
    let p = Path::new(-0.5, 0.5, 0.25)
        .and_then(|p| p.with_y(0.2))
        .and_then(|p| p.with_heading(0.3))
        .unwrap();
    let xs: Vec<f64> = p.stations().iter().map(|s| s.x).collect();
    assert_eq!(xs, [-0.5, -0.25, 0.0, 0.25, 0.5]);
    assert!(p.stations().iter().all(|s| s.y == 0.2 && s.heading == 0.3));
    assert_eq!(Path::new(1.0, 1.0, 0.1).unwrap().stations().len(), 1);
    assert_eq!(Path::at(2.0).unwrap().stations()[0].x, 2.0);
    // Rounding in (to - from) / step does not drop the last station.
    assert_eq!(Path::new(0.0, 0.3, 0.1).unwrap().stations().len(), 4);
}
