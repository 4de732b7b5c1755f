//! The mobility stage of quasistatic: Grübler's count and a rank-based analysis.
//!
//! Grübler's formula counts freedoms and constraints, `MO = 6n - 5f1 - 4f2 - 3f3 - 2f4 - f5`
//! (planar `3n - 2f1 - f2`), and is blind to geometry: a parallelogram, whose constraints are
//! dependent, fools it. The rank analysis builds the equilibrium matrix `A` of all joint
//! reactions at one state (6 rows a part, one column per constrained axis) and reads
//!
//! - the true infinitesimal mobility `m = rows - rank(A)` (the motions compatible with every joint),
//! - the degree of hyperstatism `h = columns - rank(A)` (the self-stress states: reactions that
//!   balance with no load, which statics cannot determine),
//! - `MO = m - h`, Grübler's count, as an identity,
//! - which joints take part in a redundancy (the support of a basis of self-stresses), and
//! - whether the internal joint forces are determined by the ground forces and torques.
//!
//! ```
//! use quasistatic_model::examples::TWO_WHEELS;
//! let model = quasistatic_model::load_str(TWO_WHEELS, "two_wheels.ron")?;
//! let report = quasistatic_mobility::analyse(&model, &model.default_state(), &Default::default())?;
//! assert_eq!(report.grubler.mobility, 1);
//! assert_eq!(report.grubler.formula, "MO = 3*3 - 2*4 = 1");
//! assert_eq!((report.rank.mobility, report.rank.hyperstatism), (1, 0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod dense;
pub mod relax;
mod structured;

use nalgebra::Vector3;
use quasistatic_model::{Dof, Model, ModelError, PoseEvaluator, Space, State};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Errors of the mobility stage.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MobilityError {
    /// The state is unusable.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The singular value decomposition did not converge.
    #[error(
        "the singular value decomposition of the {rows}x{cols} equilibrium matrix did not converge"
    )]
    Decomposition {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// Invalid settings.
    #[error("invalid mobility settings: {setting} is {value}, it must be {expected}")]
    Settings {
        /// The setting.
        setting: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// `relax --write` could not edit the model's text for a suggestion.
    #[error("cannot write the suggestion into the model's text at `{item}`: {reason}")]
    Edit {
        /// The joint, contact or model.
        item: String,
        /// Why.
        reason: &'static str,
    },
    /// The structured rank analysis met a broken internal invariant (a bug: please report it
    /// with the model).
    #[error("internal error in the structured rank analysis: {0}")]
    Structure(&'static str),
    /// The structured rank analysis gave counts that do not add up (a bug: please report it
    /// with the model).
    #[error(
        "internal error in the structured rank analysis: rank {rank}, mobility {mobility} and hyperstatism {hyperstatism} do not add up to {equations} equations and {columns} columns"
    )]
    Inconsistent {
        /// The rank found.
        rank: usize,
        /// The mobility found.
        mobility: usize,
        /// The hyperstatism found.
        hyperstatism: usize,
        /// Equations.
        equations: usize,
        /// Unknowns.
        columns: usize,
    },
    /// The dense rank analysis would not fit in memory or finish in reasonable time.
    #[error(
        "the dense rank analysis of `{model}` (the reference check, or the relax assistant's self-stress basis) needs a {rows}x{cols} equilibrium matrix ({megabytes} MB for the matrix and its factors), more than the limit of {limit} entries: it is refused rather than left to exhaust the memory; `mobility` (by structure), `reduce` and `optimize` still work on this model"
    )]
    TooLarge {
        /// Model name.
        model: String,
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// Memory estimate.
        megabytes: usize,
        /// The limit on `rows * cols`.
        limit: usize,
    },
}

/// Largest `rows * cols` of the dense equilibrium matrix that [`analyse_dense`] and the relax
/// assistant take on (about a 400-part spatial rover): its SVD needs about five such matrices of memory and grows as the
/// cube of the size.
pub const MAX_DENSE_ENTRIES: usize = 6_000_000;

/// Knobs of the rank analysis.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct MobilitySettings {
    /// A singular value counts as zero below this fraction of the largest (default 1e-9).
    pub rank_tolerance: f64,
}

impl Default for MobilitySettings {
    fn default() -> Self {
        MobilitySettings {
            rank_tolerance: 1e-9,
        }
    }
}

impl MobilitySettings {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), MobilityError> {
        if !(self.rank_tolerance > 0.0 && self.rank_tolerance < 1.0) {
            return Err(MobilityError::Settings {
                setting: "rank_tolerance",
                value: self.rank_tolerance,
                expected: "strictly between 0 and 1",
            });
        }
        Ok(())
    }
}

