//! A bounded, deterministic campaign over the upper surfaces, next to the model mutation test:
//! terrain shorthands built from a grammar with hostile values (0, negative, 1e-12, 1e300,
//! NaN, inf, words, missing and unknown keys, one-sided features), each parsed and, when it
//! parses, traversed by a shipped rover over a short random path with the exact chain.
//!
//! Nothing may panic; every error says something, in a bounded message; and every solved
//! position is re-checked against physics: torques within the motor limits, every loaded
//! wheel with `N_i >= n_min`, finite figures, each wheel centre one radius from its contact
//! point and not under the terrain (a placement is a pose the rover can be in).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{Rng, position_defects};
use quasistatic::{NamedChain, Path, Terrain};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Cases of the campaign (`TERRAIN_CAMPAIGN_CASES` overrides it, for a longer local run).
const CASES: usize = 240;

/// The campaign's seed.
const SEED: u64 = 0x7e55_a1e5;

/// The longest error message a case may print, in bytes.
const MAX_MESSAGE: usize = 4_000;

/// A value for a key: mostly sensible, sometimes hostile.
fn value(rng: &mut Rng, sensible: (f64, f64)) -> String {
    const HOSTILE: [&str; 12] = [
        "0", "-0.3", "1e-12", "1e300", "-1e300", "NaN", "inf", "-inf", "abc", "", "1e400", "0x10",
    ];
    if rng.unit() < 0.8 {
        let (lo, hi) = sensible;
        format!("{}", (rng.uniform(lo, hi) * 1e4).round() / 1e4)
    } else {
        HOSTILE[rng.index(HOSTILE.len())].to_string()
    }
}

/// A key of a terrain kind with the range of its sensible values.
type Key = (&'static str, (f64, f64));

/// A terrain shorthand from the grammar `kind:key=value,...`, with keys sometimes dropped,
/// doubled or unknown, and one-sided bounds sometimes.
fn shorthand(rng: &mut Rng) -> String {
    let kinds: [(&str, &[Key]); 5] = [
        ("flat", &[("height", (-0.2, 0.2))]),
        ("step", &[("at", (0.0, 1.5)), ("height", (-0.15, 0.25))]),
        (
            "ramp",
            &[
                ("at", (0.0, 1.5)),
                ("length", (0.1, 2.0)),
                ("rise", (-0.3, 0.4)),
            ],
        ),
        (
            "stairs",
            &[
                ("at", (0.0, 1.5)),
                ("rise", (0.02, 0.2)),
                ("run", (0.05, 0.6)),
                ("count", (1.0, 6.0)),
            ],
        ),
        (
            "sine",
            &[
                ("at", (0.0, 1.5)),
                ("length", (0.1, 1.0)),
                ("amplitude", (0.0, 0.1)),
            ],
        ),
    ];
    let (kind, keys) = kinds[rng.index(kinds.len())];
    let mut parts = Vec::new();
    for (key, range) in keys {
        if rng.unit() < 0.05 {
            continue;
        }
        let mut v = value(rng, *range);
        if *key == "count" && rng.unit() < 0.8 {
            v = format!("{}", 1 + rng.index(6));
        }
        parts.push(format!("{key}={v}"));
    }
    if rng.unit() < 0.3 {
        let a = rng.uniform(-0.4, 0.2);
        parts.push(format!("y_min={:.3}", a));
        if rng.unit() < 0.7 {
            parts.push(format!("y_max={:.3}", a + rng.uniform(-0.1, 0.5)));
        }
    }
    if rng.unit() < 0.05 {
        parts.push("colour=red".into());
    }
    if rng.unit() < 0.05 && !parts.is_empty() {
        let again = parts[0].clone();
        parts.push(again);
    }
    if parts.is_empty() {
        kind.to_string()
    } else {
        format!("{kind}:{}", parts.join(","))
    }
}

#[test]
fn hostile_terrains_and_paths_never_panic_and_solved_positions_are_physical() {
    let cases: usize = std::env::var("TERRAIN_CAMPAIGN_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(CASES);
    let rovers = [common::load("three_wheels"), common::load("rocker_bogie")];
    let mut rng = Rng::mixed(SEED);
    let mut traversed = 0;
    let mut failures = Vec::new();
    for case in 0..cases {
        let arg = shorthand(&mut rng);
        let p = &rovers[case % rovers.len()];
        let from = rng.uniform(-0.6, 1.4);
        let step = [0.05, 0.1, 0.25][rng.index(3)];
        let to = from + step * rng.index(4) as f64;
        let outcome = catch_unwind(AssertUnwindSafe(|| -> Result<Vec<String>, String> {
            let terrain =
                Terrain::parse_arg(&arg, std::path::Path::new(".")).map_err(|e| e.to_string())?;
            let path = Path::new(from, to, step).map_err(|e| e.to_string())?;
            let report = p
                .traverse(&terrain, &path, &[NamedChain::exact()], &Default::default())
                .map_err(|e| e.to_string())?;
            let mut defects = Vec::new();
            for q in &report.positions {
                defects.extend(
                    position_defects(p, &terrain, q)
                        .into_iter()
                        .map(|d| format!("s = {}: {d}", q.s)),
                );
            }
            Ok(defects)
        }));
        let what = format!(
            "{} on `{arg}` from {from} to {to} every {step}",
            p.model().name()
        );
        match outcome {
            Err(_) => failures.push(format!("{what}: panicked")),
            Ok(Err(message)) => {
                if message.trim().is_empty() || message.len() > MAX_MESSAGE {
                    failures.push(format!("{what}: error of {} bytes", message.len()));
                }
            }
            Ok(Ok(defects)) => {
                traversed += 1;
                failures.extend(defects.into_iter().map(|d| format!("{what}: {d}")));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} defects:\n{}",
        failures.len(),
        failures.join("\n")
    );
    // The campaign must exercise the traversal, not only the parser's refusals.
    assert!(
        traversed >= cases / 3,
        "only {traversed} of {cases} cases traversed"
    );
}
