//! Guards the reduction of the per-part equilibrium equations to `M U = R` on the four shipped
//! models: the published counts (paper sections IV-V), the recovery of the internal forces, the
//! weight balance on flat ground, invariance to the order of the model file, and the printing
//! of the equations.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic::Pipeline;
use quasistatic::model::{Model, State};
use quasistatic::statics::{ReducedSystem, ReductionPlan, SolutionSpace, Unknown, UnknownKind};
use std::collections::HashMap;

/// What one shipped model must give.
struct Expected {
    /// File name under `models/`, without `.ron`.
    name: &'static str,
    /// Per-part equations (6 or 3 a part).
    equations: usize,
    /// All unknowns.
    unknowns: usize,
    /// Ground forces (contact forces and other ground reactions).
    ground: usize,
    /// Motor torques.
    torques: usize,
    /// Internal reactions.
    internal: usize,
    /// Reduced system `(rows, cols)`, its rank and the solution space dimension, where the
    /// model is isostatic (the same at every state).
    reduced: Option<((usize, usize), usize, usize)>,
    /// Grübler's count.
    grubler: i64,
    /// Grübler's formula as printed.
    formula: &'static str,
    /// True when the model has redundant constraints.
    hyperstatic: bool,
}

const MODELS: [Expected; 4] = [
    // Section V: 15 equations, 17 unknowns, M 7x9, a 2-dimensional torque space (m2, m3).
    Expected {
        name: "three_wheels",
        equations: 15,
        unknowns: 17,
        ground: 6,
        torques: 3,
        internal: 8,
        reduced: Some(((7, 9), 7, 2)),
        grubler: 1,
        formula: "MO = 3*5 - 2*7 = 1",
        hyperstatic: false,
    },
    // Section IV: 108 equations, 113 unknowns = 14 ground forces + 6 torques + 93 internal,
    // M 15x20 of rank 15, a 5-dimensional solution space (wheels - 1), equation (10).
    Expected {
        name: "shrimp",
        equations: 108,
        unknowns: 113,
        ground: 14,
        torques: 6,
        internal: 93,
        reduced: Some(((15, 20), 15, 5)),
        grubler: 1,
        formula: "MO = 6*18 - 5*14 - 4*1 - 3*7 - 2*6 = 1",
        hyperstatic: false,
    },
    // Section IV's first, hyperstatic model: every pin 1-DOF, every contact spherical.
    Expected {
        name: "shrimp_rigid",
        equations: 108,
        unknowns: 134,
        ground: 18,
        torques: 6,
        internal: 110,
        reduced: None,
        grubler: -20,
        formula: "MO = 6*18 - 5*22 - 3*6 = -20",
        hyperstatic: true,
    },
    // An isostatic six-wheeler like the Shrimp: 20 unknowns of interest, 5 free torques.
    Expected {
        name: "rocker_bogie",
        equations: 84,
        unknowns: 89,
        ground: 14,
        torques: 6,
        internal: 69,
        reduced: Some(((15, 20), 15, 5)),
        grubler: 1,
        formula: "MO = 6*14 - 5*11 - 4*2 - 3*4 - 2*4 = 1",
        hyperstatic: false,
    },
];

mod common;
use common::{Rng, load};

/// A random state over the variables the model has: contact angles in [-0.6, 0.6], pitch and
/// roll in [-0.3, 0.3], joint angles (the ThreeWheels fork) in [-0.3, 0.3].
fn random_state(model: &Model, rng: &mut Rng) -> State {
    let mut state = model.default_state();
    for var in model.state_variables() {
        let range = match var.name.as_str() {
            "pitch" | "roll" => 0.3,
            name if name.starts_with("delta") => 0.6,
            _ => 0.3,
        };
        model
            .set(&mut state, &var.name, rng.within(range))
            .unwrap_or_else(|e| panic!("{}: {e}", var.name));
    }
    model.close(&mut state).unwrap();
    state
}

fn interest(plan: &ReductionPlan) -> &[Unknown] {
    &plan.equations().unknowns()[..plan.interest()]
}

