//! A bounded, deterministic mutation test of the whole pipeline: a few thousand mutants of the
//! shipped model files (byte- and token-level edits from a seeded generator) are loaded and, when
//! they load, run through the mobility analysis, the reduction at every named state and the
//! paper's chain at one state. No stage may panic or hang, and every `solved` result is
//! re-checked (finite numbers, motor limits, `N_i >= n_min`, the full per-part equilibrium).
//!
//! The edits: delete, duplicate or swap lines; replace a number (0, -1, 1e308, 1e-300, 1e400,
//! inf, NaN, `0/0` in a quoted expression, a huge integer) or scale it; change a `Revolute(..)`
//! into another degree-of-freedom shorthand; rename an identifier or a quoted name; delete a
//! bracket; nest a quoted expression deeply; append garbage; insert a byte-order mark; truncate;
//! insert or delete a byte. One to three edits a mutant.
//!
//! One file on purpose (about 900 lines): the edit generator, the runner and the re-checks
//! serve this one test and its parentheses companion, and read best side by side.
//!
//! CI runs this bounded version of the fuzz target `fuzz/fuzz_targets/model_pipeline.rs`; see
//! `fuzz/README.md` for open-ended fuzzing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic::Pipeline;
use quasistatic::model::load_str;
use quasistatic::optimize::{Chain, ChainStatus};
use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, mpsc};
use std::time::{Duration, Instant};

mod common;
use common::{XorShift, solved_defects};

/// The shipped models that are mutated.
const MODELS: [&str; 4] = ["three_wheels", "shrimp", "shrimp_rigid", "rocker_bogie"];
/// Mutants of each model (`MUTATION_PER_MODEL` overrides it, for a longer local run).
const MUTANTS_PER_MODEL: usize = 750;
/// Seed of the generator (`MUTATION_SEED` overrides it; `MUTATION_DUMP=DIR` writes the texts
/// of the failing mutants to DIR).
const SEED: u64 = 0x5EED_F022;
/// Longest a single mutant may take, loading and every stage included.
const MAX_SECONDS_PER_MUTANT: u64 = 10;
/// Models with more parts than this skip the (dense) mobility analysis.
const MOBILITY_MAX_PARTS: usize = 40;
/// Levels of the deep-nesting edits (`- - - -`, `^1^1^1`).
const DEEP: usize = 5_000;
/// Levels of the nested-parentheses edits. It would be `DEEP` like the others, but the
/// expression parser recurses once per parenthesis and 5,000 levels overflow a 2 MiB stack (an
/// abort that no `catch_unwind` survives): see the ignored test
/// `five_thousand_nested_parentheses_are_an_error_not_a_stack_overflow`, which keeps that
/// depth. Raise this to `DEEP` when it passes.
const PAREN_DEPTH: usize = 5_000;
/// Stack of the thread that runs the mutants: the 2 MiB of a test thread, as a library user's
/// worker thread would have.
const STACK_BYTES: usize = 2 << 20;

/// Replacements of a number.
const NUMBERS: [&str; 12] = [
    "0",
    "-1",
    "1",
    "1e308",
    "-1e308",
    "1e-300",
    "1e400",
    "123456789012345678901234567890",
    "-0.0",
    "inf",
    "NaN",
    "NAN_IN_QUOTES",
];

/// Factors of the number-scaling edit.
const SCALES: [f64; 8] = [-1.0, 0.5, 2.0, 10.0, 1e3, 1e6, 1e-3, 1e-6];

/// Replacements of a degree-of-freedom shorthand.
const DOFS: [&str; 14] = [
    "Revolute(X)",
    "Revolute(Y)",
    "Revolute(Z)",
    "Prismatic(X)",
    "Prismatic(Z)",
    "Cylindrical(Y)",
    "Universal(Y, X)",
    "Universal(Y, Y)",
    "Spherical",
    "SphericalSlider(Z)",
    "Fixed",
    "Dofs([Tx, Ry])",
    "Dofs([])",
    "Dofs([Ry, Ry, Rx, Tx, Ty, Tz, Rz])",
];

/// Strings appended as garbage.
const GARBAGE: [&str; 8] = [
    ")",
    "]])}",
    "Model()",
    "// trailing comment",
    "\u{0}\u{1}\u{7f}",
    "ü€𝄞",
    "(((((((((((",
    ",,,,",
];

