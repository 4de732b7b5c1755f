//! The models shipped in `models/`: Grübler's counts, the rank analysis at the default state, at
//! every named state and at deterministic pseudo-random states, and the counts of equations and
//! unknowns (for the Shrimp, those of the paper's sections III and IV).

#![allow(clippy::expect_used, clippy::unwrap_used)]

use quasistatic_mobility::{MobilityReport, analyse};
use quasistatic_model::{Model, State};
use std::collections::BTreeMap;

/// What one shipped model must give.
struct Expected {
    /// File name under `models/`, without `.ron`.
    name: &'static str,
    /// Moving parts.
    parts: usize,
    /// Grübler's joint counts: (freedoms, joints).
    joints_by_dof: &'static [(usize, usize)],
    /// Grübler's formula as printed.
    formula: &'static str,
    /// Equations (6 or 3 a part).
    equations: usize,
    /// Unknowns: external (ground), actuators (motors), internal.
    unknowns: (usize, usize, usize),
    /// Rank mobility, hyperstatism and internal determinacy at the default state.
    default_rank: (usize, usize, bool),
    /// Whether the model is isostatic (mobility 1, hyperstatism 0, determinate) at every state.
    isostatic_everywhere: bool,
}

const THREE_WHEELS: Expected = Expected {
    name: "three_wheels",
    parts: 5,
    joints_by_dof: &[(1, 7)],
    formula: "MO = 3*5 - 2*7 = 1",
    equations: 15,
    unknowns: (6, 3, 8),
    default_rank: (1, 0, true),
    isostatic_everywhere: true,
};

const SHRIMP: Expected = Expected {
    name: "shrimp",
    parts: 18,
    joints_by_dof: &[(1, 14), (2, 1), (3, 7), (4, 6)],
    formula: "MO = 6*18 - 5*14 - 4*1 - 3*7 - 2*6 = 1",
    equations: 108,
    unknowns: (14, 6, 93),
    default_rank: (1, 0, true),
    isostatic_everywhere: true,
};

const SHRIMP_RIGID: Expected = Expected {
    name: "shrimp_rigid",
    parts: 18,
    joints_by_dof: &[(1, 22), (3, 6)],
    formula: "MO = 6*18 - 5*22 - 3*6 = -20",
    equations: 108,
    unknowns: (18, 6, 110),
    default_rank: (1, 21, false),
    isostatic_everywhere: false,
};

const ROCKER_BOGIE: Expected = Expected {
    name: "rocker_bogie",
    parts: 14,
    joints_by_dof: &[(1, 11), (2, 2), (3, 4), (4, 4)],
    formula: "MO = 6*14 - 5*11 - 4*2 - 3*4 - 2*4 = 1",
    equations: 84,
    unknowns: (14, 6, 69),
    default_rank: (1, 0, true),
    isostatic_everywhere: true,
};

