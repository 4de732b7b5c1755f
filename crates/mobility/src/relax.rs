//! The isostatic design assistant: which joint freedoms to add so that a hyperstatic model
//! becomes isostatic with its mobility unchanged, after the seed paper's relaxation of the
//! Shrimp (spherical pins, a universal pin, sliders, wheels free to slide sideways).
//!
//! The self-stresses of the equilibrium matrix `A` (its null space `S`, one column per
//! self-stress, one row per constrained joint axis) say which reactions are redundant. Freeing
//! the axes of a set of rows removes those columns from `A`; the hyperstatism falls to zero and
//! the mobility stays as it was exactly when the chosen rows of `S` form a non-singular square
//! matrix: then no self-stress survives and no removed column was needed for the rank (which
//! would have created an idle motion). The rows are chosen greedily in the order of a
//! designer's preferences (see [`RULES`]), each kept only when it is independent of those
//! already chosen, so every suggestion has exactly as many added freedoms as the hyperstatism.
//! Each suggestion is then built as a model and analysed again at several random states, so
//! that it holds at general positions and not only at the nominal geometry.

use crate::dense::{equilibrium_matrix, rank_and_nulls};
use crate::{MobilityError, MobilitySettings, analyse};
use quasistatic_model::schema::{DofSpec, ModelFile};
use quasistatic_model::{Dof, JointDofs, Model, PoseEvaluator, State};
use serde::Serialize;

mod edit;
pub use edit::edit_source;

/// How the suggestions are ranked, in words (also printed by the command line).
pub const RULES: &str = "suggestions with the fewest joints changed first, then the fewest added translations; each is built from rotations of pins first, then wheels' lateral translations (or these first, in a second family), then translations of pins, a joint already changed before a new one and the left or right twin of a changed joint next (symmetry kept); joints with a motor or a spring are left alone; each further suggestion of a family avoids the first joint of the ones before";

/// One added freedom set on one joint or contact.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Relaxation {
    /// The joint or contact.
    pub joint: String,
    /// Its free axes before.
    pub from: Vec<Dof>,
    /// Its free axes after.
    pub to: Vec<Dof>,
    /// Which redundancy the change removes, in one line (the `reasons` joined).
    pub explanation: String,
    /// Per freed axis, the redundancy it removes: suggestions that free several joints of one
    /// loop share the loop's cause, which a report states once.
    pub reasons: Vec<Reason>,
}

/// Why freeing one axis removes a redundancy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Reason {
    /// The freed axis.
    pub dof: Dof,
    /// The redundancy, in words (the same sentence for every joint of one loop).
    pub cause: String,
}

impl std::fmt::Display for Reason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "frees {}: {}", self.dof.name(), self.cause)
    }
}

/// A set of changes that makes the model isostatic.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Suggestion {
    /// The changes, in model order.
    pub changes: Vec<Relaxation>,
    /// Mobility after the changes (the same as before).
    pub mobility: usize,
    /// Hyperstatism after the changes (zero).
    pub hyperstatism: usize,
    /// Number of random states at which the relaxed model was checked isostatic.
    pub states_checked: usize,
}

/// What [`suggest`] finds.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct RelaxReport {
    /// Model name.
    pub model: String,
    /// Mobility before.
    pub mobility: usize,
    /// Hyperstatism before.
    pub hyperstatism: usize,
    /// The suggestions, best first (see [`RULES`]).
    pub suggestions: Vec<Suggestion>,
    /// A sentence for a model that needs no suggestion, or why there is none.
    pub note: String,
}

/// Settings of [`suggest`].
#[derive(Debug, Clone, PartialEq)]
pub struct RelaxSettings {
    /// Largest number of suggestions (default 3).
    pub max: usize,
    /// Random states at which every suggestion is checked (default 4).
    pub states: usize,
    /// The rank analysis' settings.
    pub mobility: MobilitySettings,
}

impl Default for RelaxSettings {
    fn default() -> Self {
        RelaxSettings {
            max: 3,
            states: 4,
            mobility: MobilitySettings::default(),
        }
    }
}

/// A candidate freedom: a constrained axis of a joint that may be freed.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Candidate {
    /// Column of the equilibrium matrix.
    column: usize,
    joint: usize,
    dof: Dof,
    /// The twin joint (left/right), if any.
    twin: Option<usize>,
}