/// The byte spans `[i, i + len)` where `is_start(text, i)` gives `Some(len)`, left to right and
/// not overlapping.
fn spans(text: &str, is_start: impl Fn(&str, usize) -> Option<usize>) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < text.len() {
        if let Some(len) = is_start(text, i) {
            out.push((i, i + len));
            i += len.max(1);
        } else {
            i += text[i..].chars().next().map_or(1, char::len_utf8);
        }
    }
    out
}

/// Numbers (`12`, `-0.5`, `7.0e10`) not part of a name.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    spans(text, |_, i| {
        let prev_ok = i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if !prev_ok || !b[i].is_ascii_digit() {
            return None;
        }
        let mut j = i;
        while j < b.len() && (b[j].is_ascii_digit() || b[j] == b'.') {
            j += 1;
        }
        if j < b.len() && (b[j] == b'e' || b[j] == b'E') {
            let mut k = j + 1;
            if k < b.len() && (b[k] == b'+' || b[k] == b'-') {
                k += 1;
            }
            if k < b.len() && b[k].is_ascii_digit() {
                while k < b.len() && b[k].is_ascii_digit() {
                    k += 1;
                }
                j = k;
            }
        }
        Some(j - i)
    })
}

/// Quoted strings, quotes excluded (`"max_trq"` gives the span of `max_trq`).
fn quoted_spans(text: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut open = None;
    for (i, c) in text.char_indices() {
        match (c, open) {
            ('"', None) => open = Some(i + 1),
            ('"', Some(s)) => {
                out.push((s, i));
                open = None;
            }
            ('\n', Some(_)) => open = None,
            _ => {}
        }
    }
    out
}

/// Identifiers (`body`, `Revolute`, `mass`).
fn identifier_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    spans(text, |_, i| {
        let prev_ok = i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if !prev_ok || !(b[i].is_ascii_alphabetic() || b[i] == b'_') {
            return None;
        }
        let mut j = i;
        while j < b.len() && (b[j].is_ascii_alphanumeric() || b[j] == b'_') {
            j += 1;
        }
        Some(j - i)
    })
}

/// True when byte `i` of `text` lies inside a quoted string on its line.
fn in_quotes(text: &str, i: usize) -> bool {
    let line_start = text[..i].rfind('\n').map_or(0, |k| k + 1);
    text[line_start..i].matches('"').count() % 2 == 1
}

/// A char boundary at or below `i`.
fn boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn pick<'a, T>(rng: &mut XorShift, v: &'a [T]) -> Option<&'a T> {
    (!v.is_empty()).then(|| &v[rng.below(v.len())])
}

fn replace(text: &str, (a, b): (usize, usize), with: &str) -> String {
    format!("{}{with}{}", &text[..a], &text[b..])
}

/// An edit's new text and what was done, or why there was nothing to edit.
type Edit = Result<(String, String), &'static str>;

/// One edit of `text`; returns the new text and what was done.
/// `deep` allows the deep-nesting edit (one per mutant, so that two do not add up).
fn mutate_once(text: &str, rng: &mut XorShift, deep: bool) -> (String, String, bool) {
    let op = match rng.below(18) {
        10 if !deep => 15,
        op => op,
    };
    let edit = match op {
        0..=2 => edit_lines(text, rng, op),
        3..=5 | 16..=17 => edit_number(text, rng, op),
        6 => edit_dofs(text, rng),
        7..=8 | 14 => edit_name(text, rng, op),
        10 => edit_deep(text, rng),
        _ => edit_bytes(text, rng, op),
    };
    match edit {
        Ok((text, what)) => (text, what, op == 10),
        Err(nothing) => (text.to_string(), nothing.to_string(), false),
    }
}

/// Delete, duplicate or swap lines.
fn edit_lines(text: &str, rng: &mut XorShift, op: usize) -> Edit {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let n = lines.len().max(1);
    let join = |v: &[&str]| v.concat();
    Ok({
        match op {
            0 => {
                let k = rng.below(n);
                let mut v = lines.clone();
                if k < v.len() {
                    v.remove(k);
                }
                (join(&v), format!("delete line {}", k + 1))
            }
            1 => {
                let k = rng.below(n);
                let mut v = lines.clone();
                if k < v.len() {
                    v.insert(k, lines[k]);
                }
                (join(&v), format!("duplicate line {}", k + 1))
            }
            _ => {
                let (a, b) = (rng.below(n), rng.below(n));
                let mut v = lines.clone();
                if a < v.len() && b < v.len() {
                    v.swap(a, b);
                }
                (join(&v), format!("swap lines {} and {}", a + 1, b + 1))
            }
        }
    })
}

