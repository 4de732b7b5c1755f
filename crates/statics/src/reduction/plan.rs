//! Building the [`ReductionPlan`] of a model, once: the layout of the compiled coefficients,
//! which columns each subtree accumulates and where they land, the reduced rows, and the loop
//! groups of rows that share chord unknowns.

use super::{LoopGroup, PartPlan, ReductionPlan, RollingData, RowOrigin, RowSpec};
use crate::equations::{Equations, UnknownKind};
use quasistatic_model::Model;
use quasistatic_model::expr::{ExprId, Tape};

/// Where each quantity sits among the tape's outputs.
struct OutputLayout {
    outputs: Vec<ExprId>,
    /// Per part: the output index of each own coefficient block (6 outputs each).
    own_index: Vec<Vec<usize>>,
    /// Per part: the output index of its 6 constants.
    const_index: Vec<usize>,
    /// Per part: the range of its coefficient outputs, entries then constants.
    block_ranges: Vec<(usize, usize)>,
    com_out: usize,
    joint_out: usize,
    cond_out: usize,
}

impl ReductionPlan {
    /// Builds the plan of `model` (generating its equations).
    ///
    /// Complexity: O(sum over parts of the accumulated columns).
    pub fn new(model: &Model) -> ReductionPlan {
        ReductionPlan::with_equations(model, Equations::new(model))
    }

    /// Builds the plan of `model` over the given equations of it (such as
    /// [`Equations::unsimplified`], to check that simplification changes no number).
    pub fn with_equations(model: &Model, equations: Equations) -> ReductionPlan {
        let total = equations.unknowns.len();
        let interest = equations.interest;
        let layout = output_layout(model, &equations);
        let tape = Tape::compile(&equations.pool, &layout.outputs, &model.parameter_values());
        let parts = subtree_plans(model, &equations, &layout);
        let (rows, row_origins) = reduced_rows(model, &parts);
        let (groups, plain_rows) = loop_groups(&rows, &parts, interest, total);
        let active = model.space().active_rows();
        let OutputLayout {
            block_ranges,
            com_out,
            joint_out,
            cond_out,
            ..
        } = layout;
        let n_rolling = equations.rolling_symbols.len();
        let mut acc_offset = vec![0];
        for plan in &parts {
            acc_offset.push(acc_offset[acc_offset.len() - 1] + plan.columns.len());
        }
        let mut part_constant = vec![0; parts.len()];
        for plan in &parts {
            part_constant[plan.part] = plan.constant;
        }
        let (motor_limits, rolling) = numbers(model, &equations);
        let rolling_sites = super::rolling::rolling_sites(
            model,
            &equations,
            &block_ranges,
            joint_out,
            &parts,
            &rows,
        );
        ReductionPlan {
            model_name: model.name().to_string(),
            fingerprint: model.fingerprint(),
            structure: model.structure(),
            block_ranges,
            motor_limits,
            rolling,
            rolling_sites,
            tape,
            n_state: model.state_variables().len(),
            n_rolling,
            interest,
            total,
            parts,
            com_out,
            joint_out,
            cond_out,
            acc_offset,
            part_constant,
            rows,
            groups,
            plain_rows,
            row_origins,
            active,
            equations: std::sync::Arc::new(equations),
        }
    }

    /// The plan of a design of this plan's model (a model with the same
    /// [structure](Model::structure) and other parameter values, see
    /// `Model::with_parameters`): this plan's structure, shared, with the design's numbers (the
    /// tape folded at its parameters, the motor limits and the rolling data). `None` for a
    /// model of another structure, which needs a plan of its own ([`ReductionPlan::new`]).
    ///
    /// Complexity: one operation per parameter-dependent node of the tape.
    ///
    /// ```
    /// use quasistatic_model::examples::TWO_WHEELS;
    /// use quasistatic_statics::ReductionPlan;
    /// let model = quasistatic_model::load_str(TWO_WHEELS, "two_wheels.ron")?;
    /// let big = model.with_parameters(&[("r".into(), 0.3), ("max_trq".into(), 0.5)])?;
    /// let plan = ReductionPlan::new(&model).for_design(&big).expect("a design of the model");
    /// assert_eq!(plan.motor_limits(), [0.5, 0.5]);
    /// let state = big.state(Some("slope"))?;
    /// let built = ReductionPlan::new(&big).reduce(&big, &state)?;
    /// assert_eq!(plan.reduce(&big, &state)?.m(), built.m());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn for_design(&self, model: &Model) -> Option<ReductionPlan> {
        if model.structure() != self.structure || self.structure == 0 {
            return None;
        }
        let mut plan = self.clone();
        plan.tape.bind(&model.parameter_values());
        (plan.motor_limits, plan.rolling) = numbers(model, &plan.equations);
        plan.model_name = model.name().to_string();
        plan.fingerprint = model.fingerprint();
        Some(plan)
    }
}