/// Grübler's count.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[non_exhaustive]
pub struct GrublerCount {
    /// Moving parts `n`.
    pub parts: usize,
    /// Number of joints by number of freedoms (0 to 5; 6-freedom joints constrain nothing).
    pub joints_by_dof: BTreeMap<usize, usize>,
    /// `MO`.
    pub mobility: i64,
    /// The formula with the numbers, as the paper prints it.
    pub formula: String,
}

/// The rank-based analysis at one state.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[non_exhaustive]
pub struct RankAnalysis {
    /// Rows of the equilibrium matrix (equations).
    pub equations: usize,
    /// Columns (constrained joint axes).
    pub constraints: usize,
    /// Rank.
    pub rank: usize,
    /// Infinitesimal mobility, `equations - rank`.
    pub mobility: usize,
    /// Degree of hyperstatism, `constraints - rank`.
    pub hyperstatism: usize,
    /// Joints that take part in a redundancy (carry a self-stress).
    pub redundant_joints: Vec<String>,
    /// Parts that move in some mechanism mode.
    pub moving_parts: Vec<String>,
    /// True when the internal joint forces follow uniquely from the ground forces and torques.
    pub internal_forces_determinate: bool,
    /// True when every reaction, ground forces included, follows from equilibrium (no
    /// hyperstatism); the joints in [`RankAnalysis::redundant_joints`] are those whose
    /// reactions cannot be found otherwise.
    pub all_reactions_determinate: bool,
    /// Smallest singular value counted as non-zero, relative to the largest.
    pub smallest_relative_singular_value: f64,
}

/// Counts of equations and unknowns.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct UnknownCounts {
    /// Ground contact and ground joint reactions.
    pub external: usize,
    /// Motor torques.
    pub actuators: usize,
    /// Internal joint reactions.
    pub internal: usize,
}

/// The mobility report.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[non_exhaustive]
pub struct MobilityReport {
    /// Model name.
    pub model: String,
    /// Grübler's count.
    pub grubler: GrublerCount,
    /// The rank analysis.
    pub rank: RankAnalysis,
    /// Equations (6 or 3 a part).
    pub equations: usize,
    /// Unknowns.
    pub unknowns: UnknownCounts,
    /// Plain-language findings (where Grübler is wrong, what is hyperstatic).
    pub findings: Vec<String>,
    /// The groups of kinematic loops whose angles move, with their independent angles.
    pub loops: Vec<LoopReport>,
}

/// A group of kinematic loops whose angles move together.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[non_exhaustive]
pub struct LoopReport {
    /// The `loops` entry's name, or the loop-closing joints' names.
    pub name: String,
    /// The joints on the loops.
    pub joints: Vec<String>,
    /// The given angles.
    pub independent: Vec<String>,
    /// The angles that follow from the closure.
    pub dependent: Vec<String>,
    /// True when the framework chose the independent angles (the model declares none).
    pub chosen: bool,
}

/// The loop groups of `model`, as reported.
pub fn loop_reports(model: &Model) -> Vec<LoopReport> {
    let names = |vars: &[usize]| {
        vars.iter()
            .map(|&k| model.state_variables()[k].name.clone())
            .collect()
    };
    model
        .closure()
        .groups
        .iter()
        .map(|g| LoopReport {
            name: g.name.clone().unwrap_or_else(|| {
                let chords: Vec<&str> = g
                    .chords
                    .iter()
                    .map(|c| model.joint(*c).name.as_str())
                    .collect();
                format!("closed by {}", chords.join(", "))
            }),
            joints: g
                .joints
                .iter()
                .map(|j| model.joint(*j).name.clone())
                .collect(),
            independent: names(&g.independent),
            dependent: names(&g.dependent),
            chosen: g.chosen,
        })
        .collect()
}

/// Grübler's count for `model`.
///
/// Complexity: O(joints).
pub fn grubler(model: &Model) -> GrublerCount {
    let dim = model.equations_per_part();
    let mut joints_by_dof = BTreeMap::new();
    let mut constraints = 0usize;
    for j in model.joints() {
        let f = j
            .dofs
            .free()
            .filter(|d| model.space_dofs().contains(d))
            .count();
        *joints_by_dof.entry(f).or_insert(0) += 1;
        constraints += dim - f;
    }
    let n = model.parts().len();
    let mobility = (dim * n) as i64 - constraints as i64;
    let mut formula = format!("MO = {dim}*{n}");
    for (&f, &count) in &joints_by_dof {
        if f < dim {
            formula.push_str(&format!(" - {}*{count}", dim - f));
        }
    }
    formula.push_str(&format!(" = {mobility}"));
    GrublerCount {
        parts: n,
        joints_by_dof,
        mobility,
        formula,
    }
}

