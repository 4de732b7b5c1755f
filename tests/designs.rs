//! Designs share their model's structure (`Model::with_parameters`, `ReductionPlan::for_design`,
//! `Pipeline::with_parameters`): over random parameter values of every shipped model, valid
//! and invalid (zero, negative, huge and tiny lengths, masses and limits), a design is accepted
//! exactly when the full validation of the overridden file accepts it, with the same error
//! otherwise, and an accepted design has the full validation's numbers: parameter values,
//! closed defaults, ranges, fingerprint, the reduced system and the exact chain's optimum.
//! A design whose checks pass takes the shared structure (the test fails if none does).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use quasistatic::Pipeline;
use quasistatic::model::{Model, State, load_file, load_file_with};
use quasistatic::optimize::Chain;
use quasistatic::statics::ReductionPlan;
use quasistatic_testkit::Rng;
use std::path::PathBuf;

/// Designs per model; `DESIGN_CASES` raises it for a longer local run.
fn cases() -> usize {
    std::env::var("DESIGN_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(40)
}

fn models() -> Vec<PathBuf> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models");
    let mut out = Vec::new();
    for dir in [root.clone(), root.join("zoo")] {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "ron") {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// A value for a parameter whose file value is `v`: mostly near it, sometimes one that a
/// check refuses or that moves a loop out of reach.
fn value(rng: &mut Rng, v: f64) -> f64 {
    match rng.below(10) {
        0 => 0.0,
        1 => -v,
        2 => v * 1e7,
        3 => v * 1e-12,
        4 => v + rng.symmetric() * 0.5,
        _ => v * rng.uniform(0.7, 1.3),
    }
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-11 * scale.max(1.0) || (a.is_nan() && b.is_nan())
}

/// The reduced systems of the two plans at `state` agree (entries and right-hand side, to
/// rounding relative to the largest entry).
fn same_reduction(shared: &ReductionPlan, own: &ReductionPlan, model: &Model, state: &State) {
    let (a, b) = match (shared.reduce(model, state), own.reduce(model, state)) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(a), Err(b)) => {
            assert_eq!(a.to_string(), b.to_string());
            return;
        }
        (a, b) => panic!("one reduction failed: {:?} / {:?}", a.err(), b.err()),
    };
    let (ma, mb) = (a.m(), b.m());
    let scale = ma.iter().chain(a.r()).fold(0.0f64, |s, x| s.max(x.abs()));
    for (x, y) in ma.iter().zip(&mb).chain(a.r().iter().zip(b.r())) {
        assert!(close(*x, *y, scale), "{x} against {y} (scale {scale})");
    }
    assert_eq!(shared.motor_limits(), own.motor_limits());
}

#[test]
fn a_design_is_the_model_its_overridden_file_validates_to() {
    let mut shared_designs = 0;
    for path in models() {
        let base = load_file(&path).unwrap();
        let pipeline = Pipeline::new(base.clone());
        let names: Vec<(String, f64)> = base
            .parameters()
            .iter()
            .map(|p| (p.name.clone(), p.value))
            .collect();
        let mut rng = Rng::new(0x5eed ^ names.len() as u64);
        let mut accepted = 0;
        for case in 0..cases() {
            let count = 1 + rng.index(3.min(names.len()));
            let design: Vec<(String, f64)> = (0..count)
                .map(|_| {
                    let (name, v) = &names[rng.index(names.len())];
                    (name.clone(), value(&mut rng, *v))
                })
                .collect();
            let what = format!("{} design {case} {design:?}", path.display());
            let fast = base.with_parameters(&design);
            let full = load_file_with(&path, &design);
            let (fast, full) = match (fast, full) {
                (Ok(a), Ok(b)) => (a, b),
                (Err(a), Err(b)) => {
                    assert_eq!(a.to_string(), b.to_string(), "{what}");
                    continue;
                }
                (Ok(_), Err(e)) => panic!("{what}: accepted, but the file is refused: {e}"),
                (Err(e), Ok(_)) => panic!("{what}: refused, but the file is accepted: {e}"),
            };
            accepted += 1;
            if fast.structure() == base.structure() {
                shared_designs += 1;
            }
            assert_eq!(fast.fingerprint(), full.fingerprint(), "{what}");
            for (a, b) in fast.parameters().iter().zip(full.parameters()) {
                assert_eq!(a.value.to_bits(), b.value.to_bits(), "{what}: {}", a.name);
            }
            for (a, b) in fast.state_variables().iter().zip(full.state_variables()) {
                assert!(
                    close(a.default, b.default, 1.0),
                    "{what}: {} default {} against {}",
                    a.name,
                    a.default,
                    b.default
                );
            }
            for (a, b) in fast.joints().iter().zip(full.joints()) {
                assert_eq!(a.range, b.range, "{what}: {}", a.name);
            }
            let own = ReductionPlan::new(&full);
            let shared = pipeline
                .plan()
                .for_design(&fast)
                .expect("a design of the model");
            let mut states = vec![fast.default_state()];
            for s in fast.scenarios() {
                let mut state = fast.state(Some(&s.name)).unwrap();
                if fast.close(&mut state).is_ok() {
                    states.push(state);
                }
            }
            for state in &states {
                same_reduction(&shared, &own, &fast, state);
            }
            // The optimum through the pipeline of the design, against the design's own.
            let design_pipeline = pipeline.with_parameters(&design).unwrap();
            let own_pipeline = Pipeline::new(full);
            let state = states.last().unwrap();
            let (a, b) = match (
                design_pipeline.optimize(state, &Chain::exact()),
                own_pipeline.optimize(state, &Chain::exact()),
            ) {
                (Ok(a), Ok(b)) => (a, b),
                (Err(a), Err(b)) => {
                    assert_eq!(a.to_string(), b.to_string(), "{what}");
                    continue;
                }
                (a, b) => panic!(
                    "{what}: one optimisation failed: {:?} / {:?}",
                    a.err(),
                    b.err()
                ),
            };
            assert_eq!(a.status, b.status, "{what}");
            if a.max_ratio.is_finite() || b.max_ratio.is_finite() {
                assert!(
                    (a.max_ratio - b.max_ratio).abs() <= 1e-9 * b.max_ratio.abs().max(1.0),
                    "{what}: {} against {}",
                    a.max_ratio,
                    b.max_ratio
                );
            }
        }
        assert!(accepted > 0, "{}: no design accepted", path.display());
    }
    assert!(shared_designs > 0, "no design took the shared structure");
}

