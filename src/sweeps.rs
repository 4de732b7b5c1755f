//! The questions asked of many models at once: a design sweep over one model's parameters
//! ([`Pipeline::sweep`]) and a comparison of several rovers ([`Pipeline::compare`]). Both ask
//! each model one [`Metric`] ([`Pipeline::answer`]) and turn its report into the columns of
//! `capability::sweep`, so that every front end prints the same numbers.

use crate::{Error, Pipeline};
use quasistatic_capability::sweep::{self, Design, Metric, Row};
use quasistatic_capability::{ClimbReport, GradeReport};
use quasistatic_optimize::{Chain, ChainReport};
use quasistatic_placement::{NamedChain, Parallelism, TraverseReport};

/// A model's report for one [`Metric`], in full.
#[derive(Debug)]
#[non_exhaustive]
pub enum Answer {
    /// Per state (by name, `None` for the defaults): the chain's report, or why the state
    /// could not be optimised.
    Optimize(Vec<(Option<String>, Result<ChainReport, Error>)>),
    /// The climbing envelope.
    Climb(ClimbReport),
    /// The gradeability.
    Gradeability(GradeReport),
    /// The traversal.
    Traverse(TraverseReport),
}

impl Answer {
    /// The answer as rows of columns (one per state for [`Answer::Optimize`], one otherwise):
    /// the columns of `capability::sweep`.
    pub fn rows(&self) -> Vec<Row> {
        let one = |values| {
            vec![Row {
                state: None,
                values,
            }]
        };
        match self {
            Answer::Optimize(per_state) => per_state
                .iter()
                .map(|(state, result)| match result {
                    Ok(report) => Row {
                        state: state.clone(),
                        values: sweep::optimize_columns(report),
                    },
                    Err(e) => Row::error(state.clone(), e.to_string()),
                })
                .collect(),
            Answer::Climb(r) => one(sweep::climb_columns(r)),
            Answer::Gradeability(r) => one(sweep::grade_columns(r)),
            Answer::Traverse(r) => one(sweep::traverse_columns(r)),
        }
    }
}

/// One design of a sweep: its parameters and its rows (an `error` column where the design
/// cannot be evaluated: its parameters do not make a valid model, the rover cannot be
/// placed...).
#[derive(Debug, Clone, serde::Serialize)]
#[non_exhaustive]
pub struct DesignReport {
    /// The parameter overrides of the design.
    pub parameters: Design,
    /// Its rows.
    pub rows: Vec<Row>,
}

/// A design sweep ([`Pipeline::sweep`]).
#[derive(Debug, Clone, serde::Serialize)]
#[non_exhaustive]
pub struct SweepReport {
    /// The metric's name.
    pub metric: &'static str,
    /// The designs, in the order given.
    pub designs: Vec<DesignReport>,
}

/// One rover of a comparison: its name, its full report and its rows.
#[derive(Debug)]
#[non_exhaustive]
pub struct Compared {
    /// The model's name.
    pub model: String,
    /// The model's largest wheel radius, m, where it can be placed.
    pub radius: Option<f64>,
    /// The full report.
    pub answer: Answer,
    /// Its rows, as a sweep prints them.
    pub rows: Vec<Row>,
}

/// A comparison of rovers ([`Pipeline::compare`]).
#[derive(Debug)]
#[non_exhaustive]
pub struct CompareReport {
    /// The chain a comparison follows (see [`NamedChain::followed`]), if any was given.
    pub followed: Option<String>,
    /// The rovers, in the order given.
    pub rovers: Vec<Compared>,
}

impl Pipeline {
    /// The same pipeline with parameters overridden (a design): the model's structure and
    /// this pipeline's plan shared, their numbers taken at the new values and every check of a
    /// value made again (see `Model::with_parameters` and `ReductionPlan::for_design`), with
    /// caches of its own.
    pub fn with_parameters(&self, parameters: &[(String, f64)]) -> Result<Pipeline, Error> {
        let model = self.model.with_parameters(parameters)?;
        Ok(match self.plan.for_design(&model) {
            Some(plan) => Pipeline::with_plan(model, plan),
            None => Pipeline::new(model),
        })
    }

    /// The model's report for `metric`, with `chains` as the strategies of the metrics that
    /// compare them (climb, traverse) and the reference chain of `chains` (else the built-in
    /// exact chain) for gradeability.
    pub fn answer(&self, metric: &Metric, chains: &[NamedChain]) -> Result<Answer, Error> {
        Ok(match metric {
            Metric::Optimize { states, chain } => Answer::Optimize(
                states
                    .iter()
                    .map(|name| (name.clone(), self.optimize_named(name.as_deref(), chain)))
                    .collect(),
            ),
            Metric::Climb(settings) => Answer::Climb(self.climb(chains, settings)?),
            Metric::Gradeability { mus } => {
                let reference = chains.iter().find(|c| c.reference);
                let exact = reference.map_or_else(Chain::exact, |c| c.chain.clone());
                Answer::Gradeability(self.grade(&exact, mus)?)
            }
            Metric::Traverse {
                terrain,
                path,
                settings,
            } => Answer::Traverse(self.traverse(terrain, path, chains, settings)?),
        })
    }

