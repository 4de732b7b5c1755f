//! The onboard allocator over many random Shrimp states (issue 25's campaign): every step's
//! status, the share certified, the time per step (p50, p99, p99.99, largest) and, on every
//! hundredth state, the agreement with the desktop exact chain's certificate.
//!
//! `cargo run --release --example onboard_campaign -- [STATES] [MODEL] [random|path]`
//! (default 1,000,000 random states of `models/shrimp.ron`). The states are drawn and closed
//! first (pitch and roll in ±0.3 rad, every independent joint and contact angle ±0.3 rad about
//! its default; `path`: the same range swept slowly, each variable a sine of its own period of
//! a few thousand steps, as a control loop sees them, each step starting from the last
//! answer); only the allocator's steps are timed. Last, the steps of most pivots and of most
//! LPs are repeated cold in nine batches (the least batch's mean is the step's time without
//! the host's other tenants; under callgrind, their instructions).

use quasistatic::Pipeline;
use quasistatic::compile::{CompileSettings, compile};
use quasistatic::optimize::{Chain, ChainStatus};
use quasistatic_onboard::{Allocator, Status, required_f64s};
use std::time::Instant;

#[path = "common/states.rs"]
mod states;
use states::{closed_states, generator};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let count: usize = args.next().map_or(Ok(1_000_000), |a| a.parse())?;
    let path = args.next().unwrap_or_else(|| "models/shrimp.ron".into());
    let sweep = args.next().is_some_and(|m| m == "path");
    let p = Pipeline::load(&path)?;
    let model = p.model();
    let blob = compile(model, p.plan(), &CompileSettings::default())?;
    let mut memory = vec![0.0; required_f64s(&blob)?];
    let mut allocator = Allocator::new(&blob, &mut memory)?;
    let (mut torques, mut normals) = (
        vec![0.0; allocator.sizes().motors],
        vec![0.0; allocator.sizes().wheels],
    );
    let mut uniform = generator();
    let phases: Vec<(f64, f64)> = (0..model.state_variables().len())
        .map(|_| {
            (
                2000.0 + 1000.0 * uniform.symmetric(),
                std::f64::consts::PI * uniform.symmetric(),
            )
        })
        .collect();
    let states = closed_states(model, count, |k, step| {
        if sweep {
            let (period, phase) = phases[k];
            0.3 * (step as f64 * std::f64::consts::TAU / period + phase).sin()
        } else {
            0.3 * uniform.symmetric()
        }
    });
    let mut micros = Vec::with_capacity(count);
    let mut by_status = [0usize; 9];
    let (mut certified, mut compared, mut agree) = (0, 0, 0);
    let (mut lps, mut most_lps, mut longest) = (0usize, 0u32, 0usize);
    let (mut pivots, mut most_pivots, mut hardest) = (0usize, 0u32, 0usize);
    // Every state the allocator does not solve, against the desktop's verdict.
    let (mut unsolved, mut desktop_unsolved) = (0, 0);
    // With rolling resistance both settle on the linearisation at the optimum's own normal
    // forces, the allocator to 1e-9 of them: the desktop to 1e-11 (its default, 1e-6, leaves
    // its certificate of a linearisation 1e-7 away, which can exclude the allocator's).
    let mut chain = Chain::exact();
    chain.settings.rolling.tolerance = 1e-11;
    for (k, s) in states.iter().enumerate() {
        let t = Instant::now();
        let r = allocator.allocate(&s.values, &mut torques, &mut normals);
        micros.push(t.elapsed().as_secs_f64() * 1e6);
        by_status[r.status as usize] += 1;
        certified += usize::from(r.certified);
        lps += r.lps as usize;
        if r.lps > most_lps {
            most_lps = r.lps;
            longest = k;
        }
        pivots += r.pivots as usize;
        if r.pivots > most_pivots {
            most_pivots = r.pivots;
            hardest = k;
        }
        if r.status != Status::Optimal {
            unsolved += 1;
            let desktop = p.optimize(s, &chain)?;
            desktop_unsolved += usize::from(desktop.status != ChainStatus::Solved);
            println!(
                "  state {k}: {:?} (desktop: {:?}, ratio {:e}), values {:?}",
                r.status, desktop.status, desktop.max_ratio, s.values
            );
        }
        if k % 100 == 0 {
            let desktop = p.optimize(s, &chain)?;
            if desktop.status == ChainStatus::Solved
                && let Some(c) = &desktop.reference
            {
                compared += 1;
                let consistent = r.status == Status::Optimal
                    && r.upper <= c.upper + 1e-9 * (1.0 + c.upper)
                    && r.lower <= c.upper
                    && c.lower <= r.upper;
                agree += usize::from(consistent);
            }
        }
    }
    micros.sort_by(f64::total_cmp);
    let at = |q: f64| micros[((q * count as f64).ceil() as usize).clamp(1, count) - 1];
    let names = [
        "optimal",
        "uncertified",
        "last_certified",
        "infeasible",
        "state_open",
        "degenerate",
        "not_equilibrium",
        "bad_input",
        "failed",
    ];
    let kind = if sweep {
        "states along a path"
    } else {
        "random states"
    };
    println!("{count} {kind} of {path}");
    for (name, n) in names.iter().zip(by_status) {
        if n > 0 {
            println!("  {name}: {n}");
        }
    }
    println!(
        "  certified: {certified} ({:.4} %)",
        100.0 * certified as f64 / count as f64
    );
    println!(
        "  µs per step: p50 {:.1}, p99 {:.1}, p99.99 {:.1}, max {:.1}",
        at(0.5),
        at(0.99),
        at(0.9999),
        micros[count - 1]
    );
    println!(
        "  LPs per step: mean {:.2}, most {most_lps}",
        lps as f64 / count as f64
    );
    println!(
        "  pivots per step: mean {:.1}, most {most_pivots}",
        pivots as f64 / count as f64
    );
    println!("  desktop exact chain on every 100th state: {agree} of {compared} consistent");
    println!(
        "  states not solved here: {unsolved}, of which the desktop does not solve {desktop_unsolved}"
    );
    // The hardest steps repeated cold, in batches: the least batch's mean is the step's time
    // on this core with the host's other tenants out of it (the percentiles above are not).
    let (repeats, batches) = (1000, 9);
    for (what, k, work) in [
        ("most pivots", hardest, format!("{most_pivots} pivots")),
        ("most LPs", longest, format!("{most_lps} LPs")),
    ] {
        let mut means: Vec<f64> = (0..batches)
            .map(|_| {
                let t = Instant::now();
                hardest_cold(&mut allocator, &states[k].values, repeats / batches);
                t.elapsed().as_secs_f64() * 1e6 / (repeats / batches) as f64
            })
            .collect();
        means.sort_by(f64::total_cmp);
        println!(
            "  the step of {what} ({work}), cold, {batches} batches of {}: {:.1} µs (least batch), {:.1} µs (median batch)",
            repeats / batches,
            means[0],
            means[batches / 2]
        );
    }
    println!(
        "  (their instructions: `valgrind --tool=callgrind --toggle-collect='*hardest_cold*'`, Ir / {})",
        2 * (repeats / batches) * batches
    );
    Ok(())
}

/// The step of most pivots, `repeats` times, each cold (no start from the last answer): its
/// own function, so that callgrind can count its instructions alone.
#[inline(never)]
fn hardest_cold(allocator: &mut Allocator, state: &[f64], repeats: usize) {
    let (mut torques, mut normals) = (
        vec![0.0; allocator.sizes().motors],
        vec![0.0; allocator.sizes().wheels],
    );
    for _ in 0..repeats {
        allocator.cold_start();
        std::hint::black_box(allocator.allocate(state, &mut torques, &mut normals));
    }
}
