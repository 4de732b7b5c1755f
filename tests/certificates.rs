//! Certified optima against an independent formulation, over random states of every shipped
//! model and of the generated families, with motor limits drawn so that they bind.
//!
//! The independent formulation is clarabel, called directly here (not through the optimiser's
//! wrapper), on the reduced system `M U = R` in the original unknowns (every contact force and
//! motor torque) with the ratio constraints written out: never the solution-space LPs the exact
//! stage solves, so that a bug in that formulation (its coordinates, its margins, its bounds)
//! cannot pass both. For a certificate `[lower, upper]`:
//! - at `mu = lower (1 - 1e-8)` the program `min s` subject to `M U = R`, the limits,
//!   `N_i >= n_min` and `ratio_i(U) - mu <= s / N_i` must have `s >= 0`: a verified point with
//!   `s < 0` has every ratio below the certified lower bound and refutes it;
//! - at `mu = upper (1 + 1e-8)` it must have `s <= 0`: a point as good as the upper bound
//!   exists, so the check has two sides and fails when the formulations disagree either way.
//!
//! Models with rolling resistance are checked at the converged linearisation (the reduced
//! system with the report's rolling coefficients).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT,
    SolverStatus, SupportedConeT, ZeroConeT,
};
use common::Rng;
use quasistatic::Pipeline;
use quasistatic::model::State;
use quasistatic::optimize::{Chain, ChainStatus, SlipMeasure};
use quasistatic::statics::{ReducedSystem, UnknownKind};

/// The relative step below `lower` and above `upper` at which the programs are solved.
const STEP: f64 = 1e-8;

/// One reduced system with its unknowns' roles.
struct Original<'a> {
    reduced: &'a ReducedSystem,
    /// Per wheel: the columns of N, T and (where carried) L.
    wheels: Vec<(usize, usize, Option<usize>)>,
    /// Per motor: its column and limit.
    motors: Vec<(usize, f64)>,
    n_min: f64,
}

impl<'a> Original<'a> {
    fn new(p: &Pipeline, reduced: &'a ReducedSystem, n_min: f64) -> Self {
        let unknowns = &p.plan().equations().unknowns()[..p.plan().interest()];
        let col = |joint: &str, kind: UnknownKind| {
            unknowns
                .iter()
                .position(|u| u.joint == joint && u.kind == kind)
        };
        let mut wheels = Vec::new();
        let mut motors = Vec::new();
        let mut limits = p.plan().motor_limits().iter();
        for (k, u) in unknowns.iter().enumerate() {
            match u.kind {
                UnknownKind::Normal => {
                    if let Some(t) = col(&u.joint, UnknownKind::Tangential) {
                        wheels.push((k, t, col(&u.joint, UnknownKind::Lateral)));
                    }
                }
                UnknownKind::Torque => motors.push((k, *limits.next().unwrap())),
                _ => {}
            }
        }
        Original {
            reduced,
            wheels,
            motors,
            n_min,
        }
    }

    /// `min s` over `(U, s)` subject to the original constraints at level `mu`; the optimum
    /// and the point, or `None` when clarabel does not solve it to full accuracy.
    fn level(&self, mu: f64, cone: bool) -> Option<(f64, Vec<f64>)> {
        let n = self.reduced.cols();
        let s = n;
        let (mut rows, mut cols, mut vals, mut b) = (vec![], vec![], vec![], vec![]);
        let mut row = 0;
        let mut entry = |r: usize, c: usize, v: f64| {
            rows.push(r);
            cols.push(c);
            vals.push(v);
        };
        // M U = R.
        for i in 0..self.reduced.rows() {
            for &(c, a) in self.reduced.row(i) {
                entry(row, c, a);
            }
            b.push(self.reduced.r()[i]);
            row += 1;
        }
        let equalities = row;
        // -N_i <= -n_min; +-m_k <= limit_k.
        for &(nc, _, _) in &self.wheels {
            entry(row, nc, -1.0);
            b.push(-self.n_min);
            row += 1;
        }
        for &(mc, limit) in &self.motors {
            for sign in [1.0, -1.0] {
                entry(row, mc, sign);
                b.push(limit);
                row += 1;
            }
        }
        // Traction: +-T_i - mu N_i - s <= 0.
        let mut socs = 0;
        for &(nc, tc, lc) in &self.wheels {
            if cone && lc.is_some() {
                continue;
            }
            for sign in [1.0, -1.0] {
                entry(row, tc, sign);
                entry(row, nc, -mu);
                entry(row, s, -1.0);
                b.push(0.0);
                row += 1;
            }
        }
        let inequalities = row - equalities;
        // Friction cone: (mu N_i + s, T_i, L_i) in the second-order cone.
        for &(nc, tc, lc) in &self.wheels {
            let Some(lc) = lc.filter(|_| cone) else {
                continue;
            };
            entry(row, nc, -mu);
            entry(row, s, -1.0);
            entry(row + 1, tc, -1.0);
            entry(row + 2, lc, -1.0);
            b.extend([0.0; 3]);
            row += 3;
            socs += 1;
        }
        let a = CscMatrix::new_from_triplets(row, n + 1, rows, cols, vals);
        let p = CscMatrix::zeros((n + 1, n + 1));
        let mut q = vec![0.0; n + 1];
        q[s] = 1.0;
        let mut cones: Vec<SupportedConeT<f64>> = vec![ZeroConeT(equalities)];
        cones.push(NonnegativeConeT(inequalities));
        cones.extend((0..socs).map(|_| SecondOrderConeT(3)));
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(1e-11)
            .tol_gap_rel(1e-11)
            .tol_feas(1e-11)
            .max_iter(400)
            .build()
            .unwrap();
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
        solver.solve();
        (solver.solution.status == SolverStatus::Solved)
            .then(|| (solver.solution.obj_val, solver.solution.x.clone()))
    }

