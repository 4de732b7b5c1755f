//! Loop closure: the constraints that keep kinematic loops closed when their joint angles move.
//!
//! The kinematics follows the spanning tree, so a loop-closing joint (a chord) sees its two
//! parts placed through two different paths. With angles on the loop's joints those two
//! placements differ unless the angles satisfy the loop-closure constraints: the chord's
//! constrained translations and rotations must vanish, and an angle on the chord itself must
//! equal the relative motion of its parts. This module builds those constraints symbolically
//! once per model (with their exact Jacobians, by differentiation of the expression graph),
//! groups loops that share angles, and decides which angles of each group are independent
//! (declared in the model's `loops` section, or chosen by rank). [`ClosurePlan::close`] then
//! solves for the dependent angles at a state by Gauss-Newton (`solve.rs`).
//!
//! The constraints for a chord with parts A (first) and B (second), origin `o` and frame
//! `F = (Fx, Fy, Fz)`, with `p_A`, `p_B` the chord origin placed through each part and `R_A`,
//! `R_B` their rotations:
//! - each translation axis `t` of the model's space: `(p_B - p_A) · R_A F_t`, equal to 0 when
//!   the joint constrains it, to the joint's angle (a displacement) when that is on `t`;
//! - rotations, by the number of free rotations: none free, `R_A F_x · R_B F_y`,
//!   `R_A F_y · R_B F_z`, `R_A F_z · R_B F_x`; one free (about `k`), `R_A F_k · R_B F_i` and
//!   `R_A F_k · R_B F_j`; two free (`a`, `b`), `R_A F_a · R_B F_b`; an angle `q` about `k` adds
//!   `R_B F_i · R_A F_i - cos q` and `R_B F_i · R_A F_j - sin q` (`(i, j, k)` cyclic). In a
//!   planar model only the rotation about y exists.
//!
//! The constraints of a planar loop built in space repeat each other (the out-of-plane ones
//! vanish identically), so the Jacobian may have more rows than rank: the solver works by
//! least squares and the rank decides the number of independent angles.

use crate::dofs::Dof;
use crate::expr::{ExprId, Tape};
use crate::kinematics::{add3, dot, mat_vec, sub3};
use crate::model::{Body, JointId, Model, PartId, Vec3};
use crate::schema::Space;

mod jacobi;
pub mod plan;
pub(crate) mod solve;

pub use plan::{ClosurePlan, LoopGroup};
pub use solve::{ClosureFailure, ClosureReport, ClosureScratch, Sensitivities};

/// Largest closure residual (m, or the sine of an angle) of a state that counts as closed.
pub const CLOSURE_TOLERANCE: f64 = 1e-9;

impl LoopGroup {
    /// A readable name: the `loops` entry's name, or the chords' names.
    pub fn label(&self, model: &Model) -> String {
        match &self.name {
            Some(n) => format!("loop `{n}`"),
            None => {
                let names: Vec<&str> = self
                    .chords
                    .iter()
                    .map(|c| model.joints[c.0].name.as_str())
                    .collect();
                format!("the loop closed by joint `{}`", names.join("`, `"))
            }
        }
    }

    /// The joints' names, for messages.
    pub fn joint_names(&self, model: &Model) -> String {
        let names: Vec<&str> = self
            .joints
            .iter()
            .map(|j| model.joints[j.0].name.as_str())
            .collect();
        names.join(", ")
    }
}

/// A group found from the tree, before its independent angles are decided.
pub(crate) struct RawGroup {
    pub(crate) chords: Vec<JointId>,
    pub(crate) joints: Vec<JointId>,
    pub(crate) variables: Vec<usize>,
    pub(crate) residuals: Vec<ExprId>,
}

/// The joints of the kinematic loop that `chord` closes: the spanning tree's path between its
/// two parts, then the chord. Empty for a joint that is not a chord between two parts.
pub fn loop_of(model: &Model, chord: JointId) -> Vec<JointId> {
    let joint = &model.joints[chord.0];
    let (Some(a), Some(b)) = (joint.parent.part(), joint.child.part()) else {
        return Vec::new();
    };
    if !model.tree.chords.contains(&chord) {
        return Vec::new();
    }
    let mut joints = tree_path(model, &depths(model), a, b);
    joints.push(chord);
    joints
}

/// Each part's depth in the spanning tree.
fn depths(model: &Model) -> Vec<usize> {
    let mut depth = vec![0usize; model.parts.len()];
    for &p in model.tree.order.iter().skip(1) {
        if let Some(q) = model.tree.parent[p.0] {
            depth[p.0] = depth[q.0] + 1;
        }
    }
    depth
}