fn space_of(plan: &ReductionPlan, reduced: &ReducedSystem) -> SolutionSpace {
    reduced
        .solution_space(interest(plan))
        .expect("solution space")
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// `|M u - R|` and the scale it is measured against: `max(1, |R|, |M|_F |u|)`.
fn system_residual(reduced: &ReducedSystem, u: &[f64]) -> (f64, f64) {
    let m_norm = norm(&reduced.m());
    let scale = 1.0f64.max(norm(reduced.r())).max(m_norm * norm(u));
    (reduced.residual(u), scale)
}

/// `|M z|` for a null-space vector and its scale `max(1, |M|_F |z|)`.
fn null_residual(reduced: &ReducedSystem, z: &[f64]) -> (f64, f64) {
    let m = reduced.m();
    let mz: Vec<f64> = (0..reduced.rows())
        .map(|i| {
            m[i * reduced.cols()..(i + 1) * reduced.cols()]
                .iter()
                .zip(z)
                .map(|(a, b)| a * b)
                .sum()
        })
        .collect();
    (norm(&mz), 1.0f64.max(norm(&m) * norm(z)))
}

#[test]
fn published_counts_of_the_shipped_models() {
    for e in &MODELS {
        let p = load(e.name);
        let eqs = p.plan().equations();
        assert_eq!(eqs.equations().len(), e.equations, "{}: equations", e.name);
        assert_eq!(eqs.unknowns().len(), e.unknowns, "{}: unknowns", e.name);
        let torques = eqs
            .unknowns()
            .iter()
            .filter(|u| u.kind == UnknownKind::Torque)
            .count();
        let ground = eqs
            .unknowns()
            .iter()
            .filter(|u| u.of_interest && u.kind != UnknownKind::Torque)
            .count();
        let internal = eqs.unknowns().iter().filter(|u| !u.of_interest).count();
        assert_eq!(
            (ground, torques, internal),
            (e.ground, e.torques, e.internal),
            "{}: (ground forces, torques, internal)",
            e.name
        );
        assert_eq!(eqs.interest(), e.ground + e.torques, "{}: interest", e.name);
        assert_eq!(eqs.internal(), e.internal, "{}: internal()", e.name);
        assert!(
            eqs.unknowns()[..eqs.interest()]
                .iter()
                .all(|u| u.of_interest)
                && eqs.unknowns()[eqs.interest()..]
                    .iter()
                    .all(|u| !u.of_interest),
            "{}: the unknowns of interest come first",
            e.name
        );

        let state = p.state(None, &[]).unwrap();
        let mobility = p.mobility(&state).unwrap();
        assert_eq!(mobility.grubler.mobility, e.grubler, "{}: MO", e.name);
        assert_eq!(mobility.grubler.formula, e.formula, "{}: formula", e.name);
        assert_eq!(
            mobility.rank.hyperstatism > 0,
            e.hyperstatic,
            "{}: hyperstatism {}",
            e.name,
            mobility.rank.hyperstatism
        );

        let reduced = p.reduce(&state).unwrap();
        assert_eq!(reduced.cols(), eqs.interest(), "{}: columns of M", e.name);
        let space = space_of(p.plan(), &reduced);
        assert!(space.consistent, "{}: M U = R is solvable", e.name);
        assert_eq!(
            space.dimension,
            reduced.cols() - space.rank,
            "{}: dimension = cols - rank",
            e.name
        );
        if let Some(((rows, cols), rank, dimension)) = e.reduced {
            assert_eq!(
                (reduced.rows(), reduced.cols()),
                (rows, cols),
                "{}: M",
                e.name
            );
            assert_eq!(space.rank, rank, "{}: rank of M", e.name);
            assert_eq!(space.dimension, dimension, "{}: solution space", e.name);
            // The free unknowns are motor torques (the paper writes m1 in terms of m2, m3).
            assert!(
                space
                    .free
                    .iter()
                    .all(|&k| eqs.unknowns()[k].kind == UnknownKind::Torque),
                "{}: free unknowns are torques",
                e.name
            );
        }
    }
}

#[test]
fn isostatic_counts_hold_at_every_state() {
    for (m, e) in MODELS.iter().enumerate() {
        let Some(((rows, cols), rank, dimension)) = e.reduced else {
            continue;
        };
        let p = load(e.name);
        let mut rng = Rng::mixed(100 + m as u64);
        let named: Vec<State> = p
            .model()
            .scenarios()
            .iter()
            .map(|s| p.model().state(Some(&s.name)).unwrap())
            .collect();
        let random: Vec<State> = (0..10).map(|_| random_state(p.model(), &mut rng)).collect();
        for state in named.iter().chain(&random) {
            let reduced = p.reduce(state).unwrap();
            let space = space_of(p.plan(), &reduced);
            assert_eq!(
                (
                    (reduced.rows(), reduced.cols()),
                    space.rank,
                    space.dimension
                ),
                ((rows, cols), rank, dimension),
                "{} at {:?}",
                e.name,
                state.values
            );
        }
    }
}

#[test]
fn recovered_internal_forces_balance_every_part() {
    for (m, e) in MODELS.iter().enumerate() {
        let p = load(e.name);
        let mut rng = Rng::mixed(1 + m as u64);
        for _ in 0..20 {
            let state = random_state(p.model(), &mut rng);
            let reduced = p.reduce(&state).unwrap();
            let space = space_of(p.plan(), &reduced);
            assert!(
                space.consistent,
                "{} at {:?}: M U = R is solvable",
                e.name, state.values
            );
            // A random point of the solution space, spread over the scale of the forces.
            let spread = norm(&space.particular).max(1.0);
            let z: Vec<f64> = (0..space.dimension).map(|_| rng.within(spread)).collect();
            let u = space.point(&z);
            let (res, scale) = system_residual(&reduced, &u);
            assert!(
                res <= 1e-9 * scale,
                "{} at {:?}: |M U - R| = {res:e} > 1e-9 * {scale:e}",
                e.name,
                state.values
            );
            let x = p.plan().recover(&reduced, &u).unwrap();
            assert_eq!(x.len(), e.unknowns, "{}: recovered unknowns", e.name);
            assert_eq!(&x[..u.len()], &u[..], "{}: recover keeps U", e.name);
            assert!(x.iter().all(|v| v.is_finite()), "{}: finite forces", e.name);
            let residuals = p.plan().residuals(&reduced, &x).unwrap();
            assert_eq!(
                residuals.len(),
                e.equations,
                "{}: one residual an equation",
                e.name
            );
            let eqs = p.plan().equations();
            for (k, (r, s)) in residuals.iter().enumerate() {
                assert!(
                    r.abs() <= 1e-9 * s.max(1.0),
                    "{} at {:?}: equation {} has residual {r:e} (scale {s:e}, tolerance 1e-9 relative)",
                    e.name,
                    state.values,
                    eqs.equation_name(&eqs.equations()[k])
                );
            }
        }
    }
}

#[test]
fn flat_ground_without_torques_carries_the_weight() {
    for e in &MODELS {
        let p = load(e.name);
        let model = &p.model();
        // Flat ground: every state variable zero.
        let mut state = model.default_state();
        for var in model.state_variables() {
            model.set(&mut state, &var.name, 0.0).unwrap();
        }
        let reduced = p.reduce(&state).unwrap();
        let space = space_of(p.plan(), &reduced);
        let unknowns = interest(p.plan());
        // The point of the space whose torques are zero: least squares over z of
        // particular[t] + sum_k basis[k][t] z_k = 0 for every torque column t.
        let torque_cols: Vec<usize> = unknowns
            .iter()
            .enumerate()
            .filter(|(_, u)| u.kind == UnknownKind::Torque)
            .map(|(i, _)| i)
            .collect();
        let a: Vec<Vec<f64>> = torque_cols
            .iter()
            .map(|&t| space.basis.iter().map(|b| b[t]).collect())
            .collect();
        let b: Vec<f64> = torque_cols.iter().map(|&t| -space.particular[t]).collect();
        // The library's least squares; the result is checked against M U = R below.
        let z = quasistatic::statics::least_squares(&a, &b, space.dimension);
        let u = space.point(&z);
        let (res, scale) = system_residual(&reduced, &u);
        assert!(
            res <= 1e-9 * scale,
            "{}: |M U - R| = {res:e} > 1e-9 * {scale:e}",
            e.name
        );
        let g = model
            .gravity()
            .iter()
            .map(|&c| model.constant_value(c).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            (g - 9.81).abs() <= 1e-12,
            "{}: g = {g} (tolerance 1e-12)",
            e.name
        );
        let weight: f64 = model
            .parts()
            .iter()
            .map(|part| model.constant_value(part.mass))
            .sum::<f64>()
            * g;
        assert!(weight > 0.0, "{}", e.name);
        for &t in &torque_cols {
            assert!(
                u[t].abs() <= 1e-9 * weight,
                "{}: {} = {:e} is not zero (tolerance 1e-9 * weight)",
                e.name,
                unknowns[t].name,
                u[t]
            );
        }
        let normals: f64 = unknowns
            .iter()
            .zip(&u)
            .filter(|(un, _)| un.kind == UnknownKind::Normal)
            .map(|(_, v)| v)
            .sum();
        assert!(
            (normals - weight).abs() <= 1e-9 * weight,
            "{}: sum of normal forces {normals} != weight {weight} (tolerance 1e-9 relative)",
            e.name
        );
        // With zero torques the tractions vanish where the statics determines them (isostatic
        // models); the hyperstatic model admits self-balanced tractions, so only their sum is
        // zero.
        let tractions: Vec<(&str, f64)> = unknowns
            .iter()
            .zip(&u)
            .filter(|(un, _)| un.kind == UnknownKind::Tangential)
            .map(|(un, v)| (un.name.as_str(), *v))
            .collect();
        assert!(!tractions.is_empty(), "{}", e.name);
        let total: f64 = tractions.iter().map(|t| t.1).sum();
        assert!(
            total.abs() <= 1e-9 * weight,
            "{}: sum of tractions {total:e} (tolerance 1e-9 * weight)",
            e.name
        );
        if !e.hyperstatic {
            for (name, t) in &tractions {
                assert!(
                    t.abs() <= 1e-9 * weight,
                    "{}: traction {name} = {t:e} (tolerance 1e-9 * weight)",
                    e.name
                );
            }
            // The affine form over the free torques gives the same point at zero torques.
            let at = space.at(&vec![0.0; space.dimension]);
            for (k, (a, b)) in at.iter().zip(&u).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-9 * weight,
                    "{}: at(0) and the least-squares point differ at {} ({a} vs {b}, tolerance 1e-9 * weight)",
                    e.name,
                    unknowns[k].name
                );
            }
        }
    }
}

