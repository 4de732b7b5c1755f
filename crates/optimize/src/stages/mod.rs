//! The optimiser stages: the paper's (equal torques, fixed point, simplex, gradient) and the
//! certified exact optimum, minimum torque and largest slip margin, one file each; this file
//! holds what they share (reports, the chain state, the [`Stage`] contract).

mod equal_torques;
mod exact;
mod fixed_point;
mod gradient;
mod level;
mod min_torque;
mod rows;
pub(crate) mod simplex;
mod slip_margin;

pub use equal_torques::{EqualTorques, EqualTorquesSettings};
pub use exact::{Exact, ExactSettings};
pub use fixed_point::{FixedPoint, FixedPointSettings};
pub use gradient::{Gradient, GradientSettings};
pub use level::LpBackend;
pub use min_torque::{MinTorque, MinTorqueSettings};
pub(crate) use rows::Z_BOX;
pub use rows::constraint_rows;
pub use simplex::{Simplex, SimplexSettings};
pub use slip_margin::{SlipMargin, SlipMarginSettings};

use crate::problem::Problem;
use quasistatic_statics::LeastSquares;
use serde::{Deserialize, Serialize};

/// How a stage ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum StageStatus {
    /// Produced a solution that satisfies every constraint.
    Solved,
    /// Produced a solution that violates a constraint (torque limit or positive normal force).
    Invalid,
    /// No torques satisfy the constraints.
    Infeasible,
    /// The iteration blew up or left the region where the normal forces are positive.
    Diverged,
    /// Stopped at its iteration limit.
    IterationLimit,
    /// Not run (its condition did not hold, or it had no start).
    Skipped,
    /// The solver failed numerically.
    Failed,
}

impl StageStatus {
    /// The status's word, as serialised (`solved`, `invalid`, `iteration_limit`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            StageStatus::Solved => "solved",
            StageStatus::Invalid => "invalid",
            StageStatus::Infeasible => "infeasible",
            StageStatus::Diverged => "diverged",
            StageStatus::IterationLimit => "iteration_limit",
            StageStatus::Skipped => "skipped",
            StageStatus::Failed => "failed",
        }
    }
}

impl std::fmt::Display for StageStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.as_str())
    }
}

/// What one stage reports.
#[derive(Debug, Clone, Serialize)]
#[non_exhaustive]
pub struct StageReport {
    /// Stage name.
    pub name: String,
    /// Status.
    pub status: StageStatus,
    /// `f` at the stage's result, if it produced one.
    pub objective: Option<f64>,
    /// Iterations (solver calls for the conic stages).
    pub iterations: usize,
    /// Wall time, microseconds.
    pub micros: f64,
    /// A remark (why it stopped, what it measured).
    pub note: String,
    /// Certificate of the global optimum, from the exact stage.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub certificate: Option<Certificate>,
    /// The stage's point, if any.
    #[serde(skip)]
    pub point: Option<Vec<f64>>,
}

impl StageReport {
    /// A report with no point.
    pub fn new(name: &str, status: StageStatus, note: impl Into<String>) -> Self {
        StageReport {
            name: name.into(),
            status,
            objective: None,
            iterations: 0,
            micros: 0.0,
            note: note.into(),
            certificate: None,
            point: None,
        }
    }

    /// A report with a point, its status following from validity.
    pub fn with_point(
        name: &str,
        problem: &Problem,
        z: Vec<f64>,
        iterations: usize,
        note: impl Into<String>,
    ) -> Self {
        let valid = problem.is_valid(&z);
        let f = problem.objective(&z);
        StageReport {
            name: name.into(),
            status: if valid {
                StageStatus::Solved
            } else {
                StageStatus::Invalid
            },
            objective: f.is_finite().then_some(f),
            iterations,
            micros: 0.0,
            note: note.into(),
            certificate: None,
            point: Some(z),
        }
    }
}