/// A planar double rocker (ground 1, crank `lc`, coupler 0.3, rocker `lc` + 0.32) whose crank
/// stands at 0.6 rad by default: whether the loop reaches that angle depends on `lc`.
const DOUBLE_ROCKER: &str = r#"Model(
    name: "double rocker",
    space: Planar,
    gravity: [0, -9.81],
    parameters: { "lc": 0.6 },
    state: {
        "theta": (default: 0.6),
        "phi": (default: 0.0),
        "psi": (default: 0.0),
    },
    parts: [
        (name: "frame", mass: 1, com: [0.5, 0]),
        (name: "crank", mass: 1, com: [0, "lc / 2"]),
        (name: "coupler", mass: 1, com: [0.15, "lc"]),
        (name: "rocker", mass: 1, com: [0.65, "lc / 2"]),
    ],
    joints: [
        (name: "crank_pin", parts: ("frame", "crank"), origin: [0, 0], dofs: Revolute(Y), angle: "theta"),
        (name: "coupler_pin", parts: ("crank", "coupler"), origin: [0, "lc"], dofs: Revolute(Y), angle: "phi"),
        (name: "rocker_top", parts: ("coupler", "rocker"), origin: [0.3, "lc"], dofs: Revolute(Y)),
        (name: "rocker_pin", parts: ("frame", "rocker"), origin: [1, 0], dofs: Revolute(Y), angle: "psi"),
    ],
)"#;

/// A design that moves a loop's geometry out of reach of its default angle is refused with the
/// full validation's located error, not accepted with an open loop; designs within reach take
/// the shared structure with their defaults closed as the full validation closes them.
#[test]
fn a_design_whose_default_state_does_not_close_is_refused_where_the_file_is() {
    let file = "double_rocker.ron";
    let base = quasistatic::model::load_str(DOUBLE_ROCKER, file).unwrap();
    let (mut refused, mut closed) = (0, 0);
    for k in 0..30 {
        let design = [("lc".to_string(), 0.1 + 0.05 * k as f64)];
        let fast = base.with_parameters(&design);
        let full = quasistatic::model::load_str_with(DOUBLE_ROCKER, file, &design);
        match (fast, full) {
            (Err(a), Err(b)) => {
                assert_eq!(a.to_string(), b.to_string());
                if a.to_string().contains("does not close") {
                    refused += 1;
                }
            }
            (Ok(a), Ok(b)) => {
                assert_eq!(a.structure(), base.structure(), "{design:?}");
                assert!(a.closure().residual(&a.default_state()) < 1e-9);
                for (x, y) in a.state_variables().iter().zip(b.state_variables()) {
                    assert!(
                        (x.default - y.default).abs() < 1e-11,
                        "{design:?}: {}",
                        x.name
                    );
                }
                closed += 1;
            }
            (a, b) => panic!("{design:?}: {:?} / {:?}", a.err(), b.err()),
        }
    }
    assert!(
        refused > 0 && closed > 0,
        "refused {refused}, closed {closed}"
    );
}
