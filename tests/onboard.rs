//! The onboard allocator (`quasistatic-onboard`, no_std) against the desktop library on the
//! shipped models: the same reduced system, and a certified optimum that agrees with the
//! desktop exact chain's certificate, over random closed states.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{Rng, compiled, load};
use quasistatic::compile::{CompileSettings, compile};
use quasistatic::model::{Model, State};
use quasistatic::optimize::{Chain, ChainStatus};
use quasistatic::statics::UnknownKind;
use quasistatic_onboard::{Allocator, LoadError, Status, required_f64s};

fn random_state(model: &Model, rng: &mut Rng) -> Option<State> {
    let mut state = model.default_state();
    for var in model.state_variables() {
        let base = state.values[model
            .state_variables()
            .iter()
            .position(|v| v.name == var.name)
            .unwrap()];
        let range = match var.name.as_str() {
            "pitch" | "roll" => 0.3,
            _ => 0.3,
        };
        model
            .set(&mut state, &var.name, base + rng.within(range))
            .ok()?;
    }
    model.close(&mut state).ok()?;
    Some(state)
}

/// The onboard answer checked by the desktop library: its unknowns of interest satisfy the
/// desktop's `M U = R`, every internal force recovered from them balances every part, they
/// carry the reported torques and normal forces, within the limits and `n_min`, and their
/// ratio is the one reported.
fn verify(
    pipeline: &quasistatic::Pipeline,
    state: &State,
    allocator: &Allocator,
    torques: &[f64],
    normals: &[f64],
    ratio: f64,
) {
    let plan = pipeline.plan();
    // With rolling resistance, at the coefficients the answer balances.
    let mut rho = vec![0.0; allocator.sizes().rolling];
    allocator.rolling_coefficients(&mut rho);
    let reduced = plan.reduce_with(pipeline.model(), state, &rho).unwrap();
    let unknowns = &plan.equations().unknowns()[..plan.interest()];
    let mut u = vec![0.0; unknowns.len()];
    allocator.unknowns(&mut u);
    let scale = 1.0 + u.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    assert!(
        reduced.residual(&u) <= 1e-9 * scale,
        "|M U - R| = {:e}",
        reduced.residual(&u)
    );
    let x = plan.recover(&reduced, &u).unwrap();
    let residual = plan.max_relative_residual(&reduced, &x).unwrap();
    assert!(residual < 1e-8, "per-part residual {residual:e}");
    let of = |kind: UnknownKind| (0..unknowns.len()).filter(move |&c| unknowns[c].kind == kind);
    for (w, c) in of(UnknownKind::Normal).enumerate() {
        assert!(
            (u[c] - normals[w]).abs() <= 1e-12 * scale,
            "normal {w}: {} against {}",
            u[c],
            normals[w]
        );
        // n_min to the LPs' accuracy, 1e-9 of the largest force (the allocator's own last check).
        assert!(u[c] >= 0.01 - 1e-9 * scale, "normal {w} = {}", u[c]);
    }
    for (j, c) in of(UnknownKind::Torque).enumerate() {
        assert!((u[c] - torques[j]).abs() <= 1e-12 * scale);
        assert!(u[c].abs() <= plan.motor_limits()[j] * (1.0 + 1e-9));
    }
    let worst = of(UnknownKind::Normal)
        .map(|c| {
            let t = unknowns
                .iter()
                .position(|v| v.joint == unknowns[c].joint && v.kind == UnknownKind::Tangential)
                .unwrap();
            u[t].abs() / u[c]
        })
        .fold(0.0, f64::max);
    assert!(
        (worst - ratio).abs() <= 1e-9 * (1.0 + ratio),
        "ratio {worst} against {ratio}"
    );
}

