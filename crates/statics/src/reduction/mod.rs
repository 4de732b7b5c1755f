//! Elimination of the internal reactions: from the per-part equations to `M U = R`.
//!
//! The elimination follows the spanning tree of the part graph and is, in effect, the principle
//! of virtual work. Walking from the leaves to the root, the wrench balance of each subtree is
//! accumulated (shifting moments to the subtree root's reference point). Summing a child's
//! balance into its parent's cancels the reactions of the joint between them exactly, and the
//! child's balance projected on each free axis of that joint (the joint's free twists, which do
//! no work against its reactions) is one reduced equation: for a pin, the moment of everything
//! beyond it about its axis. The root keeps its 6 (3) equations of global balance. Joints that
//! close loops (chords) stay as unknowns in the reduced rows; each connected group of them is
//! removed by a small column-pivoted Householder QR, whose rank also tells whether the loop's
//! internal forces are determinate.
//!
//! What depends only on the model (which columns live in which subtree, where each one lands
//! when merged, which rows meet which chords) is the [`ReductionPlan`], built once. Per state
//! the work is one tape evaluation, the merges and the small QRs: linear in the number of parts
//! for rovers whose subtrees have bounded width.

mod export;
mod householder;
mod numeric;
mod plan;
mod rolling;

pub use export::{GroupExport, PartExport, PlanExport, RowExport};
pub use householder::{LeastSquares, least_squares};
pub use numeric::RecoveryScratch;

use crate::equations::Equations;
use quasistatic_model::expr::Tape;
use quasistatic_model::{Model, State};
use serde::Serialize;

/// Errors of the statics stage.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StaticsError {
    /// The state is unusable (unknown variable, NaN, degenerate geometry).
    #[error(transparent)]
    Model(#[from] quasistatic_model::ModelError),
    /// A vector has the wrong length.
    #[error("{what} has {got} entries, expected {expected}")]
    Dimension {
        /// What.
        what: String,
        /// Its length.
        got: usize,
        /// The expected length.
        expected: usize,
    },
    /// The decomposition of the reduced matrix failed.
    #[error(
        "the singular value decomposition of the reduced {rows}x{cols} matrix did not converge"
    )]
    Decomposition {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// A plan or reduced system was used with a model other than the one it was built for.
    #[error(
        "this {what} was built for model `{planned}`, not for model `{given}` (or for another version of it)"
    )]
    WrongModel {
        /// What was misused.
        what: &'static str,
        /// The model it was built for.
        planned: String,
        /// The model it was used with.
        given: String,
    },
    /// No torques satisfy the equations (the reduced system is inconsistent).
    #[error(
        "no torques balance the robot in this state (|M U - R| = {residual:.3e}): it is not a static equilibrium, for instance a part that would tip or roll away; check the state and the model's springs and contacts"
    )]
    Inconsistent {
        /// Least-squares residual.
        residual: f64,
    },
}

/// A dimension error unless `got == expected`.
fn check_len(what: &str, got: usize, expected: usize) -> Result<(), StaticsError> {
    if got != expected {
        return Err(StaticsError::Dimension {
            what: what.into(),
            got,
            expected,
        });
    }
    Ok(())
}

/// Per part: which accumulated column each own entry and each child's slot lands in.
#[derive(Debug, Clone)]
struct PartPlan {
    part: usize,
    /// Columns of the accumulated wrench of the subtree, sorted.
    columns: Vec<usize>,
    /// Own entries: (index into the coefficient outputs of its first component, slot).
    own: Vec<(usize, usize)>,
    /// Own constant: index of its first component in the outputs.
    constant: usize,
    /// Children: (child position in `parts`, for each child slot the parent slot or none).
    children: Vec<(usize, Vec<Option<usize>>)>,
    /// The tree joint to the parent and its free axes (as Dof indices), unless root.
    joint: Option<usize>,
    /// Slots of the tree joint's own reaction columns (they do no work on its free twists).
    skip: Vec<usize>,
    /// The other slots, in order.
    kept: Vec<usize>,
}

/// One reduced row before chord elimination: a joint's free axis, or a global balance row.
#[derive(Debug, Clone, Serialize)]
pub struct RowOrigin {
    /// The part whose subtree the row balances.
    pub part: String,
    /// The joint whose free axis gives the row (none for the root's global rows).
    pub joint: Option<String>,
    /// The free axis, or the component of the global balance.
    pub axis: String,
}

/// The material data of a contact with rolling resistance, evaluated once per model.
#[derive(Debug, Clone, PartialEq)]
pub struct RollingData {
    /// Contact name.
    pub contact: String,
    /// Column of its normal force in `U`.
    pub normal_col: usize,
    /// Wheel radius `R`.
    pub radius: f64,
    /// Contact patch length `l`.
    pub contact_length: f64,
    /// Wheel modulus `E1`.
    pub wheel_modulus: f64,
    /// Ground modulus `E2`.
    pub ground_modulus: f64,
}