/// The joint named like `name` with `left` and `right` swapped.
fn twin_of(model: &Model, name: &str) -> Option<usize> {
    let swapped = if name.contains("left") {
        name.replace("left", "right")
    } else if name.contains("right") {
        name.replace("right", "left")
    } else {
        return None;
    };
    model.joint_id(&swapped).map(|j| j.0)
}

/// A candidate's place in the preference order (smaller is better): kind of freedom, joint,
/// file order.
type Rank = (u8, u8, usize);

/// The axes that may be freed: on internal joints without a motor or a spring, any
/// constrained axis; on a contact, its lateral translation only.
fn candidates(model: &Model, columns: &[(usize, [f64; 6])], dofs: &[Dof]) -> Vec<Candidate> {
    columns
        .iter()
        .zip(dofs)
        .enumerate()
        .filter_map(|(column, ((joint, _), &dof))| {
            let j = &model.joints()[*joint];
            let allowed = if j.contact.is_some() {
                dof == Dof::Ty
            } else {
                !j.is_ground() && j.motor.is_none() && j.spring.is_none()
            };
            allowed.then(|| Candidate {
                column,
                joint: *joint,
                dof,
                twin: twin_of(model, &j.name),
            })
        })
        .collect()
}

/// Rows of `s` (one per column of `A`) chosen greedily: at each step the best candidate by
/// `key` among those independent of the rows already chosen. `s[column]` is the row.
fn choose(
    s: &[Vec<f64>],
    h: usize,
    candidates: &[Candidate],
    key: &dyn Fn(&Candidate, &[Candidate]) -> Rank,
) -> Option<Vec<Candidate>> {
    let mut chosen: Vec<Candidate> = Vec::new();
    // Orthonormal basis of the chosen rows (Gram-Schmidt; h is small).
    let mut basis: Vec<Vec<f64>> = Vec::new();
    let scale = s
        .iter()
        .map(|r| r.iter().map(|x| x * x).sum::<f64>().sqrt())
        .fold(0.0f64, f64::max)
        .max(1e-300);
    let residual = |row: &[f64], basis: &[Vec<f64>]| -> Vec<f64> {
        let mut r = row.to_vec();
        for b in basis {
            let d: f64 = r.iter().zip(b).map(|(x, y)| x * y).sum();
            for (x, y) in r.iter_mut().zip(b) {
                *x -= d * y;
            }
        }
        r
    };
    while chosen.len() < h {
        let mut best: Option<(Candidate, Vec<f64>, Rank)> = None;
        for c in candidates {
            if chosen.iter().any(|x| x.column == c.column) {
                continue;
            }
            let r = residual(&s[c.column], &basis);
            let norm = r.iter().map(|x| x * x).sum::<f64>().sqrt();
            if !(norm > 1e-6 * scale) {
                continue;
            }
            let k = key(c, &chosen);
            if best.as_ref().is_none_or(|(_, _, bk)| k < *bk) {
                best = Some((*c, r, k));
            }
        }
        let (c, r, _) = best?;
        let norm = r.iter().map(|x| x * x).sum::<f64>().sqrt();
        basis.push(r.iter().map(|x| x / norm).collect());
        chosen.push(c);
    }
    Some(chosen)
}

/// The preference key of a candidate given those already chosen (smaller is better).
fn preference<'a>(
    model: &'a Model,
    avoid: &'a [usize],
    laterals_first: bool,
) -> impl Fn(&Candidate, &[Candidate]) -> Rank + 'a {
    move |c: &Candidate, chosen: &[Candidate]| {
        // Fewest joints: a joint already changed first, then the twin of one (symmetry).
        let joint_rank = if chosen.iter().any(|x| x.joint == c.joint) {
            0
        } else if chosen
            .iter()
            .any(|x| Some(c.joint) == x.twin && x.dof == c.dof)
        {
            1
        } else if avoid.contains(&c.joint) {
            3
        } else {
            2
        };
        let is_contact = model.joints()[c.joint].contact.is_some();
        let kind = match (is_contact, c.dof.is_rotation()) {
            (true, _) if laterals_first => 0,
            (true, _) => 1,
            (false, true) if laterals_first => 1,
            (false, true) => 0,
            (false, false) => 2,
        };
        (kind, joint_rank, c.joint * 6 + c.dof.index())
    }
}