/// Column `j` of `to`'s unknowns of interest taken from `from` by name.
fn reorder(from: &[Unknown], to: &[Unknown], values: &[f64]) -> Vec<f64> {
    let index: HashMap<&str, usize> = from
        .iter()
        .enumerate()
        .map(|(i, u)| (u.name.as_str(), i))
        .collect();
    to.iter().map(|u| values[index[u.name.as_str()]]).collect()
}

#[test]
fn reduction_is_invariant_to_the_order_of_parts_and_joints() {
    for (m, e) in MODELS.iter().enumerate() {
        let a = load(e.name);
        let mut rng = Rng::mixed(50 + m as u64);
        let mut spec = a.model().spec().clone();
        spec.root = Some("body".into());
        rng.shuffle(&mut spec.parts);
        rng.shuffle(&mut spec.joints);
        rng.shuffle(&mut spec.contacts);
        assert!(
            spec.parts
                .iter()
                .map(|p| &p.name)
                .ne(a.model().spec().parts.iter().map(|p| &p.name)),
            "{}: the shuffle changed the part order",
            e.name
        );
        let b = Pipeline::new(quasistatic::model::from_spec(&spec).unwrap());
        assert_eq!(
            b.model().part(b.model().root()).name,
            "body",
            "{}: root",
            e.name
        );
        // Same unknowns by name (in another order).
        let sorted_names = |p: &Pipeline| {
            let mut names: Vec<String> = p
                .plan()
                .equations()
                .unknowns()
                .iter()
                .map(|u| u.name.clone())
                .collect();
            names.sort_unstable();
            names
        };
        let (names_a, names_b) = (sorted_names(&a), sorted_names(&b));
        assert_eq!(names_a, names_b, "{}: unknown names", e.name);
        let (ua, ub) = (interest(a.plan()), interest(b.plan()));
        let mut states = vec![a.model().default_state()];
        states.extend((0..3).map(|_| random_state(a.model(), &mut rng)));
        for state in &states {
            let ra = a.reduce(state).unwrap();
            let rb = b.reduce(state).unwrap();
            let sa = space_of(a.plan(), &ra);
            let sb = space_of(b.plan(), &rb);
            assert_eq!(
                sa.dimension, sb.dimension,
                "{} at {:?}: null space dimensions",
                e.name, state.values
            );
            for (label, (from, to), (s_from, r_to)) in [
                ("original into shuffled", (ua, ub), (&sa, &rb)),
                ("shuffled into original", (ub, ua), (&sb, &ra)),
            ] {
                let u = reorder(from, to, &s_from.particular);
                let (res, scale) = system_residual(r_to, &u);
                assert!(
                    res <= 1e-9 * scale,
                    "{} at {:?}, {label}: particular solution gives |M U - R| = {res:e} > 1e-9 * {scale:e}",
                    e.name,
                    state.values
                );
                for (k, basis) in s_from.basis.iter().enumerate() {
                    let z = reorder(from, to, basis);
                    let (res, scale) = null_residual(r_to, &z);
                    assert!(
                        res <= 1e-9 * scale,
                        "{} at {:?}, {label}: basis vector {k} gives |M z| = {res:e} > 1e-9 * {scale:e}",
                        e.name,
                        state.values
                    );
                }
            }
        }
    }
}