impl RollingData {
    /// The Hertz-Foeppl coefficient `0.15 sqrt(R / (l E))`, `E = 2 E1 E2 / (E1 + E2)`: the
    /// rolling torque is `base N^1.5`, linearised as `rho N` with `rho = base sqrt(N)`.
    pub fn base(&self) -> f64 {
        let e = 2.0 * self.wheel_modulus * self.ground_modulus
            / (self.wheel_modulus + self.ground_modulus);
        0.15 * (self.radius / (self.contact_length * e)).sqrt()
    }
}

/// The model-only structure of the elimination, built once per model; [`ReductionPlan::reduce`]
/// then turns a state into `M U = R`. A plan refuses a model other than its own.
///
/// ```
/// use quasistatic_model::examples::TWO_WHEELS;
/// use quasistatic_statics::ReductionPlan;
/// let model = quasistatic_model::load_str(TWO_WHEELS, "two_wheels.ron")?;
/// let plan = ReductionPlan::new(&model);
/// for pitch in [0.0, 0.05, 0.1] {
///     let mut state = model.default_state();
///     model.set(&mut state, "pitch", pitch)?;
///     let reduced = plan.reduce(&model, &state)?;
///     // Two wheels on a body: five reduced equations over N, T of each wheel and two torques.
///     assert_eq!((reduced.rows(), reduced.cols()), (5, 6));
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct ReductionPlan {
    /// The model's name and fingerprint: the plan refuses other models.
    model_name: String,
    fingerprint: u64,
    /// The model's structure (see `Model::structure`): the designs this plan serves.
    structure: u64,
    /// Per part (by part index): the range of its coefficient outputs, entries then constants.
    block_ranges: Vec<(usize, usize)>,
    /// Torque limit of each motor column, in column order.
    motor_limits: Vec<f64>,
    /// Rolling data, in the order of the rolling coefficients.
    rolling: Vec<RollingData>,
    /// Per rolling coefficient, where its torque enters (see [`ReductionPlan::relinearise_in`]).
    rolling_sites: Vec<Option<rolling::RollingSite>>,
    tape: Tape,
    /// Number of model state variables; then rolling coefficients.
    n_state: usize,
    n_rolling: usize,
    interest: usize,
    total: usize,
    parts: Vec<PartPlan>,
    /// Output indices: com of each part (3), origin and axes of each joint (12).
    com_out: usize,
    joint_out: usize,
    /// Output index of the first geometric condition.
    cond_out: usize,
    /// Start of each part position's slots in the flat accumulator (`parts + 1` entries).
    acc_offset: Vec<usize>,
    /// Output index of the constant term of each part, in part order (the order of
    /// [`Equations::blocks`]).
    part_constant: Vec<usize>,
    /// Rows before chord elimination: (part position, free dof or global component).
    rows: Vec<RowSpec>,
    /// Loop groups: rows that meet a connected set of chord columns.
    groups: Vec<LoopGroup>,
    /// Rows that meet no chord.
    plain_rows: Vec<usize>,
    /// Row origins.
    row_origins: Vec<RowOrigin>,
    active: &'static [usize],
    /// Shared by the plans of a model's designs.
    equations: std::sync::Arc<Equations>,
}

/// Rows that share chord (loop-closing) unknowns, with the unknowns of interest they touch.
#[derive(Debug, Clone)]
struct LoopGroup {
    rows: Vec<usize>,
    chords: Vec<usize>,
    ucols: Vec<usize>,
}

#[derive(Debug, Clone, Copy)]
enum RowSpec {
    /// Free axis `dof` of the tree joint above part position `pos`.
    Joint {
        pos: usize,
        joint: usize,
        dof: quasistatic_model::Dof,
    },
    /// Global component `k` of the root.
    Global { pos: usize, k: usize },
}

/// The reduced system at one state: `M U = R`, with what is needed to recover the internal
/// forces. Read-only: a reduction is only ever the plan's output for one state.
#[derive(Debug, Clone)]
pub struct ReducedSystem {
    /// Number of rows.
    pub(crate) rows: usize,
    /// Number of columns (unknowns of interest).
    pub(crate) cols: usize,
    /// Right-hand side.
    pub(crate) r: Vec<f64>,
    /// Sparse rows of `M`: `row_start[i]..row_start[i + 1]` index `entries`.
    pub(crate) row_start: Vec<usize>,
    /// (column, value) pairs of `M`, row by row.
    pub(crate) entries: Vec<(usize, f64)>,
    /// Ranks of the chord groups (loops); a deficit means indeterminate loop forces.
    pub(crate) loop_rank_deficit: usize,
    /// Fingerprint of the model it was reduced for.
    fingerprint: u64,
    /// Accumulated subtree wrenches (per part position: per slot 6 values), for recovery.
    acc: Vec<[f64; 6]>,
    acc_const: Vec<[f64; 6]>,
    /// Per chord group: its rows before elimination, kept for the recovery.
    group_blocks: Vec<GroupBlock>,
    coefficients: Vec<f64>,
    /// The rolling images (see [`ReductionPlan::relinearise_in`]): per row, one value per
    /// rolling coefficient; empty for a model without rolling resistance.
    images: Vec<f64>,
}

