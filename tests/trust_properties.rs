//! Guards what a `solved` report promises, over random states of every shipped model, for the
//! paper's chain and the exact chain: finite numbers, feasibility (normal forces and torque
//! limits), the full per-part equilibrium with the internal forces recovered, a passed
//! verification, a certificate that brackets the value, agreement between the two chains within
//! their certificates, and honest infeasibility (an infeasible state is never solved by the
//! other chain), also under torque limits tight enough to make states infeasible.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic::model::{ModelError, State, load_str};
use quasistatic::optimize::{Chain, ChainReport, ChainStatus};
use quasistatic::statics::StaticsError;
use quasistatic::{Error, Pipeline};

mod common;
use common::{Rng, load, random_state, solved_defects};

/// Slack of the certificate's lower bound against a chain's value.
const LOWER_SLACK: f64 = 1e-9;
/// Slack of the exact chain's value against its own upper bound.
const UPPER_SLACK: f64 = 1e-12;
/// Slack of the comparisons between the two chains.
const AGREEMENT_SLACK: f64 = 1e-7;

/// The value of the model parameter `name`.
fn parameter(p: &Pipeline, name: &str) -> f64 {
    p.model()
        .parameters()
        .iter()
        .find(|q| q.name == name)
        .unwrap_or_else(|| panic!("model `{}` has no parameter `{name}`", p.model().name()))
        .value
}

/// True for an error that says the state is unusable (degenerate geometry and the like).
fn is_state_error(e: &Error) -> bool {
    matches!(
        e,
        Error::Model(ModelError::State { .. })
            | Error::Statics(StaticsError::Model(ModelError::State { .. }))
    )
}

/// True for an optimiser error that says the state is not an equilibrium or unusable.
fn is_unusable_state(e: &Error) -> bool {
    use quasistatic::optimize::OptimizeError;
    matches!(
        e,
        Error::Optimize(OptimizeError::Statics(
            StaticsError::Inconsistent { .. } | StaticsError::Model(ModelError::State { .. })
        ))
    )
}

/// Counts of one property run.
#[derive(Debug, Default)]
struct Tally {
    states: usize,
    /// States whose reduction failed with a state error.
    skipped: usize,
    /// States the optimiser refused as not an equilibrium.
    inconsistent: usize,
    paper_solved: usize,
    exact_solved: usize,
    infeasible: usize,
    /// States where both chains solved with certified references.
    compared: usize,
    /// States where one chain solved and the other neither solved nor proved infeasibility
    /// (failed or not converged): not a broken promise, but worth a look.
    one_sided: Vec<String>,
}

/// Checks the properties of one chain's report; `exact` is true for the exact chain.
fn check_chain(
    p: &Pipeline,
    state: &State,
    r: &ChainReport,
    exact: bool,
    limit: f64,
    what: &str,
) -> Vec<String> {
    let mut defects = Vec::new();
    let n_min = Chain::paper().settings.n_min;
    match r.status {
        ChainStatus::Solved => {
            let limits = vec![limit; p.model().motors().count()];
            defects.extend(solved_defects(p, state, r, &limits, n_min));
            // (e) The certificate brackets the value.
            match &r.reference {
                None => defects.push("solved without a reference".into()),
                Some(c) => {
                    if !(c.lower <= r.max_ratio + LOWER_SLACK) {
                        defects.push(format!(
                            "reference lower bound {} above max_ratio {} (slack {LOWER_SLACK})",
                            c.lower, r.max_ratio
                        ));
                    }
                    if exact && !(r.max_ratio <= c.upper + UPPER_SLACK) {
                        defects.push(format!(
                            "exact max_ratio {} above its reference upper bound {} (slack {UPPER_SLACK})",
                            r.max_ratio, c.upper
                        ));
                    }
                }
            }
        }
        ChainStatus::Infeasible => match &r.infeasibility {
            // (g) An infeasible report says by how much.
            None => defects.push("infeasible without an infeasibility".into()),
            Some(i) if !(i.least_violation > 0.0) => defects.push(format!(
                "infeasible with least violation {}",
                i.least_violation
            )),
            Some(_) => {}
        },
        _ => {}
    }
    defects
        .into_iter()
        .map(|d| format!("{what} ({}): {d}", if exact { "exact" } else { "paper" }))
        .collect()
}