#[test]
fn equations_print_as_text_and_latex() {
    use quasistatic::statics::equations::Names;
    for e in &MODELS {
        let p = load(e.name);
        let eqs = p.plan().equations();
        let text = eqs.to_text(Names::Full);
        let latex = eqs.to_latex(Names::Short);
        let lines: Vec<&str> = text
            .lines()
            .filter(|l| l.starts_with("  ") && l.ends_with(" = 0"))
            .collect();
        assert_eq!(lines.len(), e.equations, "{}: one line an equation", e.name);
        assert!(latex.starts_with("\\documentclass"), "{}: LaTeX", e.name);
        assert!(
            latex.trim_end().ends_with("\\end{document}"),
            "{}: LaTeX",
            e.name
        );
        for part in p.model().parts() {
            assert!(
                text.lines()
                    .any(|l| l.starts_with(&format!("{}:", part.name))
                        || l.starts_with(&format!("{} (", part.name))),
                "{}: the text heads part {}",
                e.name,
                part.name
            );
            assert!(
                latex.contains(&part.name.replace('_', "\\_")),
                "{}: the LaTeX names part {}",
                e.name,
                part.name
            );
        }
        // Every unknown appears somewhere, under its full name and, with short names, in the
        // legend.
        let short = eqs.to_text(Names::Short);
        for u in eqs.unknowns() {
            assert!(
                text.contains(&u.name),
                "{}: the text names {}",
                e.name,
                u.name
            );
            assert!(short.contains(&u.short), "{}: {}", e.name, u.short);
        }
    }
}

