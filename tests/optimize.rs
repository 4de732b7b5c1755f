//! Guards the optimal wheel torques (paper section V): the paper's chain and the certified
//! optimum give torques that satisfy the statics and the limits, the certificate bounds every
//! heuristic, the ThreeWheels `slope10` trace follows Fig. 7's branch, the unconstrained
//! optimum equalises the slip ratios (Fig. 6b), and the batch API matches single runs.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic::Pipeline;
use quasistatic::model::{Model, State};
use quasistatic::optimize::{Chain, ChainReport, ChainStatus, StageStatus};
use quasistatic::statics::UnknownKind;

/// Smallest admissible normal force of the default chain settings, N.
const N_MIN: f64 = 0.01;

/// A model and its motor torque limit (`max_trq`), N m.
struct Case {
    name: &'static str,
    limit: f64,
}

const THREE_WHEELS: Case = Case {
    name: "three_wheels",
    limit: 2.0,
};

const SHRIMP: Case = Case {
    name: "shrimp",
    limit: 0.5,
};

mod common;
use common::{Rng, load, random_state};

/// A flat-ish state: a uniform slope `s` (pitch and every contact angle), contact angles
/// perturbed by up to `noise`, the other variables (fork) within [-0.1, 0.1], no roll.
fn slope_state(model: &Model, s: f64, noise: f64, rng: &mut Rng) -> State {
    let mut state = model.default_state();
    for var in model.state_variables() {
        let value = match var.name.as_str() {
            "pitch" => s,
            "roll" => 0.0,
            name if name.starts_with("delta") => s + rng.within(noise),
            _ => rng.within(0.1),
        };
        model.set(&mut state, &var.name, value).unwrap();
    }
    model.close(&mut state).unwrap();
    state
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Checks a solved report against the statics at `state` and the constraints.
fn check_solution(p: &Pipeline, case: &Case, state: &State, r: &ChainReport) {
    let what = format!("{} at {:?}", case.name, state.values);
    let reduced = p.reduce(state).unwrap();
    assert_eq!(
        r.unknowns.len(),
        reduced.cols(),
        "{what}: U has one entry a column"
    );
    let res = reduced.residual(&r.unknowns);
    let scale = 1.0f64
        .max(norm(reduced.r()))
        .max(norm(&reduced.m()) * norm(&r.unknowns));
    assert!(
        res <= 1e-7 * scale,
        "{what}: |M U - R| = {res:e} > 1e-7 * {scale:e}"
    );
    let unknowns = &p.plan().equations().unknowns()[..p.plan().interest()];
    let value_of = |name: &str| {
        let k = unknowns
            .iter()
            .position(|u| u.name == name)
            .unwrap_or_else(|| panic!("{what}: no unknown {name}"));
        r.unknowns[k]
    };
    assert_eq!(
        r.contacts.len(),
        unknowns
            .iter()
            .filter(|u| u.kind == UnknownKind::Normal)
            .count(),
        "{what}: one report a contact"
    );
    let force_scale = r
        .contacts
        .iter()
        .map(|c| c.normal.abs())
        .fold(1.0, f64::max);
    for c in &r.contacts {
        assert!(
            c.normal >= N_MIN - 1e-9,
            "{what}: N at {} = {} < n_min (tolerance 1e-9)",
            c.contact,
            c.normal
        );
        // The reported forces are those of U (tolerance 1e-9 of the largest normal force).
        let n = value_of(&format!("N_{}", c.contact));
        let t = value_of(&format!("T_{}", c.contact));
        assert!(
            (n - c.normal).abs() <= 1e-9 * force_scale
                && (t - c.tangential).abs() <= 1e-9 * force_scale,
            "{what}: the report of {} differs from U",
            c.contact
        );
        let ratio = c.tangential.abs() / c.normal;
        assert!(
            (ratio - c.ratio).abs() <= 1e-12 * ratio.max(1.0),
            "{what}: ratio of {} is |T|/N (tolerance 1e-12)",
            c.contact
        );
    }
    let max = r.contacts.iter().map(|c| c.ratio).fold(0.0, f64::max);
    assert!(
        (r.max_ratio - max).abs() <= 1e-12 * max.max(1.0),
        "{what}: max_ratio {} is the largest ratio {max} (tolerance 1e-12)",
        r.max_ratio
    );
    assert_eq!(
        r.torques.len(),
        p.model().motors().count(),
        "{what}: torques"
    );
    for (joint, m) in &r.torques {
        assert!(
            m.abs() <= case.limit + 1e-9,
            "{what}: |m_{joint}| = {} > {} (tolerance 1e-9)",
            m.abs(),
            case.limit
        );
        let u = value_of(&format!("m_{joint}"));
        assert!(
            (u - m).abs() <= 1e-9 * case.limit,
            "{what}: torque {joint} differs from U (tolerance 1e-9 * limit)"
        );
    }
}

/// The paper's chain over random valid states: statics, limits, certificate and trace.
fn paper_chain_over_random_states(case: &Case, seed: u64) {
    let p = load(case.name);
    let mut rng = Rng::mixed(seed);
    let chain = Chain::paper();
    assert!(
        chain.settings.reference,
        "the paper chain computes the reference"
    );
    assert_eq!(chain.settings.n_min, N_MIN);
    let mut solved = 0;
    for _ in 0..15 {
        let state = random_state(p.model(), &mut rng);
        let what = format!("{} at {:?}", case.name, state.values);
        let r = p.optimize(&state, &chain).unwrap();
        if r.status != ChainStatus::Solved {
            assert_eq!(r.status, ChainStatus::Infeasible, "{what}: {:?}", r.stages);
            continue;
        }
        solved += 1;
        check_solution(&p, case, &state, &r);
        let (lower, upper) = r.reference.as_ref().expect("the reference is on").bounds();
        assert!(lower <= upper, "{what}: certificate [{lower}, {upper}]");
        assert!(
            lower <= r.max_ratio + 1e-9,
            "{what}: lower bound {lower} above the chain's {} (tolerance 1e-9)",
            r.max_ratio
        );
        assert!(
            upper <= r.max_ratio + 1e-7,
            "{what}: the exact value {upper} is above the chain's {} (tolerance 1e-7)",
            r.max_ratio
        );
        for s in &r.stages {
            if let (StageStatus::Solved, Some(f)) = (s.status, s.objective) {
                assert!(
                    lower <= f + 1e-9,
                    "{what}: the certified lower bound {lower} is above stage {}'s {f} (tolerance 1e-9)",
                    s.name
                );
            }
        }
        let first_valid = r
            .stages
            .iter()
            .find(|s| s.status == StageStatus::Solved && s.objective.is_some())
            .expect("a solved chain has a valid stage");
        let f0 = first_valid.objective.unwrap();
        assert!(
            r.max_ratio <= f0 + 1e-9,
            "{what}: the chain ends at {} above its first valid stage {} ({f0}, tolerance 1e-9)",
            r.max_ratio,
            first_valid.name
        );
    }
    assert!(
        solved >= 10,
        "{}: only {solved} of 15 random states solved",
        case.name
    );
}

#[test]
fn paper_chain_three_wheels_satisfies_statics_limits_and_certificate() {
    paper_chain_over_random_states(&THREE_WHEELS, 11);
}

#[test]
fn paper_chain_shrimp_satisfies_statics_limits_and_certificate() {
    paper_chain_over_random_states(&SHRIMP, 12);
}

#[test]
fn flat_ground_needs_no_traction() {
    for case in [&THREE_WHEELS, &SHRIMP] {
        let p = load(case.name);
        let state = p.state(Some("flat"), &[]).unwrap();
        assert!(
            state.values.iter().all(|&v| v == 0.0),
            "{}: flat",
            case.name
        );
        for (label, chain) in [("paper", Chain::paper()), ("exact", Chain::exact())] {
            let r = p.optimize(&state, &chain).unwrap();
            assert_eq!(r.status, ChainStatus::Solved, "{} {label}", case.name);
            assert!(
                r.max_ratio.abs() <= 1e-9,
                "{} {label}: optimum ratio {} on flat ground (tolerance 1e-9)",
                case.name,
                r.max_ratio
            );
            let (lower, upper) = r.reference.as_ref().expect("reference").bounds();
            assert!(
                lower.abs() <= 1e-9 && upper.abs() <= 1e-9,
                "{} {label}: certificate [{lower}, {upper}] (tolerance 1e-9)",
                case.name
            );
            check_solution(&p, case, &state, &r);
        }
    }
}

#[test]
fn slope10_trace_follows_the_simplex_branch() {
    let p = load(THREE_WHEELS.name);
    let state = p.state(Some("slope10"), &[]).unwrap();
    let chain = Chain::paper();
    let r = p.optimize(&state, &chain).unwrap();
    assert_eq!(r.status, ChainStatus::Solved, "{:?}", r.stages);
    let trace: Vec<(&str, StageStatus)> = r
        .stages
        .iter()
        .map(|s| (s.name.as_str(), s.status))
        .collect();
    let names: Vec<&str> = trace.iter().map(|t| t.0).collect();
    assert_eq!(
        names,
        [
            "equal_torques",
            "fixed_point",
            "simplex",
            "gradient",
            "exact (reference)"
        ],
        "trace {trace:?}"
    );
    let equal = &r.stages[0];
    assert_eq!(equal.status, StageStatus::Invalid, "trace {trace:?}");
    assert!(
        equal.note.contains("N_contact_front"),
        "the equal-torques note names the front normal force: {}",
        equal.note
    );
    assert_eq!(r.stages[1].status, StageStatus::Skipped, "trace {trace:?}");
    assert_eq!(r.stages[2].status, StageStatus::Solved, "trace {trace:?}");
    // The equal-torques point violates exactly the front wheel's normal force constraint.
    let problem =
        quasistatic::optimize::problem_at(p.model(), p.plan(), &state, &[], &chain.settings)
            .unwrap();
    let z = equal.point.as_ref().expect("the equal-torques point");
    let (_, violated) = problem.violation(z);
    assert_eq!(
        violated,
        ["N_contact_front >= 0.01"],
        "violations at equal torques"
    );
    let front = problem
        .wheels()
        .iter()
        .find(|w| w.contact == "contact_front")
        .unwrap();
    assert!(
        front.normal.at(z) < N_MIN,
        "front normal force {} at equal torques",
        front.normal.at(z)
    );
    let torques: Vec<f64> = problem.motors().iter().map(|m| m.torque.at(z)).collect();
    assert!(
        torques
            .iter()
            .all(|t| (t - torques[0]).abs() <= 1e-9 * torques[0].abs().max(1.0)),
        "equal torques {torques:?} (tolerance 1e-9)"
    );
    check_solution(&p, &THREE_WHEELS, &state, &r);
}

#[test]
fn unconstrained_optimum_equalises_the_slip_ratios() {
    // Fig. 6b: where no constraint is active at the optimum, the wheels' ratios are equal.
    for (case, seed) in [(&THREE_WHEELS, 21), (&SHRIMP, 22)] {
        let p = load(case.name);
        let mut rng = Rng::mixed(seed);
        let mut states = vec![slope_state(p.model(), 0.05, 0.0, &mut rng)];
        for k in 0..11 {
            let s = 0.02 + 0.1 * rng.unit();
            let noise = if k < 4 { 0.0 } else { 0.05 };
            states.push(slope_state(p.model(), s, noise, &mut rng));
        }
        let mut found = 0;
        for state in &states {
            let what = format!("{} at {:?}", case.name, state.values);
            let r = p.optimize(state, &Chain::exact()).unwrap();
            if r.status != ChainStatus::Solved {
                continue;
            }
            check_solution(&p, case, state, &r);
            let inactive = r.contacts.iter().all(|c| c.normal > N_MIN * 10.0)
                && r.torques.iter().all(|(_, m)| m.abs() < 0.95 * case.limit);
            if !inactive {
                continue;
            }
            found += 1;
            let ratios: Vec<f64> = r
                .contacts
                .iter()
                .map(|c| c.ratio)
                .filter(|&x| x > 1e-9)
                .collect();
            assert!(!ratios.is_empty(), "{what}: a sloped state needs traction");
            let hi = ratios.iter().copied().fold(0.0, f64::max);
            let lo = ratios.iter().copied().fold(f64::INFINITY, f64::min);
            assert!(
                hi - lo <= 1e-5 * hi,
                "{what}: ratios {ratios:?} are not equal (tolerance 1e-5 relative)"
            );
        }
        assert!(
            found >= 1,
            "{}: no state with an unconstrained optimum among {} flat-ish states",
            case.name,
            states.len()
        );
    }
}

/// Runs the exact chain over random valid states; calls `check` on every solved one.
fn exact_over_random_states(check: impl Fn(&str, &ChainReport, (f64, f64))) {
    for (case, seed) in [(&THREE_WHEELS, 31), (&SHRIMP, 32)] {
        let p = load(case.name);
        let mut rng = Rng::mixed(seed);
        let mut certified = 0;
        for _ in 0..12 {
            let state = random_state(p.model(), &mut rng);
            let what = format!("{} at {:?}", case.name, state.values);
            let r = p.optimize(&state, &Chain::exact()).unwrap();
            if r.status != ChainStatus::Solved {
                assert_eq!(r.status, ChainStatus::Infeasible, "{what}: {:?}", r.stages);
                continue;
            }
            certified += 1;
            check_solution(&p, case, &state, &r);
            let bounds = r.reference.clone().expect("the exact chain certifies");
            check(&what, &r, bounds.bounds());
        }
        assert!(
            certified >= 8,
            "{}: only {certified} of 12 solved",
            case.name
        );
    }
}

#[test]
fn exact_chain_solutions_are_valid_and_bounded() {
    exact_over_random_states(|what, r, (lower, upper)| {
        assert!(
            0.0 <= lower && lower <= upper,
            "{what}: certificate [{lower}, {upper}]"
        );
        assert!(
            (r.max_ratio - upper).abs() <= 1e-12 * upper.max(1.0),
            "{what}: the exact solution's ratio {} is the upper bound {upper} (tolerance 1e-12)",
            r.max_ratio
        );
        let exact = r
            .stages
            .iter()
            .find(|s| s.name == "exact")
            .expect("the exact stage");
        assert_eq!(
            exact.certificate.as_ref().map(|c| c.bounds()),
            Some((lower, upper)),
            "{what}: the stage's bounds are the reference"
        );
    });
}

#[test]
fn exact_chain_certifies_the_optimum() {
    exact_over_random_states(|what, r, (lower, upper)| {
        let exact = r
            .stages
            .iter()
            .find(|s| s.name == "exact")
            .expect("the exact stage");
        // The certificate's documented tolerance: relative 1e-6 plus absolute 1e-7 (the
        // interior-point solver's accuracy bounds how tight an infeasibility proof can be).
        let tol = quasistatic::optimize::stages::ExactSettings::default();
        assert!(
            upper - lower <= tol.tolerance * upper + tol.absolute_tolerance,
            "{what}: gap {:e} above {} * {upper:e} + {} (stage {:?}: {})",
            upper - lower,
            tol.tolerance,
            tol.absolute_tolerance,
            exact.status,
            exact.note
        );
    });
}

fn same_f64(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

#[test]
fn batch_runs_equal_single_runs_in_input_order() {
    for (case, seed) in [(&THREE_WHEELS, 41), (&SHRIMP, 42)] {
        let p = load(case.name);
        let mut rng = Rng::mixed(seed);
        let mut states: Vec<State> = (0..6).map(|_| random_state(p.model(), &mut rng)).collect();
        states.push(p.state(Some("slope10"), &[]).unwrap());
        states.push(p.state(Some("flat"), &[]).unwrap());
        let chain = Chain::paper();
        let batch = p.optimize_batch(&states, &chain, &Default::default());
        assert_eq!(
            batch.len(),
            states.len(),
            "{}: one result a state",
            case.name
        );
        for (k, (state, b)) in states.iter().zip(&batch).enumerate() {
            let what = format!("{} state {k} {:?}", case.name, state.values);
            let b = b.as_ref().unwrap();
            let s = p.optimize(state, &chain).unwrap();
            // Deterministic: the batch gives bit-identical numbers (tolerance 0).
            assert_eq!(b.status, s.status, "{what}: status");
            assert!(
                same_f64(b.max_ratio, s.max_ratio),
                "{what}: max_ratio {} vs {}",
                b.max_ratio,
                s.max_ratio
            );
            assert_eq!(b.torques.len(), s.torques.len(), "{what}");
            for (x, y) in b.torques.iter().zip(&s.torques) {
                assert!(
                    x.0 == y.0 && same_f64(x.1, y.1),
                    "{what}: torque {x:?} vs {y:?}"
                );
            }
            assert!(
                b.unknowns.len() == s.unknowns.len()
                    && b.unknowns
                        .iter()
                        .zip(&s.unknowns)
                        .all(|(x, y)| same_f64(*x, *y)),
                "{what}: U"
            );
            assert_eq!(
                b.reference
                    .as_ref()
                    .map(|c| (c.lower.to_bits(), c.upper.to_bits())),
                s.reference
                    .as_ref()
                    .map(|c| (c.lower.to_bits(), c.upper.to_bits())),
                "{what}: reference"
            );
            let trace = |r: &ChainReport| -> Vec<(String, StageStatus)> {
                r.stages
                    .iter()
                    .map(|st| (st.name.clone(), st.status))
                    .collect()
            };
            assert_eq!(trace(b), trace(&s), "{what}: trace");
        }
        // Input order: the results differ from state to state, so a permutation would show.
        let ratios: Vec<f64> = batch
            .iter()
            .map(|r| r.as_ref().unwrap().max_ratio)
            .collect();
        assert!(
            ratios.windows(2).any(|w| !same_f64(w[0], w[1])),
            "{}: the states give distinct results",
            case.name
        );
    }
}

/// Regression: the gradient stage used to stop at the simplex vertex (or after two steps) when
/// one ratio was far steeper than the others near `N_i = N_min`, ending at f = 221 against an
/// optimum of 0.59. From the simplex start it must now end within 0.1 % of the certified value.
#[test]
fn gradient_descends_from_the_simplex_vertex_to_near_the_optimum() {
    let p = load("three_wheels");
    let states: Vec<State> = vec![
        p.state(Some("slope10"), &[]).unwrap(),
        p.state(Some("step_front"), &[]).unwrap(),
        p.state(
            None,
            &[
                ("pitch", 0.044264036896565224),
                ("fork", -0.0889992470167818),
                ("delta_front", 0.033731199937949555),
                ("delta_middle", 0.0738393179693525),
                ("delta_rear", 0.006825302761328186),
            ],
        )
        .unwrap(),
        p.state(
            None,
            &[
                ("pitch", 0.09101737815794148),
                ("fork", -0.05493138161566633),
                ("delta_front", 0.09373221317285216),
                ("delta_middle", 0.0977557651117302),
                ("delta_rear", 0.09756736546078118),
            ],
        )
        .unwrap(),
    ];
    for (k, state) in states.iter().enumerate() {
        let r = p.optimize(state, &Chain::paper()).unwrap();
        assert_eq!(r.status, ChainStatus::Solved, "state {k}");
        let simplex = r.stages.iter().find(|s| s.name == "simplex").unwrap();
        assert_eq!(
            simplex.status,
            StageStatus::Solved,
            "state {k}: the simplex branch runs"
        );
        let (_, best) = r.reference.as_ref().unwrap().bounds();
        assert!(
            r.max_ratio <= best * (1.0 + 1e-3) + 1e-9,
            "state {k}: the chain ends at {} against the optimum {best} (tolerance 0.1 %)",
            r.max_ratio
        );
    }
}

/// Each motor of a rocker-bogie `report` balances its wheel's traction and the exact
/// Hertz-Foeppl torque `M_r = 0.15 sqrt(R N^3 / (l E))` at the reported normal force, to
/// `relative` of the expected torque (or of `floor`, where that is larger), and the resistance
/// is not zero.
fn motors_follow_hertz_foeppl(report: &ChainReport, label: &str, (relative, floor): (f64, f64)) {
    let (r, l, e1, e2) = (0.10, 0.12, 7.0e10, 2.0e5);
    let e = 2.0 * e1 * e2 / (e1 + e2);
    for w in &report.contacts {
        let joint = w.wheel.replace("wheel_", "axle_");
        let torque = report
            .torques
            .iter()
            .find(|(j, _)| *j == joint)
            .map(|(_, t)| *t)
            .unwrap();
        let m_r = 0.15 * (r * w.normal.powi(3) / (l * e)).sqrt();
        let expected = r * w.tangential + m_r;
        assert!(
            (torque - expected).abs() <= relative * expected.abs().max(floor),
            "{label}, {}: motor {torque} vs r T + M_r = {expected} (tolerance {relative:e} relative)",
            w.wheel
        );
        assert!(m_r > 0.0, "{label}: the resistance is not zero");
    }
}

/// Rolling resistance (Hertz-Foeppl, section II): after the re-linearisation settles, each
/// motor balances its wheel's traction and the nonlinear resistance torque
/// `M_r = 0.15 sqrt(R N^3 / (l E))`, `E = 2 E1 E2 / (E1 + E2)`, and the solution still satisfies
/// the full per-part equilibrium with the linearised coefficients.
#[test]
fn rolling_resistance_torque_follows_hertz_foeppl() {
    let p = load("rocker_bogie");
    for name in ["flat", "slope10"] {
        let state = p.state(Some(name), &[]).unwrap();
        let report = p.optimize(&state, &Chain::paper()).unwrap();
        assert_eq!(report.status, ChainStatus::Solved, "{name}");
        let rolling = report
            .rolling
            .as_ref()
            .expect("the rocker-bogie has rolling data");
        assert!(
            rolling.converged && rolling.change <= Chain::paper().settings.rolling.tolerance,
            "{name}: the linearisation settled ({})",
            rolling.change
        );
        motors_follow_hertz_foeppl(&report, name, (1e-6, 1e-3));
        let worst = p
            .internal_forces(&state, &report)
            .unwrap()
            .max_relative_residual;
        assert!(
            worst <= 1e-9,
            "{name}: per-part residual {worst} (tolerance 1e-9 relative)"
        );
    }
}

/// The other criteria: the minimum-torque point keeps f within its bound and needs no more
/// torque than the certified optimum's point (which is feasible for it); the slip-margin point
/// has a margin at least that of the optimum's point.
#[test]
fn min_torque_and_slip_margin_beat_the_optimum_point_on_their_own_criteria() {
    use quasistatic::optimize::stages::{MinTorqueSettings, SlipMarginSettings};
    use quasistatic::optimize::{ChainSettings, StageSpec, problem_at};
    let p = load("shrimp");
    for name in ["slope10", "step_front"] {
        let state = p.state(Some(name), &[]).unwrap();
        let problem =
            problem_at(p.model(), p.plan(), &state, &[], &ChainSettings::default()).unwrap();
        let exact = p.optimize(&state, &Chain::exact()).unwrap();
        let z_opt = exact
            .stages
            .iter()
            .find(|s| s.name == "exact")
            .unwrap()
            .point
            .clone()
            .unwrap();
        let f_opt = exact.max_ratio;
        let mu_max = 1.5 * f_opt;
        let mu = 0.6;
        let chain = Chain::of(vec![
            StageSpec::MinTorque(MinTorqueSettings {
                mu_max: Some(mu_max),
            }),
            StageSpec::SlipMargin(SlipMarginSettings { mu }),
        ])
        .unwrap();
        let r = p.optimize(&state, &chain).unwrap();
        let torque2 = |z: &[f64]| {
            problem
                .motors()
                .iter()
                .map(|m| m.torque.at(z).powi(2))
                .sum::<f64>()
        };
        let margin = |z: &[f64]| {
            problem
                .wheels()
                .iter()
                .map(|w| mu * w.normal.at(z) - w.tangential.at(z).abs())
                .fold(f64::INFINITY, f64::min)
        };
        let mt = r.stages.iter().find(|s| s.name == "min_torque").unwrap();
        assert_eq!(mt.status, StageStatus::Solved, "{name}: {}", mt.note);
        let z = mt.point.as_ref().unwrap();
        assert!(
            problem.objective(z) <= mu_max * (1.0 + 1e-6),
            "{name}: f within mu_max (1e-6 relative)"
        );
        assert!(
            torque2(z) <= torque2(&z_opt) * (1.0 + 1e-6) + 1e-9,
            "{name}: sum m^2 {} vs {}",
            torque2(z),
            torque2(&z_opt)
        );
        let sm = r.stages.iter().find(|s| s.name == "slip_margin").unwrap();
        assert_eq!(sm.status, StageStatus::Solved, "{name}: {}", sm.note);
        let z = sm.point.as_ref().unwrap();
        assert!(
            problem.is_valid(z),
            "{name}: the slip-margin point satisfies the constraints"
        );
        assert!(
            margin(z) >= margin(&z_opt) - 1e-7,
            "{name}: margin {} vs {}",
            margin(z),
            margin(&z_opt)
        );
    }
}

/// The friction-cone measure counts the lateral force too, so its certified optimum is never
/// below the traction measure's, and its solution is valid.
#[test]
fn friction_cone_optimum_is_never_below_the_traction_optimum() {
    use quasistatic::optimize::SlipMeasure;
    let p = load("shrimp");
    for name in ["flat", "slope10", "side_slope10", "step_front"] {
        let state = p.state(Some(name), &[]).unwrap();
        let traction = p.optimize(&state, &Chain::exact()).unwrap();
        let mut chain = Chain::exact();
        chain.settings.measure = SlipMeasure::FrictionCone;
        let cone = p.optimize(&state, &chain).unwrap();
        assert_eq!(cone.status, ChainStatus::Solved, "{name}");
        assert!(
            cone.max_ratio >= traction.reference.as_ref().unwrap().lower - 1e-7,
            "{name}: cone optimum {} below the traction optimum {:?} (tolerance 1e-7)",
            cone.max_ratio,
            traction.reference
        );
        let (lo, hi) = cone.reference.as_ref().unwrap().bounds();
        assert!(
            lo <= hi && hi <= cone.max_ratio + 1e-12,
            "{name}: certificate [{lo}, {hi}]"
        );
    }
}

/// The rolling-resistance iteration at random rocker-bogie states, with both slip measures:
/// every solved answer is a secant linearisation at its own normal forces (each motor balances
/// its wheel's traction and the exact Hertz-Foeppl torque at the reported normal force, the
/// full per-part equilibrium holds at the reported coefficients), and the Newton step after
/// the first linearisation (on its active set, with the exact torques) lands nine in ten
/// traction-measure states on the fixed point to 1e-10 and settles every one in three (the friction
/// cone's optima, from the interior-point method, take one or two plain steps more).
#[test]
fn rolling_resistance_settles_at_random_states() {
    use quasistatic::optimize::SlipMeasure;
    let p = load("rocker_bogie");
    let mut rng = Rng::new(0x005E_ED0F_2011);
    let (mut solved, mut in_three, mut most, mut exact) = (0, 0, 0, 0);
    for k in 0..60 {
        let state = random_state(p.model(), &mut rng);
        let mut chain = Chain::exact();
        if k % 2 == 1 {
            chain.settings.measure = SlipMeasure::FrictionCone;
        }
        let Ok(report) = p.optimize(&state, &chain) else {
            continue;
        };
        let rolling = report.rolling.as_ref().expect("rolling data");
        if report.status != ChainStatus::Solved {
            assert!(!rolling.converged || report.reference.is_none());
            continue;
        }
        solved += 1;
        assert!(rolling.converged, "state {k}: {rolling:?}");
        assert!(
            rolling.change <= chain.settings.rolling.tolerance,
            "state {k}"
        );
        most = most.max(rolling.iterations);
        if k % 2 == 0 {
            // The traction measure's optimum is a vertex: the Newton step lands on it.
            assert!(rolling.iterations <= 3, "state {k}: {rolling:?}");
            in_three += 1;
            // ... on the exact Hertz-Foeppl torques' optimum, where its active set holds.
            exact += usize::from(rolling.change <= 1e-10);
        }
        motors_follow_hertz_foeppl(&report, &format!("state {k}"), (1e-5, 1e-2));
        let worst = p
            .internal_forces(&state, &report)
            .unwrap()
            .max_relative_residual;
        assert!(worst <= 1e-9, "state {k}: per-part residual {worst}");
        assert!(
            report.reference.as_ref().is_some_and(|c| c.certified),
            "state {k}"
        );
    }
    assert!(solved >= 40, "{solved} of 60 random states solved");
    assert!(in_three >= 20, "{in_three} traction-measure states solved");
    assert!(
        exact * 10 >= in_three * 9,
        "{exact} of {in_three} traction-measure states at the exact fixed point"
    );
    assert!(most <= 6, "a state took {most} linearisations");
}
