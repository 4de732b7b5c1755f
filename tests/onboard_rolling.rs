//! The onboard allocator with rolling resistance (the rocker-bogie's Hertz-Foeppl data): its
//! linearisation's fixed point, checked from the plan's data, and its blob sections altered.
//! (The comparison with the desktop over random states is in `tests/onboard.rs`.)

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{compiled, load};
use quasistatic_onboard::{Allocator, Status, required_f64s};

/// Rolling resistance onboard (the rocker-bogie's Hertz-Foeppl data): each answer is the
/// fixed point of its linearisation (every rolling coefficient `base sqrt(N)` at the answer's
/// own normal forces, from the plan's data, not the allocator's), its torques overcome the
/// rolling torques (on flat ground, where none are needed without them, they are not zero),
/// and a step starts from the last one's normal forces: the same state again takes one
/// linearisation, a step along a path fewer than a cold start.
#[test]
fn rolling_resistance_is_linearised_at_the_answers_own_normal_forces() {
    let pipeline = load("rocker_bogie");
    let plan = pipeline.plan();
    let (blob, needed) = compiled(&pipeline);
    let mut memory = vec![0.0; needed];
    let mut allocator = Allocator::new(&blob, &mut memory).unwrap();
    let rolling = plan.rolling_data();
    assert_eq!(allocator.sizes().rolling, rolling.len());
    assert!(!rolling.is_empty());
    let unknowns = &plan.equations().unknowns()[..plan.interest()];
    let (mut torques, mut normals) = ([0.0; 6], [0.0; 6]);
    let mut u = vec![0.0; unknowns.len()];
    let mut rho = vec![0.0; rolling.len()];
    for name in ["flat", "slope10", "step_front"] {
        let Ok(state) = pipeline.state(Some(name), &[]) else {
            continue;
        };
        allocator.cold_start();
        let cold = allocator.allocate(&state.values, &mut torques, &mut normals);
        assert_eq!(cold.status, Status::Optimal, "{name}: {cold:?}");
        assert!(
            cold.certified && cold.linearisations >= 3,
            "{name}: {cold:?}"
        );
        allocator.unknowns(&mut u);
        allocator.rolling_coefficients(&mut rho);
        let scale = u.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        for (r, data) in rolling.iter().enumerate() {
            let n = u[data.normal_col];
            let expected = data.base() * n.max(0.0).sqrt();
            assert!(
                (rho[r] - expected).abs() <= 1e-8 * expected.max(1e-12),
                "{name} {}: rho {} against base sqrt(N) {expected} (N {n}, scale {scale})",
                data.contact,
                rho[r]
            );
            assert!(rho[r] > 0.0, "{name} {}: {}", data.contact, rho[r]);
        }
        if name == "flat" {
            assert!(
                torques.iter().all(|t| t.abs() > 1e-6),
                "{name}: torques {torques:?} do not overcome the rolling resistance"
            );
        }
        // The same state again, then a step along a path: from the last normal forces.
        let warm = allocator.allocate(&state.values, &mut torques, &mut normals);
        assert!(
            warm.status == Status::Optimal && warm.linearisations == 1,
            "{name}: {warm:?}"
        );
        let mut next = state.clone();
        if let Some(k) = pipeline
            .model()
            .state_variables()
            .iter()
            .position(|v| v.name == "pitch")
        {
            next.values[k] += 1e-3;
        }
        if pipeline.model().close(&mut next).is_ok() {
            let r = allocator.allocate(&next.values, &mut torques, &mut normals);
            assert!(
                r.status == Status::Optimal && r.linearisations < cold.linearisations,
                "{name} along the path: {r:?}, cold {cold:?}"
            );
        }
    }
}

/// The rolling-resistance sections altered where the random flips above seldom land: each
/// coefficient not finite, negative or huge, each normal-force column out of range or another
/// column, the count in `Meta` off by one. Each blob is refused at load or runs its step
/// without a panic (an altered column answers for another force, not out of bounds).
#[test]
fn altered_rolling_sections_are_refused_or_run_but_never_panic() {
    use quasistatic_onboard::blob::{Blob, HEADER_BYTES, Tag, checksum};
    let pipeline = load("rocker_bogie");
    let (blob, _) = compiled(&pipeline);
    let state = pipeline.state(Some("slope10"), &[]).unwrap();
    let parsed = Blob::parse(&blob).unwrap();
    let section = |t: Tag| parsed.range(t).unwrap();
    let (bases, normals, meta) = (
        section(Tag::RollingBase),
        section(Tag::RollingNormal),
        section(Tag::Meta),
    );
    let mut variants: Vec<Vec<u8>> = Vec::new();
    for value in [f64::NAN, f64::INFINITY, -1.0, 1e300, 0.0] {
        let mut bad = blob.clone();
        bad[bases.start..bases.start + 8].copy_from_slice(&value.to_le_bytes());
        variants.push(bad);
    }
    for value in [u32::MAX, 24, 1000, 0, 5] {
        let mut bad = blob.clone();
        bad[normals.start + 4..normals.start + 8].copy_from_slice(&value.to_le_bytes());
        variants.push(bad);
    }
    for delta in [1i64, -1] {
        let mut bad = blob.clone();
        let at = meta.start + 4; // Meta's second word: the rolling inputs.
        let n = u32::from_le_bytes(bad[at..at + 4].try_into().unwrap()) as i64 + delta;
        bad[at..at + 4].copy_from_slice(&(n as u32).to_le_bytes());
        variants.push(bad);
    }
    let (mut refused, mut ran) = (0, 0);
    for (k, mut bad) in variants.into_iter().enumerate() {
        let sum = checksum(&bad[HEADER_BYTES..]);
        bad[16..24].copy_from_slice(&sum.to_le_bytes());
        let outcome = std::panic::catch_unwind(|| {
            let Ok(needed) = required_f64s(&bad) else {
                return false;
            };
            let mut memory = vec![0.0; needed];
            let Ok(mut a) = Allocator::new(&bad, &mut memory) else {
                return false;
            };
            let (mut torques, mut normals) =
                (vec![0.0; a.sizes().motors], vec![0.0; a.sizes().wheels]);
            let mut values = state.values.clone();
            values.resize(a.sizes().states, 0.0);
            a.allocate(&values, &mut torques, &mut normals);
            true
        });
        match outcome {
            Ok(false) => refused += 1,
            Ok(true) => ran += 1,
            Err(_) => panic!("variant {k}: an altered rolling section panicked"),
        }
    }
    // Not finite or negative coefficients, columns out of range and a wrong count are refused.
    assert!(refused >= 8, "{refused} refused, {ran} ran");
}