/// The row indices of a part's equations among the six (fx fy fz mx my mz).
pub fn active_rows(space: Space) -> &'static [usize] {
    space.active_rows()
}

/// The wrench (force; moment about the body origin) of a unit reaction along `dof` of a joint
/// with origin `o` and axes `axes`.
pub fn unit_wrench(dof: Dof, o: [f64; 3], axes: &[[f64; 3]; 3]) -> [f64; 6] {
    let e = Vector3::from(axes[dof.axis()]);
    if dof.is_rotation() {
        return [0.0, 0.0, 0.0, e[0], e[1], e[2]];
    }
    let m = Vector3::from(o).cross(&e);
    [e[0], e[1], e[2], m[0], m[1], m[2]]
}

/// Analyses `model` at `state`: Grübler's count and the rank analysis.
///
/// The rank analysis works by structure (see the `structured` module): the equilibrium matrix
/// is reduced along the spanning tree of the parts with small SVDs, one a part, so that a
/// 1,000-part rover takes milliseconds and memory linear in its size. [`analyse_dense`] gives
/// the same report from one SVD of the whole matrix, for cross-checks on small models.
///
/// Complexity: O(n (d + c)³) for `n` parts in `d` dimensions with at most `c` chord axes open
/// across any tree joint, run four times (all reactions, the internal ones, those of the joints
/// and those but the lateral contact forces).
pub fn analyse(
    model: &Model,
    state: &State,
    settings: &MobilitySettings,
) -> Result<MobilityReport, MobilityError> {
    analyse_with(model, state, settings, Engine::Structured)
}

/// The report of [`analyse`] from one dense SVD of the whole equilibrium matrix (and one of
/// each subset of its columns): the reference the structured analysis is checked against.
///
/// Complexity: O(n c²) for `n` equations and `c` columns; refused past
/// [`MAX_DENSE_ENTRIES`] matrix entries ([`MobilityError::TooLarge`]).
pub fn analyse_dense(
    model: &Model,
    state: &State,
    settings: &MobilitySettings,
) -> Result<MobilityReport, MobilityError> {
    analyse_with(model, state, settings, Engine::Dense)
}

/// How the rank facts are computed.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Engine {
    Structured,
    Dense,
}

/// One column of the equilibrium matrix: a constrained axis of a joint.
#[derive(Debug, Clone)]
pub(crate) struct Column {
    /// The joint.
    pub(crate) joint: usize,
    /// The constrained axis.
    pub(crate) dof: Dof,
    /// Its unit wrench (force; moment about the body origin), normalised to length 1.
    pub(crate) wrench: [f64; 6],
}

/// The columns of the equilibrium matrix at a pose: every constrained axis of every joint.
pub(crate) fn columns(model: &Model, pose: &quasistatic_model::Pose) -> Vec<Column> {
    let mut out = Vec::new();
    for (ji, j) in model.joints().iter().enumerate() {
        for d in j.dofs.constrained(model.space_dofs()) {
            let w = unit_wrench(d, pose.joint_origin[ji], &pose.joint_axes[ji]);
            let norm = w
                .iter()
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt()
                .max(f64::MIN_POSITIVE);
            out.push(Column {
                joint: ji,
                dof: d,
                wrench: w.map(|x| x / norm),
            });
        }
    }
    out
}

/// What a rank analysis of a subset of the columns finds.
#[derive(Debug, Clone)]
pub(crate) struct RankFacts {
    /// Rank of the kept columns.
    pub(crate) rank: usize,
    /// Kept columns minus rank.
    pub(crate) hyperstatism: usize,
    /// Rows minus rank.
    pub(crate) mobility: usize,
    /// Per column (all columns, dropped ones false): carries a self-stress.
    pub(crate) column_redundant: Vec<bool>,
    /// Per part: moves in some motion.
    pub(crate) moving: Vec<bool>,
    /// Smallest singular value counted in the rank, relative to its matrix' largest.
    pub(crate) smallest: f64,
}

fn rank_facts(
    engine: Engine,
    model: &Model,
    pose: &quasistatic_model::Pose,
    columns: &[Column],
    keep: &[bool],
    tol: f64,
    supports: bool,
) -> Result<RankFacts, MobilityError> {
    match engine {
        Engine::Structured => structured::facts(model, pose, columns, keep, tol, supports),
        Engine::Dense => dense::facts(model, columns, keep, tol),
    }
}

