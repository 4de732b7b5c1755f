//! Per-part equilibrium equations as symbolic linear forms over named unknowns.
//!
//! Each part gives 6 equations (3 in a plane): force balance and moment balance about its
//! centre of mass, in the root part's frame. A joint's reactions act positively on its second
//! part and negatively on its first; the unknowns are the reaction components along the joint's
//! constrained axes, the ground contact forces and the motor torques. Gravity and springs are
//! the known terms.

use quasistatic_model::expr::Simplifier;
use quasistatic_model::kinematics::{Kinematics, cross};
use quasistatic_model::model::Vec3;
use quasistatic_model::{Body, Dof, ExprId, ExprPool, JointId, Model, PartId, Space};
use serde::{Deserialize, Serialize};

mod display;
mod print;

pub use display::{Display, DisplayEquation, MomentPoint, PartFrame};
pub use print::{Names, line, short_labels};

/// What an unknown is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UnknownKind {
    /// Contact force along the contact normal (positive pushes the wheel off the ground).
    Normal,
    /// Contact force along the rolling direction (positive pushes the wheel forward).
    Tangential,
    /// Contact force along the wheel axis.
    Lateral,
    /// Motor torque (positive on the joint's second part about the axis).
    Torque,
    /// A joint reaction force along a constrained translation.
    Force,
    /// A joint reaction moment about a constrained rotation.
    Moment,
}

/// One unknown of the equilibrium equations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unknown {
    /// Printable name, such as `N_contact_front` or `Fx_fork_pivot`.
    pub name: String,
    /// Kind.
    pub kind: UnknownKind,
    /// The joint it belongs to.
    pub joint: String,
    /// The part it acts on (the wheel of a contact, the second part of a joint).
    pub part: String,
    /// The joint axis.
    pub dof: Dof,
    /// True for ground forces and torques (the unknowns of interest `U`), false for internal
    /// reactions.
    pub of_interest: bool,
    /// Short name for printed equations, such as `N_cf` (the kind and the initials of the
    /// joint's name, unique in the model).
    pub short: String,
    /// The frame its direction is fixed in: `contact` for a contact force (normal, tangent,
    /// wheel axis), otherwise the name of the part that carries the joint's axes.
    pub frame: String,
    #[serde(skip)]
    pub(crate) joint_id: usize,
}

impl Unknown {
    /// The joint's id.
    pub fn joint_id(&self) -> JointId {
        JointId(self.joint_id)
    }
}

/// Component names of a part's equations.
pub const COMPONENTS: [&str; 6] = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];

/// One equation: `sum(coefficient * unknown) + constant = 0`.
#[derive(Debug, Clone)]
pub struct Equation {
    /// The part.
    pub part: PartId,
    /// Component 0..6 (Fx Fy Fz Mx My Mz).
    pub component: usize,
    /// Terms (unknown index, coefficient).
    pub terms: Vec<(usize, ExprId)>,
    /// Known term (gravity, springs).
    pub constant: ExprId,
}

/// The symbolic equilibrium equations of a model.
#[derive(Debug, Clone)]
pub struct Equations {
    /// The expression pool: the model's, plus the coefficients (and one rolling-resistance
    /// coefficient symbol per contact, a per-state input after the model's state variables).
    pub(crate) pool: ExprPool,
    /// Unknowns: first those of interest (contacts, ground joints, motors), then internal.
    pub(crate) unknowns: Vec<Unknown>,
    /// Number of unknowns of interest.
    pub(crate) interest: usize,
    /// Equations, part by part, in component order.
    pub(crate) equations: Vec<Equation>,
    /// Space.
    pub(crate) space: Space,
    /// Part names.
    pub(crate) part_names: Vec<String>,
    /// Per part: the sparse coefficient block (unknown, 6 coefficients) and the 6 constants.
    pub(crate) blocks: Vec<PartBlock>,
    /// Rolling coefficient symbols, one per contact (by joint index), if it has rolling data.
    pub(crate) rolling_symbols: Vec<(JointId, ExprId)>,
    /// What printing a part's equations along its own axes and about another point needs.
    pub(crate) views: display::Views,
}

