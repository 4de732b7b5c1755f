#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]
use quasistatic::Pipeline;
use quasistatic::optimize::{Chain, ChainSettings, StageSpec, problem_at};
use std::time::Instant;
fn med(mut f: impl FnMut()) -> f64 {
    let mut v: Vec<f64> = (0..5000)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
fn main() {
    let p = Pipeline::load("models/shrimp.ron").unwrap();
    let s = p.state(Some("slope10"), &[]).unwrap();
    if std::env::args().nth(1).as_deref() == Some("exact") {
        let mut c = Chain::of(vec![StageSpec::Exact(Default::default())]).unwrap();
        c.settings.reference = false;
        for _ in 0..100000 {
            std::hint::black_box(p.optimize(&s, &c).unwrap());
        }
        return;
    }
    let plan = p.plan();
    let model = p.model();
    let unknowns = &plan.equations().unknowns[..plan.interest()];
    let red = p.reduce(&s).unwrap();
    println!(
        "reduce {:.2}",
        med(|| {
            std::hint::black_box(p.reduce(&s).unwrap());
        })
    );
    println!(
        "space {:.2}",
        med(|| {
            std::hint::black_box(red.solution_space(unknowns).unwrap());
        })
    );
    let settings = ChainSettings::default();
    println!(
        "problem_at {:.2}",
        med(|| {
            std::hint::black_box(problem_at(model, plan, &s, &[], &settings).unwrap());
        })
    );
    let mk = |st: Vec<StageSpec>| {
        let mut c = Chain::of(st).unwrap();
        c.settings.reference = false;
        c
    };
    let empty = mk(vec![]);
    println!(
        "empty chain {:.2}",
        med(|| {
            std::hint::black_box(p.optimize(&s, &empty).unwrap());
        })
    );
    let eq = mk(vec![StageSpec::EqualTorques(Default::default())]);
    println!(
        "equal {:.2}",
        med(|| {
            std::hint::black_box(p.optimize(&s, &eq).unwrap());
        })
    );
    let eqf = mk(vec![
        StageSpec::EqualTorques(Default::default()),
        StageSpec::FixedPoint(Default::default()),
    ]);
    println!(
        "equal+fixed {:.2}",
        med(|| {
            std::hint::black_box(p.optimize(&s, &eqf).unwrap());
        })
    );
    let mut paper = Chain::paper();
    paper.settings.reference = false;
    println!(
        "paper {:.2}",
        med(|| {
            std::hint::black_box(p.optimize(&s, &paper).unwrap());
        })
    );
    let ex = mk(vec![StageSpec::Exact(Default::default())]);
    println!(
        "exact {:.2}",
        med(|| {
            std::hint::black_box(p.optimize(&s, &ex).unwrap());
        })
    );
    let r = p.optimize(&s, &ex).unwrap();
    for st in &r.stages {
        println!(
            "  {} {} {:.1} {}",
            st.name, st.iterations, st.micros, st.note
        );
    }
    let r = p.optimize(&s, &paper).unwrap();
    for st in &r.stages {
        println!(
            "  {} {} {:.1} {}",
            st.name, st.iterations, st.micros, st.note
        );
    }
}
#[allow(dead_code)]
fn only_exact() {}
