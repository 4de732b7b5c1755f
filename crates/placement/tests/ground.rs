//! Placement and traversal on flat ground and on ramps: every wheel one radius from the
//! terrain, the normal forces carrying the weight, and the exact chain's required friction
//! `tan(a)` on a slope of angle `a` when every wheel is driven.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic_model::Model;
use quasistatic_placement::{
    LiftCache, NamedChain, Path, PositionReport, PositionStatus, Rover, Station, StrategyStatus,
    Traversal, TraverseReport, place,
};
use quasistatic_statics::ReductionPlan;
use quasistatic_terrain::Terrain;

/// Distances, m.
const LENGTH_TOLERANCE: f64 = 1e-6;
/// Relative, on forces and friction coefficients.
const RELATIVE_TOLERANCE: f64 = 1e-6;

const MODELS: [&str; 3] = ["three_wheels", "shrimp", "rocker_bogie"];

fn model(name: &str) -> Model {
    let path = format!("{}/../../models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
    quasistatic_model::load_file(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The exact chain's sweep of `m` over `terrain` at `stations`.
fn traverse(m: &Model, terrain: &Terrain, stations: &[Station]) -> TraverseReport {
    let plan = ReductionPlan::new(m);
    let rover = Rover::new(m).unwrap();
    let chains = vec![NamedChain::exact()];
    let lifts = LiftCache::new();
    let t = Traversal::new(
        m,
        &plan,
        &rover,
        terrain,
        &chains,
        &lifts,
        Default::default(),
    );
    t.run(stations, &|| {}).unwrap()
}

/// A report vector as `[x, y, z]` (planar reports give `[x, z]`).
fn xyz(v: &[f64]) -> [f64; 3] {
    match v {
        [x, z] => [*x, 0.0, *z],
        [x, y, z] => [*x, *y, *z],
        _ => panic!("a vector of {} components", v.len()),
    }
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

/// The stations of the flat-ground tests: spread along x, and for spatial models off the
/// x axis and turned too.
fn flat_stations(planar: bool) -> Vec<Station> {
    let mut out: Vec<Station> = Path::new(-1.5, 2.5, 1.0).unwrap().stations();
    if !planar {
        out.extend(
            Path::new(-0.3, 0.3, 0.3)
                .and_then(|p| p.with_y(0.7))
                .and_then(|p| p.with_heading(0.6))
                .unwrap()
                .stations(),
        );
    }
    out
}

/// On flat ground every wheel of every shipped model touches the terrain: its centre is one
/// radius from its contact point, the contact point is on the ground (z = 0) and the centre
/// right above it, all within 1e-6 m; every position is `placed`, no wheel lifted.
#[test]
fn on_flat_ground_every_wheel_centre_is_one_radius_from_the_terrain() {
    let flat = Terrain::flat();
    for name in MODELS {
        let m = model(name);
        let rover = Rover::new(&m).unwrap();
        let stations = flat_stations(rover.planar());
        let report = traverse(&m, &flat, &stations);
        assert_eq!(report.positions.len(), stations.len());
        for (p, st) in report.positions.iter().zip(&stations) {
            assert_eq!(p.s, st.x);
            assert_eq!(p.status, PositionStatus::Placed, "{name} s = {}", p.s);
            assert!(p.lifted.is_empty(), "{name} s = {}: {:?}", p.s, p.lifted);
            assert_eq!(p.contacts.len(), rover.wheels().len());
            for wheel in rover.wheels() {
                let c = &p.contacts[&wheel.contact];
                let (centre, point) = (xyz(&c.centre), xyz(&c.point));
                let what = format!("{name} s = {} {}", p.s, wheel.contact);
                assert!(!c.lifted, "{what}: lifted");
                assert!(
                    (distance(centre, point) - wheel.radius).abs() < LENGTH_TOLERANCE,
                    "{what}: centre {centre:?} is {} from the contact point {point:?}, radius {}",
                    distance(centre, point),
                    wheel.radius
                );
                assert!(point[2].abs() < LENGTH_TOLERANCE, "{what}: point {point:?}");
                assert!(
                    (centre[2] - wheel.radius).abs() < LENGTH_TOLERANCE,
                    "{what}: centre {centre:?}"
                );
                assert!(c.angle.abs() < 1e-6, "{what}: contact angle {}", c.angle);
            }
        }
    }
}

/// The weight of `m`: its masses times the magnitude of gravity, N.
fn weight(rover: &Rover) -> f64 {
    rover.masses().iter().map(|(_, mass)| mass).sum::<f64>() * rover.gravity().norm()
}

fn normal_sum(p: &PositionReport) -> f64 {
    let s = &p.strategies["exact"];
    assert_eq!(
        s.status,
        StrategyStatus::Solved,
        "s = {}: {:?}",
        p.s,
        s.message
    );
    s.normals.values().sum()
}

/// On flat ground the normal forces are vertical and the tractions zero, so the exact chain's
/// normal forces sum to the weight (within 1e-6 relative) and it needs no friction. For the
/// planar ThreeWheels gravity lies in the x-z plane (along -z), and its weight is that of its
/// parts, 11.5 kg.
#[test]
fn on_flat_ground_the_exact_normal_forces_sum_to_the_weight() {
    let flat = Terrain::flat();
    for name in MODELS {
        let m = model(name);
        let rover = Rover::new(&m).unwrap();
        let g = rover.gravity();
        assert!(
            g.x == 0.0 && g.y == 0.0 && g.z < 0.0,
            "{name}: gravity {g:?}"
        );
        let w = weight(&rover);
        if name == "three_wheels" {
            assert!(rover.planar());
            assert!(
                (w - 11.5 * 9.81).abs() < 1e-9 * w,
                "ThreeWheels weighs {w} N"
            );
        }
        let report = traverse(&m, &flat, &flat_stations(rover.planar()));
        for p in &report.positions {
            let n = normal_sum(p);
            assert!(
                (n - w).abs() <= RELATIVE_TOLERANCE * w,
                "{name} s = {}: normal forces sum to {n} N, weight {w} N",
                p.s
            );
            let mu = p.strategies["exact"].required_mu.unwrap();
            assert!(mu < 1e-9, "{name} s = {}: required friction {mu}", p.s);
        }
    }
}

/// True when every contact's wheel carries a motor (a motor on a joint of the wheel part).
fn every_wheel_driven(m: &Model) -> bool {
    m.contacts().all(|(_, c)| {
        m.motors().any(|(j, _)| {
            let joint = m.joint(j);
            joint.parent.part() == Some(c.wheel) || joint.child.part() == Some(c.wheel)
        })
    })
}

/// On a ramp of angle `a` the tractions carry `W sin a` and the normal forces `W cos a`, so
/// no torques need less friction than `tan a`; with every wheel driven (all three shipped
/// models) and the motors within their limits at 10 degrees the exact optimum reaches it:
/// uphill and downhill, the exact chain's required friction is `tan(a)` within 1e-6 relative,
/// the ramp placed with the pitch and every contact angle at the slope, and the normal
/// forces summing to `W cos a`.
#[test]
fn on_a_ramp_the_exact_required_friction_is_tan_of_the_slope_when_every_wheel_is_driven() {
    let a = 10f64.to_radians();
    for name in MODELS {
        let m = model(name);
        assert!(every_wheel_driven(&m), "{name}: not every wheel is driven");
        let rover = Rover::new(&m).unwrap();
        let w = weight(&rover);
        for sign in [1.0, -1.0] {
            // Long enough that every wheel is on the slope around x = 0.
            let ramp = Terrain::ramp(-3.0, 6.0, sign * 6.0 * a.tan()).unwrap();
            let stations = Path::new(-0.2, 0.2, 0.2).unwrap().stations();
            let report = traverse(&m, &ramp, &stations);
            for p in &report.positions {
                let what = format!("{name} slope {} s = {}", sign * 10.0, p.s);
                assert_eq!(p.status, PositionStatus::Placed, "{what}");
                for (contact, c) in &p.contacts {
                    assert!(
                        (c.angle - sign * a).abs() < 1e-6,
                        "{what}: {contact} at {} rad",
                        c.angle
                    );
                }
                let mu = p.strategies["exact"].required_mu.unwrap();
                assert!(
                    (mu - a.tan()).abs() <= RELATIVE_TOLERANCE * a.tan(),
                    "{what}: required friction {mu}, tan(a) = {}",
                    a.tan()
                );
                let n = normal_sum(p);
                assert!(
                    (n - w * a.cos()).abs() <= RELATIVE_TOLERANCE * w,
                    "{what}: normal forces {n} N, W cos a = {}",
                    w * a.cos()
                );
            }
        }
    }
}

/// `place` on its own agrees with the traversal: on flat ground at the origin every wheel's
/// gap is zero (within the placement's own tolerance) and the centre one radius above the
/// contact point.
#[test]
fn place_puts_every_wheel_on_flat_ground() {
    for name in MODELS {
        let m = model(name);
        let rover = Rover::new(&m).unwrap();
        let placed = place(&m, &rover, &Terrain::flat(), Station::default(), None).unwrap();
        assert_eq!(placed.wheels.len(), rover.wheels().len());
        for (w, slot) in placed.wheels.iter().zip(rover.wheels()) {
            assert_eq!(w.contact, slot.contact);
            assert!(!w.lifted);
            assert!(
                w.gap.abs() <= quasistatic_placement::GAP_TOLERANCE,
                "{name} {}: gap {}",
                w.contact,
                w.gap
            );
            assert!(
                ((w.centre - w.point).norm() - slot.radius).abs() < LENGTH_TOLERANCE,
                "{name} {}",
                w.contact
            );
            assert!(w.point.z.abs() < LENGTH_TOLERANCE, "{name} {}", w.contact);
        }
        assert!(placed.closure_residual < 1e-10, "{name}");
    }
}