#[test]
fn the_onboard_allocator_certifies_the_desktop_optimum() {
    let mut rng = Rng::new(2026);
    let mut names = vec![
        "shrimp".to_string(),
        "shrimp_rigid".to_string(),
        "rocker_bogie".to_string(),
        "three_wheels".to_string(),
    ];
    let zoo = format!("{}/models/zoo", env!("CARGO_MANIFEST_DIR"));
    let mut imported: Vec<String> = std::fs::read_dir(&zoo)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter_map(|f| f.strip_suffix(".ron").map(|n| format!("zoo/{n}")))
        .collect();
    imported.sort();
    names.extend(imported);
    for name in &names {
        let pipeline = load(name);
        let (blob, needed) = compiled(&pipeline);
        let mut memory = vec![0.0; needed];
        let mut allocator = Allocator::new(&blob, &mut memory).unwrap();
        let motors = allocator.sizes().motors;
        let wheels = allocator.sizes().wheels;
        let (mut torques, mut normals) = (vec![0.0; motors], vec![0.0; wheels]);
        // With rolling resistance (the rocker-bogie's), both converge on the linearisation at
        // the optimum's own normal forces: the desktop to 1e-11 (its default is 1e-6), so that
        // its fixed point is the one the allocator's 1e-9 settles on.
        let mut chain = Chain::exact();
        chain.settings.rolling.tolerance = 1e-11;
        let (mut compared, mut certified) = (0, 0);
        for trial in 0..200 {
            let Some(state) = random_state(pipeline.model(), &mut rng) else {
                continue;
            };
            let Ok(desktop) = pipeline.optimize(&state, &chain) else {
                continue;
            };
            let onboard = allocator.allocate(&state.values, &mut torques, &mut normals);
            if desktop.status != ChainStatus::Solved {
                continue;
            }
            compared += 1;
            let reference = desktop.reference.as_ref().unwrap();
            assert!(
                onboard.status == Status::Optimal || onboard.status == Status::Uncertified,
                "{name} {trial}: {onboard:?}"
            );
            assert!(
                onboard.upper <= reference.upper + 1e-9 * (1.0 + reference.upper),
                "{name} {trial}: onboard {onboard:?} desktop {reference:?}"
            );
            verify(
                &pipeline,
                &state,
                &allocator,
                &torques,
                &normals,
                onboard.upper,
            );
            if onboard.certified {
                certified += 1;
                assert!(
                    onboard.lower <= reference.upper + 1e-12,
                    "{name} {trial}: {onboard:?} {reference:?}"
                );
                assert!(
                    reference.lower <= onboard.upper + 1e-12,
                    "{name} {trial}: {onboard:?} {reference:?}"
                );
            }
        }
        eprintln!("{name}: {compared} compared, {certified} certified");
        assert!(compared >= 50, "{name}: {compared}");
        assert!(
            certified * 100 >= compared * 99,
            "{name}: {certified} of {compared}"
        );
    }
}