/// Errors a stage raises (bad settings, or a failure of a user stage's own machinery); "no
/// solution" is a status, not an error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StageError {
    /// Invalid settings.
    #[error("stage `{stage}`: {source}")]
    Settings {
        /// Stage.
        stage: String,
        /// What is wrong.
        #[source]
        source: SettingError,
    },
    /// Any other error of a stage (for stages of your own: an I/O error, a solver of yours).
    #[error("stage `{stage}`: {source}")]
    Other {
        /// Stage.
        stage: String,
        /// The cause.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

impl StageError {
    /// Wraps an error of a stage of your own.
    pub fn other(
        stage: impl Into<String>,
        source: impl Into<Box<dyn std::error::Error + Send + Sync>>,
    ) -> Self {
        StageError::Other {
            stage: stage.into(),
            source: source.into(),
        }
    }
}

/// Bounds on the global optimum of the slip measure: `lower <= min f <= upper`, with `upper` the
/// value at a valid point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Certificate {
    /// A value no point can go below.
    pub lower: f64,
    /// The value at the best valid point found.
    pub upper: f64,
    /// True only when every solve behind the bounds succeeded to full accuracy and the gap meets
    /// the tolerance; a bound from a reduced-accuracy solve ("almost solved") or an unconverged
    /// linearisation is reported with `certified: false` and says why in `note`.
    pub certified: bool,
    /// Why it is not certified, or what it certifies (for example the problem linearised at
    /// the solution's normal forces, with rolling resistance).
    #[serde(skip_serializing_if = "String::is_empty")]
    pub note: String,
    /// The dual solutions behind `lower`, which the chain checks against the reduced system
    /// in the original unknowns before it reports the certificate ([`crate::certify`]): the
    /// reported lower bound is the best they prove, and a positive lower bound without one is
    /// not reported.
    #[serde(skip)]
    pub duals: Vec<crate::dual::LevelDual>,
}

impl Certificate {
    /// `(lower, upper)`.
    pub fn bounds(&self) -> (f64, f64) {
        (self.lower, self.upper)
    }

    /// True when `value` lies within the bounds, up to `tolerance` (relative to the bounds).
    pub fn brackets(&self, value: f64, tolerance: f64) -> bool {
        let slack = tolerance * self.upper.abs().max(1.0);
        value >= self.lower - slack && value <= self.upper + slack
    }
}

/// What the chain carries between stages: the current point and the certificate.
///
/// A stage reads it and returns its own point in [`StageReport::point`]; the chain, not the
/// stage, checks that point against the constraints and decides whether it becomes current.
/// So a stage cannot make an invalid point current or call it valid.
#[derive(Debug, Clone, Default)]
pub struct ChainState {
    pub(crate) current: Option<Vec<f64>>,
    pub(crate) current_valid: bool,
    /// The objective at `current` (kept with it, so that a comparison costs one evaluation).
    pub(crate) current_objective: f64,
    pub(crate) reference: Option<Certificate>,
}

impl ChainState {
    /// The current point `z` (the best valid one so far, or the latest when none is valid).
    pub fn current(&self) -> Option<&[f64]> {
        self.current.as_deref()
    }

    /// True when the current point satisfies the constraints (checked by the chain).
    pub fn current_valid(&self) -> bool {
        self.current_valid
    }

    /// The valid current point, if there is one.
    pub fn valid_point(&self) -> Option<&[f64]> {
        self.current.as_deref().filter(|_| self.current_valid)
    }

    /// The certificate of the global optimum, once the exact stage has run.
    pub fn reference(&self) -> Option<&Certificate> {
        self.reference.as_ref()
    }

    /// A state whose current point is `z`, its validity checked against `problem`.
    pub fn starting_at(problem: &Problem, z: Vec<f64>) -> ChainState {
        let current_valid = problem.is_valid(&z);
        ChainState {
            current_objective: problem.objective(&z),
            current: Some(z),
            current_valid,
            reference: None,
        }
    }
}