    /// The largest ratio at `u` (the cone ratio on contacts with a lateral force when `cone`),
    /// or `None` when `u` does not satisfy `M U = R`, the limits and `N_i >= n_min` to 1e-9.
    fn verified_ratio(&self, u: &[f64], cone: bool) -> Option<f64> {
        let scale = self.reduced.r().iter().fold(1.0f64, |a, r| a.max(r.abs()));
        let feasible = self.reduced.residual(u) <= 1e-9 * scale
            && self
                .wheels
                .iter()
                .all(|&(nc, _, _)| u[nc] >= self.n_min * (1.0 - 1e-9))
            && self
                .motors
                .iter()
                .all(|&(mc, limit)| u[mc].abs() <= limit * (1.0 + 1e-9));
        feasible.then(|| {
            self.wheels
                .iter()
                .map(|&(nc, tc, lc)| {
                    let l = lc.filter(|_| cone).map_or(0.0, |l| u[l]);
                    u[tc].hypot(l) / u[nc]
                })
                .fold(0.0, f64::max)
        })
    }
}

/// What the campaign saw.
#[derive(Default)]
struct Tally {
    certified: usize,
    /// Certified states with a motor at its limit.
    limited: usize,
    /// Certified states the independent solver could not decide (counted, not failures).
    undecided: usize,
    defects: Vec<String>,
}

/// A random closed state: contact angles within 0.6 rad, the rest within 0.25.
fn random_state(p: &Pipeline, rng: &mut Rng) -> Option<State> {
    common::random_state_within(p.model(), rng, 0.6, 0.25)
}

/// Checks the exact chain's certificate at `state` against the independent programs.
fn check(p: &Pipeline, state: &State, measure: SlipMeasure, label: &str, tally: &mut Tally) {
    let mut chain = Chain::exact();
    chain.settings.measure = measure;
    let Ok(report) = p.optimize(state, &chain) else {
        return;
    };
    if report.status != ChainStatus::Solved {
        return;
    }
    let Some(c) = report.reference.as_ref().filter(|c| c.certified) else {
        return;
    };
    tally.certified += 1;
    // The solution itself: the full per-part equilibrium, the limits and n_min.
    let defects = common::solved_defects(
        p,
        state,
        &report,
        p.plan().motor_limits(),
        chain.settings.n_min,
    );
    tally
        .defects
        .extend(defects.into_iter().map(|d| format!("{label}: {d}")));
    let reduced = p
        .plan()
        .reduce_with(p.model(), state, &report.rolling_coefficients)
        .unwrap();
    let original = Original::new(p, &reduced, chain.settings.n_min);
    if original
        .motors
        .iter()
        .any(|&(mc, limit)| report.unknowns[mc].abs() >= limit * (1.0 - 1e-5))
    {
        tally.limited += 1;
    }
    let cone = measure == SlipMeasure::FrictionCone;
    let force = original
        .wheels
        .iter()
        .map(|&(nc, _, _)| report.unknowns[nc].abs())
        .fold(1e-9, f64::max);
    let below = c.lower * (1.0 - STEP);
    match original.level(below, cone) {
        Some((s, u)) if s < -1e-10 * force => {
            if let Some(ratio) = original.verified_ratio(&u[..reduced.cols()], cone)
                && ratio < c.lower
            {
                tally.defects.push(format!(
                    "{label}: certified [{}, {}] refuted: a point with ratio {ratio}",
                    c.lower, c.upper
                ));
            }
        }
        Some(_) => {}
        None => tally.undecided += 1,
    }
    let above = c.upper * (1.0 + STEP) + 1e-12;
    match original.level(above, cone) {
        Some((s, _)) if s > 1e-9 * force => tally.defects.push(format!(
            "{label}: no point reaches the certified upper bound {} (s = {s:e})",
            c.upper
        )),
        Some(_) => {}
        None => tally.undecided += 1,
    }
}

