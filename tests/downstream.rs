//! Uses the library the way a downstream project does, through its public API only: a model
//! from a file and from text, a model built in code, a stage of its own, a batch over states,
//! results by name, and the round trip of a model to RON and back.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic::model::examples::TWO_WHEELS;
use quasistatic::model::schema::{Axis, DofSpec};
use quasistatic::model::{ModelBuilder, Space};
use quasistatic::optimize::{
    Chain, ChainState, ChainStatus, Condition, Problem, Stage, StageError, StageReport,
    StageScratch, StageStatus,
};
use quasistatic::{Error, Pipeline};

const SHRIMP: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/shrimp.ron");

#[test]
fn a_model_from_a_file_and_from_text_give_the_same_numbers() -> Result<(), Error> {
    let from_file = Pipeline::load(SHRIMP)?;
    let text = std::fs::read_to_string(SHRIMP).unwrap();
    let from_text = Pipeline::from_str(&text, "shrimp.ron")?;
    let state = from_file.state(Some("step_front"), &[])?;
    let (a, b) = (from_file.reduce(&state)?, from_text.reduce(&state)?);
    assert_eq!((a.rows(), a.cols()), (15, 20));
    assert_eq!(a.m(), b.m());
    assert_eq!(a.r(), b.r());
    Ok(())
}

#[test]
fn a_model_built_in_code_round_trips_through_ron() -> Result<(), Error> {
    let model = ModelBuilder::new("built", Space::Planar)
        .parameter("r", 0.1)
        .state("pitch", 0.0)
        .state("delta_front", 0.0)
        .state("delta_rear", 0.0)
        .attitude([0.0, -1.0, 0.0], "pitch")
        .part("body", 8.0, &[0.2.into(), 0.25.into()])
        .part("front", 0.5, &[0.4.into(), "r".into()])
        .part("rear", 0.5, &[0.0.into(), "r".into()])
        .joint(
            "axle_front",
            "body",
            "front",
            &[0.4.into(), "r".into()],
            DofSpec::Revolute(Axis::Y),
        )
        .motor("axle_front", 2.0)
        .joint(
            "axle_rear",
            "body",
            "rear",
            &[0.0.into(), "r".into()],
            DofSpec::Revolute(Axis::Y),
        )
        .motor("axle_rear", 2.0)
        .contact("contact_front", "front", "r", "delta_front", false)
        .contact("contact_rear", "rear", "r", "delta_rear", false)
        .build()?;
    let text = model.spec().to_ron().unwrap();
    assert!(
        text.starts_with("Model(") && !text.contains("PartSpec"),
        "{text}"
    );
    let again = Pipeline::from_str(&text, "again.ron")?;
    let built = Pipeline::new(model);
    let mut state = built.state(None, &[])?;
    // A slope: the body pitched and both contacts at the slope's angle.
    for name in ["pitch", "delta_front", "delta_rear"] {
        state.set(name, 0.1)?;
    }
    assert_eq!(state.get("pitch"), Some(0.1));
    let (a, b) = (
        built.optimize(&state, &Chain::exact())?,
        again.optimize(&state, &Chain::exact())?,
    );
    assert_eq!(a.status, ChainStatus::Solved);
    assert_eq!(a.max_ratio.to_bits(), b.max_ratio.to_bits());
    // On a slope with both wheels driven the optimum is tan(slope).
    assert!((a.max_ratio - 0.1f64.tan()).abs() < 1e-6, "{}", a.max_ratio);
    Ok(())
}

/// A stage of our own: halves the current torques' distance to zero, if that stays valid.
struct Shrink;

impl Stage for Shrink {
    fn name(&self) -> &str {
        "shrink"
    }
    fn run(
        &self,
        problem: &Problem,
        state: &ChainState,
        _scratch: &mut StageScratch,
    ) -> Result<StageReport, StageError> {
        let Some(z) = state.valid_point() else {
            return Ok(StageReport::new(
                self.name(),
                StageStatus::Skipped,
                "no valid point",
            ));
        };
        let half: Vec<f64> = z.iter().map(|x| 0.5 * x).collect();
        Ok(StageReport::with_point(
            self.name(),
            problem,
            half,
            1,
            "halved",
        ))
    }
}