/// A stage of an optimiser chain. Implement it to add your own.
///
/// The contract: `run` reads the chain's [`ChainState`] (its current point, the certificate)
/// and returns a [`StageReport`]; a stage that found a point puts it in
/// [`StageReport::point`] (build the report with [`StageReport::with_point`], which sets the
/// status from the point's validity). The chain then re-checks the point itself: a point that
/// violates a constraint is never made current as valid, whatever status the stage claimed,
/// and a claimed `solved` with an invalid point is reported as `invalid`. "No solution" is a
/// [`StageStatus`], not an error; return `Err` only for bad settings.
///
/// ```
/// use quasistatic_optimize::{
///     Chain, ChainState, Condition, Problem, Stage, StageError, StageReport, StageScratch,
/// };
///
/// /// Starts from zero torque perturbation: `z = 0`.
/// struct Zero;
///
/// impl Stage for Zero {
///     fn name(&self) -> &str {
///         "zero"
///     }
///     fn run(
///         &self,
///         problem: &Problem,
///         _state: &ChainState,
///         _scratch: &mut StageScratch,
///     ) -> Result<StageReport, StageError> {
///         Ok(StageReport::with_point(self.name(), problem, vec![0.0; problem.dim()], 0, "z = 0"))
///     }
/// }
///
/// let mut chain = Chain::paper();
/// chain.push(Zero, Condition::Always);
/// # let _ = chain;
/// ```
pub trait Stage: Send + Sync {
    /// Name shown in reports.
    fn name(&self) -> &str;
    /// Runs on `problem`, reading `state`, in the buffers of `scratch` (lent by the chain's
    /// runner, kept from state to state; a stage of one's own may ignore it); returns the
    /// stage's report with its point, if any.
    fn run(
        &self,
        problem: &Problem,
        state: &ChainState,
        scratch: &mut StageScratch,
    ) -> Result<StageReport, StageError>;
}

/// The buffers the built-in stages work in: the chain's runner keeps one in its
/// [`crate::Workspace`] and lends it to every stage, so that a chain allocates nothing in its
/// solvers after the first state, and nothing is kept per thread behind the caller's back. A
/// stage that runs another passes it on; where two need the same buffer at once, the inner
/// one works in fresh buffers.
#[derive(Debug, Default)]
pub struct StageScratch {
    pub(crate) min_norm: MinNormSolver,
    pub(crate) gradient: gradient::Buffers,
    pub(crate) level: level::LevelSolver,
    /// Set by the runner when the problem re-linearises the one before (rolling resistance):
    /// where the exact stage starts when it is valid, its LPs warm-started with the last
    /// working set.
    pub(crate) relinearised: Option<Relinearised>,
    /// Set by the runner when the problem is a linearisation that cannot be the answer (the
    /// first of a rolling-resistance iteration, or a tangent one): its optimum only says where
    /// the next is made, so the exact stage skips the bounds that only certify it.
    pub(crate) provisional: bool,
}

/// The start of a re-linearised problem (see [`StageScratch::relinearised`]).
#[derive(Debug)]
pub(crate) struct Relinearised {
    /// The point, in this problem's coordinates.
    pub(crate) point: Vec<f64>,
    /// True when the point is this problem's optimum itself (the rolling iteration's Newton
    /// step solved it), not only the previous problem's optimum near it: the exact stage then
    /// tries to certify it before any Dinkelbach LP.
    pub(crate) optimal: bool,
}

impl StageScratch {
    /// Empty buffers; they grow on the first state.
    pub fn new() -> StageScratch {
        StageScratch::default()
    }
}

/// Accepts a stage's point into the chain state, after checking it: a valid point replaces an
/// invalid current one or a worse valid one; an invalid point is kept only while nothing valid
/// is known. The report's status is corrected when the stage claimed more than its point is.
pub(crate) fn accept(problem: &Problem, state: &mut ChainState, report: &mut StageReport) {
    let Some(z) = &report.point else { return };
    let valid = problem.is_valid(z);
    if !valid && report.status == StageStatus::Solved {
        report.status = StageStatus::Invalid;
        if !report.note.is_empty() {
            report.note.push_str("; ");
        }
        let (_, names) = problem.violation(z);
        report.note.push_str(&format!(
            "the chain found its point invalid: violates {}",
            if names.is_empty() {
                "a constraint (non-finite value)".to_string()
            } else {
                names.join(", ")
            }
        ));
    }
    if matches!(
        report.status,
        StageStatus::Diverged | StageStatus::Failed | StageStatus::Skipped
    ) {
        return;
    }
    let f = problem.objective(z);
    let better = match (&state.current, state.current_valid) {
        (None, _) => true,
        (Some(_), false) => valid || f <= state.current_objective,
        (Some(_), true) => valid && f <= state.current_objective,
    };
    if better {
        state.current = Some(z.clone());
        state.current_valid = valid;
        state.current_objective = f;
    }
}