/// The joints, in model order, with a redundant column among `cols`.
fn joints_of(model: &Model, columns: &[Column], facts: &RankFacts, cols: &[bool]) -> Vec<String> {
    let mut hit = vec![false; model.joints().len()];
    for (k, c) in columns.iter().enumerate() {
        if cols[k] && facts.column_redundant[k] {
            hit[c.joint] = true;
        }
    }
    model
        .joints()
        .iter()
        .zip(&hit)
        .filter(|(_, h)| **h)
        .map(|(j, _)| j.name.clone())
        .collect()
}

fn analyse_with(
    model: &Model,
    state: &State,
    settings: &MobilitySettings,
    engine: Engine,
) -> Result<MobilityReport, MobilityError> {
    settings.validate()?;
    let pose = PoseEvaluator::new(model, model.kinematics()).pose(model, state)?;
    let dim = model.equations_per_part();
    let n = model.parts().len();
    let equations = dim * n;
    let columns = columns(model, &pose);
    let c = columns.len();
    if engine == Engine::Dense {
        dense::check_size(model, equations, c)?;
    }
    let tol = settings.rank_tolerance;
    let facts = |keep: &[bool], supports: bool| {
        rank_facts(engine, model, &pose, &columns, keep, tol, supports)
    };
    let all = vec![true; c];
    let main = facts(&all, true)?;
    let rank = main.rank;
    let mobility = main.mobility;
    let hyperstatism = main.hyperstatism;
    if rank + hyperstatism != c || mobility + rank != equations {
        return Err(MobilityError::Inconsistent {
            rank,
            mobility,
            hyperstatism,
            equations,
            columns: c,
        });
    }
    let redundant_joints = joints_of(model, &columns, &main, &all);
    let moving_parts: Vec<String> = model
        .parts()
        .iter()
        .zip(&main.moving)
        .filter(|(_, m)| **m)
        .map(|(p, _)| p.name.clone())
        .collect();
    let (mut external, mut internal) = (0, 0);
    for col in &columns {
        if model.joints()[col.joint].is_ground() {
            external += 1;
        } else {
            internal += 1;
        }
    }
    // Internal determinacy: the internal columns alone have full column rank.
    let internal_cols: Vec<bool> = columns
        .iter()
        .map(|col| !model.joints()[col.joint].is_ground())
        .collect();
    let internal_forces_determinate = facts(&internal_cols, false)?.hyperstatism == 0;
    // Self-stresses through joints alone (not contacts): closed loops, the ground included.
    let joint_cols: Vec<bool> = columns
        .iter()
        .map(|col| model.joints()[col.joint].contact.is_none())
        .collect();
    let loops = {
        let f = facts(&joint_cols, true)?;
        Redundancy {
            deficit: f.hyperstatism,
            joints: joints_of(model, &columns, &f, &joint_cols),
        }
    };
    // Lateral contact forces alone: two wheels whose lateral forces act along one line.
    let lateral_cols: Vec<bool> = columns
        .iter()
        .map(|col| model.joints()[col.joint].contact.is_some() && col.dof == Dof::Ty)
        .collect();
    // How many redundancies freeing the lateral contact forces would remove.
    let lateral = if !lateral_cols.contains(&true) || hyperstatism == 0 {
        Redundancy {
            deficit: 0,
            joints: Vec::new(),
        }
    } else {
        let others: Vec<bool> = lateral_cols.iter().map(|l| !l).collect();
        let h_rest = facts(&others, false)?.hyperstatism;
        Redundancy {
            deficit: hyperstatism.saturating_sub(h_rest),
            joints: joints_of(model, &columns, &main, &lateral_cols),
        }
    };

    let grubler = grubler(model);
    let mut findings = Vec::new();
    let cause = redundancy_cause(hyperstatism, &lateral, &loops, &redundant_joints);
    if hyperstatism > 0 {
        findings.push(format!(
            "hyperstatic: {hyperstatism} redundant constraint(s); the reactions of {} cannot all be found from equilibrium alone: {cause}",
            redundant_joints.join(", ")
        ));
    }
    if grubler.mobility != mobility as i64 {
        findings.push(format!(
            "Grübler's count (MO = {}) differs from the true mobility {mobility}: the constraints are not independent (hyperstatism {hyperstatism}; {cause}); MO = mobility - hyperstatism = {mobility} - {hyperstatism}",
            grubler.mobility
        ));
    }
    if hyperstatism == 0 && mobility == 1 {
        findings.push("mobility 1 and no redundant constraint: the model is isostatic, as the paper's reduction requires".into());
    }
    if !internal_forces_determinate {
        findings.push(
            "the internal joint forces are not determined by the ground forces and torques".into(),
        );
    }
    Ok(MobilityReport {
        model: model.name().to_string(),
        grubler,
        rank: RankAnalysis {
            equations,
            constraints: c,
            rank,
            mobility,
            hyperstatism,
            redundant_joints,
            moving_parts,
            internal_forces_determinate,
            all_reactions_determinate: hyperstatism == 0,
            smallest_relative_singular_value: main.smallest,
        },
        equations,
        unknowns: UnknownCounts {
            external,
            actuators: model.motors().count(),
            internal,
        },
        findings,
        loops: loop_reports(model),
    })
}