/// Replace a number by an extreme one, or scale it.
fn edit_number(text: &str, rng: &mut XorShift, op: usize) -> Edit {
    Ok({
        match op {
            3..=5 => {
                let spans = number_spans(text);
                let Some(&span) = pick(rng, &spans) else {
                    return Err("no number");
                };
                let with = *pick(rng, &NUMBERS).unwrap();
                let quoted = in_quotes(text, span.0);
                let with = match (with, quoted) {
                    ("NAN_IN_QUOTES", true) => "0/0".to_string(),
                    ("NAN_IN_QUOTES", false) => "\"0/0\"".to_string(),
                    (w, _) => w.to_string(),
                };
                (
                    replace(text, span, &with),
                    format!("number `{}` -> `{with}`", &text[span.0..span.1]),
                )
            }
            _ => {
                // Scale a number: the model stays valid more often, in another numerical regime.
                let spans = number_spans(text);
                let Some(&span) = pick(rng, &spans) else {
                    return Err("no number");
                };
                let old = &text[span.0..span.1];
                let factor = *pick(rng, &SCALES).unwrap();
                let with = match old.parse::<f64>() {
                    Ok(v) => format!("{:e}", v * factor),
                    Err(_) => old.to_string(),
                };
                (
                    replace(text, span, &with),
                    format!("number `{old}` -> `{with}` (x {factor:e})"),
                )
            }
        }
    })
}

/// Change a `Revolute(..)` into another degree-of-freedom shorthand.
fn edit_dofs(text: &str, rng: &mut XorShift) -> Edit {
    Ok({
        let starts: Vec<(usize, usize)> = text
            .match_indices("Revolute(")
            .filter_map(|(i, _)| text[i..].find(')').map(|k| (i, i + k + 1)))
            .collect();
        let Some(&span) = pick(rng, &starts) else {
            return Err("no revolute");
        };
        let with = *pick(rng, &DOFS).unwrap();
        (
            replace(text, span, with),
            format!("`{}` -> `{with}`", &text[span.0..span.1]),
        )
    })
}

/// Rename an identifier or a quoted name, or put another quoted expression in its place.
fn edit_name(text: &str, rng: &mut XorShift, op: usize) -> Edit {
    Ok({
        match op {
            7..=8 => {
                // Rename an identifier or a quoted name: a typo, another name of the file, empty.
                let ids = if rng.next() < 0.5 {
                    quoted_spans(text)
                } else {
                    identifier_spans(text)
                };
                let Some(&span) = pick(rng, &ids) else {
                    return Err("no identifier");
                };
                let old = &text[span.0..span.1];
                let with = match rng.below(4) {
                    0 => format!("{old}x"),
                    1 => String::new(),
                    2 => old.chars().rev().collect(),
                    _ => {
                        let &(a, b) = pick(rng, &ids).unwrap();
                        text[a..b].to_string()
                    }
                };
                (
                    replace(text, span, &with),
                    format!("rename `{old}` -> `{with}`"),
                )
            }
            _ => {
                // Replace a quoted expression by another of the file (a part name by a state
                // variable, an angle by a parameter...).
                let q = quoted_spans(text);
                let (Some(&a), Some(&b)) = (pick(rng, &q), pick(rng, &q)) else {
                    return Err("no quoted string");
                };
                let with = text[b.0..b.1].to_string();
                (
                    replace(text, a, &with),
                    format!("`{}` -> `{with}`", &text[a.0..a.1]),
                )
            }
        }
    })
}

/// Deep nesting inside a quoted expression.
fn edit_deep(text: &str, rng: &mut XorShift) -> Edit {
    Ok({
        // Deep nesting inside a quoted expression.
        let q = quoted_spans(text);
        let Some(&span) = pick(rng, &q) else {
            return Err("no quoted string");
        };
        let old = &text[span.0..span.1];
        let (with, what) = match rng.below(4) {
            0 => (
                format!(
                    "{}{old}{}",
                    "(".repeat(PAREN_DEPTH),
                    ")".repeat(PAREN_DEPTH)
                ),
                "parentheses",
            ),
            1 => (format!("{}{old}", "- ".repeat(DEEP)), "minus signs"),
            2 => (
                format!("{}{old}", "(".repeat(PAREN_DEPTH)),
                "open parentheses",
            ),
            _ => (
                format!("{old}{}", "^1".repeat(DEEP)),
                "powers (right-associative)",
            ),
        };
        (
            replace(text, span, &with),
            format!("deep {what} around `{old}`"),
        )
    })
}