/// The tree joints from `a` and from `b` up to their common ancestor.
fn tree_path(model: &Model, depth: &[usize], mut a: PartId, mut b: PartId) -> Vec<JointId> {
    let mut path = Vec::new();
    while a != b {
        let step = if depth[a.0] >= depth[b.0] {
            &mut a
        } else {
            &mut b
        };
        let (Some(j), Some(up)) = (model.tree.parent_joint[step.0], model.tree.parent[step.0])
        else {
            break;
        };
        path.push(j);
        *step = up;
    }
    path
}

/// A loop without a state-dependent angle: its chord and its closure residuals.
pub(crate) type RigidLoop = (JointId, Vec<ExprId>);

/// Why the loops of a model cannot be set up; the validator turns it into a located error.
pub(crate) enum LoopSetupError {
    /// A joint angle on a loop is an expression of the state, not a bare state variable.
    NotVariable { joint: JointId },
    /// A loop-closing joint with several angles.
    ChordAngles { joint: JointId },
    /// A held angle (a fixed joint's servo) on a loop.
    HeldOnLoop { joint: JointId },
}

/// The groups of chords whose loops share angles, with their symbolic residuals. Loops with no
/// state-dependent angle keep their nominal geometry and need no closure; their residuals are
/// returned too (as group-less residuals) so that the validator can check that constant angles
/// do not open them.
pub(crate) fn raw_groups(
    model: &mut Model,
) -> Result<(Vec<RawGroup>, Vec<RigidLoop>), LoopSetupError> {
    let depth = depths(model);
    // Each chord's loop joints and angle variables.
    let mut loops: Vec<(JointId, Vec<JointId>, Vec<usize>)> = Vec::new();
    for &c in &model.tree.chords.clone() {
        let joint = &model.joints[c.0];
        let (Some(a), Some(b)) = (joint.parent.part(), joint.child.part()) else {
            continue;
        };
        if joint.coordinates.len() > 1 {
            return Err(LoopSetupError::ChordAngles { joint: c });
        }
        let mut joints = tree_path(model, &depth, a, b);
        joints.push(c);
        let mut vars = Vec::new();
        for &j in &joints {
            for coord in &model.joints[j.0].coordinates {
                if coord.held {
                    return Err(LoopSetupError::HeldOnLoop { joint: j });
                }
                if !model.pool.depends_on_state(coord.value) {
                    continue;
                }
                let v = model
                    .bare_state_variable(coord.value)
                    .ok_or(LoopSetupError::NotVariable { joint: j })?;
                if !vars.contains(&v) {
                    vars.push(v);
                }
            }
        }
        loops.push((c, joints, vars));
    }
    // Group loops that share a variable (union-find over loops).
    let mut sets = petgraph::unionfind::UnionFind::<usize>::new(loops.len());
    for i in 0..loops.len() {
        for k in (i + 1)..loops.len() {
            if loops[i].2.iter().any(|v| loops[k].2.contains(v)) {
                sets.union(i, k);
            }
        }
    }
    let mut groups: Vec<RawGroup> = Vec::new();
    let mut rigid = Vec::new();
    let mut group_of: Vec<Option<usize>> = vec![None; loops.len()];
    for i in 0..loops.len() {
        let (chord, joints, vars) = loops[i].clone();
        let residuals = chord_residuals(model, chord);
        if vars.is_empty() {
            rigid.push((chord, residuals));
            continue;
        }
        let root = sets.find(i);
        let g = match group_of[root] {
            Some(g) => g,
            None => {
                groups.push(RawGroup {
                    chords: Vec::new(),
                    joints: Vec::new(),
                    variables: Vec::new(),
                    residuals: Vec::new(),
                });
                group_of[root] = Some(groups.len() - 1);
                groups.len() - 1
            }
        };
        let group = &mut groups[g];
        group.chords.push(chord);
        for j in joints {
            if !group.joints.contains(&j) {
                group.joints.push(j);
            }
        }
        for v in vars {
            if !group.variables.contains(&v) {
                group.variables.push(v);
            }
        }
        group.residuals.extend(residuals);
    }
    for g in &mut groups {
        g.joints.sort();
        g.variables.sort();
        // Constraints that fold to zero (the out-of-plane ones of a planar loop) say nothing.
        g.residuals.retain(|&r| model.pool.as_const(r) != Some(0.0));
    }
    Ok((groups, rigid))
}