/// Writing a shipped model back to RON and loading it again gives the same model: the same
/// unknowns and the same reduced system at a state (to 1e-12 relative).
#[test]
fn shipped_models_round_trip_through_ron() {
    for name in ["three_wheels", "shrimp", "shrimp_rigid", "rocker_bogie"] {
        let p = load(name);
        let text = p.model().spec().to_ron().unwrap();
        let again = quasistatic::Pipeline::new(
            quasistatic::model::load_str(&text, "roundtrip.ron").unwrap(),
        );
        let names = |q: &quasistatic::Pipeline| {
            q.plan()
                .equations()
                .unknowns()
                .iter()
                .map(|u| u.name.clone())
                .collect::<Vec<_>>()
        };
        assert_eq!(names(&p), names(&again), "{name}: same unknowns");
        let state = p.state(None, &[]).unwrap();
        let (a, b) = (p.reduce(&state).unwrap(), again.reduce(&state).unwrap());
        assert_eq!((a.rows(), a.cols()), (b.rows(), b.cols()), "{name}");
        let scale = a
            .m()
            .iter()
            .chain(a.r())
            .fold(1.0f64, |m, x| m.max(x.abs()));
        for (x, y) in a.m().iter().chain(a.r()).zip(b.m().iter().chain(b.r())) {
            assert!(
                (x - y).abs() <= 1e-12 * scale,
                "{name}: {x} vs {y} (tolerance 1e-12 relative)"
            );
        }
    }
}