/// The self-stresses within a subset of the columns: how many, and which joints carry them.
struct Redundancy {
    deficit: usize,
    joints: Vec<String>,
}

/// Says in words what the self-stresses run through: lateral contact forces along one line
/// (which equilibrium cannot split between the wheels), closed loops of internal joints (as in
/// a parallelogram), or the ground contacts together with the joints.
fn redundancy_cause(
    hyperstatism: usize,
    lateral: &Redundancy,
    loops: &Redundancy,
    redundant: &[String],
) -> String {
    let mut parts = Vec::new();
    if lateral.deficit > 0 {
        parts.push(format!(
            "{} that freeing the lateral forces of contacts {} would remove: lateral forces of wheels on one line cannot be split between the wheels by equilibrium, so keep `lateral: true` on one wheel of each such line and set `lateral: false` on the others",
            lateral.deficit,
            lateral.joints.join(", ")
        ));
    }
    if loops.deficit > 0 {
        parts.push(format!(
            "{} in closed loops of joints {}, which constrain the same motions twice, as in a parallelogram: give one joint of each loop more freedom",
            loops.deficit,
            loops.joints.join(", ")
        ));
    }
    // Pure loop self-stresses involve no lateral force, so the two counts do not overlap.
    let rest = hyperstatism.saturating_sub(lateral.deficit + loops.deficit);
    if rest > 0 {
        parts.push(format!(
            "{rest} between the ground contacts and the joints ({}): the contacts constrain motions that the joints already constrain",
            redundant.join(", ")
        ));
    }
    if parts.is_empty() {
        "the constraints are dependent".into()
    } else {
        parts.join("; ")
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use quasistatic_model::schema::{Axis, DofSpec};
    use quasistatic_model::{ModelBuilder, Space};

    /// A planar double parallelogram (three parallel cranks): Grübler says 0 (rigid), the rank
    /// says mobility 1 and hyperstatism 1.
    #[test]
    fn parallelogram_fools_grubler() {
        let pin = || DofSpec::Revolute(Axis::Y);
        let model = ModelBuilder::new("parallelogram", Space::Planar)
            .part("crank_a", 1.0, &[0.0.into(), 0.5.into()])
            .part("crank_b", 1.0, &[1.0.into(), 0.5.into()])
            .part("coupler", 1.0, &[0.5.into(), 1.0.into()])
            .part("crank_c", 1.0, &[2.0.into(), 0.5.into()])
            .joint(
                "ground_a",
                "ground",
                "crank_a",
                &[0.0.into(), 0.0.into()],
                pin(),
            )
            .joint(
                "ground_b",
                "ground",
                "crank_b",
                &[1.0.into(), 0.0.into()],
                pin(),
            )
            .joint(
                "ground_c",
                "ground",
                "crank_c",
                &[2.0.into(), 0.0.into()],
                pin(),
            )
            .joint(
                "top_a",
                "crank_a",
                "coupler",
                &[0.0.into(), 1.0.into()],
                pin(),
            )
            .joint(
                "top_b",
                "crank_b",
                "coupler",
                &[1.0.into(), 1.0.into()],
                pin(),
            )
            .joint(
                "top_c",
                "crank_c",
                "coupler",
                &[2.0.into(), 1.0.into()],
                pin(),
            )
            .build()
            .unwrap();
        let report = analyse(&model, &model.default_state(), &MobilitySettings::default()).unwrap();
        assert_eq!(report.grubler.mobility, 0);
        assert_eq!(report.rank.mobility, 1);
        assert_eq!(report.rank.hyperstatism, 1);
        assert!(report.findings.iter().any(|f| f.contains("parallelogram")));
    }
}