#[derive(Debug, Clone)]
pub(crate) struct PartBlock {
    pub entries: Vec<(usize, [ExprId; 6])>,
    pub constant: [ExprId; 6],
}

fn unknown_name(model: &Model, j: JointId, d: Dof, kind: UnknownKind) -> String {
    let joint = &model.joints()[j.0];
    match kind {
        UnknownKind::Normal => format!("N_{}", joint.name),
        UnknownKind::Tangential => format!("T_{}", joint.name),
        UnknownKind::Lateral => format!("L_{}", joint.name),
        UnknownKind::Torque => format!("m_{}", joint.name),
        UnknownKind::Force => format!("F{}_{}", ["x", "y", "z"][d.axis()], joint.name),
        UnknownKind::Moment => format!("M{}_{}", ["x", "y", "z"][d.axis()], joint.name),
    }
}

/// The unknowns of a model in their fixed order: contact forces (normal, tangential, lateral)
/// and other ground reactions, then motor torques, then internal reactions.
pub fn unknowns(model: &Model) -> Vec<Unknown> {
    let mut out = Vec::new();
    let names: Vec<&str> = model.joints().iter().map(|j| j.name.as_str()).collect();
    let labels = short_labels(&names);
    let mk = |j: usize, d: Dof, kind: UnknownKind, interest: bool| {
        let joint = &model.joints()[j];
        let part_name = |p: Option<PartId>| {
            p.map(|p| model.parts()[p.0].name.clone())
                .unwrap_or_default()
        };
        let part = part_name(joint.child.part().or(joint.parent.part()));
        let frame = if joint.contact.is_some() {
            "contact".to_string()
        } else {
            part_name(joint.carrier())
        };
        let name = unknown_name(model, JointId(j), d, kind);
        let head = name.split('_').next().unwrap_or_default();
        Unknown {
            short: format!("{head}_{}", labels[j]),
            frame,
            name,
            kind,
            joint: joint.name.clone(),
            part,
            dof: d,
            of_interest: interest,
            joint_id: j,
        }
    };
    for (j, joint) in model.joints().iter().enumerate() {
        if !joint.is_ground() {
            continue;
        }
        let constrained = joint.dofs.constrained(model.space_dofs());
        if joint.contact.is_some() {
            for (d, kind) in [
                (Dof::Tz, UnknownKind::Normal),
                (Dof::Tx, UnknownKind::Tangential),
                (Dof::Ty, UnknownKind::Lateral),
            ] {
                if constrained.contains(&d) {
                    out.push(mk(j, d, kind, true));
                }
            }
        } else {
            for d in constrained {
                out.push(mk(
                    j,
                    d,
                    if d.is_rotation() {
                        UnknownKind::Moment
                    } else {
                        UnknownKind::Force
                    },
                    true,
                ));
            }
        }
    }
    for (j, joint) in model.joints().iter().enumerate() {
        if let Some(m) = &joint.motor {
            out.push(mk(j, m.axis, UnknownKind::Torque, true));
        }
    }
    for (j, joint) in model.joints().iter().enumerate() {
        if joint.is_ground() {
            continue;
        }
        for d in joint.dofs.constrained(model.space_dofs()) {
            out.push(mk(
                j,
                d,
                if d.is_rotation() {
                    UnknownKind::Moment
                } else {
                    UnknownKind::Force
                },
                false,
            ));
        }
    }
    out
}