/// The largest entry-wise difference of `a` and `b`.
fn largest_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Every contact of the shipped model `name` with Hertz-Foeppl rolling data.
fn with_rolling(name: &str) -> Model {
    let mut spec = load(name).model().spec().clone();
    for contact in &mut spec.contacts {
        contact.rolling = Some(quasistatic::model::schema::RollingSpec {
            contact_length: 0.02.into(),
            wheel_modulus: 2e9.into(),
            ground_modulus: 5e7.into(),
        });
    }
    quasistatic::model::from_spec(&spec).unwrap()
}

/// A re-linearisation moves the reduced system along the wheels' rolling images instead of
/// reducing again: it must be the reduction of the re-linearised equations, on models with
/// and without loops. Secant coefficients are checked against a fresh reduction (`M`, `R`
/// and the recovered forces); tangent ones (with constant terms, which no fresh reduction
/// takes) by the full per-part residual of the forces recovered from their `M U = R`.
#[test]
fn a_relinearised_reduction_is_the_reduction_of_the_relinearised_equations() {
    let mut rng = Rng::new(17);
    for name in ["shrimp", "rocker_bogie", "three_wheels"] {
        let model = with_rolling(name);
        let plan = ReductionPlan::new(&model);
        let nr = plan.rolling_inputs();
        assert!(nr > 0, "{name}");
        let mut workspace = quasistatic::statics::ReductionWorkspace::default();
        for trial in 0..20 {
            let state = random_state(&model, &mut rng);
            let first: Vec<f64> = (0..nr).map(|_| 0.01 * rng.within(1.0).abs()).collect();
            plan.reduce_in(&model, &state, &first, &mut workspace)
                .unwrap();
            for step in 0..3 {
                let rho: Vec<f64> = (0..nr).map(|_| 0.02 * rng.within(1.0).abs()).collect();
                let offsets: Vec<f64> = if step == 1 {
                    (0..nr).map(|_| rng.within(0.5)).collect()
                } else {
                    Vec::new()
                };
                let again = plan
                    .relinearise_in(&model, &state, &rho, &offsets, &mut workspace)
                    .unwrap()
                    .clone();
                let fresh = plan.reduce_with(&model, &state, &rho).unwrap();
                let scale = 1.0f64.max(norm(&fresh.m()));
                let dm = largest_difference(&again.m(), &fresh.m());
                assert!(
                    dm <= 1e-13 * scale,
                    "{name} trial {trial}: M moved by {dm:e}"
                );
                let space = space_of(&plan, &again);
                assert!(space.consistent, "{name} trial {trial}");
                let u = &space.particular;
                if offsets.is_empty() {
                    let dr = largest_difference(again.r(), fresh.r());
                    assert!(
                        dr <= 1e-12 * 1.0f64.max(norm(fresh.r())),
                        "{name}: R {dr:e}"
                    );
                    let x = plan.recover(&again, u).unwrap();
                    let y = plan.recover(&fresh, u).unwrap();
                    let dx = largest_difference(&x, &y);
                    assert!(dx <= 1e-9 * 1.0f64.max(norm(&y)), "{name}: recovery {dx:e}");
                }
                let x = plan.recover(&again, u).unwrap();
                let worst = plan.max_relative_residual(&again, &x).unwrap();
                assert!(
                    worst < 1e-10,
                    "{name} trial {trial} step {step}: residual {worst:e}"
                );
            }
        }
    }
}