/// The joints `chosen` changes, with their free axes after.
fn changed_joints(model: &Model, chosen: &[Candidate]) -> Vec<(usize, JointDofs)> {
    let mut changed: Vec<(usize, JointDofs)> = Vec::new();
    for c in chosen {
        match changed.iter_mut().find(|(j, _)| *j == c.joint) {
            Some((_, d)) => *d = d.with(c.dof),
            None => changed.push((c.joint, model.joints()[c.joint].dofs.with(c.dof))),
        }
    }
    changed.sort_by_key(|(j, _)| *j);
    changed
}

/// A copy of `model`'s schema with the joints of `changed` given their new free axes (a
/// contact gains its lateral translation: `lateral: false`); each changed joint's `doc` says
/// what changed and, when given, why.
fn apply_changes(model: &Model, changed: &[(usize, JointDofs, String)]) -> ModelFile {
    let mut spec = model.spec().clone();
    for (j, dofs, why) in changed {
        let joint = &model.joints()[*j];
        let names = |d: JointDofs| d.free().map(|x| x.name()).collect::<Vec<_>>().join(" ");
        let mut note = format!(
            "relaxed by `quasistatic relax`: {} -> {}",
            names(joint.dofs),
            names(*dofs)
        );
        if !why.is_empty() {
            note = format!("{note} ({why})");
        }
        let with_note = |doc: &mut String| {
            *doc = if doc.is_empty() {
                note.clone()
            } else {
                format!("{doc}; {note}")
            };
        };
        if joint.contact.is_some() {
            if let Some(cs) = spec.contacts.iter_mut().find(|c| c.name == joint.name) {
                cs.lateral = false;
                with_note(&mut cs.doc);
            }
        } else if let Some(js) = spec.joints.iter_mut().find(|s| s.name == joint.name) {
            js.dofs = DofSpec::Dofs(dofs.free().collect());
            // An angle about the joint's only rotation needs its axis once the joint frees more.
            if js.angle.is_some() && js.angle_axis.is_none() {
                js.angle_axis = joint.coordinates.first().map(|c| c.axis);
            }
            with_note(&mut js.doc);
        }
    }
    spec
}

/// The schema of `model` with `suggestion` applied, each changed joint's `doc` saying what
/// changed and why: write it with
/// [`ModelFile::to_ron`](quasistatic_model::schema::ModelFile::to_ron), or validate it with
/// [`quasistatic_model::from_spec`].
pub fn apply(model: &Model, suggestion: &Suggestion) -> ModelFile {
    let changed: Vec<(usize, JointDofs, String)> = suggestion
        .changes
        .iter()
        .filter_map(|c| {
            let j = model.joint_id(&c.joint)?;
            Some((j.0, JointDofs::from_dofs(&c.to), c.explanation.clone()))
        })
        .collect();
    apply_changes(model, &changed)
}