/// Delete a bracket, append garbage, insert a byte-order mark, truncate, or edit a byte.
fn edit_bytes(text: &str, rng: &mut XorShift, op: usize) -> Edit {
    Ok({
        match op {
            9 => {
                let brackets: Vec<(usize, usize)> = text
                    .char_indices()
                    .filter(|(_, c)| "()[]{}".contains(*c))
                    .map(|(i, _)| (i, i + 1))
                    .collect();
                let Some(&span) = pick(rng, &brackets) else {
                    return Err("no bracket");
                };
                (
                    replace(text, span, ""),
                    format!("delete `{}` at byte {}", &text[span.0..span.1], span.0),
                )
            }
            11 => {
                let g = *pick(rng, &GARBAGE).unwrap();
                (format!("{text}{g}"), format!("append {g:?}"))
            }
            12 => {
                let at = if rng.next() < 0.5 {
                    0
                } else {
                    boundary(text, rng.below(text.len() + 1))
                };
                (
                    format!("{}\u{FEFF}{}", &text[..at], &text[at..]),
                    format!("BOM at byte {at}"),
                )
            }
            13 => {
                let at = boundary(text, rng.below(text.len() + 1));
                (text[..at].to_string(), format!("truncate at byte {at}"))
            }
            _ => {
                // A random byte-level edit: delete, or insert one ASCII character.
                let at = boundary(text, rng.below(text.len() + 1));
                if rng.next() < 0.5 && at < text.len() {
                    let end = at + text[at..].chars().next().map_or(1, char::len_utf8);
                    (
                        replace(text, (at, end), ""),
                        format!("delete byte {at} `{}`", &text[at..end]),
                    )
                } else {
                    let c = (b' ' + rng.below(95) as u8) as char;
                    (
                        format!("{}{c}{}", &text[..at], &text[at..]),
                        format!("insert `{c}` at byte {at}"),
                    )
                }
            }
        }
    })
}

/// A mutant: one to three edits.
fn mutant(text: &str, rng: &mut XorShift) -> (String, Vec<String>) {
    let edits = match rng.below(20) {
        0..=11 => 1,
        12..=16 => 2,
        _ => 3,
    };
    let mut text = text.to_string();
    let mut what = Vec::new();
    let mut deep = true;
    for _ in 0..edits {
        let (t, w, was_deep) = mutate_once(&text, rng, deep);
        deep &= !was_deep;
        text = t;
        what.push(w);
    }
    (text, what)
}

/// What happened to one mutant.
#[derive(Debug, Default)]
struct Outcome {
    loaded: bool,
    /// States whose reduction succeeded.
    reduced: usize,
    /// Mobility analyses that succeeded.
    mobility: usize,
    status: Option<ChainStatus>,
    /// Errors of load, mobility, reduce or optimize.
    errors: usize,
    /// Panics (stage and message) and defects of solved results.
    failures: Vec<String>,
    /// An infeasible result that does not say why (no least violation).
    unexplained_infeasible: Option<String>,
}

/// True when an infeasible result without a positive least violation fails the test. It is a
/// known library bug (the least-violation program gives no point for extreme numbers, such
/// as a torque limit of 1e-12 N m or a spring preload of 1e29 N m; see the ignored test
/// `an_infeasible_report_says_why_even_under_tiny_limits` in `tests/trust_properties.rs`), so
/// such mutants are counted in the summary instead; set this to true once it is fixed.
const INFEASIBLE_MUST_SAY_WHY: bool = true;

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a non-string panic".into())
}

/// Runs `f`, recording a panic as a failure of `stage`.
fn guarded<T>(outcome: &mut Outcome, stage: &str, f: impl FnOnce() -> T) -> Option<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(v) => Some(v),
        Err(p) => {
            outcome
                .failures
                .push(format!("{stage} panicked: {}", panic_message(&*p)));
            None
        }
    }
}

