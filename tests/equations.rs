//! The printed equations: simplification changes no number, the printed views hold for the
//! recovered forces, and the shipped models print as a person would check them by hand
//! (ThreeWheels' wheel moments without trigonometry, no Shrimp line past 300 characters, the
//! paper's structure of which forces act on which part).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{Rng, dense_system, load, printed_residuals, random_state};
use quasistatic::model::Model;
use quasistatic::statics::equations::Names;
use quasistatic::statics::{Equations, ReductionPlan};
use std::collections::{HashMap, HashSet};

const SHIPPED: [&str; 4] = ["three_wheels", "shrimp", "shrimp_rigid", "rocker_bogie"];

/// Every coefficient and constant of the equations at symbol values `values`, by equation.
fn values_of(eqs: &Equations, values: &[f64]) -> Vec<(HashMap<usize, f64>, f64)> {
    eqs.equations()
        .iter()
        .map(|e| {
            let terms = e
                .terms
                .iter()
                .map(|&(c, x)| (c, eqs.pool().eval(x, values)))
                .collect();
            (terms, eqs.pool().eval(e.constant, values))
        })
        .collect()
}

#[test]
fn simplification_changes_no_number() {
    for (m, name) in SHIPPED.iter().enumerate() {
        let p = load(name);
        let model: &Model = p.model();
        let plain = Equations::unsimplified(model);
        let plain_plan = ReductionPlan::with_equations(model, plain.clone());
        let simple = p.plan().equations();
        assert_eq!(simple.equations().len(), plain.equations().len(), "{name}");
        let mut rng = Rng::mixed(7 + m as u64);
        for _ in 0..25 {
            // The reduced system at a valid (closed) state.
            let state = random_state(model, &mut rng);
            let a = p.plan().reduce(model, &state).unwrap();
            let b = plain_plan.reduce(model, &state).unwrap();
            assert_eq!((a.rows(), a.cols()), (b.rows(), b.cols()), "{name}: shape");
            let (ma, mb) = (dense_system(&a), dense_system(&b));
            let scale = mb.iter().fold(1.0f64, |s, v| s.max(v.abs()));
            for (x, y) in ma.iter().zip(&mb) {
                assert!(
                    (x - y).abs() <= 1e-11 * scale,
                    "{name} at {:?}: {x} simplified, {y} not",
                    state.values
                );
            }
            // Every coefficient, at any values of the state variables (closed or not): the
            // rewriting holds for every real value.
            let mut values = simple.symbol_values(model, &state.values);
            for (v, s) in values.iter_mut().zip(simple.pool().symbols()) {
                if matches!(s.kind, quasistatic::model::expr::SymbolKind::State(_)) {
                    *v = rng.within(2.0);
                }
            }
            let (va, vb) = (values_of(simple, &values), values_of(&plain, &values));
            for (k, ((ta, ca), (tb, cb))) in va.iter().zip(&vb).enumerate() {
                let eq = simple.equation_name(&simple.equations()[k]);
                let cols: HashSet<usize> = ta.keys().chain(tb.keys()).copied().collect();
                for c in cols {
                    let (x, y) = (ta.get(&c).unwrap_or(&0.0), tb.get(&c).unwrap_or(&0.0));
                    assert!(
                        (x - y).abs() <= 1e-12 * (1.0 + y.abs()),
                        "{name} {eq}, {}: {x} simplified, {y} not",
                        simple.unknowns()[c].name
                    );
                }
                assert!(
                    (ca - cb).abs() <= 1e-12 * (1.0 + cb.abs()),
                    "{name} {eq}: constant {ca} simplified, {cb} not"
                );
            }
        }
    }
}

#[test]
fn printed_equations_hold_for_the_recovered_forces() {
    for (m, name) in SHIPPED.iter().enumerate() {
        let p = load(name);
        let model = p.model();
        let eqs = p.plan().equations();
        let display = eqs.display();
        assert_eq!(display.equations.len(), eqs.equations().len(), "{name}");
        let mut rng = Rng::mixed(70 + m as u64);
        for _ in 0..10 {
            let state = random_state(model, &mut rng);
            let reduced = p.reduce(&state).unwrap();
            let unknowns = &eqs.unknowns()[..p.plan().interest()];
            let space = reduced.solution_space(unknowns).unwrap();
            if !space.consistent {
                continue;
            }
            let z: Vec<f64> = (0..space.dimension).map(|_| rng.within(10.0)).collect();
            let u = space.point(&z);
            let x = p.plan().recover(&reduced, &u).unwrap();
            let values = eqs.symbol_values(model, &state.values);
            let residuals = printed_residuals(&display, &values, &x);
            for (e, (sum, scale)) in display.equations.iter().zip(residuals) {
                assert!(
                    sum.abs() <= 1e-8 * scale.max(1.0),
                    "{name}: printed {}.{} has residual {sum:e} (scale {scale:e}) at {:?}",
                    eqs.part_names()[e.part.0],
                    quasistatic::statics::equations::COMPONENTS[e.component],
                    state.values
                );
            }
        }
    }
}