/// What the plan takes from the parameter values besides the tape: each motor column's torque
/// limit and each rolling contact's data.
fn numbers(model: &Model, equations: &Equations) -> (Vec<f64>, Vec<RollingData>) {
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
    (motor_limits, rolling)
}

/// The tape's outputs: coefficients block by block, then centres of mass, joint frames and
/// the geometric conditions.
fn output_layout(model: &Model, equations: &Equations) -> OutputLayout {
    let n = model.parts().len();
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
    for c in &model.kinematics().com {
        outputs.extend_from_slice(c);
    }
    let joint_out = outputs.len();
    for j in 0..model.joints().len() {
        outputs.extend_from_slice(&model.kinematics().joint_origin[j]);
        for a in &model.kinematics().joint_axes[j] {
            outputs.extend_from_slice(a);
        }
    }
    let cond_out = outputs.len();
    outputs.extend(model.kinematics().conditions.iter().map(|(_, e)| *e));
    OutputLayout {
        outputs,
        own_index,
        const_index,
        block_ranges,
        com_out,
        joint_out,
        cond_out,
    }
}

/// For each column, the parts it appears on (`usize::MAX` for the ground).
fn column_touches(model: &Model, equations: &Equations) -> Vec<Vec<usize>> {
    // Which parts each column touches.
    // A column on a ground joint touches the ground too (usize::MAX), so it never cancels.
    let mut touches: Vec<Vec<usize>> = equations
        .unknowns
        .iter()
        .map(|u| {
            if model.joints()[u.joint_id].is_ground() {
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
    touches
}

/// Per part position (breadth-first order): the columns its subtree accumulates, where its own
/// entries and its children's slots land, and the tree joint above it.
fn subtree_plans(model: &Model, equations: &Equations, layout: &OutputLayout) -> Vec<PartPlan> {
    let n = model.parts().len();
    let touches = column_touches(model, equations);
    let (own_index, const_index) = (&layout.own_index, &layout.const_index);
    // Subtree membership via the BFS order: position of each part, children lists.
    let order = &model.tree().order;
    let mut pos_of = vec![0usize; n];
    for (i, p) in order.iter().enumerate() {
        pos_of[p.0] = i;
    }
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    for &p in order.iter().skip(1) {
        if let Some(parent) = model.tree().parent[p.0] {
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
        let joint = model.tree().parent_joint[p].map(|j| j.0);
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
        let kept = (0..columns.len()).filter(|s| !skip.contains(s)).collect();
        plans[pos] = Some(PartPlan {
            part: p,
            columns,
            own,
            constant: const_index[p],
            children: child_maps,
            joint,
            skip,
            kept,
        });
        subtree[pos] = members;
    }

    plans.into_iter().flatten().collect()
}

/// The reduced rows before loop elimination: the tree joints' free axes in post-order
/// (reverse breadth-first), then the root's global balance.
fn reduced_rows(model: &Model, parts: &[PartPlan]) -> (Vec<RowSpec>, Vec<RowOrigin>) {
    let n = parts.len();
    // Rows: joints in post-order (reverse BFS), then the root's global rows.
    let mut rows = Vec::new();
    let mut row_origins = Vec::new();
    for pos in (1..n).rev() {
        let plan = &parts[pos];
        if let Some(j) = plan.joint {
            for dof in model.joints()[j]
                .dofs
                .free()
                .filter(|d| model.space_dofs().contains(d))
            {
                rows.push(RowSpec::Joint { pos, joint: j, dof });
                row_origins.push(RowOrigin {
                    part: model.parts()[plan.part].name.clone(),
                    joint: Some(model.joints()[j].name.clone()),
                    axis: dof.name().to_string(),
                });
            }
        }
    }
    for &k in model.space().active_rows() {
        rows.push(RowSpec::Global { pos: 0, k });
        row_origins.push(RowOrigin {
            part: model.parts()[parts[0].part].name.clone(),
            joint: None,
            axis: crate::equations::COMPONENTS[k].to_string(),
        });
    }
    (rows, row_origins)
}

/// Groups the rows that meet connected sets of chord (loop-closing) unknowns; the other rows
/// are plain.
fn loop_groups(
    rows: &[RowSpec],
    parts: &[PartPlan],
    interest: usize,
    total: usize,
) -> (Vec<LoopGroup>, Vec<usize>) {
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
    (groups, plain_rows)
}