/// Checks (f) and (g) between the two chains' reports at one state.
fn check_agreement(paper: &ChainReport, exact: &ChainReport, what: &str) -> (Vec<String>, bool) {
    let mut defects = Vec::new();
    let mut compared = false;
    // (g) Infeasible for one chain is never solved by the other.
    if paper.status == ChainStatus::Infeasible && exact.status == ChainStatus::Solved {
        defects.push(format!(
            "{what}: paper says infeasible, exact solved it at {}",
            exact.max_ratio
        ));
    }
    if exact.status == ChainStatus::Infeasible && paper.status == ChainStatus::Solved {
        defects.push(format!(
            "{what}: exact says infeasible, paper solved it at {}",
            paper.max_ratio
        ));
    }
    // (f) Agreement within the certificates.
    if paper.status == ChainStatus::Solved
        && exact.status == ChainStatus::Solved
        && let (Some(pc), Some(ec)) = (&paper.reference, &exact.reference)
        && pc.certified
        && ec.certified
    {
        compared = true;
        if !(pc.lower <= ec.upper + AGREEMENT_SLACK && ec.lower <= pc.upper + AGREEMENT_SLACK) {
            defects.push(format!(
                "{what}: the references do not overlap: paper [{}, {}], exact [{}, {}]",
                pc.lower, pc.upper, ec.lower, ec.upper
            ));
        }
        if !(paper.max_ratio >= ec.lower - AGREEMENT_SLACK) {
            defects.push(format!(
                "{what}: paper max_ratio {} below the exact lower bound {}",
                paper.max_ratio, ec.lower
            ));
        }
        if !(exact.max_ratio <= paper.max_ratio + AGREEMENT_SLACK) {
            defects.push(format!(
                "{what}: exact max_ratio {} above paper's {}",
                exact.max_ratio, paper.max_ratio
            ));
        }
    }
    (defects, compared)
}

/// Runs both chains over `count` random states of `p` and checks every property; returns the
/// tally and every defect found.
///
/// `TRUST_STATES=N` runs N states instead (and `TRUST_SEED=S` adds S to the seed), for a longer
/// local run.
fn run_states(p: &Pipeline, label: &str, seed: u64, count: usize) -> (Tally, Vec<String>) {
    let env = |name: &str| std::env::var(name).ok().map(|v| v.parse::<u64>().unwrap());
    let count = env("TRUST_STATES").map_or(count, |n| n as usize);
    let seed = seed.wrapping_add(env("TRUST_SEED").unwrap_or(0));
    let limit = parameter(p, "max_trq");
    let (paper_chain, exact_chain) = (Chain::paper(), Chain::exact());
    let mut rng = Rng::mixed(seed);
    let mut tally = Tally::default();
    let mut defects = Vec::new();
    for _ in 0..count {
        tally.states += 1;
        let state = random_state(p.model(), &mut rng);
        let what = format!("{label} at {:?}", state.values);
        match p.reduce(&state) {
            Ok(_) => {}
            Err(e) if is_state_error(&e) => {
                tally.skipped += 1;
                continue;
            }
            Err(e) => {
                defects.push(format!("{what}: reduce failed: {e}"));
                continue;
            }
        }
        let run = |chain: &Chain| p.optimize(&state, chain);
        let (paper, exact) = match (run(&paper_chain), run(&exact_chain)) {
            (Ok(a), Ok(b)) => (a, b),
            (Err(a), Err(b)) if is_unusable_state(&a) && is_unusable_state(&b) => {
                tally.inconsistent += 1;
                continue;
            }
            (a, b) => {
                defects.push(format!(
                    "{what}: the chains disagree on the state or fail: paper {:?}, exact {:?}",
                    a.map(|r| r.status),
                    b.map(|r| r.status)
                ));
                continue;
            }
        };
        tally.paper_solved += usize::from(paper.status == ChainStatus::Solved);
        tally.exact_solved += usize::from(exact.status == ChainStatus::Solved);
        tally.infeasible += usize::from(
            paper.status == ChainStatus::Infeasible || exact.status == ChainStatus::Infeasible,
        );
        let settled =
            |r: &ChainReport| matches!(r.status, ChainStatus::Solved | ChainStatus::Infeasible);
        if settled(&paper) != settled(&exact) && tally.one_sided.len() < 5 {
            tally.one_sided.push(format!(
                "{what}: paper {:?}, exact {:?} ({:?})",
                paper.status, exact.status, exact.warnings
            ));
        }
        defects.extend(check_chain(p, &state, &paper, false, limit, &what));
        defects.extend(check_chain(p, &state, &exact, true, limit, &what));
        let (d, compared) = check_agreement(&paper, &exact, &what);
        defects.extend(d);
        tally.compared += usize::from(compared);
    }
    eprintln!("{label}: {tally:?}");
    (tally, defects)
}

/// Asserts no defect, showing the first five.
fn assert_no_defects(label: &str, defects: &[String]) {
    assert!(
        defects.is_empty(),
        "{label}: {} defects, the first:\n{}",
        defects.len(),
        defects[..defects.len().min(5)].join("\n")
    );
}

