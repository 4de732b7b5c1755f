//! Optimiser chains: stages with a branch rule, as data (RON) or built in code, and the run that
//! turns a state into torques, forces, ratios and a trace.

use crate::problem::{Problem, SlipMeasure};
use crate::stages::{
    ChainState, EqualTorques, EqualTorquesSettings, Exact, ExactSettings, FixedPoint,
    FixedPointSettings, Gradient, GradientSettings, MinTorque, MinTorqueSettings, Simplex,
    SimplexSettings, SlipMargin, SlipMarginSettings, Stage, StageError, StageReport, StageStatus,
};
use quasistatic_model::{Model, State};
use quasistatic_statics::{ReductionPlan, StaticsError};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Errors of the optimisation stage (bad chains and settings, unusable states); infeasibility is
/// a result, not an error.
#[derive(Debug, thiserror::Error)]
pub enum OptimizeError {
    /// A chain file could not be read or parsed.
    #[error("{file}:{line}:{column}: {message}")]
    ChainFile {
        /// File.
        file: String,
        /// Line.
        line: usize,
        /// Column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// Invalid settings.
    #[error("invalid optimiser settings: {0}")]
    Settings(String),
    /// A stage refused its settings.
    #[error(transparent)]
    Stage(#[from] StageError),
    /// The state or the reduction failed.
    #[error(transparent)]
    Statics(#[from] StaticsError),
    /// The model has no motor to optimise.
    #[error("model `{0}` has no motors: there are no torques to optimise")]
    NoMotors(String),
}

/// When a step runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Condition {
    /// Always.
    #[default]
    Always,
    /// When the current point satisfies the constraints.
    IfValid,
    /// When no valid point is known yet.
    IfInvalid,
}

/// A built-in stage with its settings, as written in a chain file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum StageSpec {
    /// Equal torques.
    EqualTorques(#[serde(default)] EqualTorquesSettings),
    /// Fixed point (Fig. 8).
    FixedPoint(#[serde(default)] FixedPointSettings),
    /// Simplex (maximise the sum of normal forces).
    Simplex(#[serde(default)] SimplexSettings),
    /// Gradient descent.
    Gradient(#[serde(default)] GradientSettings),
    /// Certified global optimum.
    Exact(#[serde(default)] ExactSettings),
    /// Minimum total torque under a slip bound.
    MinTorque(#[serde(default)] MinTorqueSettings),
    /// Largest slip margin for a known friction coefficient.
    SlipMargin(#[serde(default)] SlipMarginSettings),
}

impl StageSpec {
    /// Checks the stage's settings.
    pub fn validate(&self) -> Result<(), OptimizeError> {
        let (name, result) = match self {
            StageSpec::EqualTorques(_) | StageSpec::Simplex(_) => return Ok(()),
            StageSpec::FixedPoint(s) => ("FixedPoint", s.validate()),
            StageSpec::Gradient(s) => ("Gradient", s.validate()),
            StageSpec::Exact(s) => ("Exact", s.validate()),
            StageSpec::MinTorque(s) => ("MinTorque", s.validate()),
            StageSpec::SlipMargin(s) => ("SlipMargin", s.validate()),
        };
        result.map_err(|m| OptimizeError::Settings(format!("stage {name}: {m}")))
    }

    fn build(&self) -> Box<dyn Stage> {
        match self {
            StageSpec::EqualTorques(s) => Box::new(EqualTorques(s.clone())),
            StageSpec::FixedPoint(s) => Box::new(FixedPoint(s.clone())),
            StageSpec::Simplex(s) => Box::new(Simplex(s.clone())),
            StageSpec::Gradient(s) => Box::new(Gradient(s.clone())),
            StageSpec::Exact(s) => Box::new(Exact(s.clone())),
            StageSpec::MinTorque(s) => Box::new(MinTorque(s.clone())),
            StageSpec::SlipMargin(s) => Box::new(SlipMargin(s.clone())),
        }
    }
}

/// One step of a chain file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StepSpec {
    /// The stage.
    pub stage: StageSpec,
    /// When it runs.
    #[serde(default)]
    pub when: Condition,
}

/// Rolling-resistance iteration settings.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RollingSettings {
    /// Largest number of re-linearisations of the Hertz-Foeppl torque.
    pub iterations: usize,
    /// Stop when the normal forces change by less than this (relative).
    pub tolerance: f64,
}

impl Default for RollingSettings {
    fn default() -> Self {
        RollingSettings {
            iterations: 20,
            tolerance: 1e-8,
        }
    }
}

/// Settings shared by a chain's stages.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ChainSettings {
    /// Smallest admissible normal force, N (default 0.01).
    pub n_min: f64,
    /// The slip measure.
    pub measure: SlipMeasure,
    /// Also compute the certified optimum as the reference of the report (default true).
    pub reference: bool,
    /// Rolling resistance iteration.
    pub rolling: RollingSettings,
}

impl Default for ChainSettings {
    fn default() -> Self {
        ChainSettings {
            n_min: 0.01,
            measure: SlipMeasure::Traction,
            reference: true,
            rolling: RollingSettings::default(),
        }
    }
}

impl ChainSettings {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), OptimizeError> {
        if !(self.n_min > 0.0 && self.n_min.is_finite()) {
            return Err(OptimizeError::Settings(format!(
                "n_min is {}, it must be a positive number of newtons",
                self.n_min
            )));
        }
        if self.rolling.iterations == 0 || !(self.rolling.tolerance > 0.0) {
            return Err(OptimizeError::Settings(
                "rolling.iterations must be at least 1 and rolling.tolerance positive".into(),
            ));
        }
        Ok(())
    }
}

/// A chain as written in a RON file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "Chain")]
pub struct ChainSpec {
    /// Steps in order.
    pub stages: Vec<StepSpec>,
    /// Shared settings.
    #[serde(default)]
    pub settings: ChainSettings,
}

/// A runnable chain.
pub struct Chain {
    /// Steps.
    pub steps: Vec<(Box<dyn Stage>, Condition)>,
    /// Settings.
    pub settings: ChainSettings,
}

impl std::fmt::Debug for Chain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names: Vec<String> = self
            .steps
            .iter()
            .map(|(s, c)| format!("{}({c:?})", s.name()))
            .collect();
        f.debug_struct("Chain")
            .field("steps", &names)
            .field("settings", &self.settings)
            .finish()
    }
}

impl Chain {
    /// The paper's chain (Fig. 7): equal torques; if valid, fixed point; else simplex; then
    /// gradient.
    pub fn paper() -> Chain {
        Chain::from_spec(&ChainSpec::paper())
    }

    /// Only the certified global optimum.
    pub fn exact() -> Chain {
        Chain::from_spec(&ChainSpec {
            stages: vec![StepSpec {
                stage: StageSpec::Exact(ExactSettings::default()),
                when: Condition::Always,
            }],
            settings: ChainSettings::default(),
        })
    }

    /// A chain that runs `stages` one after the other, each always, with default settings.
    pub fn of(stages: Vec<StageSpec>) -> Chain {
        Chain::from_spec(&ChainSpec {
            stages: stages
                .into_iter()
                .map(|stage| StepSpec {
                    stage,
                    when: Condition::Always,
                })
                .collect(),
            settings: ChainSettings::default(),
        })
    }

    /// Builds a chain from its file form.
    pub fn from_spec(spec: &ChainSpec) -> Chain {
        Chain {
            steps: spec
                .stages
                .iter()
                .map(|s| (s.stage.build(), s.when))
                .collect(),
            settings: spec.settings.clone(),
        }
    }

    /// Parses a chain file (RON); `file` names it in errors.
    pub fn from_ron(text: &str, file: &str) -> Result<Chain, OptimizeError> {
        let spec: ChainSpec = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .from_str(text)
            .map_err(|e| OptimizeError::ChainFile {
                file: file.into(),
                line: e.span.start.line,
                column: e.span.start.col,
                message: format!("{}; the stages are EqualTorques, FixedPoint, Simplex, Gradient, Exact, MinTorque, SlipMargin", e.code),
            })?;
        if spec.stages.is_empty() {
            return Err(OptimizeError::ChainFile {
                file: file.into(),
                line: 1,
                column: 1,
                message: "the chain has no stages".into(),
            });
        }
        spec.settings.validate()?;
        for step in &spec.stages {
            step.stage.validate()?;
        }
        Ok(Chain::from_spec(&spec))
    }

    /// Adds a stage of your own.
    pub fn push(&mut self, stage: Box<dyn Stage>, when: Condition) -> &mut Self {
        self.steps.push((stage, when));
        self
    }
}

impl ChainSpec {
    /// The paper's chain in file form.
    pub fn paper() -> ChainSpec {
        ChainSpec {
            stages: vec![
                StepSpec {
                    stage: StageSpec::EqualTorques(Default::default()),
                    when: Condition::Always,
                },
                StepSpec {
                    stage: StageSpec::FixedPoint(Default::default()),
                    when: Condition::IfValid,
                },
                StepSpec {
                    stage: StageSpec::Simplex(Default::default()),
                    when: Condition::IfInvalid,
                },
                StepSpec {
                    stage: StageSpec::Gradient(Default::default()),
                    when: Condition::Always,
                },
            ],
            settings: ChainSettings::default(),
        }
    }
}

/// Overall outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ChainStatus {
    /// A valid solution was found.
    Solved,
    /// No torques satisfy the limits and positive normal forces.
    Infeasible,
    /// No stage produced a valid solution although one exists.
    Failed,
}

/// Forces at one wheel.
#[derive(Debug, Clone, Serialize)]
pub struct ContactReport {
    /// Wheel part.
    pub wheel: String,
    /// Contact.
    pub contact: String,
    /// Normal force.
    pub normal: f64,
    /// Traction.
    pub tangential: f64,
    /// Lateral force, where carried.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lateral: Option<f64>,
    /// Slip ratio.
    pub ratio: f64,
    /// Linear rolling-resistance coefficient used (torque `-rho N`), if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rolling_coefficient: Option<f64>,
}

/// Why a problem is infeasible.
#[derive(Debug, Clone, Serialize)]
pub struct Infeasibility {
    /// Smallest possible largest relative violation.
    pub least_violation: f64,
    /// Constraints that bind at the least violation.
    pub binding: Vec<String>,
    /// Torques at the least violation.
    pub torques: Vec<(String, f64)>,
}

/// Rolling-resistance iteration outcome.
#[derive(Debug, Clone, Serialize)]
pub struct RollingReport {
    /// Re-linearisations done.
    pub iterations: usize,
    /// Largest relative change of a normal force in the last one.
    pub change: f64,
    /// Final alpha per contact (the square root of its normal force).
    pub alpha: Vec<(String, f64)>,
}

/// The result of a chain run.
#[derive(Debug, Clone, Serialize)]
pub struct ChainReport {
    /// Outcome.
    pub status: ChainStatus,
    /// `f` of the chosen solution.
    pub max_ratio: f64,
    /// Torques per motor joint.
    pub torques: Vec<(String, f64)>,
    /// Forces per wheel.
    pub contacts: Vec<ContactReport>,
    /// Stage trace.
    pub stages: Vec<StageReport>,
    /// Certified optimum `[lower, upper]`, when computed.
    pub reference: Option<(f64, f64)>,
    /// The unknowns of interest `U` of the chosen solution (in the reduced system's order).
    pub unknowns: Vec<f64>,
    /// Why it is infeasible, when it is.
    pub infeasibility: Option<Infeasibility>,
    /// Rolling resistance, when the model has it.
    pub rolling: Option<RollingReport>,
    /// Rolling coefficients used for the final reduction (pass to `reduce_with` to recover the
    /// internal forces of this solution).
    #[serde(skip)]
    pub rolling_coefficients: Vec<f64>,
}

fn run_chain(
    problem: &Problem,
    chain: &Chain,
) -> Result<(ChainState, Vec<StageReport>), OptimizeError> {
    let mut state = ChainState::default();
    let mut reports = Vec::new();
    for (stage, when) in &chain.steps {
        let run = match when {
            Condition::Always => true,
            Condition::IfValid => state.current_valid,
            Condition::IfInvalid => !state.current_valid,
        };
        if !run {
            reports.push(StageReport::new(
                stage.name(),
                StageStatus::Skipped,
                format!("condition {when:?} does not hold"),
            ));
            continue;
        }
        let t = Instant::now();
        let mut r = stage.run(problem, &mut state)?;
        r.micros = t.elapsed().as_secs_f64() * 1e6;
        reports.push(r);
    }
    if chain.settings.reference && state.reference.is_none() {
        let t = Instant::now();
        let mut tmp = state.clone();
        let mut r = Exact::default().run(problem, &mut tmp)?;
        r.micros = t.elapsed().as_secs_f64() * 1e6;
        r.name = "exact (reference)".into();
        state.reference = tmp.reference;
        reports.push(r);
    }
    Ok((state, reports))
}

/// Least-violation analysis: minimise the largest relative violation `t` of all constraints.
fn infeasibility(problem: &Problem) -> Option<Infeasibility> {
    let d = problem.dim;
    let mut lp = crate::conic::ConicProgram::new(d + 1, {
        let mut q = vec![0.0; d + 1];
        q[d] = 1.0;
        q
    });
    for c in &problem.constraints {
        let mut a = c.a.clone();
        a.push(-c.scale.max(1e-12));
        lp.inequalities.push((a, c.b));
    }
    for k in 0..d {
        for s in [1.0, -1.0] {
            let mut a = vec![0.0; d + 1];
            a[k] = s;
            lp.inequalities.push((a, 1e6));
        }
    }
    let sol = lp.solve();
    if sol.status != crate::conic::ConicStatus::Solved {
        return None;
    }
    let z = &sol.x[..d];
    let binding = problem
        .constraints
        .iter()
        .zip(&sol.inequality_duals)
        .filter(|&(_, &dual)| dual > 1e-7)
        .map(|(c, _)| c.name.clone())
        .collect();
    Some(Infeasibility {
        least_violation: sol.x[d].max(0.0),
        binding,
        torques: problem
            .motors
            .iter()
            .map(|m| (m.joint.clone(), m.torque.at(z)))
            .collect(),
    })
}

/// Builds the torque problem of a model at a state, with given rolling coefficients.
pub fn problem_at(
    model: &Model,
    plan: &ReductionPlan,
    state: &State,
    rolling: &[f64],
    settings: &ChainSettings,
) -> Result<Problem, OptimizeError> {
    let reduced = plan.reduce_with(model, state, rolling)?;
    let unknowns = &plan.equations().unknowns[..plan.interest()];
    let space = reduced.solution_space(unknowns)?;
    if !space.consistent {
        // No torques balance the robot: the state is not a static equilibrium.
        return Err(StaticsError::Inconsistent {
            residual: space.residual,
        }
        .into());
    }
    Ok(Problem::new(
        space,
        unknowns,
        plan.motor_limits(),
        settings.n_min,
        settings.measure,
    ))
}

/// Runs `chain` on `model` at `state`.
///
/// When the model's contacts give rolling-resistance data, the Hertz-Foeppl torque
/// `M_r = 0.15 sqrt(R N^3 / (l E))` is linearised as `rho N` with
/// `rho = alpha 0.15 sqrt(R / (l E))`, `alpha = sqrt(N)` at the current solution, and the chain
/// is re-run until the normal forces settle.
pub fn optimize(
    model: &Model,
    plan: &ReductionPlan,
    state: &State,
    chain: &Chain,
) -> Result<ChainReport, OptimizeError> {
    chain.settings.validate()?;
    if model.motors().next().is_none() {
        return Err(OptimizeError::NoMotors(model.name.clone()));
    }
    // Per contact with rolling, its base coefficient 0.15 sqrt(R / (l E)), E = 2 E1 E2 / (E1 + E2).
    let rolling_base: Vec<(String, f64, usize)> = plan
        .rolling_data()
        .iter()
        .map(|r| {
            let e = 2.0 * r.wheel_modulus * r.ground_modulus / (r.wheel_modulus + r.ground_modulus);
            (
                r.contact.clone(),
                0.15 * (r.radius / (r.contact_length * e)).sqrt(),
                r.normal_col,
            )
        })
        .collect();
    let mut rho = vec![0.0; rolling_base.len()];
    let mut rolling_report = None;
    let mut outcome;
    let mut iterations = 0;
    loop {
        let problem = problem_at(model, plan, state, &rho, &chain.settings)?;
        let (cs, reports) = run_chain(&problem, chain)?;
        iterations += 1;
        outcome = (problem, cs, reports);
        if rolling_base.is_empty() {
            break;
        }
        let Some(z) = outcome
            .1
            .current
            .as_ref()
            .filter(|_| outcome.1.current_valid)
        else {
            break;
        };
        let u = outcome.0.unknowns(z);
        let next: Vec<f64> = rolling_base
            .iter()
            .map(|(_, base, col)| base * u[*col].max(0.0).sqrt())
            .collect();
        let change = rolling_base
            .iter()
            .zip(next.iter().zip(&rho))
            .map(|((_, base, _), (a, b))| {
                if *base > 0.0 {
                    ((a / base).powi(2) - (b / base).powi(2)).abs() / (a / base).powi(2).max(1e-12)
                } else {
                    0.0
                }
            })
            .fold(0.0, f64::max);
        let done = iterations > 1 && change <= chain.settings.rolling.tolerance;
        rolling_report = Some(RollingReport {
            iterations,
            change,
            alpha: rolling_base
                .iter()
                .zip(&next)
                .map(|((name, base, _), r)| (name.clone(), r / base))
                .collect(),
        });
        if done || iterations >= chain.settings.rolling.iterations {
            break;
        }
        rho = next;
    }
    let (problem, cs, reports) = outcome;
    let (status, z, infeasible) = match (&cs.current, cs.current_valid) {
        (Some(z), true) => (ChainStatus::Solved, Some(z.clone()), None),
        _ => {
            let inf = infeasibility(&problem);
            let really_infeasible = inf.as_ref().is_some_and(|i| i.least_violation > 1e-9)
                || reports.iter().any(|r| r.status == StageStatus::Infeasible);
            if really_infeasible {
                (ChainStatus::Infeasible, cs.current.clone(), inf)
            } else {
                (ChainStatus::Failed, cs.current.clone(), inf)
            }
        }
    };
    let z = z.unwrap_or_else(|| vec![0.0; problem.dim]);
    let u = problem.unknowns(&z);
    let contacts = problem
        .wheels
        .iter()
        .enumerate()
        .map(|(i, w)| ContactReport {
            wheel: w.part.clone(),
            contact: w.contact.clone(),
            normal: w.normal.at(&z),
            tangential: w.tangential.at(&z),
            lateral: w.lateral.as_ref().map(|l| l.at(&z)),
            ratio: problem.ratio(i, &z),
            rolling_coefficient: rolling_base
                .iter()
                .position(|(n, _, _)| *n == w.contact)
                .map(|k| rho[k]),
        })
        .collect();
    Ok(ChainReport {
        status,
        max_ratio: problem.objective(&z),
        torques: problem
            .motors
            .iter()
            .map(|m| (m.joint.clone(), m.torque.at(&z)))
            .collect(),
        contacts,
        stages: reports,
        reference: cs.reference,
        unknowns: u,
        infeasibility: infeasible,
        rolling: rolling_report,
        rolling_coefficients: rho,
    })
}