/// The campaign over `pipelines` (each a design with its own motor limit), `states` random
/// states each, for each measure.
fn campaign(pipelines: &[(String, Pipeline)], states: usize, measures: &[SlipMeasure]) -> Tally {
    let mut tally = Tally::default();
    for (d, (name, p)) in pipelines.iter().enumerate() {
        let mut rng = Rng::mixed(0xCE57 + d as u64);
        let mut done = 0;
        for attempt in 0..4 * states {
            if done == states {
                break;
            }
            let Some(state) = random_state(p, &mut rng) else {
                continue;
            };
            done += 1;
            for &measure in measures {
                let label = format!("{name} state {attempt} {measure:?}");
                check(p, &state, measure, &label, &mut tally);
            }
        }
    }
    tally
}

/// Every shipped model at its nominal motor limit and at half of it.
fn shipped() -> Vec<(String, Pipeline)> {
    let mut out = Vec::new();
    for name in SHIPPED {
        let limit = common::load(name).plan().motor_limits()[0];
        for fraction in [1.0, 0.5] {
            out.push((
                format!("{name} (max_trq {})", limit * fraction),
                variant(name, limit * fraction),
            ));
        }
    }
    out
}

const SHIPPED: [&str; 4] = ["three_wheels", "rocker_bogie", "shrimp", "shrimp_rigid"];