/// Loads the mutant and runs every stage; `pick` chooses the state the optimiser runs at.
fn exercise(text: &str, pick: f64) -> Outcome {
    let mut out = Outcome::default();
    let Some(loaded) = guarded(&mut out, "load_str", || load_str(text, "mutant.ron")) else {
        return out;
    };
    let model = match loaded {
        Ok(m) => m,
        Err(_) => {
            out.errors += 1;
            return out;
        }
    };
    out.loaded = true;
    let Some(p) = guarded(&mut out, "Pipeline::new", || Pipeline::new(model)) else {
        return out;
    };
    let names: Vec<Option<String>> = std::iter::once(None)
        .chain(p.model().scenarios().iter().map(|s| Some(s.name.clone())))
        .collect();
    let mut usable = Vec::new();
    for name in &names {
        let label = name.as_deref().unwrap_or("default");
        let Some(state) = guarded(&mut out, &format!("state {label}"), || {
            p.state(name.as_deref(), &[])
        }) else {
            continue;
        };
        let state = match state {
            Ok(s) => s,
            Err(_) => {
                out.errors += 1;
                continue;
            }
        };
        if p.model().parts().len() <= MOBILITY_MAX_PARTS {
            match guarded(&mut out, &format!("mobility at {label}"), || {
                p.mobility(&state)
            }) {
                Some(Ok(_)) => out.mobility += 1,
                Some(Err(_)) => out.errors += 1,
                None => {}
            }
        }
        match guarded(&mut out, &format!("reduce at {label}"), || p.reduce(&state)) {
            Some(Ok(_)) => {
                out.reduced += 1;
                usable.push((label.to_string(), state));
            }
            Some(Err(_)) => out.errors += 1,
            None => {}
        }
    }
    let Some((label, state)) = (if usable.is_empty() {
        None
    } else {
        usable.get(((pick * usable.len() as f64) as usize).min(usable.len() - 1))
    }) else {
        return out;
    };
    let chain = Chain::paper();
    let report = match guarded(&mut out, &format!("optimize at {label}"), || {
        p.optimize(state, &chain)
    }) {
        Some(Ok(r)) => r,
        Some(Err(_)) => {
            out.errors += 1;
            return out;
        }
        None => return out,
    };
    out.status = Some(report.status);
    if report.status == ChainStatus::Infeasible
        && !report
            .infeasibility
            .as_ref()
            .is_some_and(|i| i.least_violation > 0.0)
    {
        let what = format!(
            "infeasible at {label} without a positive least violation: {:?}",
            report.infeasibility
        );
        if INFEASIBLE_MUST_SAY_WHY {
            out.failures.push(what);
        } else {
            out.unexplained_infeasible = Some(what);
        }
    }
    if report.status == ChainStatus::Solved {
        let limits = p.plan().motor_limits().to_vec();
        if let Some(defects) = guarded(&mut out, &format!("re-check at {label}"), || {
            solved_defects(&p, state, &report, &limits, chain.settings.n_min)
        }) {
            out.failures.extend(
                defects
                    .into_iter()
                    .map(|d| format!("solved at {label}, but: {d}")),
            );
        }
    }
    out
}

/// Every mutant, in order: model, edits and text.
/// A mutant: its model's name, the edits made, the mutated text and the pick of its state.
type Mutant = (String, Vec<String>, String, f64);