/// The closure residuals of chord `c` (see the module documentation).
fn chord_residuals(model: &mut Model, c: JointId) -> Vec<ExprId> {
    let joint = model.joints[c.0].clone();
    let (Body::Part(a), Body::Part(b)) = (joint.parent, joint.child) else {
        return Vec::new();
    };
    let space = model.space;
    let kin = &model.kinematics;
    let (ra, ta) = (kin.part_rotation[a.0], kin.part_translation[a.0]);
    let (rb, tb) = (kin.part_rotation[b.0], kin.part_translation[b.0]);
    let pool = std::sync::Arc::make_mut(&mut model.pool);
    let place = |pool: &mut crate::expr::ExprPool, r, t, x: Vec3| {
        let rx = mat_vec(pool, &r, x);
        add3(pool, rx, t)
    };
    let pa = place(pool, ra, ta, joint.origin);
    let pb = place(pool, rb, tb, joint.origin);
    let fa: [Vec3; 3] = joint.frame.map(|f| mat_vec(pool, &ra, f));
    let fb: [Vec3; 3] = joint.frame.map(|f| mat_vec(pool, &rb, f));
    let gap = sub3(pool, pb, pa);
    // The tree puts joints with coordinates first, so a chord carries at most the one the
    // validator allows (see `LoopSetupError::ChordAngles`).
    let coordinate = joint.coordinates.first().map(|q| (q.axis, q.value));
    let exists = |d: Dof| space == Space::Spatial || Dof::PLANAR.contains(&d);
    let mut out = Vec::new();
    for (t, dof) in [(0, Dof::Tx), (1, Dof::Ty), (2, Dof::Tz)] {
        if !exists(dof) {
            continue;
        }
        let along = dot(pool, gap, fa[t]);
        match coordinate {
            Some((axis, q)) if axis == dof => out.push(pool.sub(along, q)),
            _ if !joint.dofs.contains(dof) => out.push(along),
            _ => {}
        }
    }
    let rotations: Vec<Dof> = [Dof::Rx, Dof::Ry, Dof::Rz]
        .into_iter()
        .filter(|&d| exists(d))
        .collect();
    let free: Vec<usize> = rotations
        .iter()
        .filter(|&&d| joint.dofs.contains(d))
        .map(|d| d.axis())
        .collect();
    let cyclic = |k: usize| ((k + 1) % 3, (k + 2) % 3);
    if space == Space::Spatial {
        match free.as_slice() {
            [] => {
                for (i, j) in [(0, 1), (1, 2), (2, 0)] {
                    out.push(dot(pool, fa[i], fb[j]));
                }
            }
            [k] => {
                let (i, j) = cyclic(*k);
                out.push(dot(pool, fa[*k], fb[i]));
                out.push(dot(pool, fa[*k], fb[j]));
            }
            [x, y] => out.push(dot(pool, fa[*x], fb[*y])),
            _ => {}
        }
    } else if free.is_empty() {
        // A planar weld: no rotation about y.
        out.push(dot(pool, fa[2], fb[0]));
    }
    if let Some((axis, q)) = coordinate
        && axis.is_rotation()
    {
        let (i, j) = cyclic(axis.axis());
        let c = pool.call(crate::expr::Func::Cos, q);
        let s = pool.call(crate::expr::Func::Sin, q);
        let ci = dot(pool, fb[i], fa[i]);
        let si = dot(pool, fb[i], fa[j]);
        out.push(pool.sub(ci, c));
        out.push(pool.sub(si, s));
    }
    out
}

/// Compiles a group's residuals and Jacobian columns.
pub(crate) fn compile_group(
    model: &mut Model,
    raw: &RawGroup,
    name: Option<String>,
    independent: Vec<usize>,
    dependent: Vec<usize>,
    chosen: bool,
) -> LoopGroup {
    let mut outputs = raw.residuals.clone();
    for &v in &raw.variables {
        let column = std::sync::Arc::make_mut(&mut model.pool).derivatives(&raw.residuals, v);
        outputs.extend(column);
    }
    let tape = Tape::compile(&model.pool, &outputs, &model.parameter_values());
    LoopGroup {
        name,
        chords: raw.chords.clone(),
        joints: raw.joints.clone(),
        variables: raw.variables.clone(),
        independent,
        dependent,
        chosen,
        equations: raw.residuals.len(),
        tape,
    }
}