/// Bad input gets a status or a load error, never a panic or a guess.
#[test]
fn bad_states_and_blobs_are_refused_with_what_is_wrong() {
    let pipeline = load("shrimp");
    let (blob, needed) = compiled(&pipeline);
    let mut small = vec![0.0; needed - 1];
    assert_eq!(
        Allocator::new(&blob, &mut small).err(),
        Some(LoadError::Memory {
            needed,
            given: needed - 1
        })
    );
    // A corrupted byte, a truncated file, another version, not a blob at all.
    let mut bad = blob.clone();
    let last = bad.len() - 9;
    bad[last] ^= 1;
    let mut memory = vec![0.0; needed];
    assert_eq!(
        Allocator::new(&bad, &mut memory).err(),
        Some(LoadError::Checksum)
    );
    assert_eq!(
        Allocator::new(&blob[..blob.len() - 8], &mut memory).err(),
        Some(LoadError::Truncated)
    );
    let mut other = blob.clone();
    other[4] = 9;
    assert_eq!(
        Allocator::new(&other, &mut memory).err(),
        Some(LoadError::Version(9))
    );
    assert_eq!(
        Allocator::new(b"{\"state\": 1}", &mut memory).err(),
        Some(LoadError::NotABlob)
    );
    for e in [LoadError::Checksum, LoadError::Memory { needed, given: 1 }] {
        assert!(
            e.to_string().contains("qs_required_bytes")
                || e.to_string().contains("compile it again"),
            "{e}"
        );
    }
    let mut allocator = Allocator::new(&blob, &mut memory).unwrap();
    let (mut torques, mut normals) = ([0.0; 6], [0.0; 6]);
    let state = pipeline.state(Some("slope10"), &[]).unwrap();
    let good = allocator.allocate(&state.values, &mut torques, &mut normals);
    assert_eq!(good.status, Status::Optimal);
    assert!(good.certified);
    let short = allocator.allocate(&state.values[1..], &mut torques, &mut normals);
    assert_eq!(short.status, Status::BadInput);
    assert!(torques.iter().all(|t| *t == 0.0));
    let mut nan = state.values.clone();
    nan[0] = f64::NAN;
    assert_eq!(
        allocator.allocate(&nan, &mut torques, &mut normals).status,
        Status::BadInput
    );
    // A dependent loop angle moved by hand: the state is not closed.
    let dependent = pipeline
        .model()
        .closure()
        .dependent()
        .next()
        .expect("the Shrimp has loops");
    let mut open = state.values.clone();
    open[dependent] += 0.01;
    assert_eq!(
        allocator.allocate(&open, &mut torques, &mut normals).status,
        Status::StateOpen
    );
    // The same state again: certified, the same torques.
    let again = allocator.allocate(&state.values, &mut torques, &mut normals);
    assert_eq!((again.status, again.upper), (good.status, good.upper));
}

/// Motor limits too small to hold the rover on a slope: infeasible is a result.
#[test]
fn limits_too_small_to_hold_the_rover_are_infeasible() {
    let base = load("shrimp");
    // The Shrimp's torque limit is its parameter `max_trq`.
    let params = [("max_trq".to_string(), 1e-3)];
    let pipeline = base.with_parameters(&params).unwrap();
    let (blob, needed) = compiled(&pipeline);
    let mut memory = vec![0.0; needed];
    let mut allocator = Allocator::new(&blob, &mut memory).unwrap();
    let state = pipeline.state(Some("slope10"), &[]).unwrap();
    let (mut torques, mut normals) = ([0.0; 6], [0.0; 6]);
    let report = allocator.allocate(&state.values, &mut torques, &mut normals);
    assert_eq!(report.status, Status::Infeasible);
    assert!(!report.certified);
    let desktop = pipeline.optimize(&state, &Chain::exact()).unwrap();
    assert_ne!(desktop.status, ChainStatus::Solved);
}

/// Along a path (consecutive states near each other, as in a control loop) each step starts
/// from the last answer: it must reach the same certified optimum as a cold start.
#[test]
fn a_step_started_from_the_last_answer_reaches_the_cold_optimum() {
    let pipeline = load("shrimp");
    let model = pipeline.model();
    let blob = compile(model, pipeline.plan(), &CompileSettings::default()).unwrap();
    let needed = required_f64s(&blob).unwrap();
    let (mut warm_memory, mut cold_memory) = (vec![0.0; needed], vec![0.0; needed]);
    let mut warm = Allocator::new(&blob, &mut warm_memory).unwrap();
    let dependent: Vec<usize> = model.closure().dependent().collect();
    let (mut torques, mut normals) = ([0.0; 6], [0.0; 6]);
    let mut lps = (0, 0);
    for step in 0..300 {
        let mut s = model.default_state();
        for k in (0..s.values.len()).filter(|k| !dependent.contains(k)) {
            s.values[k] += 0.12 * (step as f64 * 0.01 + k as f64).sin();
        }
        model.close(&mut s).unwrap();
        let w = warm.allocate(&s.values, &mut torques, &mut normals);
        let mut cold = Allocator::new(&blob, &mut cold_memory).unwrap();
        let c = cold.allocate(&s.values, &mut torques, &mut normals);
        assert_eq!(
            (w.status, c.status),
            (Status::Optimal, Status::Optimal),
            "step {step}"
        );
        assert!(w.certified && c.certified);
        assert!(
            w.lower <= c.upper && c.lower <= w.upper,
            "step {step}: {w:?} {c:?}"
        );
        assert!(
            (w.upper - c.upper).abs() <= 1e-8 * c.upper.max(1e-12),
            "step {step}: {w:?} {c:?}"
        );
        lps = (lps.0 + w.lps, lps.1 + c.lps);
    }
    assert!(lps.0 < lps.1, "warm {} LPs, cold {}", lps.0, lps.1);
}