/// Asserts no defect, and that most states were usable and solved.
fn assert_clean(label: &str, tally: &Tally, defects: &[String], min_solved: f64) {
    assert_no_defects(label, defects);
    let usable = tally.states - tally.skipped - tally.inconsistent;
    assert!(
        usable * 4 >= tally.states * 3,
        "{label}: only {usable} of {} states usable: {tally:?}",
        tally.states
    );
    assert!(
        tally.exact_solved as f64 >= min_solved * usable as f64,
        "{label}: the exact chain solved only {} of {usable} usable states: {tally:?}",
        tally.exact_solved
    );
}

fn shipped(name: &str, seed: u64, count: usize) {
    let p = load(name);
    let (tally, defects) = run_states(&p, name, seed, count);
    assert_clean(name, &tally, &defects, 0.5);
}

#[test]
fn three_wheels_solved_reports_are_trustworthy() {
    shipped("three_wheels", 101, 40);
}

#[test]
fn shrimp_solved_reports_are_trustworthy() {
    shipped("shrimp", 102, 40);
}

#[test]
fn rocker_bogie_solved_reports_are_trustworthy() {
    shipped("rocker_bogie", 103, 40);
}

#[test]
fn shrimp_rigid_solved_reports_are_trustworthy() {
    // Hyperstatic: the internal forces are one choice among many, the reports warn about it.
    let p = load("shrimp_rigid");
    let state = p.state(None, &[]).unwrap();
    let r = p.optimize(&state, &Chain::paper()).unwrap();
    assert!(
        r.warnings.iter().any(|w| w.contains("hyperstatic")),
        "shrimp_rigid warns that it is hyperstatic: {:?}",
        r.warnings
    );
    let (tally, defects) = run_states(&p, "shrimp_rigid", 104, 12);
    assert_clean("shrimp_rigid", &tally, &defects, 0.5);
}

/// `models/NAME.ron` with its `"max_trq": X` replaced by `"max_trq": LIMIT`.
fn with_limit(name: &str, limit: &str) -> Pipeline {
    let path = format!("{}/models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let key = "\"max_trq\":";
    let start = text.find(key).expect("a max_trq parameter") + key.len();
    let end = start + text[start..].find(',').expect("a comma after max_trq");
    let text = format!("{} {limit}{}", &text[..start], &text[end..]);
    Pipeline::new(load_str(&text, &format!("{name}_weak.ron")).unwrap())
}

#[test]
fn tight_limits_make_states_infeasible_and_never_solved_by_the_other_chain() {
    for (name, limit, seed) in [
        ("three_wheels", "0.3", 201),
        ("shrimp", "0.04", 202),
        ("rocker_bogie", "0.15", 203),
    ] {
        let p = with_limit(name, limit);
        assert_eq!(parameter(&p, "max_trq"), limit.parse::<f64>().unwrap());
        let label = format!("{name} with max_trq {limit}");
        let (tally, defects) = run_states(&p, &label, seed, 20);
        assert_no_defects(&label, &defects);
        assert!(
            tally.infeasible > 0,
            "{label}: the tight limit makes some states infeasible: {tally:?}"
        );
        assert!(
            tally.exact_solved > 0,
            "{label}: and leaves some feasible: {tally:?}"
        );
    }
}

#[test]
fn an_infeasible_report_says_why_even_under_tiny_limits() {
    let p = with_limit("three_wheels", "1e-12");
    let state = p.state(Some("slope10"), &[]).unwrap();
    for (label, chain) in [("paper", Chain::paper()), ("exact", Chain::exact())] {
        let r = p.optimize(&state, &chain).unwrap();
        assert_eq!(r.status, ChainStatus::Infeasible, "{label}");
        let least = r.infeasibility.as_ref().map(|i| i.least_violation);
        assert!(
            least.is_some_and(|v| v > 0.0),
            "{label}: an infeasible report gives its positive least violation, not {least:?}"
        );
    }
}

#[test]
fn exact_chain_solves_where_the_paper_chain_does() {
    let p = load("shrimp_rigid");
    let state = p
        .state(
            None,
            &[
                ("pitch", -0.062189140357719636),
                ("roll", -0.0500601855262381),
                ("delta_front", -0.09579285203827902),
                ("delta_rear", -0.3256965300860164),
                ("delta_left_front", -0.16118217157573245),
                ("delta_left_rear", -0.1844852431528904),
                ("delta_right_front", 0.05119758766861482),
                ("delta_right_rear", -0.384440529994094),
            ],
        )
        .unwrap();
    let paper = p.optimize(&state, &Chain::paper()).unwrap();
    assert_eq!(
        paper.status,
        ChainStatus::Solved,
        "paper: {:?}",
        paper.warnings
    );
    let exact = p.optimize(&state, &Chain::exact()).unwrap();
    assert_eq!(
        exact.status,
        ChainStatus::Solved,
        "exact: {:?} {:?}",
        exact.warnings,
        exact.verification
    );
    assert!(exact.max_ratio <= paper.max_ratio + AGREEMENT_SLACK);
}