/// The wrench (force, moment about `c`) of a unit action along `dof` of a joint with origin `o`
/// and axes `axes`, scaled by `s`.
fn wrench(
    pool: &mut ExprPool,
    dof: Dof,
    o: Vec3,
    axes: &[Vec3; 3],
    c: Vec3,
    s: ExprId,
) -> [ExprId; 6] {
    let e = axes[dof.axis()];
    let zero = pool.zero();
    let se = e.map(|x| pool.mul(s, x));
    if dof.is_rotation() {
        [zero, zero, zero, se[0], se[1], se[2]]
    } else {
        let r = [0, 1, 2].map(|i| pool.sub(o[i], c[i]));
        let m = cross(pool, r, se);
        [se[0], se[1], se[2], m[0], m[1], m[2]]
    }
}

impl Equations {
    /// The expression pool: the model's, plus the coefficients (and one rolling-resistance
    /// coefficient symbol per contact, a per-state input after the model's state variables).
    pub fn pool(&self) -> &ExprPool {
        &self.pool
    }

    /// Unknowns: first those of interest (contacts, ground joints, motors), then internal.
    pub fn unknowns(&self) -> &[Unknown] {
        &self.unknowns
    }

    /// Number of unknowns of interest.
    pub fn interest(&self) -> usize {
        self.interest
    }

    /// Equations, part by part, in component order.
    pub fn equations(&self) -> &[Equation] {
        &self.equations
    }

    /// Spatial or planar.
    pub fn space(&self) -> Space {
        self.space
    }

    /// Part names.
    pub fn part_names(&self) -> &[String] {
        &self.part_names
    }

    /// Rolling coefficient symbols, one per contact (by joint index), if it has rolling data.
    pub fn rolling_symbols(&self) -> &[(JointId, ExprId)] {
        &self.rolling_symbols
    }

    /// Generates the equations of `model`, their coefficients
    /// [simplified](quasistatic_model::expr::Simplifier).
    ///
    /// Complexity: O(joints) expression constructions, each simplified once.
    pub fn new(model: &Model) -> Equations {
        Equations::build(model, true)
    }

    /// Generates the equations of `model` with the coefficients as the kinematics builds them,
    /// not simplified: the same numbers, for checking the simplifier.
    pub fn unsimplified(model: &Model) -> Equations {
        Equations::build(model, false)
    }