/// A step whose LP budget runs out says so and returns valid torques, never better than the
/// certified optimum.
#[test]
fn a_step_out_of_budget_returns_valid_uncertified_torques() {
    let pipeline = load("shrimp");
    let (blob, needed) = compiled(&pipeline);
    let (mut tight_memory, mut full_memory) = (vec![0.0; needed], vec![0.0; needed]);
    let mut tight = Allocator::new(&blob, &mut tight_memory).unwrap();
    tight.set_lp_budget(2);
    let mut full = Allocator::new(&blob, &mut full_memory).unwrap();
    let (mut torques, mut normals) = ([0.0; 6], [0.0; 6]);
    let mut rng = Rng::new(7);
    let mut uncertified = 0;
    for _ in 0..100 {
        let Some(state) = random_state(pipeline.model(), &mut rng) else {
            continue;
        };
        let best = full.allocate(&state.values, &mut torques, &mut normals);
        let r = tight.allocate(&state.values, &mut torques, &mut normals);
        assert!(r.lps <= 2, "{r:?}");
        match r.status {
            Status::Optimal => assert!(r.certified),
            Status::Uncertified => {
                uncertified += 1;
                assert!(!r.certified);
                verify(&pipeline, &state, &tight, &torques, &normals, r.upper);
            }
            other => panic!("{other:?}"),
        }
        assert!(r.upper >= best.lower, "{r:?} against {best:?}");
    }
    assert!(
        uncertified > 0,
        "two LPs certify every state: the test does not test the budget"
    );
}

/// A pivot budget bounds a step's time whatever the state. Too small for the first LP, the
/// step has no torques of its own: it returns the last certified torques, unchanged, as
/// `LastCertified` (before any certified step: `Failed` with zero torques); large enough for
/// the first LP, every answer is valid (full equilibrium, limits, `n_min`) and never below
/// the unbounded step's certificate.
#[test]
fn a_pivot_budget_falls_back_to_the_last_certified_torques_or_gives_valid_ones() {
    let pipeline = load("shrimp");
    let (blob, needed) = compiled(&pipeline);
    let (mut memory, mut full_memory) = (vec![0.0; needed], vec![0.0; needed]);
    let mut a = Allocator::new(&blob, &mut memory).unwrap();
    let mut full = Allocator::new(&blob, &mut full_memory).unwrap();
    let (mut torques, mut normals) = ([0.0; 6], [0.0; 6]);
    let (slope, step) = (
        pipeline.state(Some("slope10"), &[]).unwrap(),
        pipeline.state(Some("step_front"), &[]).unwrap(),
    );
    a.set_pivot_budget(1);
    let r = a.allocate(&slope.values, &mut torques, &mut normals);
    assert_eq!(r.status, Status::Failed, "{r:?}");
    assert_eq!(torques, [0.0; 6]);
    a.set_pivot_budget(u32::MAX);
    let r = a.allocate(&slope.values, &mut torques, &mut normals);
    assert!(r.certified, "{r:?}");
    let certified = torques;
    a.set_pivot_budget(1);
    let r = a.allocate(&step.values, &mut torques, &mut normals);
    assert_eq!(r.status, Status::LastCertified, "{r:?}");
    assert_eq!(torques, certified);
    // Budgets from a few pivots up: valid torques whenever the step has its own.
    let mut rng = Rng::new(11);
    let (mut own, mut fallback) = (0, 0);
    for budget in (4..60).step_by(4) {
        a.set_pivot_budget(budget);
        for _ in 0..5 {
            let Some(state) = random_state(pipeline.model(), &mut rng) else {
                continue;
            };
            let best = full.allocate(&state.values, &mut torques, &mut normals);
            let r = a.allocate(&state.values, &mut torques, &mut normals);
            match r.status {
                Status::Optimal | Status::Uncertified => {
                    own += 1;
                    verify(&pipeline, &state, &a, &torques, &normals, r.upper);
                    assert!(r.upper >= best.lower, "{r:?} against {best:?}");
                }
                Status::LastCertified => fallback += 1,
                other => panic!("budget {budget}: {other:?}"),
            }
        }
    }
    assert!(own > 0 && fallback > 0, "own {own}, fallbacks {fallback}");
}

