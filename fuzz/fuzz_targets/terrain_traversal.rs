//! Fuzzes the upper surfaces with terrain text: the input bytes, as UTF-8, are parsed as a
//! terrain shorthand, a terrain file's RON text or (first line) the shorthand and (the rest)
//! a path `from to step`; when they parse, ThreeWheels and the rocker-bogie traverse the
//! terrain with the exact chain. Nothing may panic, and every traversed position is re-checked
//! (`tests/common/mod.rs`, `position_defects`): a placed wheel never under the terrain, and a
//! solved result within the motor limits with `N_i >= n_min`.
//!
//! `tests/terrain_campaign.rs` is the bounded, deterministic version that CI runs.
#![no_main]

use libfuzzer_sys::fuzz_target;
use quasistatic::{NamedChain, Path, Pipeline, Terrain};
use std::sync::OnceLock;

// The re-checks of a traversed position, shared with the integration tests.
#[path = "../../tests/common/mod.rs"]
mod common;

/// The most stations a fuzzed path may have (a traversal costs milliseconds a station).
const MAX_FUZZ_STATIONS: f64 = 40.0;

fn rovers() -> &'static [Pipeline; 2] {
    static ROVERS: OnceLock<[Pipeline; 2]> = OnceLock::new();
    ROVERS.get_or_init(|| [common::load("three_wheels"), common::load("rocker_bogie")])
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (first, rest) = text.split_once('\n').unwrap_or((text, ""));
    let terrain = Terrain::parse_arg(first.trim(), std::path::Path::new("."))
        .or_else(|_| Terrain::load_str(text, "fuzz.ron", std::path::Path::new(".")));
    let Ok(terrain) = terrain else {
        return;
    };
    let numbers: Vec<f64> = rest
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    let (from, to, step) = match numbers.as_slice() {
        [a, b, c, ..] => (*a, *b, *c),
        _ => (0.0, 1.0, 0.1),
    };
    let Ok(path) = Path::new(from, to, step) else {
        return;
    };
    if path.stations().len() as f64 > MAX_FUZZ_STATIONS {
        return;
    }
    for p in rovers() {
        let Ok(report) = p.traverse(&terrain, &path, &[NamedChain::exact()], &Default::default())
        else {
            continue;
        };
        for q in &report.positions {
            let defects = common::position_defects(p, &terrain, q);
            assert!(defects.is_empty(), "s = {}: {defects:#?}", q.s);
        }
    }
});