/// The printed equation lines of each part: `part -> [(component, line)]`.
fn blocks(text: &str) -> HashMap<String, Vec<(String, String)>> {
    let mut out: HashMap<String, Vec<(String, String)>> = HashMap::new();
    let mut part = None;
    for line in text.lines() {
        if let Some(eq) = line.strip_prefix("  ")
            && line.ends_with(" = 0")
            && let Some(p) = &part
            && let Some((component, _)) = eq.split_once(": ")
        {
            let list: &mut Vec<(String, String)> = out.entry(String::clone(p)).or_default();
            list.push((component.to_string(), line.to_string()));
        } else if !line.starts_with(' ') && line.ends_with(':') {
            let name = line.trim_end_matches(':');
            part = Some(name.split(" (").next().unwrap_or(name).to_string());
        }
    }
    out
}

#[test]
fn three_wheels_wheel_moments_read_motor_torque_plus_r_times_traction() {
    let p = load("three_wheels");
    let text = p.plan().equations().to_text(Names::Short);
    let parts = blocks(&text);
    assert_eq!(parts.values().map(Vec::len).sum::<usize>(), 15, "{text}");
    for (part, lines) in &parts {
        for (component, line) in lines {
            if part.starts_with("wheel") && component == "My" {
                assert!(!line.contains("sin") && !line.contains("cos"), "{line}");
                assert!(line.contains("r*T_") && line.contains("m_"), "{line}");
            }
            if part == "body" || part == "fork" {
                assert!(line.len() <= 120, "{} characters: {line}", line.len());
            }
        }
    }
    // The full names read the same.
    let full = p.plan().equations().to_text(Names::Full);
    assert!(
        full.contains("-r*T_contact_front + m_axle_front = 0"),
        "{full}"
    );
}

#[test]
fn shrimp_prints_short_lines_with_the_papers_structure() {
    let p = load("shrimp");
    let model = p.model();
    let eqs = p.plan().equations();
    assert_eq!((eqs.equations().len(), eqs.unknowns().len()), (108, 113));
    let text = eqs.to_text(Names::Short);
    let parts = blocks(&text);
    assert_eq!(parts.values().map(Vec::len).sum::<usize>(), 108);
    for line in text.lines() {
        assert!(line.len() <= 300, "{} characters: {line}", line.len());
    }
    // Which forces appear on which part: exactly the unknowns of the joints it touches.
    let short: HashMap<&str, usize> = eqs
        .unknowns()
        .iter()
        .enumerate()
        .map(|(i, u)| (u.short.as_str(), i))
        .collect();
    for (pi, part) in model.parts().iter().enumerate() {
        let lines = &parts[&part.name];
        let mut seen = HashSet::new();
        for (_, line) in lines {
            for token in line.split(|c: char| !(c.is_alphanumeric() || c == '_')) {
                if let Some(&u) = short.get(token) {
                    seen.insert(u);
                }
            }
        }
        let expected: HashSet<usize> = eqs
            .unknowns()
            .iter()
            .enumerate()
            .filter(|(_, u)| {
                let joint = model.joint(u.joint_id());
                joint.parent.part().map(|q| q.0) == Some(pi)
                    || joint.child.part().map(|q| q.0) == Some(pi)
            })
            .map(|(i, _)| i)
            .collect();
        assert_eq!(seen, expected, "{}: unknowns on the part", part.name);
    }
}

#[test]
fn the_latex_document_is_well_formed() {
    for name in SHIPPED {
        let p = load(name);
        let latex = p.plan().equations().to_latex(Names::Short);
        assert!(latex.starts_with("\\documentclass"), "{name}");
        assert!(latex.trim_end().ends_with("\\end{document}"), "{name}");
        for env in ["document", "equation*", "aligned", "itemize"] {
            assert_eq!(
                latex.matches(&format!("\\begin{{{env}}}")).count(),
                latex.matches(&format!("\\end{{{env}}}")).count(),
                "{name}: {env}"
            );
        }
        let mut depth = 0i64;
        for (i, ch) in latex.char_indices() {
            let escaped = latex[..i].ends_with('\\') && !latex[..i].ends_with("\\\\");
            match ch {
                '{' if !escaped => depth += 1,
                '}' if !escaped => depth -= 1,
                _ => {}
            }
            assert!(depth >= 0, "{name}: unbalanced braces");
        }
        assert_eq!(depth, 0, "{name}: unbalanced braces");
        // Math mode holds every name with an underscore: text has them escaped.
        for line in latex.lines().filter(|l| l.starts_with("\\paragraph")) {
            assert!(!line.contains("_") || line.contains("\\_"), "{line}");
        }
    }
}
