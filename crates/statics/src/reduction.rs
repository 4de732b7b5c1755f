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

use crate::equations::{Equations, UnknownKind};
use nalgebra::Vector3;
use quasistatic_model::expr::{ExprId, Tape};
use quasistatic_model::{Model, State};
use serde::Serialize;

/// Errors of the statics stage.
#[derive(Debug, thiserror::Error)]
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
///     assert_eq!((reduced.rows, reduced.cols), (5, 6));
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct ReductionPlan {
    /// The model's name and fingerprint: the plan refuses other models.
    model_name: String,
    fingerprint: u64,
    /// Per part (by part index): the range of its coefficient outputs, entries then constants.
    block_ranges: Vec<(usize, usize)>,
    /// Torque limit of each motor column, in column order.
    motor_limits: Vec<f64>,
    /// Rolling data, in the order of the rolling coefficients.
    rolling: Vec<RollingData>,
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
    /// Rows before chord elimination: (part position, free dof or global component).
    rows: Vec<RowSpec>,
    /// Loop groups: rows that meet a connected set of chord columns.
    groups: Vec<LoopGroup>,
    /// Rows that meet no chord.
    plain_rows: Vec<usize>,
    /// Row origins.
    row_origins: Vec<RowOrigin>,
    active: &'static [usize],
    equations: Equations,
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
/// forces.
#[derive(Debug, Clone)]
pub struct ReducedSystem {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns (unknowns of interest).
    pub cols: usize,
    /// Right-hand side.
    pub r: Vec<f64>,
    /// Sparse rows of `M`: `row_start[i]..row_start[i + 1]` index `entries`.
    pub row_start: Vec<usize>,
    /// (column, value) pairs of `M`, row by row.
    pub entries: Vec<(usize, f64)>,
    /// Ranks of the chord groups (loops); a deficit means indeterminate loop forces.
    pub loop_rank_deficit: usize,
    /// Fingerprint of the model it was reduced for.
    fingerprint: u64,
    /// Accumulated subtree wrenches (per part position: per slot 6 values), for recovery.
    acc: Vec<[f64; 6]>,
    acc_const: Vec<[f64; 6]>,
    /// Per chord group: its rows before elimination, kept for the recovery.
    group_blocks: Vec<GroupBlock>,
    coefficients: Vec<f64>,
}

/// A loop group's rows before elimination, column-major over [chords | its U columns | const].
#[derive(Debug, Clone)]
struct GroupBlock {
    rows: usize,
    chords: usize,
    ucols: Vec<usize>,
    data: Vec<f64>,
}

impl ReducedSystem {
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

/// Adds the wrench `w` (force; moment about a point at `d` from the target's reference point)
/// to `target`, moving its moment to the target's reference point.
#[inline]
fn add_shifted(target: &mut [f64; 6], w: &[f64; 6], d: &Vector3<f64>) {
    let m = d.cross(&Vector3::new(w[0], w[1], w[2]));
    for k in 0..3 {
        target[k] += w[k];
        target[k + 3] += w[k + 3] + m[k];
    }
}

impl ReductionPlan {
    /// Builds the plan of `model` (generating its equations).
    ///
    /// Complexity: O(sum over parts of the accumulated columns).
    pub fn new(model: &Model) -> ReductionPlan {
        let equations = Equations::new(model);
        let n = model.parts.len();
        let total = equations.unknowns.len();
        let interest = equations.interest;
        // Tape outputs: coefficients block by block, then coms, then joint frames.
        let mut outputs: Vec<ExprId> = Vec::new();
        let mut own_index: Vec<Vec<usize>> = Vec::with_capacity(n);
        let mut const_index = Vec::with_capacity(n);
        let mut block_ranges = Vec::with_capacity(n);
        for block in &equations.blocks {
            block_ranges.push((outputs.len(), outputs.len() + 6 * (block.entries.len() + 1)));
            let mut idx = Vec::new();
            for (_, w) in &block.entries {
                idx.push(outputs.len());
                outputs.extend_from_slice(w);
            }
            own_index.push(idx);
            const_index.push(outputs.len());
            outputs.extend_from_slice(&block.constant);
        }
        let com_out = outputs.len();
        for c in &model.kinematics.com {
            outputs.extend_from_slice(c);
        }
        let joint_out = outputs.len();
        for j in 0..model.joints.len() {
            outputs.extend_from_slice(&model.kinematics.joint_origin[j]);
            for a in &model.kinematics.joint_axes[j] {
                outputs.extend_from_slice(a);
            }
        }
        let cond_out = outputs.len();
        outputs.extend(model.kinematics.conditions.iter().map(|(_, e)| *e));
        let tape = Tape::compile(&equations.pool, &outputs, &model.parameter_values());

        // Which parts each column touches.
        // A column on a ground joint touches the ground too (usize::MAX), so it never cancels.
        let mut touches: Vec<Vec<usize>> = equations
            .unknowns
            .iter()
            .map(|u| {
                if model.joints[u.joint_id].is_ground() {
                    vec![usize::MAX]
                } else {
                    Vec::new()
                }
            })
            .collect();
        for (p, block) in equations.blocks.iter().enumerate() {
            for (c, _) in &block.entries {
                if !touches[*c].contains(&p) {
                    touches[*c].push(p);
                }
            }
        }
        // Subtree membership via the BFS order: position of each part, children lists.
        let order = &model.tree.order;
        let mut pos_of = vec![0usize; n];
        for (i, p) in order.iter().enumerate() {
            pos_of[p.0] = i;
        }
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
        for &p in order.iter().skip(1) {
            if let Some(parent) = model.tree.parent[p.0] {
                children[pos_of[parent.0]].push(pos_of[p.0]);
            }
        }
        // Subtree sets as sorted part lists, built bottom-up.
        let mut subtree: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut plans: Vec<Option<PartPlan>> = vec![None; n];
        for pos in (0..n).rev() {
            let p = order[pos].0;
            let mut members = vec![p];
            for &c in &children[pos] {
                members.extend_from_slice(&subtree[c]);
            }
            members.sort_unstable();
            let inside = |part: usize| members.binary_search(&part).is_ok();
            let mut columns: Vec<usize> = Vec::new();
            for (c, _) in &equations.blocks[p].entries {
                columns.push(*c);
            }
            for &c in &children[pos] {
                if let Some(cp) = &plans[c] {
                    columns.extend_from_slice(&cp.columns);
                }
            }
            columns.sort_unstable();
            columns.dedup();
            columns.retain(|&c| !touches[c].iter().all(|&t| inside(t)));
            let slot = |c: usize| columns.binary_search(&c).ok();
            let own: Vec<(usize, usize)> = equations.blocks[p]
                .entries
                .iter()
                .zip(&own_index[p])
                .filter_map(|((c, _), &o)| slot(*c).map(|s| (o, s)))
                .collect();
            let child_maps: Vec<(usize, Vec<Option<usize>>)> = children[pos]
                .iter()
                .map(|&c| {
                    let map = plans[c]
                        .as_ref()
                        .map(|cp| cp.columns.iter().map(|&col| slot(col)).collect())
                        .unwrap_or_default();
                    (c, map)
                })
                .collect();
            let joint = model.tree.parent_joint[p].map(|j| j.0);
            let skip: Vec<usize> = match joint {
                Some(j) => columns
                    .iter()
                    .enumerate()
                    .filter(|&(_, &c)| {
                        let u = &equations.unknowns[c];
                        u.joint_id == j && u.kind != UnknownKind::Torque
                    })
                    .map(|(s, _)| s)
                    .collect(),
                None => Vec::new(),
            };
            plans[pos] = Some(PartPlan {
                part: p,
                columns,
                own,
                constant: const_index[p],
                children: child_maps,
                joint,
                skip,
            });
            subtree[pos] = members;
        }
        let parts: Vec<PartPlan> = plans.into_iter().flatten().collect();

        // Rows: joints in post-order (reverse BFS), then the root's global rows.
        let mut rows = Vec::new();
        let mut row_origins = Vec::new();
        let active = model.space.active_rows();
        for pos in (1..n).rev() {
            let plan = &parts[pos];
            if let Some(j) = plan.joint {
                for dof in model.joints[j]
                    .dofs
                    .free()
                    .filter(|d| model.space_dofs().contains(d))
                {
                    rows.push(RowSpec::Joint { pos, joint: j, dof });
                    row_origins.push(RowOrigin {
                        part: model.parts[plan.part].name.clone(),
                        joint: Some(model.joints[j].name.clone()),
                        axis: dof.name().to_string(),
                    });
                }
            }
        }
        for &k in active {
            rows.push(RowSpec::Global { pos: 0, k });
            row_origins.push(RowOrigin {
                part: model.parts[parts[0].part].name.clone(),
                joint: None,
                axis: crate::equations::COMPONENTS[k].to_string(),
            });
        }
        // Chord columns met by each row, grouped by union-find.
        let row_chords: Vec<Vec<usize>> = rows
            .iter()
            .map(|r| {
                let (pos, skip): (usize, &[usize]) = match r {
                    RowSpec::Joint { pos, .. } => (*pos, &parts[*pos].skip),
                    RowSpec::Global { pos, .. } => (*pos, &[]),
                };
                parts[pos]
                    .columns
                    .iter()
                    .enumerate()
                    .filter(|&(s, &c)| c >= interest && !skip.contains(&s))
                    .map(|(_, &c)| c)
                    .collect()
            })
            .collect();
        let mut sets = petgraph::unionfind::UnionFind::<usize>::new(total);
        for cs in &row_chords {
            for w in cs.windows(2) {
                sets.union(w[0], w[1]);
            }
        }
        let mut group_of_root: std::collections::BTreeMap<usize, usize> = Default::default();
        let mut groups: Vec<LoopGroup> = Vec::new();
        let mut plain_rows = Vec::new();
        for (r, cs) in row_chords.iter().enumerate() {
            if cs.is_empty() {
                plain_rows.push(r);
                continue;
            }
            let root = sets.find_mut(cs[0]);
            let g = *group_of_root.entry(root).or_insert_with(|| {
                groups.push(LoopGroup {
                    rows: Vec::new(),
                    chords: Vec::new(),
                    ucols: Vec::new(),
                });
                groups.len() - 1
            });
            groups[g].rows.push(r);
            groups[g].chords.extend_from_slice(cs);
            // The unknowns of interest this row touches.
            let pos = match rows[r] {
                RowSpec::Joint { pos, .. } | RowSpec::Global { pos, .. } => pos,
            };
            groups[g]
                .ucols
                .extend(parts[pos].columns.iter().copied().filter(|&c| c < interest));
        }
        for g in &mut groups {
            g.chords.sort_unstable();
            g.chords.dedup();
            g.ucols.sort_unstable();
            g.ucols.dedup();
        }
        let n_rolling = equations.rolling_symbols.len();
        let mut acc_offset = vec![0];
        for plan in &parts {
            acc_offset.push(acc_offset[acc_offset.len() - 1] + plan.columns.len());
        }
        let motor_limits = model
            .motors()
            .map(|(_, m)| model.constant_value(m.limit))
            .collect();
        let rolling = equations
            .rolling_symbols
            .iter()
            .filter_map(|(j, _)| {
                let contact = model.joint(*j).contact.as_ref()?;
                let r = contact.rolling.as_ref()?;
                Some(RollingData {
                    contact: model.joint(*j).name.clone(),
                    normal_col: equations
                        .unknowns
                        .iter()
                        .position(|u| u.joint_id == j.0 && u.kind == UnknownKind::Normal)?,
                    radius: model.constant_value(contact.radius),
                    contact_length: model.constant_value(r.contact_length),
                    wheel_modulus: model.constant_value(r.wheel_modulus),
                    ground_modulus: model.constant_value(r.ground_modulus),
                })
            })
            .collect();
        ReductionPlan {
            model_name: model.name.clone(),
            fingerprint: model.fingerprint(),
            block_ranges,
            motor_limits,
            rolling,
            tape,
            n_state: model.state.len(),
            n_rolling,
            interest,
            total,
            parts,
            com_out,
            joint_out,
            cond_out,
            acc_offset,
            rows,
            groups,
            plain_rows,
            row_origins,
            active,
            equations,
        }
    }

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
        self.check_model(model)?;
        model.check_state(state)?;
        if rolling.len() != self.n_rolling {
            return Err(StaticsError::Dimension {
                what: "the rolling coefficients".into(),
                got: rolling.len(),
                expected: self.n_rolling,
            });
        }
        let mut input = Vec::with_capacity(self.n_state + self.n_rolling);
        input.extend_from_slice(&state.values);
        input.extend_from_slice(rolling);
        let mut scratch = Vec::new();
        let mut coefficients = Vec::new();
        self.evaluate(&input, &mut scratch, &mut coefficients);
        quasistatic_model::kinematics::check_conditions(model, &coefficients[self.cond_out..])?;
        if let Some(bad) = coefficients.iter().position(|x| !x.is_finite()) {
            return Err(self.degenerate(model, bad).into());
        }
        Ok(self.reduce_numeric(coefficients))
    }

    /// Checks that `model` is the model this plan was built for.
    pub fn check_model(&self, model: &Model) -> Result<(), StaticsError> {
        if model.fingerprint() != self.fingerprint {
            return Err(StaticsError::WrongModel {
                what: "reduction plan",
                planned: self.model_name.clone(),
                given: model.name.clone(),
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

    fn degenerate(&self, model: &Model, output: usize) -> quasistatic_model::ModelError {
        if output >= self.cond_out {
            let (j, _) = model.kinematics.conditions[output - self.cond_out];
            return quasistatic_model::kinematics::degenerate(model, j);
        }
        if output >= self.joint_out {
            let j = (output - self.joint_out) / 12;
            return quasistatic_model::kinematics::degenerate(model, quasistatic_model::JointId(j));
        }
        if output >= self.com_out {
            let p = (output - self.com_out) / 3;
            return quasistatic_model::ModelError::state(
                format!(
                    "the centre of mass of part `{}` is not finite in this state",
                    model.parts[p].name
                ),
                "check the part's expressions and the joint angles on its path",
            );
        }
        let Some(p) = self
            .block_ranges
            .iter()
            .position(|&(start, end)| output >= start && output < end)
        else {
            return quasistatic_model::ModelError::state(
                "a coefficient of the equilibrium equations is not finite in this state",
                "check the state values",
            );
        };
        let (start, _) = self.block_ranges[p];
        let entries = &self.equations.blocks[p].entries;
        let k = (output - start) / 6;
        let component = crate::equations::COMPONENTS[(output - start) % 6];
        let name = &model.parts[p].name;
        let what = match entries.get(k) {
            Some((col, _)) => format!(
                "the coefficient of `{}` in equation {name}.{component}",
                self.equations.unknowns[*col].name
            ),
            None => format!("the known term (weight, springs) of equation {name}.{component}"),
        };
        quasistatic_model::ModelError::state(
            format!("{what} is not finite in this state"),
            format!(
                "check the state values and the expressions of part `{name}` and of the joints and springs acting on it"
            ),
        )
    }

    fn com(&self, v: &[f64], p: usize) -> Vector3<f64> {
        let i = self.com_out + 3 * p;
        Vector3::new(v[i], v[i + 1], v[i + 2])
    }

    fn joint_frame(&self, v: &[f64], j: usize) -> (Vector3<f64>, [Vector3<f64>; 3]) {
        let i = self.joint_out + 12 * j;
        let g = |k: usize| Vector3::new(v[i + k], v[i + k + 1], v[i + k + 2]);
        (g(0), [g(3), g(6), g(9)])
    }

    fn reduce_numeric(&self, v: Vec<f64>) -> ReducedSystem {
        let n = self.parts.len();
        let off = &self.acc_offset;
        let mut acc: Vec<[f64; 6]> = vec![[0.0; 6]; off[n]];
        let mut acc_const: Vec<[f64; 6]> = vec![[0.0; 6]; n];
        for pos in (0..n).rev() {
            let plan = &self.parts[pos];
            let (done, rest) = acc.split_at_mut(off[pos + 1]);
            let mine = &mut done[off[pos]..];
            for &(o, s) in &plan.own {
                for k in 0..6 {
                    mine[s][k] += v[o + k];
                }
            }
            let mut cst = [0.0; 6];
            cst.copy_from_slice(&v[plan.constant..plan.constant + 6]);
            let cp = self.com(&v, plan.part);
            for (child, map) in &plan.children {
                let d = self.com(&v, self.parts[*child].part) - cp;
                let child_acc = &rest[off[*child] - off[pos + 1]..off[*child + 1] - off[pos + 1]];
                for (w, target) in child_acc.iter().zip(map) {
                    if let Some(s) = *target {
                        add_shifted(&mut mine[s], w, &d);
                    }
                }
                add_shifted(&mut cst, &acc_const[*child], &d);
            }
            acc_const[pos] = cst;
        }
        // One row before loop elimination, written into `out` as (col, value) pairs; returns
        // its constant.
        let row_into = |spec: &RowSpec, out: &mut Vec<(usize, f64)>| -> f64 {
            out.clear();
            match *spec {
                RowSpec::Global { pos, k } => {
                    let plan = &self.parts[pos];
                    out.extend(
                        plan.columns
                            .iter()
                            .zip(&acc[off[pos]..off[pos + 1]])
                            .map(|(&c, w)| (c, w[k])),
                    );
                    acc_const[pos][k]
                }
                RowSpec::Joint { pos, joint, dof } => {
                    let plan = &self.parts[pos];
                    let (o, axes) = self.joint_frame(&v, joint);
                    let e = axes[dof.axis()];
                    let c = self.com(&v, plan.part);
                    // Free twist about the subtree's reference point c.
                    let (omega, vel) = if dof.is_rotation() {
                        (e, e.cross(&(c - o)))
                    } else {
                        (Vector3::zeros(), e)
                    };
                    let power = |w: &[f64; 6]| {
                        omega.dot(&Vector3::new(w[3], w[4], w[5]))
                            + vel.dot(&Vector3::new(w[0], w[1], w[2]))
                    };
                    out.extend(
                        plan.columns
                            .iter()
                            .zip(&acc[off[pos]..off[pos + 1]])
                            .enumerate()
                            .filter(|(s, _)| !plan.skip.contains(s))
                            .map(|(_, (&col, w))| (col, power(w))),
                    );
                    power(&acc_const[pos])
                }
            }
        };
        let mut row = Vec::with_capacity(64);
        let nu = self.interest;
        let mut entries: Vec<(usize, f64)> = Vec::with_capacity(4 * self.rows.len() + 8 * nu);
        let mut row_start = Vec::with_capacity(self.rows.len() + 1);
        row_start.push(0);
        let mut r = Vec::with_capacity(self.rows.len());
        for &ri in &self.plain_rows {
            let cst = row_into(&self.rows[ri], &mut row);
            entries.extend(row.iter().copied().filter(|&(c, _)| c < nu));
            row_start.push(entries.len());
            r.push(-cst);
        }
        let mut group_blocks = Vec::with_capacity(self.groups.len());
        let mut deficit = 0;
        for group in &self.groups {
            let (m, nc, nk) = (group.rows.len(), group.chords.len(), group.ucols.len());
            let width = nc + nk + 1;
            let mut data = vec![0.0; width * m];
            for (i, &ri) in group.rows.iter().enumerate() {
                let cst = row_into(&self.rows[ri], &mut row);
                for &(c, x) in &row {
                    let col = if c < nu {
                        group.ucols.binary_search(&c).map(|k| nc + k)
                    } else {
                        group.chords.binary_search(&c)
                    };
                    if let Ok(col) = col {
                        data[col * m + i] += x;
                    }
                }
                data[(width - 1) * m + i] = cst;
            }
            group_blocks.push(GroupBlock {
                rows: m,
                chords: nc,
                ucols: group.ucols.clone(),
                data: data.clone(),
            });
            let (rank, _) = householder_eliminate(&mut data, m, width, nc);
            deficit += nc - rank;
            for i in rank..m {
                entries.extend(
                    group
                        .ucols
                        .iter()
                        .enumerate()
                        .map(|(k, &c)| (c, data[(nc + k) * m + i])),
                );
                row_start.push(entries.len());
                r.push(-data[(width - 1) * m + i]);
            }
        }
        ReducedSystem {
            rows: r.len(),
            cols: nu,
            r,
            row_start,
            entries,
            loop_rank_deficit: deficit,
            fingerprint: self.fingerprint,
            acc,
            acc_const,
            group_blocks,
            coefficients: v,
        }
    }

    /// Recovers every unknown (internal reactions included) from the unknowns of interest `u`,
    /// which should satisfy `M u = R`. Loop forces that are indeterminate take their
    /// least-squares (basic) values.
    pub fn recover(&self, reduced: &ReducedSystem, u: &[f64]) -> Result<Vec<f64>, StaticsError> {
        self.check_reduced(reduced)?;
        if u.len() != self.interest {
            return Err(StaticsError::Dimension {
                what: "the unknowns of interest".into(),
                got: u.len(),
                expected: self.interest,
            });
        }
        let mut x = vec![0.0; self.total];
        x[..self.interest].copy_from_slice(u);
        // Loop (chord) unknowns: least squares on each group's rows.
        for (g, group) in reduced.group_blocks.iter().zip(&self.groups) {
            let (m, nc) = (g.rows, g.chords);
            let width = nc + g.ucols.len() + 1;
            let a: Vec<Vec<f64>> = (0..m)
                .map(|i| (0..nc).map(|k| g.data[k * m + i]).collect())
                .collect();
            let b: Vec<f64> = (0..m)
                .map(|i| {
                    let known: f64 = g
                        .ucols
                        .iter()
                        .enumerate()
                        .map(|(k, &c)| g.data[(nc + k) * m + i] * u[c])
                        .sum();
                    -(g.data[(width - 1) * m + i] + known)
                })
                .collect();
            let sol = least_squares(&a, &b, nc);
            for (k, &c) in group.chords.iter().enumerate() {
                x[c] = sol[k];
            }
        }
        // Tree joints, from each subtree's accumulated balance.
        for (pos, plan) in self.parts.iter().enumerate() {
            if plan.joint.is_none() {
                continue;
            }
            let mut s = reduced.acc_const[pos];
            let acc = &reduced.acc[self.acc_offset[pos]..self.acc_offset[pos + 1]];
            for (slot, (&c, w)) in plan.columns.iter().zip(acc).enumerate() {
                if plan.skip.contains(&slot) {
                    continue;
                }
                for k in 0..6 {
                    s[k] += w[k] * x[c];
                }
            }
            // W lambda = -s over the active components.
            let a: Vec<Vec<f64>> = self
                .active
                .iter()
                .map(|&k| plan.skip.iter().map(|&sl| acc[sl][k]).collect())
                .collect();
            let b: Vec<f64> = self.active.iter().map(|&k| -s[k]).collect();
            let sol = least_squares(&a, &b, plan.skip.len());
            for (i, &sl) in plan.skip.iter().enumerate() {
                x[plan.columns[sl]] = sol[i];
            }
        }
        Ok(x)
    }

    /// Residuals of every per-part equation for the full unknown vector `x`, in the order of
    /// [`Equations::equations`], with the scale (largest term magnitude) of each.
    ///
    /// Errors when `reduced` comes from another model's plan or `x` has the wrong length.
    pub fn residuals(
        &self,
        reduced: &ReducedSystem,
        x: &[f64],
    ) -> Result<Vec<(f64, f64)>, StaticsError> {
        self.check_reduced(reduced)?;
        if x.len() != self.total {
            return Err(StaticsError::Dimension {
                what: "the unknowns".into(),
                got: x.len(),
                expected: self.total,
            });
        }
        let v = &reduced.coefficients;
        let mut out = Vec::new();
        // Blocks are in part order; own entries index the coefficient outputs.
        let mut by_part: Vec<&PartPlan> = self.parts.iter().collect();
        by_part.sort_by_key(|p| p.part);
        for (p, block) in self.equations.blocks.iter().enumerate() {
            let mut offset = by_part[p].constant - 6 * block.entries.len();
            let mut sum = [0.0; 6];
            let mut scale = [0.0f64; 6];
            for (c, _) in &block.entries {
                for k in 0..6 {
                    let t = v[offset + k] * x[*c];
                    sum[k] += t;
                    scale[k] = scale[k].max(t.abs());
                }
                offset += 6;
            }
            let cst = by_part[p].constant;
            for &k in self.active {
                let total = sum[k] + v[cst + k];
                out.push((total, scale[k].max(v[cst + k].abs())));
            }
        }
        Ok(out)
    }
}

/// Column-pivoted Householder elimination of the first `nc` columns of the column-major
/// `m x width` block `data` (applied to every column); returns the numerical rank. Afterwards
/// rows `rank..` have (numerically) zero entries in the first `nc` columns.
fn householder_eliminate(
    data: &mut [f64],
    m: usize,
    width: usize,
    nc: usize,
) -> (usize, Vec<usize>) {
    if m == 0 || nc == 0 {
        return (0, (0..nc).collect());
    }
    let mut perm: Vec<usize> = (0..nc).collect();
    let col_norm2 = |data: &[f64], c: usize, from: usize| {
        data[c * m + from..(c + 1) * m]
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
    };
    let scale = (0..nc)
        .map(|c| col_norm2(data, c, 0))
        .fold(0.0f64, f64::max)
        .sqrt();
    let tol = 1e-10 * scale.max(f64::MIN_POSITIVE);
    let mut v = vec![0.0; m];
    let mut rank = 0;
    for k in 0..nc.min(m) {
        let (best, norm2) = (k..nc)
            .map(|c| (c, col_norm2(data, perm[c], k)))
            .fold((k, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        let norm = norm2.max(0.0).sqrt();
        if norm <= tol {
            break;
        }
        perm.swap(k, best);
        let c = perm[k];
        let head = data[c * m + k];
        let alpha = if head > 0.0 { -norm } else { norm };
        v[k..m].copy_from_slice(&data[c * m + k..(c + 1) * m]);
        v[k] -= alpha;
        let vnorm2: f64 = v[k..m].iter().map(|x| x * x).sum();
        if vnorm2 > 0.0 {
            for j in 0..width {
                let col = &mut data[j * m + k..(j + 1) * m];
                let dot: f64 = col.iter().zip(&v[k..m]).map(|(a, b)| a * b).sum();
                let f = 2.0 * dot / vnorm2;
                if f != 0.0 {
                    for (a, b) in col.iter_mut().zip(&v[k..m]) {
                        *a -= f * b;
                    }
                }
            }
        }
        rank += 1;
    }
    (rank, perm)
}

/// Least squares `min |A x - b|` for a small dense `A` (rows x n, row-major) by
/// column-pivoted Householder QR; rank-deficient directions are set to zero (a basic solution).
///
/// Complexity: O(rows n²).
pub fn least_squares(a: &[Vec<f64>], b: &[f64], n: usize) -> Vec<f64> {
    if n == 0 {
        return Vec::new();
    }
    let m = a.len();
    // Column-major [A | b].
    let mut data = vec![0.0; m * (n + 1)];
    for (i, (row, &bi)) in a.iter().zip(b).enumerate() {
        for (j, &x) in row.iter().take(n).enumerate() {
            data[j * m + i] = x;
        }
        data[n * m + i] = bi;
    }
    let (rank, perm) = householder_eliminate(&mut data, m, n + 1, n);
    let mut x = vec![0.0; n];
    for k in (0..rank).rev() {
        let c = perm[k];
        let mut s = data[n * m + k];
        for &cc in &perm[k + 1..rank] {
            s -= data[cc * m + k] * x[cc];
        }
        x[c] = s / data[c * m + k];
    }
    x
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn least_squares_solves_square_and_tall_systems() {
        let a = vec![vec![2.0, 1.0], vec![1.0, 3.0], vec![0.0, 0.0]];
        let b = vec![3.0, 5.0, 0.0];
        let x = least_squares(&a, &b, 2);
        assert!(
            (x[0] - 0.8).abs() < 1e-12 && (x[1] - 1.4).abs() < 1e-12,
            "{x:?}"
        );
    }

    #[test]
    fn householder_reports_rank_of_dependent_columns() {
        // Column-major 3x3: columns (1,2,3), (2,4,6), (5,1,0).
        let mut data = vec![1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 5.0, 1.0, 0.0];
        assert_eq!(householder_eliminate(&mut data, 3, 3, 2).0, 1);
    }
}