/// Random states of `model` (angles and contact angles within 0.3 rad), closed.
pub fn random_states(model: &Model, n: usize, seed: u64) -> Vec<State> {
    let mut x = seed.max(1);
    let mut next = || {
        // xorshift64*: reproducible, no dependency.
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        (x.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    };
    let dependent: Vec<usize> = model.closure().dependent().collect();
    (0..n)
        .filter_map(|_| {
            let mut s = model.default_state();
            for k in 0..s.values.len() {
                if !dependent.contains(&k) {
                    s.values[k] = 0.6 * next() - 0.3;
                }
            }
            model.close(&mut s).ok().map(|_| s)
        })
        .collect()
}

/// Why freeing `c` removes a redundancy, in words: the smallest kinematic loop through its
/// joint (planar or with parallel geometry), or the loop through the ground that the wheel
/// contacts close.
fn explain(model: &Model, pose: &quasistatic_model::Pose, c: &Candidate) -> Reason {
    let reason = |cause: String| Reason { dof: c.dof, cause };
    if model.joints()[c.joint].contact.is_some() {
        return reason(
            "the wheels' lateral forces held the rover's sideways motion more than once, so one was undetermined".into(),
        );
    }
    let what = if c.dof.is_rotation() {
        format!("the moment about {}", &c.dof.name()[1..])
    } else {
        format!("the force along {}", &c.dof.name()[1..])
    };
    let j = quasistatic_model::JointId(c.joint);
    let smallest = model
        .tree()
        .chords
        .iter()
        .map(|&ch| quasistatic_model::closure::loop_of(model, ch))
        .filter(|l| l.contains(&j))
        .min_by_key(|l| l.len());
    let Some(lp) = smallest else {
        return reason(format!(
            "{what} at this joint was constrained again through the ground by the wheel contacts"
        ));
    };
    let names: Vec<&str> = lp
        .iter()
        .map(|k| model.joints()[k.0].name.as_str())
        .collect();
    let axis = pose.joint_axes[c.joint][c.dof.axis()];
    let out_of_plane = plane_normal(lp.iter().map(|k| pose.joint_origin[k.0])).is_some_and(|n| {
        let d = (axis[0] * n[0] + axis[1] * n[1] + axis[2] * n[2]).abs();
        if c.dof.is_rotation() {
            d < 1e-6
        } else {
            d > 1.0 - 1e-6
        }
    });
    if out_of_plane {
        reason(format!(
            "the loop {} is planar, so built in space its out-of-plane constraints repeat (each freed axis removes one)",
            names.join(" - ")
        ))
    } else {
        reason(format!(
            "the loop {} constrains {what} twice (its geometry makes the constraints dependent, as in a parallelogram)",
            names.join(" - ")
        ))
    }
}

/// The unit normal of the plane through `points`, when they span one (and only one).
fn plane_normal(points: impl Iterator<Item = [f64; 3]>) -> Option<[f64; 3]> {
    let p: Vec<[f64; 3]> = points.collect();
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let norm = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let first = *p.first()?;
    let mut normal = None;
    for i in 1..p.len() {
        for k in (i + 1)..p.len() {
            let n = cross(sub(p[i], first), sub(p[k], first));
            if norm(n) > 1e-9 {
                let l = norm(n);
                normal = Some([n[0] / l, n[1] / l, n[2] / l]);
                break;
            }
        }
        if normal.is_some() {
            break;
        }
    }
    let n = normal?;
    let coplanar = p.iter().all(|q| {
        let d = sub(*q, first);
        (d[0] * n[0] + d[1] * n[1] + d[2] * n[2]).abs() < 1e-9
    });
    coplanar.then_some(n)
}

/// The changes of a suggestion, in words.
fn describe(
    model: &Model,
    pose: &quasistatic_model::Pose,
    chosen: &[Candidate],
    changed: &[(usize, JointDofs)],
) -> Vec<Relaxation> {
    changed
        .iter()
        .map(|(j, dofs)| {
            let joint = &model.joints()[*j];
            let reasons: Vec<Reason> = chosen
                .iter()
                .filter(|c| c.joint == *j)
                .map(|c| explain(model, pose, c))
                .collect();
            Relaxation {
                joint: joint.name.clone(),
                from: joint.dofs.free().collect(),
                to: dofs.free().collect(),
                explanation: reasons
                    .iter()
                    .map(Reason::to_string)
                    .collect::<Vec<_>>()
                    .join("; "),
                reasons,
            }
        })
        .collect()
}

/// The suggestions for `model` at `state` (see the module documentation).
pub fn suggest(
    model: &Model,
    state: &State,
    settings: &RelaxSettings,
) -> Result<RelaxReport, MobilityError> {
    let report = analyse(model, state, &settings.mobility)?;
    let (mobility, hyperstatism) = (report.rank.mobility, report.rank.hyperstatism);
    let mut out = RelaxReport {
        model: model.name().to_string(),
        mobility,
        hyperstatism,
        suggestions: Vec::new(),
        note: String::new(),
    };
    if hyperstatism == 0 {
        out.note = format!(
            "nothing to relax: the model is isostatic (mobility {mobility}, no redundant constraint); `relax --check --mobility N` says whether that mobility is the intended one"
        );
        return Ok(out);
    }
    let pose = PoseEvaluator::new(model, model.kinematics()).pose(model, state)?;
    let eq = equilibrium_matrix(model, &pose)?;
    let (_, _, right, _) = rank_and_nulls(&eq.a, settings.mobility.rank_tolerance)?;
    // Rows of the self-stress basis, one per column of A.
    let s: Vec<Vec<f64>> = (0..eq.columns.len())
        .map(|k| right.iter().map(|v| v[k]).collect())
        .collect();
    let cands = candidates(model, &eq.columns, &eq.column_dofs);
    let states = random_states(model, settings.states, 0x5eed);
    for laterals_first in [false, true] {
        let mut avoid: Vec<usize> = Vec::new();
        for _ in 0..settings.max.max(1) + 2 {
            let chosen = {
                let key = preference(model, &avoid, laterals_first);
                choose(&s, hyperstatism, &cands, &key)
            };
            let Some(chosen) = chosen else {
                break;
            };
            let changed = changed_joints(model, &chosen);
            // The next suggestion avoids the first joint this one changed.
            if let Some((j, _)) = changed.first() {
                avoid.push(*j);
            }
            let plain: Vec<(usize, JointDofs, String)> = changed
                .iter()
                .map(|(j, d)| (*j, *d, String::new()))
                .collect();
            let Ok(relaxed) = quasistatic_model::from_spec(&apply_changes(model, &plain)) else {
                continue;
            };
            let holds = states.iter().all(|st| {
                analyse(&relaxed, st, &settings.mobility)
                    .is_ok_and(|r| r.rank.hyperstatism == 0 && r.rank.mobility == mobility)
            });
            if !holds {
                continue;
            }
            let changes = describe(model, &pose, &chosen, &changed);
            if out.suggestions.iter().any(|x| x.changes == changes) {
                continue;
            }
            out.suggestions.push(Suggestion {
                changes,
                mobility,
                hyperstatism: 0,
                states_checked: states.len(),
            });
        }
    }
    // Best first: fewest joints changed, then fewest translations, then the order found.
    out.suggestions.sort_by_key(|s| {
        let translations: usize = s
            .changes
            .iter()
            .map(|c| {
                c.to.iter()
                    .filter(|d| !d.is_rotation() && !c.from.contains(d))
                    .count()
            })
            .sum();
        (s.changes.len(), translations)
    });
    out.suggestions.truncate(settings.max);
    if out.suggestions.is_empty() {
        out.note = "no set of freeable axes removes every redundancy: the redundant reactions are on joints with motors, springs or angles, or on the ground".into();
    }
    Ok(out)
}

/// What [`check`] finds about a hand-relaxed model.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct CheckReport {
    /// Model name.
    pub model: String,
    /// Grübler's count, as the paper prints it.
    pub formula: String,
    /// Mobility at the checked states (the largest).
    pub mobility: usize,
    /// Hyperstatism at the checked states (the largest).
    pub hyperstatism: usize,
    /// True when isostatic with the intended mobility at every checked state, hence minimal:
    /// taking back any freedom either adds a redundancy or removes a wanted motion.
    pub valid: bool,
    /// Why not, or what was checked.
    pub reason: String,
}

