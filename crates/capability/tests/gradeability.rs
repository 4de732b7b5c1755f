//! `gradeability`: the steepest slopes held against the friction bound `tan(a) <= mu`, the
//! tip-over angles against the slopes held, planar and spatial models, and refused input.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic_capability::{CapabilityError, GradeReport, gradeability};
use quasistatic_model::Model;
use quasistatic_optimize::Chain;
use quasistatic_statics::ReductionPlan;
use std::collections::BTreeMap;
use std::sync::OnceLock;

/// The friction coefficients of every report.
const MUS: [f64; 3] = [0.2, 0.5, 1.0];

/// The slope search's resolution: a scan by degrees, then bisection to an interval of 0.005
/// degree whose lower end is reported.
const DEGREE_TOLERANCE: f64 = 0.01;

fn model(name: &str) -> Model {
    let path = format!("{}/../../models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
    quasistatic_model::load_file(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The report of a shipped model for [`MUS`] with the exact chain, computed once for every
/// test of this file (the rocker-bogie's takes the longest, about a second).
fn report(name: &'static str) -> &'static GradeReport {
    static REPORTS: OnceLock<BTreeMap<&'static str, OnceLock<GradeReport>>> = OnceLock::new();
    let all = REPORTS.get_or_init(|| {
        ["three_wheels", "shrimp", "rocker_bogie"]
            .into_iter()
            .map(|n| (n, OnceLock::new()))
            .collect()
    });
    all[name].get_or_init(|| {
        let m = model(name);
        let plan = ReductionPlan::new(&m);
        gradeability(&m, &plan, &Chain::exact(), &MUS).unwrap_or_else(|e| panic!("{name}: {e}"))
    })
}

const MODELS: [&str; 3] = ["three_wheels", "shrimp", "rocker_bogie"];

/// Every wheel of `m` is driven (a motor on a joint of its wheel part): every traction can
/// then be chosen. (Rolling resistance, on the rocker-bogie, is a couple on the wheel: it
/// changes the torques, not the balance of forces.)
fn every_wheel_driven(m: &Model) -> bool {
    m.contacts().all(|(_, c)| {
        m.motors().any(|(j, _)| {
            let joint = m.joint(j);
            joint.parent.part() == Some(c.wheel) || joint.child.part() == Some(c.wheel)
        })
    })
}

/// On a plane of angle `a`, `sum T_i = W sin a` and `sum N_i = W cos a`, so no torques need
/// less friction than `tan a`; with every wheel driven and no motor at its limit the optimum
/// reaches it. At mu = 0.2 nothing else binds on any shipped model, uphill or downhill:
/// the slope reported is friction-limited and `tan(a) = mu` to the search's resolution
/// (0.01 degree).
#[test]
fn friction_limited_slope_satisfies_tan_a_equals_mu_when_every_wheel_is_driven() {
    let mu = MUS[0];
    let expected = mu.atan().to_degrees();
    for name in MODELS {
        assert!(every_wheel_driven(&model(name)), "{name}");
        let g = &report(name).gradeability[0];
        assert_eq!(g.mu, mu);
        for direction in ["uphill", "downhill"] {
            let s = &g.slopes[direction];
            assert_eq!(s.limited_by, "friction", "{name} {direction}: {s:?}");
            assert!(
                (s.degrees - expected).abs() <= DEGREE_TOLERANCE,
                "{name} {direction}: {} degrees held, atan({mu}) = {expected}",
                s.degrees
            );
        }
    }
}

/// Whatever stops the rover (friction, a motor limit, a wheel unloading), no slope held is
/// steeper than `atan(mu)` (plus the search's 0.01 degree): the friction bound holds in every
/// direction, cross slopes included (their lateral loads need `sqrt(T^2 + L^2)/N`).
#[test]
fn no_slope_held_is_steeper_than_atan_mu() {
    for name in MODELS {
        for g in &report(name).gradeability {
            let bound = g.mu.atan().to_degrees();
            for (direction, s) in &g.slopes {
                assert!(
                    s.degrees >= 0.0 && s.degrees <= bound + DEGREE_TOLERANCE,
                    "{name} mu = {} {direction}: {} degrees held, atan(mu) = {bound}",
                    g.mu,
                    s.degrees
                );
                assert!(
                    ["friction", "motor torque limit", "motor limits or lift-off"]
                        .contains(&s.limited_by.as_str()),
                    "{name} mu = {} {direction}: limited by {:?}",
                    g.mu,
                    s.limited_by
                );
            }
        }
    }
}

/// Past its tip-over angle the centre of mass leaves the support polygon and no torques keep
/// every wheel loaded, so a slope where friction is what binds is never steeper than the
/// tip-over angle in that direction (and, the slope search stopping first, neither is any
/// other slope held).
#[test]
fn tip_over_angle_is_no_smaller_than_a_friction_limited_slope() {
    let mut friction_limited = 0;
    for name in MODELS {
        let r = report(name);
        for g in &r.gradeability {
            for (direction, s) in &g.slopes {
                let tip = r.tip_over[direction];
                assert!(
                    tip >= s.degrees,
                    "{name} mu = {} {direction}: held to {} degrees ({}), tips at {tip}",
                    g.mu,
                    s.degrees,
                    s.limited_by
                );
                if s.limited_by == "friction" {
                    friction_limited += 1;
                }
            }
        }
    }
    assert!(
        friction_limited >= 10,
        "only {friction_limited} friction-limited slopes"
    );
}

/// A planar model has pitch slopes only (uphill, downhill), a spatial one the cross slopes
/// too; both give tip-over angles strictly between 0 and 90 degrees and one entry per friction
/// coefficient, in order.
#[test]
fn planar_and_spatial_models_both_run() {
    let planar = ["downhill", "uphill"];
    let spatial = ["cross_left_down", "cross_right_down", "downhill", "uphill"];
    for (name, model_name, directions) in [
        ("three_wheels", "ThreeWheels", &planar[..]),
        ("shrimp", "Shrimp", &spatial[..]),
        ("rocker_bogie", "RockerBogie", &spatial[..]),
    ] {
        let r = report(name);
        assert_eq!(r.model, model_name);
        let tips: Vec<&str> = r.tip_over.keys().map(String::as_str).collect();
        assert_eq!(tips, directions, "{name}: tip-over directions");
        for (direction, a) in &r.tip_over {
            assert!(*a > 0.0 && *a < 90.0, "{name} {direction}: tips at {a}");
        }
        let mus: Vec<f64> = r.gradeability.iter().map(|g| g.mu).collect();
        assert_eq!(mus, MUS, "{name}");
        for g in &r.gradeability {
            let held: Vec<&str> = g.slopes.keys().map(String::as_str).collect();
            assert_eq!(held, directions, "{name} mu = {}", g.mu);
        }
    }
    // The Shrimp is symmetric left to right: both cross slopes agree.
    let shrimp = report("shrimp");
    assert_eq!(
        shrimp.tip_over["cross_left_down"],
        shrimp.tip_over["cross_right_down"]
    );
}

/// A friction coefficient that is not a positive finite number is refused, not searched.
#[test]
fn friction_coefficients_that_are_not_positive_are_refused() {
    let m = model("three_wheels");
    let plan = ReductionPlan::new(&m);
    for mu in [0.0, -0.3, f64::NAN, f64::INFINITY] {
        match gradeability(&m, &plan, &Chain::exact(), &[0.5, mu]) {
            Err(e @ CapabilityError::OutOfRange { .. }) => {
                let message = e.to_string();
                assert!(message.contains("friction coefficient"), "{mu}: {message}")
            }
            other => panic!("mu = {mu}: {other:?}"),
        }
    }
}