fn variant(name: &str, max_trq: f64) -> Pipeline {
    let path = format!("{}/models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
    Pipeline::load_with(&path, &[("max_trq".into(), max_trq)]).unwrap()
}

/// Random states of every shipped model, each with a motor limit drawn below the largest
/// torque of its optimum at the nominal limit (between 55% and 100% of it), so that the limits
/// bind in most states.
fn binding_campaign(states: usize, measures: &[SlipMeasure]) -> Tally {
    let mut tally = Tally::default();
    let mut variants: std::collections::HashMap<(usize, u64), Pipeline> = Default::default();
    for (m, name) in SHIPPED.iter().enumerate() {
        let nominal = common::load(name);
        let mut rng = Rng::mixed(0xB1D + m as u64);
        let mut done = 0;
        for attempt in 0..4 * states {
            if done == states {
                break;
            }
            let Some(state) = random_state(&nominal, &mut rng) else {
                continue;
            };
            let Ok(r) = nominal.optimize(&state, &Chain::exact()) else {
                continue;
            };
            let largest = r.torques.iter().map(|(_, t)| t.abs()).fold(0.0, f64::max);
            if r.status != ChainStatus::Solved || !(largest > 0.0) {
                continue;
            }
            done += 1;
            // Three significant digits, so that nearby draws share a design.
            let limit = format!("{:.2e}", largest * (0.55 + 0.45 * rng.unit()));
            let limit: f64 = limit.parse().unwrap();
            let p = variants
                .entry((m, limit.to_bits()))
                .or_insert_with(|| variant(name, limit));
            for &measure in measures {
                let label = format!("{name} (max_trq {limit}) state {attempt} {measure:?}");
                check(p, &state, measure, &label, &mut tally);
            }
        }
    }
    tally
}

fn assert_clean(tally: &Tally, at_least: usize, limits_bind: bool) {
    assert!(
        tally.defects.is_empty(),
        "{} of {} certificates disagree with the independent formulation: {:#?}",
        tally.defects.len(),
        tally.certified,
        &tally.defects[..tally.defects.len().min(10)]
    );
    assert!(
        tally.certified >= at_least,
        "only {} certified states ({} with a limit binding)",
        tally.certified,
        tally.limited
    );
    // The limits must bind in a large share, or the campaign misses the regime it is for.
    assert!(
        !limits_bind || tally.limited * 3 >= tally.certified,
        "a motor limit binds in only {} of {} states",
        tally.limited,
        tally.certified
    );
    assert!(
        tally.undecided * 50 <= 2 * tally.certified,
        "the independent solver could not decide {} programs",
        tally.undecided
    );
}

#[test]
fn certificates_of_the_shipped_models_hold_against_clarabel_in_the_original_unknowns() {
    let tally = campaign(
        &shipped(),
        60,
        &[SlipMeasure::Traction, SlipMeasure::FrictionCone],
    );
    assert_clean(&tally, 8 * 60, false);
}

#[test]
fn certificates_hold_against_clarabel_where_the_motor_limits_bind() {
    let tally = binding_campaign(250, &[SlipMeasure::Traction, SlipMeasure::FrictionCone]);
    assert_clean(&tally, 2 * 250, true);
}

/// The two certificates issue 20 found refuted: a constraint margin of 1e-6 made the exact
/// stage certify a shrunk problem, which the slip ratio near lift-off amplified (241.4276
/// certified where 241.0392 is reachable). Both are checked here against the independent
/// formulation, and the first against the optimum HiGHS found for it.
#[test]
fn the_certificates_issue_20_refuted_hold() {
    let cases: [(f64, [(&str, f64); 5]); 2] = [
        (
            3.0,
            [
                ("pitch", -0.19780498363575694),
                ("fork", -0.4903941825439706),
                ("delta_front", -0.12131519632178223),
                ("delta_middle", 0.2584773369539799),
                ("delta_rear", -0.7420003370241745),
            ],
        ),
        (
            2.0,
            [
                ("pitch", 0.17453292509423857),
                ("fork", -0.3025213026833047),
                ("delta_front", 0.0),
                ("delta_middle", 0.1745329250942392),
                ("delta_rear", 0.17453292509423804),
            ],
        ),
    ];
    let mut tally = Tally::default();
    for (k, (max_trq, values)) in cases.iter().enumerate() {
        let p = variant("three_wheels", *max_trq);
        let mut state = p.model().default_state();
        for (name, value) in values {
            p.model().set(&mut state, name, *value).unwrap();
        }
        p.model().close(&mut state).unwrap();
        check(
            &p,
            &state,
            SlipMeasure::Traction,
            &format!("case {k}"),
            &mut tally,
        );
        if k == 0 {
            let r = p.optimize(&state, &Chain::exact()).unwrap();
            let c = r.reference.unwrap();
            assert!(
                c.lower <= 241.0392 && c.upper >= 241.0391,
                "[{}, {}] misses HiGHS's 241.03920",
                c.lower,
                c.upper
            );
        }
    }
    assert_eq!(tally.certified, 2, "both states certified");
    assert!(tally.defects.is_empty(), "{:#?}", tally.defects);
}

#[cfg(feature = "families")]
#[test]
fn certificates_of_the_generated_families_hold_against_clarabel_in_the_original_unknowns() {
    use quasistatic::families::{bogie_train, wheeled_chain};
    let mut designs = Vec::new();
    for (name, model) in [
        ("bogie_train(1)", bogie_train(1)),
        ("bogie_train(3)", bogie_train(3)),
        ("wheeled_chain(2)", wheeled_chain(2)),
        ("wheeled_chain(4)", wheeled_chain(4)),
    ] {
        designs.push((name.to_string(), Pipeline::new(model.unwrap())));
    }
    // The families' limits are fixed by their builders: this checks the generated structures
    // (longer chains, more loops), the shipped models check the limits.
    let tally = campaign(&designs, 100, &[SlipMeasure::Traction]);
    assert_clean(&tally, 200, false);
}

/// The exhaustive run: `cargo test --release --test certificates -- --ignored`.
#[test]
#[ignore]
fn certificates_hold_over_thousands_of_states() {
    let measures = [SlipMeasure::Traction, SlipMeasure::FrictionCone];
    for tally in [
        campaign(&shipped(), 1000, &measures),
        binding_campaign(2500, &measures),
    ] {
        eprintln!(
            "{} certified, {} with a limit binding, {} undecided",
            tally.certified, tally.limited, tally.undecided
        );
        assert_clean(&tally, 4 * 1000, false);
    }
}

/// Holding still with a wheel in a step's corner: the model with the wheel's second contact
/// (hyperstatic: the wheel can be squeezed between the ground and the face) is certified
/// against the independent formulation, at the Shrimp's corner station of issue 20 and at
/// ThreeWheels' three corners, for both measures and at the nominal and a binding motor limit.
#[test]
fn certificates_of_a_wheel_in_a_corner_hold_against_clarabel() {
    use quasistatic::placement::{LiftCache, Rover, Station, place};
    use quasistatic::terrain::Terrain;
    let cases = [
        ("shrimp", "step:at=0.5,height=0.1", vec![0.2]),
        // Just past each wheel's corner event (found by `traverse`'s event search).
        (
            "three_wheels",
            "step:at=0.8,height=0.02",
            vec![0.14, 0.44, 0.7466666650000001],
        ),
    ];
    let mut tally = Tally::default();
    let mut corners = 0;
    for (name, ground, stations) in cases {
        for max_trq in [None, Some(0.5)] {
            let p = match max_trq {
                None => Pipeline::load(format!("models/{name}.ron")).unwrap(),
                Some(f) => {
                    let nominal = Pipeline::load(format!("models/{name}.ron")).unwrap();
                    let limit = nominal.plan().motor_limits()[0];
                    variant(name, f * limit)
                }
            };
            let rover = Rover::new(p.model()).unwrap();
            let terrain = Terrain::parse_arg(ground, std::path::Path::new(".")).unwrap();
            let lifts = LiftCache::new();
            for &x in &stations {
                let station = Station {
                    x,
                    ..Default::default()
                };
                let placed = place(p.model(), &rover, &terrain, station, None).unwrap();
                let doubled: Vec<String> = placed
                    .wheels
                    .iter()
                    .filter(|w| w.behind.is_some())
                    .map(|w| w.contact.clone())
                    .collect();
                if doubled.is_empty() {
                    continue;
                }
                corners += 1;
                let sub = lifts.get(p.model(), &[], &doubled).unwrap();
                let two = Pipeline::new(sub.model.clone());
                let state = sub.state(&placed);
                for measure in [SlipMeasure::Traction, SlipMeasure::FrictionCone] {
                    check(&two, &state, measure, &format!("{name} at {x}"), &mut tally);
                }
            }
        }
    }
    assert!(
        corners >= 6,
        "only {corners} stations had a wheel in a corner"
    );
    assert_clean(&tally, 2 * corners - 2, false);
}

/// The Shrimp with its rear wheel against the face of a 0.195 m step and its other wheels on
/// top, at stations 1e-11 m apart: the exact stage left some of them uncertified at 1.29,
/// their optimum 0.49 (it stopped at its start, which sat a rounding past a torque limit where
/// the level program's answer lay a rounding past the same limit). Each is certified now, at
/// one optimum, and the certificates hold against clarabel in the original unknowns.
#[test]
fn a_start_on_a_torque_limit_does_not_stop_the_exact_stage() {
    use quasistatic::placement::{Rover, Station, place};
    use quasistatic::terrain::Terrain;
    let p = Pipeline::load("models/shrimp.ron").unwrap();
    let rover = Rover::new(p.model()).unwrap();
    let terrain =
        Terrain::parse_arg("step:at=0.5,height=0.195", std::path::Path::new(".")).unwrap();
    let mut chain = Chain::exact();
    chain.settings.measure = SlipMeasure::FrictionCone;
    let mut tally = Tally::default();
    let mut optima = Vec::new();
    for x in [
        0.64544487752,
        0.64544487755,
        0.64544488,
        0.6454449,
        0.645445,
    ] {
        let station = Station {
            x,
            ..Default::default()
        };
        let placed = place(p.model(), &rover, &terrain, station, None).unwrap();
        let report = p.optimize(&placed.state, &chain).unwrap();
        let c = report.reference.as_ref().unwrap();
        assert!(
            c.certified && report.status == ChainStatus::Solved,
            "at {x}: {:?} [{}, {}] {}",
            report.status,
            c.lower,
            c.upper,
            c.note
        );
        optima.push(c.upper);
        check(
            &p,
            &placed.state,
            SlipMeasure::FrictionCone,
            &format!("at {x}"),
            &mut tally,
        );
    }
    let (lo, hi) = optima
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
    assert!(hi - lo <= 1e-5 * hi, "optima {optima:?}");
    assert_clean(&tally, optima.len(), false);
}