/// Checks that `model` is isostatic with mobility `intended` at its default state and at
/// `states` random states.
pub fn check(
    model: &Model,
    intended: usize,
    states: usize,
    settings: &MobilitySettings,
) -> Result<CheckReport, MobilityError> {
    let mut all = vec![model.default_state()];
    all.extend(random_states(model, states, 0x5eed));
    let mut mobility = 0;
    let mut hyperstatism = 0;
    let mut reason = String::new();
    let mut formula = String::new();
    for st in &all {
        let r = analyse(model, st, settings)?;
        formula = r.grubler.formula.clone();
        mobility = mobility.max(r.rank.mobility);
        hyperstatism = hyperstatism.max(r.rank.hyperstatism);
        if reason.is_empty() && r.rank.hyperstatism > 0 {
            reason = format!(
                "hyperstatic ({} redundant constraints, on {}): run `quasistatic relax` for the freedoms to add",
                r.rank.hyperstatism,
                r.rank.redundant_joints.join(", ")
            );
        } else if reason.is_empty() && r.rank.mobility > intended {
            reason = format!(
                "mobility {} where {intended} is intended: an idle motion moves {}; take back a freedom there",
                r.rank.mobility,
                r.rank.moving_parts.join(", ")
            );
        } else if reason.is_empty() && r.rank.mobility < intended {
            reason = format!(
                "mobility {} where {intended} is intended: the model is over-constrained for the wanted motion",
                r.rank.mobility
            );
        }
    }
    let valid = reason.is_empty();
    if valid {
        reason = format!(
            "isostatic with mobility {intended} at the default state and {} random states: minimal, since taking back any freedom adds a redundancy or removes the wanted motion",
            all.len() - 1
        );
    }
    Ok(CheckReport {
        model: model.name().to_string(),
        formula,
        mobility,
        hyperstatism,
        valid,
        reason,
    })
}