/// A blob altered after compiling (its checksum made to match again, so that only the
/// validation stands between the bytes and the step) is refused or runs (its odometry and its
/// step): never a panic.
#[test]
fn altered_blobs_are_refused_or_run_but_never_panic() {
    use quasistatic_onboard::blob::{HEADER_BYTES, checksum};
    let pipeline = load("shrimp");
    let (blob, _) = compiled(&pipeline);
    let state = pipeline.state(Some("slope10"), &[]).unwrap();
    let mut rng = Rng::new(99);
    let (mut refused, mut ran) = (0, 0);
    for trial in 0..400 {
        let mut bad = blob.clone();
        for _ in 0..1 + trial % 3 {
            let at =
                HEADER_BYTES + (rng.within(1.0).abs() * (bad.len() - HEADER_BYTES) as f64) as usize;
            let at = at.min(bad.len() - 1);
            bad[at] = match trial % 4 {
                0 => 0xff,
                1 => 0,
                2 => bad[at].wrapping_add(1),
                _ => bad[at] ^ 0x80,
            };
        }
        let sum = checksum(&bad[HEADER_BYTES..]);
        bad[16..24].copy_from_slice(&sum.to_le_bytes());
        let outcome = std::panic::catch_unwind(|| {
            let Ok(needed) = required_f64s(&bad) else {
                return false;
            };
            let mut memory = vec![0.0; needed.min(1 << 24)];
            let Ok(mut a) = Allocator::new(&bad, &mut memory) else {
                return false;
            };
            let (mut torques, mut normals) =
                (vec![0.0; a.sizes().motors], vec![0.0; a.sizes().wheels]);
            let mut values = state.values.clone();
            values.resize(a.sizes().states, 0.0);
            a.close(&mut values);
            // Two samples of the odometry (a reference, then every wheel rolled a little).
            let mut encoders = vec![0.0; a.sizes().wheels];
            a.estimate(&mut values, &encoders);
            encoders.iter_mut().for_each(|e| *e = 0.1);
            a.estimate(&mut values, &encoders);
            a.allocate(&values, &mut torques, &mut normals);
            true
        });
        match outcome {
            Ok(false) => refused += 1,
            Ok(true) => ran += 1,
            Err(_) => panic!("trial {trial}: an altered blob panicked"),
        }
    }
    assert!(refused > 0 && ran > 0, "{refused} refused, {ran} ran");
}

/// Found by the alteration test: a closure tape starting inside an instruction was checked
/// from one boundary and run from another (an instruction code out of range). Refused now.
#[test]
fn a_closure_tape_starting_inside_an_instruction_is_refused() {
    use quasistatic_onboard::blob::{HEADER_BYTES, Tag, checksum};
    let pipeline = load("shrimp");
    let (mut blob, needed) = compiled(&pipeline);
    // Walk the sections to the closure's table and move its second tape's code start by one
    // word.
    let word = |b: &[u8], at: usize| u32::from_le_bytes(b[at..at + 4].try_into().unwrap()) as usize;
    let mut at = HEADER_BYTES;
    let loops = loop {
        let (tag, width, count) = (word(&blob, at), word(&blob, at + 4), word(&blob, at + 8));
        if tag == Tag::Loops as usize {
            break at + 16;
        }
        at += 16 + (count * width).div_ceil(8) * 8;
    };
    let start = loops + 4 * (quasistatic_onboard::closure::LOOP_WORDS + 2);
    let moved = (word(&blob, start) + 1) as u32;
    blob[start..start + 4].copy_from_slice(&moved.to_le_bytes());
    let sum = checksum(&blob[HEADER_BYTES..]);
    blob[16..24].copy_from_slice(&sum.to_le_bytes());
    let mut memory = vec![0.0; needed];
    assert_eq!(
        Allocator::new(&blob, &mut memory).err(),
        Some(LoadError::Malformed(Tag::Loops))
    );
}