    fn optimize_named(&self, name: Option<&str>, chain: &Chain) -> Result<ChainReport, Error> {
        let mut state = self.model.state(name)?;
        self.model.close(&mut state)?;
        self.optimize(&state, chain)
    }

    /// A design sweep: for each design (parameter overrides of this pipeline's model, see
    /// [`capability::sweep::grid`](quasistatic_capability::sweep::grid)), the rows of
    /// `metric`, the designs run on the threads of `parallelism`. A design that cannot be
    /// evaluated is a row with an `error` column, not an error of the sweep; an error only
    /// for more than [`MAX_DESIGNS`](quasistatic_capability::sweep::MAX_DESIGNS) designs.
    ///
    /// ```
    /// use quasistatic::capability::sweep::{Metric, Value, grid};
    /// let p = quasistatic::Pipeline::load("models/three_wheels.ron")?;
    /// let designs = grid(&[("m_body".to_string(), vec![10.0, 30.0])])?;
    /// let metric = Metric::Gradeability { mus: vec![0.5] };
    /// let report = p.sweep(&designs, &metric, &[], &Default::default())?;
    /// assert_eq!(report.designs.len(), 2);
    /// for design in &report.designs {
    ///     let Some(Value::Number(uphill)) = design.rows[0].values.get("uphill_mu0.5") else {
    ///         panic!("no uphill slope: {:?}", design.rows)
    ///     };
    ///     assert!(*uphill > 0.0 && *uphill <= 26.57 + 0.01);
    /// }
    /// # Ok::<(), quasistatic::Error>(())
    /// ```
    pub fn sweep(
        &self,
        designs: &[Design],
        metric: &Metric,
        chains: &[NamedChain],
        parallelism: &Parallelism,
    ) -> Result<SweepReport, Error> {
        self.sweep_with_progress(designs, metric, chains, parallelism, &|| {})
    }

    /// [`Pipeline::sweep`], calling `progress` once a design is evaluated.
    pub fn sweep_with_progress(
        &self,
        designs: &[Design],
        metric: &Metric,
        chains: &[NamedChain],
        parallelism: &Parallelism,
        progress: &(dyn Fn() + Sync),
    ) -> Result<SweepReport, Error> {
        use rayon::prelude::*;
        if designs.len() > sweep::MAX_DESIGNS {
            return Err(quasistatic_capability::CapabilityError::TooMany {
                what: "designs",
                count: designs.len() as f64,
                max: sweep::MAX_DESIGNS,
            }
            .into());
        }
        let one = |parameters: &Design| {
            let rows = match self.with_parameters(parameters) {
                Ok(p) => p.rows(metric, chains),
                Err(e) => Row::errors(metric, &e.to_string()),
            };
            progress();
            DesignReport {
                parameters: parameters.clone(),
                rows,
            }
        };
        let designs = parallelism.install(|| designs.par_iter().map(one).collect());
        Ok(SweepReport {
            metric: metric.name(),
            designs,
        })
    }

    /// The rows of `metric` for this model; an error becomes the `error` column (of every
    /// state's row for [`Metric::Optimize`]).
    pub fn rows(&self, metric: &Metric, chains: &[NamedChain]) -> Vec<Row> {
        match self.answer(metric, chains) {
            Ok(answer) => answer.rows(),
            Err(e) => Row::errors(metric, &e.to_string()),
        }
    }

    /// Several rovers asked the same `metric` with the same `chains`, in order: each one's
    /// full report and its rows (what `quasistatic compare` prints). An error names the model
    /// whose analysis failed.
    ///
    /// ```
    /// use quasistatic::capability::sweep::Metric;
    /// use quasistatic::{NamedChain, Path, Pipeline, Terrain};
    /// let rovers = [
    ///     Pipeline::load("models/three_wheels.ron")?,
    ///     Pipeline::load("models/three_wheels.ron")?.with_parameters(&[("m_body".into(), 30.0)])?,
    /// ];
    /// let metric = Metric::Traverse {
    ///     terrain: Terrain::flat(),
    ///     path: Path::new(0.0, 0.2, 0.1)?,
    ///     settings: Default::default(),
    /// };
    /// let report = Pipeline::compare(&rovers, &metric, &[NamedChain::exact()])?;
    /// assert_eq!(report.followed.as_deref(), Some("exact"));
    /// for rover in &report.rovers {
    ///     assert!(rover.rows[0].values.contains_key("required_mu_exact"));
    /// }
    /// # Ok::<(), quasistatic::Error>(())
    /// ```
    pub fn compare(
        pipelines: &[Pipeline],
        metric: &Metric,
        chains: &[NamedChain],
    ) -> Result<CompareReport, Error> {
        let rovers = pipelines
            .iter()
            .map(|p| {
                let model = p.model.name().to_string();
                let answer = p.answer(metric, chains).map_err(|e| Error::Compared {
                    model: model.clone(),
                    source: Box::new(e),
                })?;
                Ok(Compared {
                    radius: p.rover().ok().map(|r| r.max_wheel_radius()),
                    rows: answer.rows(),
                    model,
                    answer,
                })
            })
            .collect::<Result<Vec<_>, Error>>()?;
        Ok(CompareReport {
            followed: NamedChain::followed(chains).map(|c| c.name.clone()),
            rovers,
        })
    }
}
