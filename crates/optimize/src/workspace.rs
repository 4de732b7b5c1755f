//! Reusable buffers for the per-state path (reduction, solution space, torque problem), so that
//! optimising state after state allocates nothing in it after the first.

use crate::chain::{ChainSettings, OptimizeError};
use crate::problem::{Problem, SlipMeasure};
use crate::stages::StageScratch;
use quasistatic_model::{Model, State};
use quasistatic_statics::{
    RecoveryScratch, ReducedSystem, ReductionPlan, ReductionWorkspace, SolutionScratch,
    SolutionSpace, StaticsError,
};

/// The per-state buffers of one thread: pass the same workspace for every state of a model
/// ([`Workspace::problem_at`], [`crate::optimize_in`]); a batch over several threads gives
/// each thread its own.
///
/// ```
/// use quasistatic_model::examples::TWO_WHEELS;
/// use quasistatic_optimize::{ChainSettings, Workspace};
/// let model = quasistatic_model::load_str(TWO_WHEELS, "two_wheels.ron")?;
/// let plan = quasistatic_statics::ReductionPlan::new(&model);
/// let mut workspace = Workspace::new();
/// for pitch in [0.0, 0.05, 0.1] {
///     let mut state = model.default_state();
///     model.set(&mut state, "pitch", pitch)?;
///     let problem = workspace.problem_at(&model, &plan, &state, &[], &ChainSettings::default())?;
///     assert_eq!(problem.dim(), 1);
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Default)]
pub struct Workspace {
    reduction: ReductionWorkspace,
    scratch: SolutionScratch,
    problem: Option<Problem>,
    /// The model fingerprint and `n_min` the constraint names were written for, and the motor
    /// limits (a design variant of a model may change them).
    names_for: Option<(u64, u64)>,
    limits_for: Vec<f64>,
    /// The verification's buffers: every unknown, and the recovery's scratch.
    full: Vec<f64>,
    recovery: RecoveryScratch,
    /// The stages' solvers.
    stages: StageScratch,
    /// True after [`Workspace::relinearise`] until the next build: the problem is not the
    /// reduced system's.
    stale: bool,
}

impl Workspace {
    /// An empty workspace; its buffers grow on the first state.
    pub fn new() -> Self {
        Workspace::default()
    }

    /// The torque problem at `state` (as [`crate::problem_at`]), built in the workspace.
    pub fn problem_at(
        &mut self,
        model: &Model,
        plan: &ReductionPlan,
        state: &State,
        rolling: &[f64],
        settings: &ChainSettings,
    ) -> Result<&Problem, OptimizeError> {
        Ok(self.build(model, plan, state, rolling, settings, None)?.0)
    }

    /// The problem and the reduced system at `state`; with `relinearise = Some(offsets)`, at
    /// the state of the last build with other rolling torques `rho N + offsets`
    /// ([`ReductionPlan::relinearise_in`]).
    pub(crate) fn build(
        &mut self,
        model: &Model,
        plan: &ReductionPlan,
        state: &State,
        rolling: &[f64],
        settings: &ChainSettings,
        relinearise: Option<&[f64]>,
    ) -> Result<(&Problem, &ReducedSystem), OptimizeError> {
        let key = (model.fingerprint(), settings.n_min.to_bits());
        let names = self.names_for != Some(key) || self.limits_for != plan.motor_limits();
        self.names_for = None;
        let reduced = match relinearise {
            Some(offsets) => {
                plan.relinearise_in(model, state, rolling, offsets, &mut self.reduction)?
            }
            None => plan.reduce_in(model, state, rolling, &mut self.reduction)?,
        };
        let unknowns = &plan.equations().unknowns()[..plan.interest()];
        let problem = self.problem.get_or_insert_with(|| {
            Problem::new(
                SolutionSpace::default(),
                &[],
                &[],
                settings.n_min,
                SlipMeasure::default(),
            )
        });
        reduced.solution_space_into(unknowns, &mut problem.space, &mut self.scratch)?;
        if !problem.space.consistent {
            // No torques balance the robot: the state is not a static equilibrium.
            return Err(StaticsError::Inconsistent {
                residual: problem.space.residual,
            }
            .into());
        }
        problem.refill(
            unknowns,
            plan.motor_limits(),
            settings.n_min,
            settings.measure,
            names,
        );
        self.names_for = Some(key);
        self.stale = false;
        self.limits_for.clear();
        self.limits_for.extend_from_slice(plan.motor_limits());
        Ok((problem, reduced))
    }

    /// The reduced system of the last [`Workspace::build`]'s state with other rolling torques
    /// `rolling_i N_i + offsets_i` (see [`ReductionPlan::relinearise_in`]), without a torque
    /// problem: until the next build, the workspace's problem is not this system's.
    pub(crate) fn relinearise(
        &mut self,
        model: &Model,
        plan: &ReductionPlan,
        state: &State,
        rolling: &[f64],
        offsets: &[f64],
    ) -> Result<&ReducedSystem, OptimizeError> {
        self.stale = true;
        Ok(plan.relinearise_in(model, state, rolling, offsets, &mut self.reduction)?)
    }

    /// The stages' buffers, taken out while a problem of this workspace is lent to them.
    pub(crate) fn take_stage_scratch(&mut self) -> StageScratch {
        std::mem::take(&mut self.stages)
    }

    /// Gives the stages' buffers back.
    pub(crate) fn put_stage_scratch(&mut self, scratch: StageScratch) {
        self.stages = scratch;
    }

    /// The problem and reduced system of the last successful [`Workspace::build`], with the
    /// verification's buffers.
    pub(crate) fn current(&mut self) -> Option<Current<'_>> {
        if self.stale {
            return None;
        }
        Some(Current {
            problem: self.problem.as_ref()?,
            reduced: self.reduction.reduced()?,
            full: &mut self.full,
            recovery: &mut self.recovery,
        })
    }
}

/// Workspaces kept for reuse by whoever optimises on several threads (a pipeline, a
/// traversal): each call borrows one for its state and gives it back, so that a batch grows
/// as many as it runs at once and allocates nothing per state after that. Nothing is kept per
/// thread; a clone starts empty.
#[derive(Debug, Default)]
pub struct WorkspacePool(std::sync::Mutex<Vec<Workspace>>);

impl Clone for WorkspacePool {
    fn clone(&self) -> Self {
        WorkspacePool::default()
    }
}

impl WorkspacePool {
    /// An empty pool.
    pub fn new() -> WorkspacePool {
        WorkspacePool::default()
    }

    /// Runs `f` with a workspace of the pool (a new one when all are in use).
    pub fn with<T>(&self, f: impl FnOnce(&mut Workspace) -> T) -> T {
        let taken = self.0.lock().ok().and_then(|mut kept| kept.pop());
        let mut workspace = taken.unwrap_or_default();
        let result = f(&mut workspace);
        // A poisoned lock (a panic elsewhere) only loses the buffers.
        if let Ok(mut kept) = self.0.lock() {
            kept.push(workspace);
        }
        result
    }
}

/// The last problem built in a [`Workspace`], and buffers to verify its solution in.
pub(crate) struct Current<'a> {
    pub problem: &'a Problem,
    pub reduced: &'a ReducedSystem,
    pub full: &'a mut Vec<f64>,
    pub recovery: &'a mut RecoveryScratch,
}