/// Found by the million-state campaign (state 970,875): a pivot of 1e-11 against entries of
/// 1 in a degenerate vertex turned the first LP's tableau into a false ray, and a feasible
/// state was called infeasible. Pivots are now relative to their column, and an infeasibility
/// is reported only with a Farkas ray checked against the LP's data.
#[test]
fn a_degenerate_vertex_does_not_make_a_feasible_state_infeasible() {
    let pipeline = load("shrimp");
    let (blob, needed) = compiled(&pipeline);
    let mut memory = vec![0.0; needed];
    let mut allocator = Allocator::new(&blob, &mut memory).unwrap();
    let values = vec![
        0.19026583544387626,
        0.2315164405292617,
        -0.04546857544041909,
        0.26645316518879414,
        0.17169550278661824,
        -0.05374450325767307,
        -0.024949180699275153,
        -0.26645316518885986,
        0.2664531651888627,
        0.2664531651887255,
        -0.17169550278661805,
        0.17169550278661835,
        0.17169550278661835,
        -0.22802322409418702,
        -0.23170024776551928,
        -0.04712170196325027,
        -0.15925066037131108,
        0.06176944400294939,
        0.12259749850844393,
    ];
    let (mut torques, mut normals) = ([0.0; 6], [0.0; 6]);
    let r = allocator.allocate(&values, &mut torques, &mut normals);
    let mut state = pipeline.model().default_state();
    state.values = values;
    let desktop = pipeline.optimize(&state, &Chain::exact()).unwrap();
    assert_eq!(desktop.status, ChainStatus::Solved);
    assert_eq!(r.status, Status::Optimal, "{r:?}");
    let reference = desktop.reference.unwrap();
    assert!(
        r.upper <= reference.upper + 1e-12 && reference.lower <= r.upper,
        "{r:?} {reference:?}"
    );
    verify(&pipeline, &state, &allocator, &torques, &normals, r.upper);
}