fn load(name: &str) -> Model {
    let path = format!("{}/../../models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
    quasistatic_model::load_file(&path).unwrap_or_else(|e| panic!("{path}: {e:?}"))
}

fn report(model: &Model, state: &State) -> MobilityReport {
    analyse(model, state, &Default::default())
        .unwrap_or_else(|e| panic!("{} at {:?}: {e}", model.name(), state.values))
}

/// `n` deterministic pseudo-random states: attitudes within +-0.5 rad, contact angles within
/// +-1 rad, other variables (joint angles) within +-0.3 rad.
fn random_states(model: &Model, seed: u64, n: usize) -> Vec<State> {
    let mut rng = quasistatic_testkit::Rng::new(seed);
    (0..n)
        .map(|_| {
            let mut state = model.default_state();
            for var in model.state_variables() {
                let range = match var.name.as_str() {
                    "pitch" | "roll" => 0.5,
                    name if name.starts_with("delta") => 1.0,
                    _ => 0.3,
                };
                let value = range * rng.symmetric();
                model
                    .set(&mut state, &var.name, value)
                    .unwrap_or_else(|e| panic!("{}: {e}", var.name));
            }
            model.close(&mut state).unwrap_or_else(|e| panic!("{e}"));
            state
        })
        .collect()
}

/// Grübler's count, the unknowns and the default-state rank analysis.
fn check_counts(e: &Expected) -> Model {
    let model = load(e.name);
    let r = report(&model, &model.default_state());
    let by_dof: BTreeMap<usize, usize> = e.joints_by_dof.iter().copied().collect();
    assert_eq!(r.grubler.parts, e.parts, "{}: parts", e.name);
    assert_eq!(r.grubler.joints_by_dof, by_dof, "{}: joints by DOF", e.name);
    assert_eq!(r.grubler.formula, e.formula, "{}: formula", e.name);
    assert_eq!(r.equations, e.equations, "{}: equations", e.name);
    assert_eq!(r.rank.equations, e.equations, "{}: rank rows", e.name);
    let u = &r.unknowns;
    assert_eq!(
        (u.external, u.actuators, u.internal),
        e.unknowns,
        "{}: unknowns (external, actuators, internal)",
        e.name
    );
    assert_eq!(
        r.rank.constraints,
        u.external + u.internal,
        "{}: one column per constrained axis",
        e.name
    );
    assert_eq!(
        (
            r.rank.mobility,
            r.rank.hyperstatism,
            r.rank.internal_forces_determinate
        ),
        e.default_rank,
        "{}: rank analysis at the default state: {:?}",
        e.name,
        r.findings
    );
    assert_eq!(
        r.rank.mobility as i64 - r.rank.hyperstatism as i64,
        r.grubler.mobility,
        "{}: MO = mobility - hyperstatism",
        e.name
    );
    model
}

/// The rank analysis at every named state and at pseudo-random states.
fn check_states(e: &Expected, model: &Model, seed: u64) {
    let named: Vec<State> = model
        .scenarios()
        .iter()
        .map(|s| model.state(Some(&s.name)).expect("named state"))
        .collect();
    assert!(
        named.len() >= 3 || e.name == "three_wheels",
        "{}: named states",
        e.name
    );
    for state in named.iter().chain(&random_states(model, seed, 8)) {
        let r = report(model, state);
        let (m, h) = (r.rank.mobility, r.rank.hyperstatism);
        assert_eq!(
            m as i64 - h as i64,
            r.grubler.mobility,
            "{} at {:?}: MO = mobility - hyperstatism",
            e.name,
            state.values
        );
        if e.isostatic_everywhere {
            assert_eq!(
                (m, h, r.rank.internal_forces_determinate),
                (1, 0, true),
                "{} at {:?}: {:?}",
                e.name,
                state.values,
                r.findings
            );
            assert!(r.rank.redundant_joints.is_empty(), "{}", e.name);
        } else {
            assert!(h > 0, "{} at {:?}: hyperstatic", e.name, state.values);
            assert!(!r.rank.internal_forces_determinate, "{}", e.name);
        }
    }
}

#[test]
fn three_wheels() {
    let model = check_counts(&THREE_WHEELS);
    check_states(&THREE_WHEELS, &model, 1);
}

#[test]
fn shrimp_counts_match_the_paper() {
    let model = check_counts(&SHRIMP);
    let r = report(&model, &model.default_state());
    // Section IV: 108 equations, 14 + 6 + 93 = 113 unknowns, 20 of interest.
    let u = &r.unknowns;
    assert_eq!(u.external + u.actuators + u.internal, 113);
    assert_eq!(u.external + u.actuators, 20);
    assert_eq!(r.rank.rank, 107);
    assert!(r.rank.redundant_joints.is_empty());
    assert_eq!(model.motors().count(), 6);
    check_states(&SHRIMP, &model, 2);
}

#[test]
fn shrimp_relaxed_joints() {
    let model = load("shrimp");
    // (joint, freedoms): the relaxations of section III (Fig. 4); every other pin is 1-DOF.
    let relaxed = [
        ("fork_upper_pin", 3),
        ("fork_lower_pin", 2),
        ("bogie_left_upper_front", 3),
        ("bogie_left_upper_rear", 3),
        ("bogie_left_lower_pivot", 4),
        ("bogie_right_upper_front", 3),
        ("bogie_right_upper_rear", 3),
        ("bogie_right_lower_pivot", 4),
        ("contact_front", 3),
        ("contact_rear", 3),
        ("contact_left_front", 4),
        ("contact_left_rear", 4),
        ("contact_right_front", 4),
        ("contact_right_rear", 4),
    ];
    for j in model.joints() {
        let want = relaxed
            .iter()
            .find(|(n, _)| *n == j.name)
            .map_or(1, |&(_, f)| f);
        assert_eq!(j.dofs.count(), want, "joint {}", j.name);
    }
    let rigid = load("shrimp_rigid");
    assert_eq!(rigid.joints().len(), model.joints().len());
    for (a, b) in rigid.joints().iter().zip(model.joints()) {
        assert_eq!(a.name, b.name);
        let want = if a.is_ground() { 3 } else { 1 };
        assert_eq!(a.dofs.count(), want, "rigid joint {}", a.name);
    }
}

#[test]
fn shrimp_rigid_is_hyperstatic() {
    let model = check_counts(&SHRIMP_RIGID);
    check_states(&SHRIMP_RIGID, &model, 3);
    // At general contact angles the linkage locks: mobility 0, hyperstatism 20.
    for state in random_states(&model, 3, 4) {
        let r = report(&model, &state);
        assert!(r.rank.hyperstatism >= 20, "{:?}", state.values);
        assert_eq!(
            r.rank.mobility as i64 - r.rank.hyperstatism as i64,
            -20,
            "{:?}",
            state.values
        );
    }
}

#[test]
fn rocker_bogie_is_isostatic() {
    let model = check_counts(&ROCKER_BOGIE);
    check_states(&ROCKER_BOGIE, &model, 4);
}

#[test]
fn attitude_is_set_by_name() {
    // The attitude variables of the spatial models are `pitch` and `roll`.
    for name in ["shrimp", "shrimp_rigid", "rocker_bogie"] {
        let model = load(name);
        let mut state = model.default_state();
        model.set(&mut state, "pitch", 0.2).expect("pitch");
        model.set(&mut state, "roll", -0.1).expect("roll");
        assert_eq!(model.attitude().len(), 2, "{name}");
        let r = report(&model, &state);
        assert_eq!(
            r.rank.mobility as i64 - r.rank.hyperstatism as i64,
            r.grubler.mobility
        );
    }
}