/// Reusable buffers of the reduction ([`ReductionPlan::reduce_in`]): the tape's scratch, the
/// inputs and the reduced system itself, kept from state to state.
#[derive(Debug, Clone, Default)]
pub struct ReductionWorkspace {
    /// The plan whose tape the scratch belongs to.
    fingerprint: Option<u64>,
    input: Vec<f64>,
    scratch: Vec<f64>,
    numeric: numeric::NumericScratch,
    closure: quasistatic_model::closure::ClosureScratch,
    reduced: Option<ReducedSystem>,
    /// True when `reduced` is the finished reduction at `input` (not one cut short by an error).
    complete: bool,
    /// The rolling torques' constant terms `reduced` holds (see
    /// [`ReductionPlan::relinearise_in`]; none after a full reduction).
    offsets: Vec<f64>,
}

impl ReductionWorkspace {
    /// The last reduced system, if any.
    pub fn reduced(&self) -> Option<&ReducedSystem> {
        self.reduced.as_ref()
    }
}

/// A loop group's rows after the elimination of its chords, column-major over
/// [chords | its U columns | const]: the triangular factor of the chord columns on top, the
/// rows of `M` below; kept for the recovery of the chord unknowns.
#[derive(Debug, Clone)]
struct GroupBlock {
    rows: usize,
    chords: usize,
    ucols: Vec<usize>,
    data: Vec<f64>,
    /// Numerical rank of the chord columns and their pivot order.
    rank: usize,
    perm: Vec<usize>,
    /// The rolling images of its rows, reflected with them: column-major, one column per
    /// rolling coefficient (empty without rolling resistance).
    images: Vec<f64>,
}

impl ReducedSystem {
    /// A system with no rows, to be filled by the reduction.
    fn empty() -> Self {
        ReducedSystem {
            rows: 0,
            cols: 0,
            r: Vec::new(),
            row_start: Vec::new(),
            entries: Vec::new(),
            loop_rank_deficit: 0,
            fingerprint: 0,
            acc: Vec::new(),
            acc_const: Vec::new(),
            group_blocks: Vec::new(),
            coefficients: Vec::new(),
            images: Vec::new(),
        }
    }

    /// Number of rows of `M`.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns of `M` (the unknowns of interest).
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The right-hand side `R`.
    pub fn r(&self) -> &[f64] {
        &self.r
    }

    /// Where each sparse row of `M` starts in [`ReducedSystem::entries`]: row `i` is
    /// `entries[row_start[i]..row_start[i + 1]]`.
    pub fn row_start(&self) -> &[usize] {
        &self.row_start
    }

    /// The (column, value) pairs of `M`, row by row.
    pub fn entries(&self) -> &[(usize, f64)] {
        &self.entries
    }

    /// The rank deficit of the chord groups (loops): a deficit means indeterminate loop
    /// forces.
    pub fn loop_rank_deficit(&self) -> usize {
        self.loop_rank_deficit
    }

    /// `M` as dense row-major data (`rows x cols`).
    pub fn m(&self) -> Vec<f64> {
        let mut m = vec![0.0; self.rows * self.cols];
        for i in 0..self.rows {
            for &(c, v) in &self.entries[self.row_start[i]..self.row_start[i + 1]] {
                m[i * self.cols + c] += v;
            }
        }
        m
    }

    /// The (column, value) entries of row `i` of `M`.
    pub fn row(&self, i: usize) -> &[(usize, f64)] {
        &self.entries[self.row_start[i]..self.row_start[i + 1]]
    }
}

impl ReductionPlan {
    /// Torque limit of each motor, in the order of the motor columns.
    pub fn motor_limits(&self) -> &[f64] {
        &self.motor_limits
    }

    /// Rolling data of the contacts that have it, in the order of the rolling coefficients.
    pub fn rolling_data(&self) -> &[RollingData] {
        &self.rolling
    }

    /// The symbolic equations behind the plan.
    pub fn equations(&self) -> &Equations {
        &self.equations
    }

    /// Number of unknowns of interest (columns of `M`).
    pub fn interest(&self) -> usize {
        self.interest
    }

    /// Where each reduced row comes from, before the loops are eliminated.
    pub fn row_origins(&self) -> &[RowOrigin] {
        &self.row_origins
    }

