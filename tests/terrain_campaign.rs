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

/// Fails with every defect listed.
fn assert_no_defects(failures: &[String]) {
    assert!(
        failures.is_empty(),
        "{} defects:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn hostile_terrains_and_paths_never_panic_and_solved_positions_are_physical() {
    let cases = count("TERRAIN_CAMPAIGN_CASES", CASES);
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
    assert_no_defects(&failures);
    // The campaign must exercise the traversal, not only the parser's refusals.
    assert!(
        traversed >= cases / 3,
        "only {traversed} of {cases} cases traversed"
    );
}

// ---------------------------------------------------------------------------------------------
// Terrain files and model mutants through the traversal.

/// The mutation operators of the model mutation test, applied to terrain and model texts.
#[path = "mutation/edits.rs"]
mod edits;
/// Levels of the edits' deep nesting (the edits read these from their parent module).
const DEEP: usize = 500;
/// Levels of the edits' nested parentheses.
const PAREN_DEPTH: usize = 500;

/// Mutants of the shipped terrain files, of their RON texts and of their CSV tables
/// (`TERRAIN_FILE_MUTANTS` overrides it).
const TERRAIN_FILE_MUTANTS: usize = 160;

/// Model mutants traversed over a step (`TRAVERSED_MODEL_MUTANTS` overrides it).
const MODEL_MUTANTS: usize = 60;

/// `default`, or the environment variable `name` where it is set to a count.
fn count(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The outcome of one traversal of a campaign: the defects of its positions, or the error.
fn traverse_checked(
    p: &quasistatic::Pipeline,
    terrain: &Terrain,
    from: f64,
    to: f64,
) -> Result<Vec<String>, String> {
    let path = Path::new(from, to, 0.1).map_err(|e| e.to_string())?;
    let report = p
        .traverse(terrain, &path, &[NamedChain::exact()], &Default::default())
        .map_err(|e| e.to_string())?;
    Ok(report
        .positions
        .iter()
        .flat_map(|q| {
            position_defects(p, terrain, q)
                .into_iter()
                .map(move |d| format!("s = {}: {d}", q.s))
        })
        .collect())
}

/// Mutants of every shipped terrain file (`models/terrain/`): the RON text, or the CSV table
/// it reads, edited. Each is refused with an error that names the file it is about, in a
/// bounded message, or traversed by the rocker-bogie with every position physical.
#[test]
fn mutated_terrain_files_are_refused_with_the_file_named_or_traversed_physically() {
    let shipped = format!("{}/models/terrain", env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<std::path::PathBuf> = std::fs::read_dir(&shipped)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    let scratch = std::env::temp_dir().join(format!("qs-terrain-campaign-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    let rover = common::load("rocker_bogie");
    let mut rng = Rng::mixed(SEED ^ 0xf11e);
    let (mut traversed, mut failures) = (0, Vec::new());
    let mutants = count("TERRAIN_FILE_MUTANTS", TERRAIN_FILE_MUTANTS);
    for case in 0..mutants {
        // Every file of the directory beside the mutant, so that a RON file finds its table.
        for f in &files {
            std::fs::copy(f, scratch.join(f.file_name().unwrap())).unwrap();
        }
        let rons: Vec<_> = files
            .iter()
            .filter(|f| f.extension().is_some_and(|e| e == "ron"))
            .collect();
        let ron = rons[case % rons.len()];
        let text = std::fs::read_to_string(ron).unwrap();
        // One case in three edits the table the file reads, where it reads one.
        let table = text
            .split('"')
            .find(|s| s.ends_with(".csv"))
            .map(|csv| scratch.join(csv));
        let (target, edits) = match table {
            Some(csv) if case % 3 == 0 => {
                let (mutant, edits) =
                    edits::mutant(&std::fs::read_to_string(&csv).unwrap(), &mut rng);
                std::fs::write(&csv, mutant).unwrap();
                (csv, edits)
            }
            _ => {
                let path = scratch.join(ron.file_name().unwrap());
                let (mutant, edits) = edits::mutant(&text, &mut rng);
                std::fs::write(&path, mutant).unwrap();
                (path, edits)
            }
        };
        let ron_path = scratch.join(ron.file_name().unwrap());
        let what = format!(
            "{} with {} edited by {edits:?}",
            ron.display(),
            target.display()
        );
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            let terrain = Terrain::load_file(&ron_path).map_err(|e| format!("{e}"))?;
            let b = terrain.bounds();
            let from = if b.x[0].is_finite() {
                b.x[0] + 0.5
            } else {
                0.0
            };
            traverse_checked(&rover, &terrain, from, from + 0.3)
        }));
        let name = target.file_name().unwrap().to_string_lossy().into_owned();
        match outcome {
            Err(_) => failures.push(format!("{what}: panicked")),
            Ok(Err(message)) => {
                let named = message.contains(&name)
                    || message.contains(&*ron_path.file_name().unwrap().to_string_lossy());
                // A traversal's own refusal (a path off the terrain's extent, a station
                // without a placement) is not about the file's text and need not name it.
                let about_file = !message.contains("station")
                    && !message.contains("terrain's extent")
                    && !message.contains("off the terrain");
                if message.trim().is_empty()
                    || message.len() > MAX_MESSAGE
                    || (about_file && !named)
                {
                    failures.push(format!(
                        "{what}: error `{}`",
                        &message[..message.len().min(300)]
                    ));
                }
            }
            Ok(Ok(defects)) => {
                traversed += 1;
                failures.extend(defects.into_iter().map(|d| format!("{what}: {d}")));
            }
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
    assert_no_defects(&failures);
    assert!(
        traversed >= mutants / 10,
        "only {traversed} of {mutants} mutants traversed"
    );
}

/// Mutants of the rovers' model files that still load are driven over a step: nothing panics
/// and every solved position is physical (the model mutation test stops at one state; here
/// the mutant goes through placement, lift-off and the exact chain at every station).
#[test]
fn mutated_models_that_load_traverse_a_step_physically() {
    let step = Terrain::step(0.3, 0.08).unwrap();
    let mut rng = Rng::mixed(SEED ^ 0x0de1);
    let (mut loaded, mut failures) = (0, Vec::new());
    let mut tries = 0;
    let mutants = count("TRAVERSED_MODEL_MUTANTS", MODEL_MUTANTS);
    while loaded < mutants && tries < 40 * mutants {
        tries += 1;
        let name = ["three_wheels", "rocker_bogie"][tries % 2];
        let path = format!("{}/models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
        let (mutant, edits) = edits::mutant(&std::fs::read_to_string(&path).unwrap(), &mut rng);
        let Ok(Ok(p)) = catch_unwind(|| quasistatic::Pipeline::from_str(&mutant, &path)) else {
            continue;
        };
        loaded += 1;
        let what = format!("{name} edited by {edits:?}");
        match catch_unwind(AssertUnwindSafe(|| traverse_checked(&p, &step, -0.2, 0.4))) {
            Err(_) => failures.push(format!("{what}: panicked")),
            Ok(Err(message)) if message.trim().is_empty() || message.len() > MAX_MESSAGE => {
                failures.push(format!("{what}: error of {} bytes", message.len()))
            }
            Ok(Err(_)) => {}
            Ok(Ok(defects)) => failures.extend(defects.into_iter().map(|d| format!("{what}: {d}"))),
        }
    }
    assert_no_defects(&failures);
    assert_eq!(
        loaded, mutants,
        "only {loaded} mutants loaded in {tries} tries"
    );
}