/// Found by the ten-thousand-state campaigns on the other shipped models: on Perseverance a
/// phase 1 ending in a reduced cost of rounding size with no pivot was taken for a failure
/// (the step then uncertified); on the hyperstatic Shrimp a certified answer 1e-11 below
/// `n_min` was refused by the last check (the step then failed); on the rocker-bogie with
/// its rolling resistance, an optimum with a wheel at `n_min` made every linearisation after
/// the first start cold (the last one's point just below `n_min` in the next), twelve LPs
/// each, and the step ran out of its LP budget uncertified. All certified now.
#[test]
fn states_the_campaigns_found_are_certified() {
    let cases: [(&str, Vec<f64>); 3] = [
        (
            "zoo/m2020",
            vec![
                -0.2519596435038217,
                0.22828034999003552,
                -0.1170459905993692,
                0.2527848746869512,
                0.20420301390026077,
                -0.19096993329254966,
                0.27835147969156204,
                -0.25152871413458855,
                -0.16083529855160253,
                -0.1784990265449126,
                -0.24714814688814846,
                -0.21530444472311835,
                -0.006402320213930346,
                -0.15372951888989322,
                0.14160020296008838,
                0.11713714105958628,
                -0.1930721049273508,
                0.2969548726145485,
                0.2086633114939919,
                0.0937580587000227,
                -0.13678111183253822,
                0.09019155517641231,
                -0.22362190797603052,
                -0.2868546233029988,
                0.26781849425694865,
                0.11767758598719706,
                -0.2845423934891095,
                -0.015312844142234059,
                0.22002904132120307,
                0.015060183408695527,
                -0.03998886609859176,
                -0.056371856709737274,
                -0.20698628237956868,
                -0.22531352823787895,
                0.0004826989255958924,
                -0.02117092931953086,
            ],
        ),
        (
            "shrimp_rigid",
            vec![
                0.25167423614013834,
                -0.05944108104954893,
                -0.25941585606687856,
                -0.26970554841039984,
                -0.17423190661847016,
                -0.0859801741148875,
                -0.09043318965731563,
                -0.16528339250273005,
            ],
        ),
        (
            "rocker_bogie",
            vec![
                -0.17766652513153564,
                0.19733637689291908,
                -0.2941794820230815,
                -0.2716713233278369,
                0.25775541262075585,
                0.2869907238671637,
                -0.13407256856011007,
                0.26413031584797936,
                -0.013876260897720094,
                -0.3155480360633148,
                0.014090755032634614,
                -0.1128528007789655,
                0.29273226482095543,
                -0.27048839046801715,
                -0.2722190191812777,
                -0.28875725363808,
                -0.2869823225356732,
            ],
        ),
    ];
    for (name, values) in cases {
        let pipeline = load(name);
        let (blob, needed) = compiled(&pipeline);
        let mut memory = vec![0.0; needed];
        let mut allocator = Allocator::new(&blob, &mut memory).unwrap();
        let (mut torques, mut normals) = (
            vec![0.0; allocator.sizes().motors],
            vec![0.0; allocator.sizes().wheels],
        );
        let r = allocator.allocate(&values, &mut torques, &mut normals);
        let mut state = pipeline.model().default_state();
        state.values = values;
        let mut chain = Chain::exact();
        chain.settings.rolling.tolerance = 1e-11;
        let desktop = pipeline.optimize(&state, &chain).unwrap();
        assert_eq!(desktop.status, ChainStatus::Solved, "{name}");
        assert_eq!(r.status, Status::Optimal, "{name}: {r:?}");
        let reference = desktop.reference.unwrap();
        assert!(
            r.upper <= reference.upper + 1e-9 * (1.0 + reference.upper)
                && reference.lower <= r.upper,
            "{name}: {r:?} {reference:?}"
        );
        verify(&pipeline, &state, &allocator, &torques, &normals, r.upper);
    }
}

/// The allocator closes a state's loops from its independent angles as the desktop does: the
/// dependent angles moved off and solved again land on the desktop's closed values.
#[test]
fn the_allocator_closes_loops_as_the_desktop_does() {
    let pipeline = load("shrimp");
    let model = pipeline.model();
    let (blob, needed) = compiled(&pipeline);
    let mut memory = vec![0.0; needed];
    let mut allocator = Allocator::new(&blob, &mut memory).unwrap();
    let dependent: Vec<usize> = model.closure().dependent().collect();
    assert!(!dependent.is_empty());
    let mut rng = Rng::new(31);
    let mut closed = 0;
    for _ in 0..100 {
        let Some(state) = random_state(model, &mut rng) else {
            continue;
        };
        let mut values = state.values.clone();
        for &d in &dependent {
            values[d] += rng.within(0.05);
        }
        let (mut torques, mut normals) = ([0.0; 6], [0.0; 6]);
        assert_eq!(
            allocator
                .allocate(&values, &mut torques, &mut normals)
                .status,
            Status::StateOpen
        );
        assert!(allocator.close(&mut values));
        for &d in &dependent {
            assert!(
                (values[d] - state.values[d]).abs() < 1e-9,
                "{} against {}",
                values[d],
                state.values[d]
            );
        }
        let r = allocator.allocate(&values, &mut torques, &mut normals);
        assert!(r.certified, "{r:?}");
        closed += 1;
    }
    assert!(closed > 50, "{closed}");
    // Not a state: refused.
    assert!(!allocator.close(&mut vec![f64::NAN; model.state_variables().len()]));
}