    /// Number of instructions the tape runs per state (the rest is folded at compile time).
    pub fn tape_instructions(&self) -> usize {
        self.tape.instructions()
    }

    /// Number of chord (loop-closing) unknowns.
    pub fn loop_unknowns(&self) -> usize {
        self.groups.iter().map(|g| g.chords.len()).sum()
    }

    /// Number of rolling-resistance coefficient inputs.
    pub fn rolling_inputs(&self) -> usize {
        self.n_rolling
    }

    /// Reduces at `state` with no rolling resistance.
    pub fn reduce(&self, model: &Model, state: &State) -> Result<ReducedSystem, StaticsError> {
        self.reduce_with(model, state, &vec![0.0; self.n_rolling])
    }

    /// Reduces at `state`, with linear rolling-resistance coefficients `rolling` (one per
    /// contact with rolling data, in [`Equations::rolling_symbols`] order; torque `-rho N`).
    pub fn reduce_with(
        &self,
        model: &Model,
        state: &State,
        rolling: &[f64],
    ) -> Result<ReducedSystem, StaticsError> {
        let mut workspace = ReductionWorkspace::default();
        self.reduce_in(model, state, rolling, &mut workspace)?;
        workspace
            .reduced
            .ok_or(StaticsError::Decomposition { rows: 0, cols: 0 })
    }

    /// As [`ReductionPlan::reduce_with`], into `workspace`: once its buffers have grown to this
    /// plan's size (after the first state), a reduction allocates nothing.
    ///
    /// ```
    /// use quasistatic_model::examples::TWO_WHEELS;
    /// use quasistatic_statics::{ReductionPlan, ReductionWorkspace};
    /// let model = quasistatic_model::load_str(TWO_WHEELS, "two_wheels.ron")?;
    /// let plan = ReductionPlan::new(&model);
    /// let mut workspace = ReductionWorkspace::default();
    /// let state = model.state(Some("slope"))?;
    /// let reduced = plan.reduce_in(&model, &state, &[], &mut workspace)?;
    /// assert_eq!(reduced.m(), plan.reduce(&model, &state)?.m());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn reduce_in<'w>(
        &self,
        model: &Model,
        state: &State,
        rolling: &[f64],
        workspace: &'w mut ReductionWorkspace,
    ) -> Result<&'w ReducedSystem, StaticsError> {
        self.check_model(model)?;
        let ws = workspace;
        ws.complete = false;
        ws.offsets.clear();
        ws.offsets.resize(self.n_rolling, 0.0);
        model.check_state_in(state, &mut ws.closure)?;
        check_len("the rolling coefficients", rolling.len(), self.n_rolling)?;
        if ws.fingerprint != Some(self.fingerprint) {
            // Another plan's buffers: the tape's scratch holds its constants.
            ws.scratch.clear();
            ws.fingerprint = Some(self.fingerprint);
        }
        ws.input.clear();
        ws.input.reserve(self.n_state + self.n_rolling);
        ws.input.extend_from_slice(&state.values);
        ws.input.extend_from_slice(rolling);
        let reduced = ws.reduced.get_or_insert_with(ReducedSystem::empty);
        let mut coefficients = std::mem::take(&mut reduced.coefficients);
        self.evaluate(&ws.input, &mut ws.scratch, &mut coefficients);
        reduced.coefficients = coefficients;
        let coefficients = &reduced.coefficients;
        quasistatic_model::kinematics::check_conditions(model, &coefficients[self.cond_out..])?;
        if let Some(bad) = coefficients.iter().position(|x| !x.is_finite()) {
            return Err(self.degenerate(model, bad).into());
        }
        self.reduce_numeric(reduced, &mut ws.numeric);
        ws.complete = true;
        Ok(reduced)
    }

    /// Checks that `model` is the model this plan was built for.
    pub fn check_model(&self, model: &Model) -> Result<(), StaticsError> {
        if model.fingerprint() != self.fingerprint {
            return Err(StaticsError::WrongModel {
                what: "reduction plan",
                planned: self.model_name.clone(),
                given: model.name().to_string(),
            });
        }
        Ok(())
    }

    fn check_reduced(&self, reduced: &ReducedSystem) -> Result<(), StaticsError> {
        if reduced.fingerprint != self.fingerprint {
            return Err(StaticsError::WrongModel {
                what: "reduced system",
                planned: "another model".into(),
                given: self.model_name.clone(),
            });
        }
        Ok(())
    }

    fn evaluate(&self, input: &[f64], scratch: &mut Vec<f64>, out: &mut Vec<f64>) {
        if scratch.is_empty() {
            *scratch = self.tape.scratch();
        }
        out.resize(self.tape.len(), 0.0);
        self.tape.eval_into(input, scratch, out);
    }
}
