//! Shared helpers of the integration tests: loading shipped models and a seeded generator.

#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use quasistatic::Pipeline;

/// Loads `models/NAME.ron`.
pub fn load(name: &str) -> Pipeline {
    let path = format!("{}/models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
    Pipeline::load(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A shipped model without its rolling-resistance data (the onboard allocator has none).
pub fn without_rolling(name: &str) -> Pipeline {
    let mut spec = load(name).model().spec().clone();
    for c in &mut spec.contacts {
        c.rolling = None;
    }
    Pipeline::new(quasistatic::model::from_spec(&spec).unwrap())
}

/// The tests' one random number generator.
pub use quasistatic_testkit::Rng;

// ---------------------------------------------------------------------------------------------
// Re-checks of a `solved` chain report, shared by `tests/trust_properties.rs`,
// `tests/mutation.rs` and the fuzz target (`fuzz/fuzz_targets/model_pipeline.rs`).

use quasistatic::model::State;
use quasistatic::optimize::ChainReport;

/// Largest worst relative per-part residual of `Pipeline::internal_forces` a solved report may
/// have (the library's own verification accepts 1e-6; the statics of a solution are exact up
/// to rounding).
pub const RESIDUAL_TOLERANCE: f64 = 1e-8;

/// Relative slack on the torque limits and on `n_min`.
pub const BOUND_SLACK: f64 = 1e-6;

/// Every number of a chain report, with its name.
pub fn report_numbers(r: &ChainReport) -> Vec<(String, f64)> {
    let mut v = vec![("max_ratio".to_string(), r.max_ratio)];
    for (j, t) in &r.torques {
        v.push((format!("torque {j}"), *t));
    }
    for c in &r.contacts {
        v.push((format!("{} normal", c.contact), c.normal));
        v.push((format!("{} tangential", c.contact), c.tangential));
        v.push((format!("{} ratio", c.contact), c.ratio));
        for (what, x) in [
            ("lateral", c.lateral),
            ("cone_ratio", c.cone_ratio),
            ("rolling_coefficient", c.rolling_coefficient),
        ] {
            if let Some(x) = x {
                v.push((format!("{} {what}", c.contact), x));
            }
        }
    }
    for s in &r.stages {
        if let Some(f) = s.objective {
            v.push((format!("stage {} objective", s.name), f));
        }
        v.push((format!("stage {} micros", s.name), s.micros));
        if let Some(c) = &s.certificate {
            v.push((format!("stage {} certificate lower", s.name), c.lower));
            v.push((format!("stage {} certificate upper", s.name), c.upper));
        }
    }
    if let Some(c) = &r.reference {
        v.push(("reference lower".into(), c.lower));
        v.push(("reference upper".into(), c.upper));
    }
    for (k, u) in r.unknowns.iter().enumerate() {
        v.push((format!("unknowns[{k}]"), *u));
    }
    if let Some(i) = &r.infeasibility {
        v.push(("least_violation".into(), i.least_violation));
        for (j, t) in &i.torques {
            v.push((format!("least-violation torque {j}"), *t));
        }
    }
    if let Some(rr) = &r.rolling {
        v.push(("rolling change".into(), rr.change));
        for (c, a) in &rr.alpha {
            v.push((format!("rolling alpha {c}"), *a));
        }
    }
    if let Some(ver) = &r.verification {
        v.push((
            "verification max_relative_residual".into(),
            ver.max_relative_residual,
        ));
        v.push(("verification min_normal".into(), ver.min_normal));
        v.push((
            "verification max_torque_fraction".into(),
            ver.max_torque_fraction,
        ));
    }
    for (k, x) in r.rolling_coefficients.iter().enumerate() {
        v.push((format!("rolling_coefficients[{k}]"), *x));
    }
    v
}

/// What is wrong with a report whose status is `Solved`, empty when nothing is: every number
/// finite; one torque per limit (`limits` in motor order, the order of `report.torques`), each
/// `|m| <= limit (1 + 1e-6)`; every `N_i >= n_min (1 - 1e-6)`; the full per-part equilibrium
/// with the internal forces recovered (`Pipeline::internal_forces`) to a worst relative
/// residual below 1e-8; the report's own verification present and passed.
pub fn solved_defects(
    p: &Pipeline,
    state: &State,
    r: &ChainReport,
    limits: &[f64],
    n_min: f64,
) -> Vec<String> {
    let mut defects = Vec::new();
    for (name, x) in report_numbers(r) {
        if !x.is_finite() {
            defects.push(format!("{name} = {x} is not finite"));
        }
    }
    if r.torques.len() != limits.len() {
        defects.push(format!(
            "{} torques for {} motor limits",
            r.torques.len(),
            limits.len()
        ));
    }
    for ((joint, m), limit) in r.torques.iter().zip(limits) {
        if !(m.abs() <= limit * (1.0 + BOUND_SLACK)) {
            defects.push(format!(
                "|m_{joint}| = {} above its limit {limit} (slack {BOUND_SLACK})",
                m.abs()
            ));
        }
    }
    for c in &r.contacts {
        if !(c.normal >= n_min * (1.0 - BOUND_SLACK)) {
            defects.push(format!(
                "N at {} = {} below n_min {n_min} (slack {BOUND_SLACK})",
                c.contact, c.normal
            ));
        }
    }
    match p.internal_forces(state, r) {
        Ok(forces) => {
            let worst = forces.max_relative_residual;
            if !(worst < RESIDUAL_TOLERANCE) {
                defects.push(format!(
                    "worst relative per-part residual {worst:e} >= {RESIDUAL_TOLERANCE:e}"
                ));
            }
            for f in &forces.forces {
                if !f.value.is_finite() {
                    defects.push(format!("internal force {} = {}", f.name, f.value));
                }
            }
        }
        Err(e) => defects.push(format!("internal_forces failed: {e}")),
    }
    match &r.verification {
        None => defects.push("no verification".into()),
        Some(v) if !v.passed => defects.push(format!("verification not passed: {v:?}")),
        Some(_) => {}
    }
    defects
}

/// A random valid state: contact angles within [-0.4, 0.4], attitude within [-0.2, 0.2], joint
/// angles (the ThreeWheels fork) within [-0.2, 0.2].
pub fn random_state(model: &quasistatic::model::Model, rng: &mut Rng) -> quasistatic::model::State {
    random_state_within(model, rng, 0.4, 0.2).unwrap()
}

/// A random state with contact angles within `[-contact, contact]` and the other independent
/// variables within `[-other, other]`, or `None` when its loops do not close.
pub fn random_state_within(
    model: &quasistatic::model::Model,
    rng: &mut Rng,
    contact: f64,
    other: f64,
) -> Option<quasistatic::model::State> {
    let mut state = model.default_state();
    let dependent: Vec<usize> = model.closure().dependent().collect();
    for (k, var) in model.state_variables().iter().enumerate() {
        if dependent.contains(&k) {
            continue;
        }
        let range = if var.name.starts_with("delta") {
            contact
        } else {
            other
        };
        model.set(&mut state, &var.name, rng.within(range)).ok()?;
    }
    model.close(&mut state).ok()?;
    Some(state)
}

/// `M` of a reduced system as a dense row-major matrix, followed by `R`.
pub fn dense_system(r: &quasistatic::statics::ReducedSystem) -> Vec<f64> {
    let mut m = vec![0.0; r.rows() * r.cols()];
    for i in 0..r.rows() {
        for &(c, v) in &r.entries()[r.row_start()[i]..r.row_start()[i + 1]] {
            m[i * r.cols() + c] = v;
        }
    }
    m.extend_from_slice(r.r());
    m
}

/// For each printed equation, its value and its scale (the sum of its terms' sizes) for the
/// unknowns `x` at symbol values `values`: a printed view holds when the value is rounding.
pub fn printed_residuals(
    display: &quasistatic::statics::equations::Display,
    values: &[f64],
    x: &[f64],
) -> Vec<(f64, f64)> {
    display
        .equations
        .iter()
        .map(|e| {
            let mut sum = display.pool.eval(e.constant, values);
            let mut scale = sum.abs();
            for &(c, coef) in &e.terms {
                let t = display.pool.eval(coef, values) * x[c];
                sum += t;
                scale += t.abs();
            }
            (sum, scale)
        })
        .collect()
}

/// A property test's configuration with `cases` cases from a fixed seed, so that CI runs the
/// same cases every time (a failure there is reproducible, and a red CI is the code's, not
/// the dice's). `PROPTEST_RNG_SEED=N` runs other cases, to explore.
pub fn proptest_config(cases: u32) -> proptest::test_runner::Config {
    let mut config = proptest::test_runner::Config {
        cases,
        ..Default::default()
    };
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        config.rng_seed = proptest::test_runner::RngSeed::Fixed(0x5eed_2026);
    }
    config
}

/// Sweeps `p` over `ground` at world x = `xs` (y and heading 0) with `chains`.
#[allow(dead_code)]
pub fn sweep_chains(
    p: &Pipeline,
    ground: &quasistatic::terrain::Terrain,
    chains: &[quasistatic::NamedChain],
    xs: impl Iterator<Item = f64>,
) -> quasistatic::placement::TraverseReport {
    use quasistatic::placement::{LiftCache, Rover, Station, Traversal};
    let rover = Rover::new(p.model()).expect("a placeable model");
    let lifts = LiftCache::new();
    let t = Traversal::new(
        p.model(),
        p.plan(),
        &rover,
        ground,
        chains,
        &lifts,
        Default::default(),
    );
    let stations: Vec<Station> = xs
        .map(|x| Station {
            x,
            ..Default::default()
        })
        .collect();
    t.run(&stations, &|| {})
        .expect("every station on the terrain")
}

// ---------------------------------------------------------------------------------------------
// Re-checks of a traversed position, shared by `tests/terrain_campaign.rs` and the fuzz target
// `fuzz/fuzz_targets/terrain_traversal.rs`.

/// What is wrong with one traversed position, if anything: a placed wheel centre under the
/// terrain; for the exact chain's solved result, torques beyond the motor limits, normal
/// forces below `n_min`, figures that are not finite.
pub fn position_defects(
    p: &Pipeline,
    terrain: &quasistatic::Terrain,
    q: &quasistatic::placement::PositionReport,
) -> Vec<String> {
    let mut defects = Vec::new();
    let model = p.model();
    if q.status == quasistatic::placement::PositionStatus::Placed {
        for (contact, pose) in &q.contacts {
            let c = &pose.centre;
            let (x, y, z) = match c.len() {
                3 => (c[0], c[1], c[2]),
                _ => (c[0], 0.0, c[1]),
            };
            if let Ok(surface) = terrain.height(x, y)
                && z < surface - 1e-6
            {
                defects.push(format!(
                    "{contact}: centre {:.4} m under the terrain",
                    surface - z
                ));
            }
        }
    }
    let Some(s) = q.strategies.get("exact") else {
        return defects;
    };
    if s.status != quasistatic::placement::StrategyStatus::Solved {
        return defects;
    }
    for (id, motor) in model.motors() {
        let name = &model.joint(id).name;
        let limit = model.constant_value(motor.limit);
        if let Some(t) = s.torques.get(name)
            && (!t.is_finite() || t.abs() > limit * (1.0 + 1e-6) + 1e-9)
        {
            defects.push(format!("torque {name} = {t} beyond {limit}"));
        }
    }
    let n_min = quasistatic::NamedChain::exact().chain.settings.n_min;
    for (contact, n) in &s.normals {
        if !n.is_finite() || *n < n_min * (1.0 - 1e-6) - 1e-9 {
            defects.push(format!("normal {contact} = {n} below n_min {n_min}"));
        }
    }
    if s.required_mu.is_some_and(|m| !(m.is_finite() && m >= 0.0)) {
        defects.push(format!("required friction {:?}", s.required_mu));
    }
    defects
}

/// The compiled rover of `pipeline` and the working memory it needs, in values.
pub fn compiled(pipeline: &quasistatic::Pipeline) -> (Vec<u8>, usize) {
    use quasistatic::compile::{CompileSettings, compile};
    let blob = compile(
        pipeline.model(),
        pipeline.plan(),
        &CompileSettings::default(),
    )
    .unwrap();
    let needed = quasistatic_onboard::required_f64s(&blob).unwrap();
    (blob, needed)
}
