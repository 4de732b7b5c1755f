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
use common::{Rng, solved_defects};

/// The mutation operators: token- and byte-level edits of a model text.
#[path = "mutation/edits.rs"]
mod edits;
use edits::{boundary, mutant};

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
    let mut rng = Rng::mixed(env("MUTATION_SEED", SEED));
    let per_model = env("MUTATION_PER_MODEL", MUTANTS_PER_MODEL as u64);
    let mut out = Vec::new();
    for name in MODELS {
        let path = format!("{}/models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap();
        for _ in 0..per_model {
            let (m, edits) = mutant(&text, &mut rng);
            out.push((name.to_string(), edits, m, rng.unit()));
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