/// Least squares for one small (possibly under- or over-determined) matrix and several
/// right-hand sides, the matrix factored once; NaN when the data are not finite.
/// A [`StageScratch`] keeps one, whose buffers are reused from state to state.
#[derive(Debug, Default)]
pub(crate) struct MinNormSolver {
    d: usize,
    /// False when there is nothing to factor (no rows, no unknowns) or the rows are not
    /// finite.
    factored: bool,
    factor: LeastSquares,
    finite: bool,
}

impl MinNormSolver {
    /// Factors the matrix of `rows` (each at least `d` entries) in this solver's buffers.
    pub(crate) fn refactor<'a, I>(&mut self, rows: I, d: usize)
    where
        I: IntoIterator<Item = &'a [f64]>,
        I::IntoIter: ExactSizeIterator + Clone,
    {
        let rows = rows.into_iter();
        self.d = d;
        self.finite = rows.clone().flatten().all(|x| x.is_finite());
        self.factored = d > 0 && rows.len() > 0 && self.finite;
        if self.factored {
            self.factor.refactor(rows, d);
        }
    }

    /// The solution for `rhs` into `x` (resized to the number of unknowns): zeros without
    /// rows, NaN when the data are not finite.
    pub(crate) fn solve_into(&mut self, rhs: &[f64], x: &mut Vec<f64>) {
        x.clear();
        if !self.finite || rhs.iter().any(|v| !v.is_finite()) {
            x.resize(self.d, f64::NAN);
            return;
        }
        x.resize(self.d, 0.0);
        if self.factored {
            self.factor.solve(rhs, x);
        }
    }
}

/// A setting outside its range: which one, its value and what it must be.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{setting} is {value}, it must be {expected}")]
pub struct SettingError {
    /// The setting (`tolerance`, `n_min`, ...).
    pub setting: &'static str,
    /// Its value.
    pub value: f64,
    /// What it must be (`positive`, `at least 1`, ...).
    pub expected: &'static str,
}

impl SettingError {
    /// `Ok` when `ok`, else the error of `setting` at `value`.
    pub fn check(
        ok: bool,
        setting: &'static str,
        value: f64,
        expected: &'static str,
    ) -> Result<(), SettingError> {
        if ok {
            Ok(())
        } else {
            Err(SettingError {
                setting,
                value,
                expected,
            })
        }
    }
}

impl SettingError {
    /// `value` must be positive.
    pub fn positive(setting: &'static str, value: f64) -> Result<(), SettingError> {
        SettingError::check(value > 0.0, setting, value, "positive")
    }

    /// A count that must be at least 1.
    pub fn at_least_one(setting: &'static str, count: usize) -> Result<(), SettingError> {
        SettingError::check(count >= 1, setting, count as f64, "at least 1")
    }
}

/// The settings of a stage: checked when a chain is built and again before the stage runs.
pub trait StageSettings {
    /// Checks the settings; the error says which value is wrong and what it must be.
    fn validate(&self) -> Result<(), SettingError> {
        Ok(())
    }

    /// [`StageSettings::validate`] as a stage error naming `stage`.
    fn check(&self, stage: &str) -> Result<(), StageError> {
        self.validate().map_err(|source| StageError::Settings {
            stage: stage.into(),
            source,
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::MinNormSolver;

    #[test]
    fn a_min_norm_solver_refactors_and_flags_data_that_are_not_finite() {
        // x + y = 2, x - y = 0 -> (1, 1); refactored, 2x = 4 -> 2.
        let mut solver = MinNormSolver::default();
        let (mut outer, mut inner) = (Vec::new(), Vec::new());
        solver.refactor([1.0, 1.0, 1.0, -1.0].chunks_exact(2), 2);
        solver.solve_into(&[2.0, 0.0], &mut outer);
        assert!(
            (outer[0] - 1.0).abs() < 1e-12 && (outer[1] - 1.0).abs() < 1e-12,
            "{outer:?}"
        );
        solver.refactor([[2.0].as_slice()], 1);
        solver.solve_into(&[4.0], &mut inner);
        assert!((inner[0] - 2.0).abs() < 1e-12, "{inner:?}");
        // Not finite: NaN, whatever the solver held before.
        solver.refactor([[f64::NAN, 1.0].as_slice()], 2);
        solver.solve_into(&[1.0], &mut outer);
        assert!(outer.iter().all(|x| x.is_nan()));
    }
}
