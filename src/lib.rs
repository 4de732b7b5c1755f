//! quasistatic: quasi-static force models and optimal wheel torques for passively suspended
//! wheeled robots, after Lamon et al., "Wheel torque control for a rough terrain rover".
//!
//! A robot is a RON model file of parts and joints ([`model`]). From it this crate computes the
//! mobility analysis ([`mobility`]), the per-part equilibrium equations and their reduction to
//! `M U = R` ([`statics`]) and optimal wheel torques ([`optimize`]). [`Pipeline`] ties the
//! stages together: structure once per model, numbers per state.
//!
//! ```
//! let pipeline = quasistatic::Pipeline::load(concat!(env!("CARGO_MANIFEST_DIR"), "/models/three_wheels.ron"))?;
//! let state = pipeline.state(Some("slope10"), &["fork=0.05"])?;
//! let mobility = pipeline.mobility(&state)?;
//! assert_eq!(mobility.grubler.mobility, 1);
//! let reduced = pipeline.reduce(&state)?;
//! assert_eq!((reduced.rows, reduced.cols), (7, 9));
//! # Ok::<(), quasistatic::Error>(())
//! ```

pub mod families;

pub use quasistatic_mobility as mobility;
pub use quasistatic_model as model;
pub use quasistatic_optimize as optimize;
pub use quasistatic_statics as statics;

use quasistatic_mobility::{MobilityReport, MobilitySettings};
use quasistatic_model::{Model, ModelError, State};
use quasistatic_statics::{ReducedSystem, ReductionPlan};

/// Any error of the pipeline.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum Error {
    /// Model file or state.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Model(#[from] ModelError),
    /// Mobility analysis.
    #[error(transparent)]
    Mobility(#[from] quasistatic_mobility::MobilityError),
    /// Equations and reduction.
    #[error(transparent)]
    Statics(#[from] quasistatic_statics::StaticsError),
    /// Optimisation.
    #[error(transparent)]
    Optimize(#[from] quasistatic_optimize::OptimizeError),
}

/// A loaded model with its once-per-model structure (the reduction plan).
#[derive(Debug, Clone)]
pub struct Pipeline {
    /// The model.
    pub model: Model,
    /// The reduction plan.
    pub plan: ReductionPlan,
}

impl Pipeline {
    /// Loads a model file and builds its plan.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Pipeline, Error> {
        Ok(Pipeline::new(quasistatic_model::load_file(path)?))
    }

    /// Builds the plan of a model.
    pub fn new(model: Model) -> Pipeline {
        let plan = ReductionPlan::new(&model);
        Pipeline { model, plan }
    }

    /// A state: the named one (or the defaults), then `VAR=VALUE` assignments.
    pub fn state(&self, name: Option<&str>, assignments: &[&str]) -> Result<State, Error> {
        let mut state = self.model.state(name)?;
        for a in assignments {
            self.model.assign(&mut state, a)?;
        }
        Ok(state)
    }

    /// Mobility analysis at a state.
    pub fn mobility(&self, state: &State) -> Result<MobilityReport, Error> {
        Ok(quasistatic_mobility::analyse(
            &self.model,
            state,
            &MobilitySettings::default(),
        )?)
    }

    /// The reduced system at a state.
    pub fn reduce(&self, state: &State) -> Result<ReducedSystem, Error> {
        Ok(self.plan.reduce(&self.model, state)?)
    }

    /// Runs an optimiser chain at a state.
    pub fn optimize(
        &self,
        state: &State,
        chain: &quasistatic_optimize::Chain,
    ) -> Result<quasistatic_optimize::ChainReport, Error> {
        Ok(quasistatic_optimize::optimize(
            &self.model,
            &self.plan,
            state,
            chain,
        )?)
    }

    /// Every unknown (internal joint forces included) of an optimisation result, with the
    /// largest relative per-part residual: the full equilibrium check of the solution.
    pub fn internal_forces(
        &self,
        state: &State,
        report: &quasistatic_optimize::ChainReport,
    ) -> Result<(Vec<(String, f64)>, f64), Error> {
        let reduced = self
            .plan
            .reduce_with(&self.model, state, &report.rolling_coefficients)?;
        let x = self.plan.recover(&reduced, &report.unknowns)?;
        let worst = self
            .plan
            .residuals(&reduced, &x)?
            .iter()
            .map(|(r, s)| r.abs() / s.max(1.0))
            .fold(0.0, f64::max);
        let names = self
            .plan
            .equations()
            .unknowns
            .iter()
            .map(|u| u.name.clone());
        Ok((names.zip(x).collect(), worst))
    }

    /// Runs a chain over many states in parallel (all cores); results keep the input order.
    pub fn optimize_batch(
        &self,
        states: &[State],
        chain: &quasistatic_optimize::Chain,
    ) -> Vec<Result<quasistatic_optimize::ChainReport, Error>> {
        use rayon::prelude::*;
        states.par_iter().map(|s| self.optimize(s, chain)).collect()
    }
}