    fn build(model: &Model, simplify: bool) -> Equations {
        let mut pool = model.pool().clone();
        let kin: &Kinematics = model.kinematics();
        let unknowns = unknowns(model);
        let interest = unknowns.iter().filter(|u| u.of_interest).count();
        let n = model.parts().len();
        let zero = pool.zero();
        let one = pool.one();
        let minus = pool.neg(one);
        let mut blocks: Vec<PartBlock> = (0..n)
            .map(|_| PartBlock {
                entries: Vec::new(),
                constant: [zero; 6],
            })
            .collect();
        let add_entry = |blocks: &mut Vec<PartBlock>, p: PartId, col: usize, w: [ExprId; 6]| {
            blocks[p.0].entries.push((col, w));
        };
        for (col, u) in unknowns.iter().enumerate() {
            let joint = &model.joints()[u.joint_id];
            let o = kin.joint_origin[u.joint_id];
            let axes = kin.joint_axes[u.joint_id];
            for (body, s) in [(joint.child, one), (joint.parent, minus)] {
                if let Body::Part(p) = body {
                    let w = wrench(&mut pool, u.dof, o, &axes, kin.com[p.0], s);
                    add_entry(&mut blocks, p, col, w);
                }
            }
        }
        // Rolling resistance: a torque -rho*N about the wheel axis on the wheel.
        let mut rolling_symbols = Vec::new();
        let mut next_slot = model.state_variables().len();
        for (j, contact) in model.contacts() {
            if contact.rolling.is_none() {
                continue;
            }
            let name = format!("rho_{}", model.joints()[j.0].name);
            let sym = pool.symbol(&name, quasistatic_model::expr::SymbolKind::State(next_slot));
            next_slot += 1;
            rolling_symbols.push((j, sym));
            if let Some(col) = unknowns
                .iter()
                .position(|u| u.joint_id == j.0 && u.kind == UnknownKind::Normal)
            {
                let a = kin.joint_axes[j.0][1];
                let neg = pool.neg(sym);
                let m = a.map(|x| pool.mul(neg, x));
                let w = [zero, zero, zero, m[0], m[1], m[2]];
                let block = &mut blocks[contact.wheel.0];
                if let Some(entry) = block.entries.iter_mut().find(|(c, _)| *c == col) {
                    for k in 3..6 {
                        entry.1[k] = pool.add(entry.1[k], w[k]);
                    }
                }
            }
        }
        // Known terms: gravity and springs.
        for (p, part) in model.parts().iter().enumerate() {
            let g = kin.gravity.map(|x| pool.mul(part.mass, x));
            for k in 0..3 {
                blocks[p].constant[k] = pool.add(blocks[p].constant[k], g[k]);
            }
        }
        let names: Vec<&str> = model.joints().iter().map(|j| j.name.as_str()).collect();
        let labels = short_labels(&names);
        for (j, joint) in model.joints().iter().enumerate() {
            let Some(spring) = &joint.spring else {
                continue;
            };
            // The spring torque is a known quantity, printed by its name like the paper's m4.
            pool.set_alias(spring.torque, &format!("s_{}", labels[j]));
            let o = kin.joint_origin[j];
            let axes = kin.joint_axes[j];
            for (body, s) in [(joint.child, one), (joint.parent, minus)] {
                if let Body::Part(p) = body {
                    let st = pool.mul(s, spring.torque);
                    let w = wrench(&mut pool, spring.axis, o, &axes, kin.com[p.0], st);
                    for k in 0..6 {
                        blocks[p.0].constant[k] = pool.add(blocks[p.0].constant[k], w[k]);
                    }
                }
            }
        }
        if simplify {
            let mut simplifier = Simplifier::new();
            for block in &mut blocks {
                for (_, w) in &mut block.entries {
                    for x in w.iter_mut() {
                        *x = simplifier.simplify(&mut pool, *x);
                    }
                }
                for x in block.constant.iter_mut() {
                    *x = simplifier.simplify(&mut pool, *x);
                }
            }
        }
        let views = display::Views::new(model, &mut pool);
        let rows = model.space().active_rows();
        let mut equations = Vec::new();
        for (p, block) in blocks.iter().enumerate() {
            for &k in rows {
                let terms: Vec<(usize, ExprId)> = block
                    .entries
                    .iter()
                    .filter(|(_, w)| pool.as_const(w[k]) != Some(0.0))
                    .map(|(c, w)| (*c, w[k]))
                    .collect();
                equations.push(Equation {
                    part: PartId(p),
                    component: k,
                    terms,
                    constant: block.constant[k],
                });
            }
        }
        Equations {
            pool,
            unknowns,
            interest,
            equations,
            space: model.space(),
            part_names: model.parts().iter().map(|p| p.name.clone()).collect(),
            blocks,
            rolling_symbols,
            views,
        }
    }

    /// Number of internal unknowns.
    pub fn internal(&self) -> usize {
        self.unknowns.len() - self.interest
    }

    /// The value of every symbol of [`Equations::pool`], for [`ExprPool::eval`]: the model's
    /// parameter values, the state's values, and no rolling resistance.
    pub fn symbol_values(&self, model: &Model, state: &[f64]) -> Vec<f64> {
        use quasistatic_model::expr::SymbolKind;
        self.pool
            .symbols()
            .iter()
            .map(|s| match s.kind {
                SymbolKind::Parameter(p) => model.parameters().get(p).map_or(f64::NAN, |p| p.value),
                SymbolKind::State(k) if k < model.state_variables().len() => {
                    state.get(k).copied().unwrap_or(f64::NAN)
                }
                SymbolKind::State(_) => 0.0,
            })
            .collect()
    }

    /// The name of an equation, such as `body.Fx`.
    pub fn equation_name(&self, e: &Equation) -> String {
        format!("{}.{}", self.part_names[e.part.0], COMPONENTS[e.component])
    }
}
