//! A placement is a pose the rover can be in: upright, and no wheel centre inside the
//! terrain. Newton's method finds any pose whose wheels touch; the Shrimp straddling a wall of
//! 1 m at its face was `placed` upside down (pitch 3.45 rad) and `solved`.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic_model::Model;
use quasistatic_placement::{
    LiftCache, NamedChain, Placement, PositionStatus, Rover, Station, Traversal, place,
};
use quasistatic_statics::ReductionPlan;
use quasistatic_terrain::Terrain;

fn model(name: &str) -> Model {
    let path = format!("{}/../../models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
    quasistatic_model::load_file(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn at(x: f64) -> Station {
    Station {
        x,
        ..Default::default()
    }
}

/// The invariants of a placement: its up axis above the horizontal, every wheel centre on
/// or above the terrain under it (to 1e-6 m), every wheel one radius from the terrain.
fn assert_reachable(p: &Placement, terrain: &Terrain, what: &str) {
    let up = p.rotation * nalgebra::Vector3::z();
    assert!(up.z > 0.0, "{what}: upside down, up axis {up:?}");
    for w in &p.wheels {
        let surface = terrain.height(w.centre.x, w.centre.y).unwrap();
        assert!(
            w.centre.z >= surface - 1e-6,
            "{what}: wheel {} centre {:.4} m under the surface",
            w.contact,
            surface - w.centre.z
        );
    }
}

#[test]
fn the_shrimp_straddling_a_wall_has_no_placement_rather_than_an_upside_down_one() {
    let m = model("shrimp");
    let rover = Rover::new(&m).unwrap();
    let wall = Terrain::step(0.5, 1.0).unwrap();
    if let Ok(p) = place(&m, &rover, &wall, at(0.5), None) {
        assert_reachable(&p, &wall, "shrimp at a 1 m wall");
    }
    // Through a traversal (warm starts, lift-off, events) the station is not placed either.
    let plan = ReductionPlan::new(&m);
    let chains = [NamedChain::exact()];
    let lifts = LiftCache::new();
    let t = Traversal::new(
        &m,
        &plan,
        &rover,
        &wall,
        &chains,
        &lifts,
        Default::default(),
    );
    let report = t.run(&[at(0.5)], &|| {}).unwrap();
    assert_eq!(report.positions[0].status, PositionStatus::NoPlacement);
}

/// Along paths over steps from low to taller than the rover, from cold and warm starts,
/// every placement found is reachable.
#[test]
fn every_placement_over_steps_of_any_height_is_upright_and_outside_the_terrain() {
    for name in ["shrimp", "rocker_bogie", "three_wheels"] {
        let m = model(name);
        let rover = Rover::new(&m).unwrap();
        let r = rover.max_wheel_radius();
        for height in [0.5 * r, 2.0 * r, 10.0 * r] {
            let step = Terrain::step(0.0, height).unwrap();
            let mut warm: Option<Placement> = None;
            for k in 0..=24 {
                let x = -1.2 + 0.1 * k as f64;
                let what = format!("{name} over a step of {height} m at x = {x}");
                if let Ok(p) = place(&m, &rover, &step, at(x), None) {
                    assert_reachable(&p, &step, &format!("{what}, cold"));
                }
                let start = warm.as_ref().map(|p| (&p.state, p.z));
                warm = place(&m, &rover, &step, at(x), start).ok();
                if let Some(p) = &warm {
                    assert_reachable(p, &step, &format!("{what}, warm"));
                }
            }
        }
    }
}

/// A tilted wheel beside a one-sided ramp: the contact in the wheel's plane sees flat ground,
/// while the rim passes 8 cm into the ramp's side. It is refused, with the wheel named,
/// rather than placed through the wall.
#[test]
fn a_wheel_through_the_side_wall_of_a_one_sided_ramp_is_refused() {
    use quasistatic_placement::{PlaceFailure, Unreachable};
    use quasistatic_terrain::TerrainKind;
    let m = model("shrimp");
    let rover = Rover::new(&m).unwrap();
    let ramp = Terrain::from_kind(
        &TerrainKind::Ramp {
            at: 0.961,
            length: 2.676,
            rise: 0.31596,
            y_min: Some(0.009),
            y_max: Some(0.188),
        },
        std::path::Path::new("."),
    )
    .unwrap();
    let station = Station {
        x: 1.2284,
        y: 0.006,
        heading: 0.0,
    };
    match place(&m, &rover, &ramp, station, None) {
        Err(PlaceFailure::Unreachable {
            reason: Unreachable::RimThrough { contact, depth, .. },
            ..
        }) => {
            assert_eq!(contact, "contact_front");
            assert!(depth > 0.05, "{depth}");
        }
        other => panic!("not refused for its rim: {other:?}"),
    }
    // Clear of the ramp's side the same wheel is placed.
    let clear = Station { y: -0.3, ..station };
    let p = place(&m, &rover, &ramp, clear, None).unwrap();
    assert_reachable(&p, &ramp, "shrimp clear of the ramp's side");
}

/// Far from the origin a gap of 1e-11 m is below the rounding of the heights: flat ground at
/// z = 2e5 m gave a false `no_placement`. The wheels stand on it, one radius above.
#[test]
fn flat_ground_far_from_the_origin_is_placed() {
    use quasistatic_terrain::TerrainKind;
    let m = model("three_wheels");
    let rover = Rover::new(&m).unwrap();
    for height in [2e5, -3e7] {
        let ground = Terrain::from_kind(
            &TerrainKind::Flat {
                height: Some(height),
                y_min: None,
                y_max: None,
            },
            std::path::Path::new("."),
        )
        .unwrap();
        let p = place(&m, &rover, &ground, at(0.0), None).unwrap();
        for w in &p.wheels {
            let above = w.centre.z - height;
            assert!((above - w.radius).abs() <= 1e-6, "{height}: {above}");
        }
    }
}

/// The deepest point of a wheel's rim under the terrain, sampled finer than the placement's
/// own check (720 points) and without its tolerance for vertical faces: the depth where every
/// neighbour 1 mm around is under the surface too.
fn rim_depth(terrain: &Terrain, w: &quasistatic_placement::WheelPlacement) -> f64 {
    let axle = w.axle.normalize();
    let u = axle.cross(&nalgebra::Vector3::z()).normalize();
    let v = axle.cross(&u);
    let mut deepest = 0.0f64;
    for k in 0..720 {
        let a = std::f64::consts::TAU * k as f64 / 720.0;
        let p = w.centre + w.radius * (a.cos() * u + a.sin() * v);
        let depth = [
            (0.0, 0.0),
            (1e-3, 0.0),
            (-1e-3, 0.0),
            (0.0, 1e-3),
            (0.0, -1e-3),
        ]
        .iter()
        .filter_map(|(dx, dy)| terrain.height(p.x + dx, p.y + dy).ok())
        .fold(f64::INFINITY, f64::min)
            - p.z;
        if depth.is_finite() {
            deepest = deepest.max(depth);
        }
    }
    deepest
}

/// A rocker-bogie crossing a one-sided step at a heading, its wheels on one side passing
/// the step's side wall at an angle (the rear wheels cross the wall's line, the front ones
/// stay clear): 24 such positions were `placed` with a rim through the wall. Every position
/// placed now has no rim point deeper than 2 mm in the terrain, by a check finer than the
/// placement's own, and the positions against the wall are refused with the rim named.
#[test]
fn a_rocker_bogie_crossing_a_one_sided_step_at_a_heading_keeps_its_rims_outside() {
    use quasistatic_placement::{PlaceFailure, Unreachable};
    use quasistatic_terrain::TerrainKind;
    let m = model("rocker_bogie");
    let rover = Rover::new(&m).unwrap();
    let r = rover.max_wheel_radius();
    let (mut placed, mut refused) = (0, 0);
    // The right wheels run at y = -0.35 m, the left at 0.35 m.
    for (heading, y_max) in [(0.2, -0.37), (0.6, -0.37), (0.2, 0.31)] {
        let step = Terrain::from_kind(
            &TerrainKind::Step {
                at: 0.0,
                height: 1.5 * r,
                y_min: None,
                y_max: Some(y_max),
            },
            std::path::Path::new("."),
        )
        .unwrap();
        let mut warm: Option<Placement> = None;
        for k in 0..=80 {
            let station = Station {
                x: -1.0 + 0.025 * k as f64,
                y: 0.0,
                heading,
            };
            let what = format!("heading {heading}, y_max {y_max}, x = {}", station.x);
            let start = warm.as_ref().map(|p| (&p.state, p.z));
            let result = place(&m, &rover, &step, station, start);
            if let Err(PlaceFailure::Unreachable {
                reason: Unreachable::RimThrough { depth, .. },
                ..
            }) = &result
            {
                assert!(*depth > 1e-4, "{what}: refused for a rim {depth} m deep");
                refused += 1;
            }
            warm = result.ok();
            if let Some(p) = &warm {
                placed += 1;
                assert_reachable(p, &step, &what);
                for w in &p.wheels {
                    let depth = rim_depth(&step, w);
                    assert!(
                        depth < 2e-3,
                        "{what}: {} rim {depth:.4} m in the step",
                        w.contact
                    );
                }
            }
        }
    }
    // The crossings meet the wall (the class is exercised) and are mostly placeable (the
    // check is not passed by refusing everything).
    assert!(refused >= 20, "only {refused} positions against the wall");
    assert!(placed > 120, "only {placed} of 243 positions placed");
}

/// A joint's `range` is its end stops: a placement that needs the angle outside it is
/// refused, naming the joint and the angle, where the model without the range places the
/// rover (the rocker-bogie's middle wheels on a 0.1 m step bend the bogies by about 0.2 rad).
#[test]
fn a_placement_past_a_joints_range_is_refused_naming_the_joint() {
    use quasistatic_placement::{PlaceFailure, Unreachable};
    let path = format!(
        "{}/../../models/rocker_bogie.ron",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let bogie = r#"angle: "bogie_left")"#;
    assert_eq!(text.matches(bogie).count(), 1);
    let stopped = text.replace(bogie, r#"angle: "bogie_left", range: (-0.05, 0.05))"#);
    let free = quasistatic_model::load_str(&text, "rocker_bogie.ron").unwrap();
    let limited = quasistatic_model::load_str(&stopped, "stopped.ron").unwrap();
    assert_eq!(
        limited
            .joints()
            .iter()
            .find(|j| j.name == "bogie_left_pivot")
            .and_then(|j| j.range),
        Some((-0.05, 0.05))
    );
    let step = Terrain::step(0.0, 0.1).unwrap();
    let (mut refused, mut compared) = (0, 0);
    for k in 0..30 {
        let station = at(-0.6 + 0.04 * k as f64);
        let Ok(p) = place(&free, &Rover::new(&free).unwrap(), &step, station, None) else {
            continue;
        };
        let bend = free.value_at(
            free.joints()
                .iter()
                .find(|j| j.name == "bogie_left_pivot")
                .unwrap()
                .coordinates[0]
                .value,
            &p.state,
        );
        compared += 1;
        match place(
            &limited,
            &Rover::new(&limited).unwrap(),
            &step,
            station,
            None,
        ) {
            Ok(q) => {
                let j = limited
                    .joints()
                    .iter()
                    .find(|j| j.name == "bogie_left_pivot")
                    .unwrap();
                let b = limited.value_at(j.coordinates[0].value, &q.state);
                assert!(b.abs() <= 0.05 + 1e-9, "x = {}: bogie at {b}", station.x);
            }
            Err(PlaceFailure::Unreachable {
                reason: Unreachable::OutOfRange { joint, value, .. },
                ..
            }) => {
                assert_eq!(joint, "bogie_left_pivot");
                assert!(value.abs() > 0.05, "{value}");
                assert!(
                    bend.abs() > 0.05,
                    "refused at x = {} with a free bend of {bend}",
                    station.x
                );
                refused += 1;
            }
            Err(e) => assert!(bend.abs() > 0.05, "x = {}: {e}", station.x),
        }
    }
    assert!(
        compared > 20 && refused > 0,
        "{refused} refused of {compared}"
    );
}
