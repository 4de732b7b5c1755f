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
    if std::env::args().nth(1).as_deref() == Some("batch") {
        let states: Vec<_> = (0..1000).map(|k| {
            let a = 0.3 * ((k as f64) * 0.37).sin();
            p.state(None, &[&format!("pitch={}", 0.1 * a), &format!("delta_front={a}")]).unwrap()
        }).collect();
        let mut c = Chain::of(vec![StageSpec::Exact(Default::default())]).unwrap(); c.settings.reference = false;
        let pools: Vec<_> = [1, 2].iter().map(|&t| rayon::ThreadPoolBuilder::new().num_threads(t).build().unwrap()).collect();
        let cpu = || {
            let s = std::fs::read_to_string("/proc/self/stat").unwrap();
            let f: Vec<&str> = s.rsplit(')').next().unwrap().split_whitespace().collect();
            (f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap()) * 10.0
        };
        let mut best = [f64::INFINITY; 2];
        let mut cpu_ms = [0.0; 2];
        let reps = 12;
        for _ in 0..reps {
            for (i, pool) in pools.iter().enumerate() {
                let c0 = cpu();
                let t = Instant::now();
                let r = pool.install(|| p.optimize_batch(&states, &c));
                std::hint::black_box(r);
                best[i] = best[i].min(t.elapsed().as_secs_f64() * 1e3);
                cpu_ms[i] += cpu() - c0;
            }
        }
        println!("batch 1000: wall (best of {reps}) 1 thread {:.1} ms, 2 threads {:.1} ms, speed-up {:.2}; cpu per batch 1 thread {:.1} ms, 2 threads {:.1} ms", best[0], best[1], best[0] / best[1], cpu_ms[0] / reps as f64, cpu_ms[1] / reps as f64);
        return;
    }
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