#[test]
fn a_stage_of_our_own_runs_in_a_chain_and_results_are_read_by_name() -> Result<(), Error> {
    let p = Pipeline::from_str(TWO_WHEELS, "two_wheels.ron")?;
    let state = p.state(Some("slope"), &[])?;
    let mut chain = Chain::paper();
    chain.push(Shrink, Condition::IfValid);
    let report = p.optimize(&state, &chain)?;
    assert_eq!(report.status, ChainStatus::Solved);
    // The chain's stages, then the reference it computes.
    assert_eq!(
        report.stages.iter().rev().nth(1).map(|s| s.name.as_str()),
        Some("shrink")
    );
    let front = report.contact("wheel_front").expect("by wheel name");
    assert_eq!(front.contact, "contact_front");
    assert!(report.contact("contact_rear").is_some(), "by contact name");
    let torque = report.torque("axle_front").expect("by motor joint name");
    assert!(torque.is_finite());
    let forces = p.internal_forces(&state, &report)?;
    assert!(forces.max_relative_residual < 1e-9);
    assert!(forces.get("Fz_axle_front").is_some());
    assert_eq!(
        forces.internal().len(),
        forces.forces.len() - forces.interest
    );
    Ok(())
}

#[test]
fn a_batch_equals_single_runs_in_input_order() -> Result<(), Error> {
    let p = Pipeline::load(SHRIMP)?;
    let states: Vec<_> = [0.0, 0.05, 0.1, 0.15]
        .iter()
        .map(|&pitch| {
            let mut s = p.state(Some("slope10"), &[]).unwrap();
            p.set(&mut s, "pitch", pitch).unwrap();
            s
        })
        .collect();
    let chain = Chain::paper();
    let batch = p.optimize_batch(&states, &chain, &Default::default());
    for (state, result) in states.iter().zip(batch) {
        let single = p.optimize(state, &chain)?;
        let result = result?;
        assert_eq!(result.status, single.status);
        assert_eq!(result.max_ratio.to_bits(), single.max_ratio.to_bits());
    }
    Ok(())
}

#[test]
fn errors_are_matchable_kinds() {
    let e = Pipeline::from_str("Model(name: \"x\", parts: [])", "empty.ron").unwrap_err();
    assert!(matches!(e, Error::Model(_)), "{e:?}");
    let p = Pipeline::from_str(TWO_WHEELS, "two_wheels.ron").unwrap();
    let e = p.state(Some("nowhere"), &[]).unwrap_err();
    assert!(
        matches!(
            e,
            Error::Model(quasistatic::model::ModelError::State { .. })
        ),
        "{e:?}"
    );
    let e =
        Chain::from_ron("Chain(stages: [(stage: Exact((max_solves: 1)))])", "c.ron").unwrap_err();
    assert!(
        matches!(e, quasistatic::optimize::OptimizeError::ChainFile { .. }),
        "{e:?}"
    );
}

#[test]
fn a_design_variant_overrides_parameters_without_editing_the_file() -> Result<(), Error> {
    let base = Pipeline::load(SHRIMP)?;
    let weak = Pipeline::load_with(SHRIMP, &[("max_trq".to_string(), 0.01)])?;
    let state = base.state(Some("slope10"), &[])?;
    assert_eq!(
        base.optimize(&state, &Chain::paper())?.status,
        ChainStatus::Solved
    );
    assert_eq!(
        weak.optimize(&state, &Chain::paper())?.status,
        ChainStatus::Infeasible
    );
    assert!(Pipeline::load_with(SHRIMP, &[("nope".to_string(), 1.0)]).is_err());
    Ok(())
}

#[test]
fn bench_times_the_reduction_and_the_chain_and_refuses_no_runs() -> Result<(), Error> {
    let p = Pipeline::load(SHRIMP)?;
    let state = p.state(Some("slope10"), &[])?;
    let mut chain = Chain::exact();
    chain.settings.reference = false;
    let b = p.bench(&state, &chain, 5)?;
    assert_eq!(b.repeat, 5);
    assert_eq!(b.report.status, ChainStatus::Solved);
    // The chain starts with a reduction of its own.
    assert!(b.reduce_us > 0.0 && b.optimize_us > b.reduce_us, "{b:?}");
    assert_eq!(b.report.max_ratio, p.optimize(&state, &chain)?.max_ratio);
    assert!(matches!(p.bench(&state, &chain, 0), Err(Error::NoRuns)));
    Ok(())
}