fn mutants() -> Vec<Mutant> {
    let env = |name: &str, default: u64| {
        std::env::var(name)
            .ok()
            .map(|v| v.parse::<u64>().expect("a number"))
            .unwrap_or(default)
    };
    let mut rng = XorShift::new(env("MUTATION_SEED", SEED));
    let per_model = env("MUTATION_PER_MODEL", MUTANTS_PER_MODEL as u64);
    let mut out = Vec::new();
    for name in MODELS {
        let path = format!("{}/models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap();
        for _ in 0..per_model {
            let (m, edits) = mutant(&text, &mut rng);
            out.push((name.to_string(), edits, m, rng.next()));
        }
    }
    out
}

/// What a worker reports: a mutant starts, or a mutant is done.
enum Message {
    Start(usize, Instant),
    Done(usize, Duration, Outcome),
}

/// A panic hook, as `std::panic::take_hook` returns it.
type PanicHook = Box<dyn Fn(&std::panic::PanicHookInfo<'_>) + Sync + Send>;

/// Restores the previous panic hook when dropped.
struct QuietPanics(Option<PanicHook>);

impl QuietPanics {
    fn new() -> Self {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        QuietPanics(Some(previous))
    }
}

impl Drop for QuietPanics {
    fn drop(&mut self) {
        if let Some(h) = self.0.take() {
            std::panic::set_hook(h);
        }
    }
}

#[test]
fn mutated_models_never_panic_hang_or_solve_wrongly() {
    let started = Instant::now();
    let all = Arc::new(mutants());
    let describe = |k: usize| {
        let (model, edits, _, _) = &all[k];
        format!("mutant #{k} of {model} ({})", edits.join("; "))
    };
    let (tx, rx) = mpsc::channel();
    let next = Arc::new(AtomicUsize::new(0));
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get().min(4));
    let quiet = QuietPanics::new();
    // The mutants run on worker threads, so that a hang is reported rather than waited for.
    let handles = spawn_workers(&all, &tx, &next, workers);
    drop(tx);
    let limit = Duration::from_secs(MAX_SECONDS_PER_MUTANT);
    let mut running: HashMap<usize, Instant> = HashMap::new();
    let mut outcomes: Vec<Option<Outcome>> = (0..all.len()).map(|_| None).collect();
    let mut slow = Vec::new();
    let mut slowest = (Duration::ZERO, 0);
    loop {
        match rx.recv_timeout(Duration::from_millis(200)) {
            Ok(Message::Start(k, t)) => {
                running.insert(k, t);
            }
            Ok(Message::Done(k, elapsed, outcome)) => {
                running.remove(&k);
                slowest = slowest.max((elapsed, k));
                if std::env::var_os("MUTATION_TIMES").is_some() {
                    eprintln!("{elapsed:?} {}", describe(k));
                }
                if elapsed > limit {
                    slow.push(format!("{} took {elapsed:?}", describe(k)));
                }
                outcomes[k] = Some(outcome);
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
            Err(mpsc::RecvTimeoutError::Timeout) => {}
        }
        if let Some((&k, _)) = running.iter().find(|(_, t)| t.elapsed() > limit) {
            drop(quiet);
            let text = &all[k].2;
            panic!(
                "{} has run for more than {MAX_SECONDS_PER_MUTANT} s (a hang); its text ({} bytes):\n{}",
                describe(k),
                text.len(),
                excerpt(text)
            );
        }
    }
    let joined: Vec<_> = handles.into_iter().map(|h| h.join()).collect();
    drop(quiet);
    for j in joined {
        if let Err(p) = j {
            panic!(
                "a mutant worker panicked outside every guard: {}",
                panic_message(&*p)
            );
        }
    }
    let outcomes: Vec<(usize, Outcome)> = outcomes
        .into_iter()
        .enumerate()
        .filter_map(|(k, o)| o.map(|o| (k, o)))
        .collect();
    let count = |f: &dyn Fn(&Outcome) -> bool| outcomes.iter().filter(|(_, o)| f(o)).count();
    let loaded = count(&|o| o.loaded);
    let reduced = count(&|o| o.reduced > 0);
    let solved = count(&|o| o.status == Some(ChainStatus::Solved));
    let infeasible = count(&|o| o.status == Some(ChainStatus::Infeasible));
    let other = count(&|o| {
        matches!(
            o.status,
            Some(ChainStatus::Failed | ChainStatus::NotConverged)
        )
    });
    let errors: usize = outcomes.iter().map(|(_, o)| o.errors).sum();
    let unexplained = count(&|o| o.unexplained_infeasible.is_some());
    let failing: Vec<&(usize, Outcome)> = outcomes
        .iter()
        .filter(|(_, o)| !o.failures.is_empty())
        .collect();
    eprintln!(
        "mutation: {} mutants in {:.1} s on {workers} threads: {loaded} loaded, {reduced} reduced at some state, {solved} solved, {infeasible} infeasible ({unexplained} of them without a least violation, a known bug), {other} failed or not converged, {errors} errors (load, state, mobility, reduce, optimize), {} failing; slowest #{} in {:.3} s",
        outcomes.len(),
        started.elapsed().as_secs_f64(),
        failing.len(),
        slowest.1,
        slowest.0.as_secs_f64()
    );
    // `MUTATION_DUMP=DIR` writes the failing mutants' texts there, to reproduce them.
    if let Some(dir) = std::env::var_os("MUTATION_DUMP") {
        std::fs::create_dir_all(&dir).unwrap();
        for (k, _) in &failing {
            let path = std::path::Path::new(&dir).join(format!("mutant_{k}.ron"));
            std::fs::write(path, &all[*k].2).unwrap();
        }
    }
    assert_eq!(outcomes.len(), all.len(), "every mutant ran");
    assert!(slow.is_empty(), "slow mutants:\n{}", slow.join("\n"));
    assert!(
        failing.is_empty(),
        "{} mutants panicked or were solved wrongly:\n{}\nthe first:\n{}",
        failing.len(),
        failing
            .iter()
            .take(20)
            .map(|(k, o)| format!("  {}: {}", describe(*k), o.failures.join("; ")))
            .collect::<Vec<_>>()
            .join("\n"),
        failing
            .iter()
            .take(3)
            .map(|(k, o)| format!(
                "{}:\n  {}\n--- text ---\n{}\n------------",
                describe(*k),
                o.failures.join("\n  "),
                excerpt(&all[*k].2)
            ))
            .collect::<Vec<_>>()
            .join("\n")
    );
    // The mutants exercise the later stages too, not only the parser's errors.
    assert!(
        loaded * 5 >= all.len() && solved * 10 >= all.len(),
        "too few mutants reach the later stages: {loaded} loaded, {solved} solved of {}",
        all.len()
    );
}

/// Starts `workers` threads that take the next mutant of `all` until none is left, reporting
/// each one's start and outcome on `tx` (so that the caller sees a hang as it happens).
fn spawn_workers(
    all: &Arc<Vec<Mutant>>,
    tx: &mpsc::Sender<Message>,
    next: &Arc<AtomicUsize>,
    workers: usize,
) -> Vec<std::thread::JoinHandle<()>> {
    (0..workers)
        .map(|w| {
            let (tx, next, all) = (tx.clone(), Arc::clone(next), Arc::clone(all));
            std::thread::Builder::new()
                .name(format!("mutants-{w}"))
                .stack_size(STACK_BYTES)
                .spawn(move || {
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        let Some((_, _, text, pick)) = all.get(k) else {
                            return;
                        };
                        let t = Instant::now();
                        if tx.send(Message::Start(k, t)).is_err() {
                            return;
                        }
                        let outcome = exercise(text, *pick);
                        if tx.send(Message::Done(k, t.elapsed(), outcome)).is_err() {
                            return;
                        }
                    }
                })
                .unwrap()
        })
        .collect()
}

/// The text, with very long lines shortened (deep nesting) so that a message stays readable.
fn excerpt(text: &str) -> String {
    text.lines()
        .map(|l| {
            if l.len() > 300 {
                let a = boundary(l, 120);
                let b = boundary(l, l.len() - 120);
                format!("{} ...[{} bytes]... {}", &l[..a], l.len() - 240, &l[b..])
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Nested parentheses at the brief's depth, `DEEP`, in every shipped model's gravity: a
/// balanced nesting loads (it is a valid expression), an unbalanced one is a located error;
/// neither overflows the stack of a 2 MiB thread.
#[test]
fn five_thousand_nested_parentheses_are_an_error_not_a_stack_overflow() {
    for name in MODELS {
        let path = format!("{}/models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.matches("\"-g\"").count(), 1, "{name}: one `\"-g\"`");
        let balanced = text.replacen(
            "\"-g\"",
            &format!("\"-{}g{}\"", "(".repeat(DEEP), ")".repeat(DEEP)),
            1,
        );
        let open = text.replacen("\"-g\"", &format!("\"-{}g\"", "(".repeat(DEEP)), 1);
        let run = move || {
            let ok = load_str(&balanced, "deep.ron").map(|m| m.gravity());
            let err = load_str(&open, "deep.ron").map(|m| m.gravity());
            (
                ok.map_err(|e| e.to_string()),
                err.map_err(|e| e.location().is_some()),
            )
        };
        let (ok, err) = std::thread::Builder::new()
            .stack_size(STACK_BYTES)
            .spawn(run)
            .unwrap()
            .join()
            .unwrap();
        // Past the parser's nesting limit, balanced parentheses are a located error too.
        match ok {
            Ok(g) => {
                let plain = load_str(&text, "plain.ron").unwrap().gravity();
                assert_eq!(g, plain, "{name}: the parentheses change nothing");
            }
            Err(e) => assert!(e.contains("nested"), "{name}: {e}"),
        }
        assert_eq!(
            err.map(|_| ()),
            Err(true),
            "{name}: unbalanced parentheses are a located error"
        );
    }
}
