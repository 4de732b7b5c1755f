//! `climb`: the climbing envelope's physical invariants (finite friction on small steps, the
//! exact optimum below every heuristic, `h_max` consistent with the per-height rows) and the
//! settings it refuses.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic_capability::{CapabilityError, Climb, ClimbReport, ClimbSettings, Obstacle, climb};
use quasistatic_model::Model;
use quasistatic_placement::{NamedChain, Rover};
use quasistatic_statics::ReductionPlan;

/// Relative slack of "the exact optimum is never above a heuristic": both are solved to
/// rounding, and where the heuristic finds the optimum too they agree to ~1e-16.
const EXACT_SLACK: f64 = 1e-9;

fn model(name: &str) -> Model {
    let path = format!("{}/../../models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
    quasistatic_model::load_file(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The three built-in strategies, as the command line runs them along a sweep.
fn strategies() -> Vec<NamedChain> {
    vec![
        NamedChain::exact(),
        NamedChain::paper(),
        NamedChain::equal_torques(),
    ]
}

/// The model with what a climb needs.
struct Job {
    model: Model,
    plan: ReductionPlan,
    rover: Rover,
    chains: Vec<NamedChain>,
    lifts: quasistatic_placement::LiftCache,
}

impl Job {
    fn new(name: &str, chains: Vec<NamedChain>) -> Job {
        let model = model(name);
        let plan = ReductionPlan::new(&model);
        let rover = Rover::new(&model).unwrap();
        Job {
            model,
            plan,
            rover,
            chains,
            lifts: Default::default(),
        }
    }

    fn climb(&self, settings: &ClimbSettings) -> Result<ClimbReport, CapabilityError> {
        let c = Climb::new(
            &self.model,
            &self.plan,
            &self.rover,
            &self.chains,
            &self.lifts,
        );
        climb(&c, settings)
    }
}

fn step(heights: &[f64], mus: &[f64], spacing: f64, refine: usize) -> ClimbSettings {
    ClimbSettings {
        obstacle: Obstacle::Step,
        heights: heights.to_vec().into(),
        mus: mus.to_vec(),
        spacing: Some(spacing),
        refine,
    }
}

/// ThreeWheels (planar, wheel radius 0.1 m) over steps of 0.05, 0.1 and 0.2 wheel radii,
/// stations every quarter radius.
fn three_wheels_small_steps() -> (Job, ClimbReport) {
    let job = Job::new("three_wheels", strategies());
    let report = job
        .climb(&step(&[0.005, 0.01, 0.02], &[], 0.025, 0))
        .unwrap();
    (job, report)
}

/// Every row names every strategy once, with exactly one of a required friction or a reason.
fn assert_rows_well_formed(job: &Job, report: &ClimbReport) {
    for row in &report.heights {
        assert_eq!(
            row.required_mu.len(),
            job.chains.len(),
            "h = {}",
            row.height
        );
        for NamedChain { name, .. } in &job.chains {
            let mu = row.required_mu[name];
            let failure = &row.failure[name];
            assert!(
                mu.is_some() != failure.is_some(),
                "h = {}, {name}: required {mu:?} and failure {failure:?}",
                row.height
            );
            if let Some(m) = mu {
                assert!(m.is_finite() && m >= 0.0, "h = {}, {name}: {m}", row.height);
            }
        }
        let r = report.radius;
        assert!(
            (row.h_over_r - row.height / r).abs() <= 1e-12 * row.h_over_r,
            "h/r of {}",
            row.height
        );
    }
}

/// On steps well below its wheel radius, the planar ThreeWheels climbs with the exact optimum
/// and the paper's chain: finite, positive friction (positive: a wheel pushes against the
/// step's edge, so some traction is needed). Equal torques fail there (the README's
/// envelope), with a reason.
#[test]
fn planar_rover_needs_finite_positive_friction_on_a_small_step() {
    let (job, report) = three_wheels_small_steps();
    assert_eq!(report.model, "ThreeWheels");
    assert_eq!(report.radius, 0.1);
    assert_eq!(report.heights.len(), 3);
    assert_rows_well_formed(&job, &report);
    for row in &report.heights {
        for name in ["exact", "paper"] {
            let mu = row.required_mu[name]
                .unwrap_or_else(|| panic!("h = {}, {name}: {:?}", row.height, row.failure[name]));
            assert!(
                mu.is_finite() && mu > 0.0,
                "h = {}, {name}: required friction {mu}",
                row.height
            );
        }
    }
}

/// The exact chain minimises `max_i sqrt(T_i^2 + L_i^2)/N_i` at every position of the same
/// sweep the heuristics run on, under the same limits: wherever a heuristic climbs a height,
/// the exact optimum climbs it too, with no more friction (relative slack 1e-9). On the planar
/// ThreeWheels (paper's chain) and the spatial Shrimp (paper's chain and equal torques).
#[test]
fn exact_strategy_never_needs_more_friction_than_a_heuristic() {
    let (three, three_report) = three_wheels_small_steps();
    let shrimp = Job::new("shrimp", strategies());
    let shrimp_report = shrimp
        .climb(&step(&[0.005, 0.01, 0.02], &[], 0.02, 0))
        .unwrap();
    assert_rows_well_formed(&shrimp, &shrimp_report);
    let mut compared = Vec::new();
    for (job, report) in [(&three, &three_report), (&shrimp, &shrimp_report)] {
        for row in &report.heights {
            for heuristic in ["paper", "equal_torques"] {
                let Some(h) = row.required_mu[heuristic] else {
                    continue;
                };
                let exact = row.required_mu["exact"].unwrap_or_else(|| {
                    panic!(
                        "{} h = {}: {heuristic} climbs with {h} but exact fails: {:?}",
                        job.model.name(),
                        row.height,
                        row.failure["exact"]
                    )
                });
                assert!(
                    exact <= h * (1.0 + EXACT_SLACK),
                    "{} h = {}: exact needs {exact}, {heuristic} {h}",
                    job.model.name(),
                    row.height
                );
                compared.push((job.model.name().to_string(), heuristic));
            }
        }
    }
    // The comparison has teeth: both heuristics solved somewhere, on both models for the paper.
    for (model, heuristic) in [
        ("ThreeWheels", "paper"),
        ("Shrimp", "paper"),
        ("Shrimp", "equal_torques"),
    ] {
        assert!(
            compared.contains(&(model.to_string(), heuristic)),
            "{model}: {heuristic} never solved: {compared:?}"
        );
    }
}

/// Without refinement, `h_max(mu)` is the documented grid value: the last height climbed
/// (required friction <= mu) before the first one that is not, 0 when the lowest is not, the
/// top of the range when all are. Checked exactly against the report's own rows, for
/// friction coefficients that give each of the three cases.
#[test]
fn h_max_is_the_last_grid_height_climbed_before_the_first_that_is_not() {
    let job = Job::new("three_wheels", strategies());
    let heights = [0.005, 0.01, 0.02, 0.03];
    let mus = [0.1, 0.3, 0.6, 1.0, 3.0];
    let report = job.climb(&step(&heights, &mus, 0.025, 0)).unwrap();
    assert_rows_well_formed(&job, &report);
    assert_eq!(report.h_max.len(), mus.len());
    let mut cases = [false; 3];
    for mu in mus {
        let per = &report.h_max[&format!("{mu}")];
        assert_eq!(per.len(), job.chains.len());
        for NamedChain { name, .. } in &job.chains {
            let climbs: Vec<bool> = report
                .heights
                .iter()
                .map(|row| row.required_mu[name].is_some_and(|m| m <= mu))
                .collect();
            let expected = match climbs.iter().position(|c| !c) {
                None => {
                    cases[2] = true;
                    heights[heights.len() - 1]
                }
                Some(0) => {
                    cases[0] = true;
                    0.0
                }
                Some(k) => {
                    cases[1] = true;
                    heights[k - 1]
                }
            };
            assert_eq!(per[name], expected, "mu = {mu}, {name}: rows {climbs:?}");
        }
    }
    assert_eq!(cases, [true; 3], "not every case of h_max was exercised");
}

/// With refinement, `h_max` lies on the bisection grid between the last climbed height and
/// the first that is not, and a climb of that very height needs no more than `mu`.
#[test]
fn refined_h_max_is_a_climbed_height_between_the_grid_neighbours() {
    let exact = vec![NamedChain::exact()];
    let job = Job::new("three_wheels", exact);
    let (lo, hi, mu, refine) = (0.005, 0.01, 0.3, 3);
    let report = job.climb(&step(&[lo, hi], &[mu], 0.025, refine)).unwrap();
    // The grid brackets the answer: the lower height is climbed, the upper is not.
    assert!(report.heights[0].required_mu["exact"].unwrap() <= mu);
    assert!(report.heights[1].required_mu["exact"].is_none_or(|m| m > mu));
    let h = report.h_max[&format!("{mu}")]["exact"];
    assert!(lo <= h && h < hi, "h_max {h} outside [{lo}, {hi})");
    let steps = (h - lo) / (hi - lo) * f64::from(1u32 << refine);
    assert!(
        (steps - steps.round()).abs() < 1e-9,
        "h_max {h} is not on the bisection grid"
    );
    let again = job.climb(&step(&[h], &[], 0.025, 0)).unwrap();
    let needed = again.heights[0].required_mu["exact"].unwrap();
    assert!(needed <= mu, "h_max {h} needs {needed} > {mu}");
}

fn refused(job: &Job, settings: &ClimbSettings, what: &str) -> String {
    match job.climb(settings) {
        Err(
            e @ (CapabilityError::OutOfRange { .. }
            | CapabilityError::NoHeights
            | CapabilityError::HeightsNotIncreasing
            | CapabilityError::SpacingTooCoarse { .. }
            | CapabilityError::Path(_)),
        ) => {
            let m = e.to_string();
            assert!(!m.is_empty(), "{what}: an empty message");
            m
        }
        Err(e) => panic!("{what}: not a settings error: {e:?}"),
        Ok(r) => panic!("{what}: accepted, {:?}", r.h_max),
    }
}

/// A station spacing past half the smallest wheel radius would step over contact events (the
/// envelope then comes out wrong, not failed): it is refused, naming the largest spacing
/// allowed; so are spacings that are not positive, and one with more stations than a path
/// may have.
#[test]
fn a_spacing_too_coarse_for_the_wheels_is_refused() {
    let job = Job::new("three_wheels", strategies());
    // Half of ThreeWheels' 0.1 m radius is the coarsest spacing allowed.
    let m = refused(&job, &step(&[0.01], &[0.5], 0.06, 0), "spacing 0.06");
    assert!(m.contains("coarser") && m.contains("0.05"), "{m}");
    for spacing in [0.0, -0.01, f64::NAN, 1e-9] {
        refused(
            &job,
            &step(&[0.01], &[0.5], spacing, 0),
            &format!("spacing {spacing}"),
        );
    }
    // The Shrimp's wheels are 0.05 m: 0.03 is too coarse for it.
    let shrimp = Job::new("shrimp", strategies());
    let m = refused(&shrimp, &step(&[0.01], &[0.5], 0.03, 0), "Shrimp 0.03");
    assert!(m.contains("0.025"), "{m}");
}

/// Heights that are not finite, not positive, not increasing, or none at all, and friction
/// coefficients that are not positive, are refused before anything is swept.
#[test]
fn heights_and_frictions_that_are_not_positive_numbers_are_refused() {
    let job = Job::new("three_wheels", strategies());
    for heights in [
        vec![],
        vec![f64::NAN],
        vec![f64::INFINITY],
        vec![-0.01],
        vec![0.0],
        vec![0.01, f64::NAN],
        vec![0.01, -0.02],
        vec![0.02, 0.01],
        vec![0.01, 0.01],
    ] {
        refused(
            &job,
            &step(&heights, &[0.5], 0.025, 0),
            &format!("heights {heights:?}"),
        );
    }
    for mu in [0.0, -0.5, f64::NAN, f64::INFINITY] {
        refused(&job, &step(&[0.01], &[mu], 0.025, 0), &format!("mu {mu}"));
    }
}
