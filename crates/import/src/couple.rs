//! Mechanisms the model writes for what the description only states: the differential linkage
//! a coupling of two rocker joints stands for (a bar pivoted on the body and two rods, as in
//! `models/rocker_bogie.ron`), the universal joint that stops a rod between two balls from
//! spinning idly, and which contacts carry the lateral forces.

use crate::build::Assembly;
use crate::mechanism::{Freedom, Mechanism};
use crate::{Finding, JointRole};
use nalgebra::{Isometry3, Point3, Vector3};
use quasistatic_model::Dof;
use quasistatic_model::schema::{
    AngleSpec, Axis, DofSpec, ExprSrc, FrameSpec, JointSpec, LoopSpec, NamedMap, PartSpec,
    StateVarSpec,
};

fn num(v: f64) -> ExprSrc {
    ExprSrc::Number((v * 1e9).round() / 1e9)
}

fn pt(p: Point3<f64>) -> Vec<ExprSrc> {
    vec![num(p.x), num(p.y), num(p.z)]
}

/// Adds, for each coupling of two passive rocker joints on one part, a differential linkage:
/// a bar pivoted on that part about the vertical, two rods with a ball at the bar and a
/// universal joint at an arm of each rocker, with arm heights that give the coupling's ratio.
#[allow(clippy::too_many_arguments)]
pub fn differentials(
    m: &Mechanism,
    a: &Assembly,
    t: &Isometry3<f64>,
    part_names: &[String],
    joint_names: &[Option<String>],
    parts: &mut Vec<PartSpec>,
    joints: &mut Vec<JointSpec>,
    state: &mut NamedMap<StateVarSpec>,
    loops: &mut Vec<LoopSpec>,
    findings: &mut Vec<Finding>,
    unique: &mut dyn FnMut(String) -> String,
) {
    for c in &m.couplings {
        let find = |n: &str| m.joints.iter().position(|j| j.name == n);
        let (Some(li), Some(fi)) = (find(&c.leader), find(&c.follower)) else {
            findings.push(Finding::warning(
                format!(
                    "{} couples `{}` to `{}`, which is not a joint of the description",
                    c.source, c.follower, c.leader
                ),
                Some(c.place.clone()),
                "fix the joint name",
            ));
            continue;
        };
        // Two held joints (servos): the follower is held at the leader's angle times the
        // multiplier, its own angle variable dropped.
        if let (Some(ln), Some(fname)) = (&joint_names[li], &joint_names[fi])
            && a.roles[li] == JointRole::Locked
            && a.roles[fi] == JointRole::Locked
            && hold_after(joints, state, ln, fname, c.multiplier)
        {
            findings.push(Finding::note(format!(
                "{} couples `{}` to `{}`, both held: `{}` is held at {} times the angle of `{}`",
                c.source, c.follower, c.leader, c.follower, c.multiplier, c.leader
            )));
            continue;
        }
        let usable =
            |i: usize| a.roles[i] == JointRole::Passive && !a.chords[i] && joint_names[i].is_some();
        if !usable(li) || !usable(fi) {
            findings.push(Finding::note(format!("{} couples `{}` to `{}`: one of them is not a passive joint here, so the coupling adds nothing to the mechanism", c.source, c.follower, c.leader)));
            continue;
        }
        let (jl, jf) = (&m.joints[li], &m.joints[fi]);
        let axis = |j: &crate::mechanism::Joint| match &j.freedom {
            Freedom::Hinges(h) if h.len() == 1 => Some(t.rotation * h[0]),
            Freedom::Fixed => j.axis.map(|x| t.rotation * x),
            _ => None,
        };
        let (Some(a1), Some(a2)) = (axis(jl), axis(jf)) else {
            continue;
        };
        let (gp, gl, gf) = (
            a.group_of[&jl.parent],
            a.group_of[&jl.child],
            a.group_of[&jf.child],
        );
        let (p1, p2) = (t * jl.origin, t * jf.origin);
        let span = (p1.y - p2.y).abs();
        if gp != a.group_of[&jf.parent]
            || a1.y.abs() < 0.9
            || a2.y.abs() < 0.9
            || span < 1e-3
            || c.multiplier.abs() < 1e-6
        {
            findings.push(Finding::warning(
                format!("{} couples `{}` to `{}`, but the importer writes a differential only for two pins about the lateral axis on one part, on either side: the joints stay independent (an open differential)", c.source, c.follower, c.leader),
                Some(c.place.clone()),
                "add the differential's linkage to the model by hand (see models/rocker_bogie.ron)",
            ));
            continue;
        }
        // `--differential` means turning opposite ways about the lateral axis, whatever the
        // signs the file gives the two pins' axes (a mirrored description often flips one);
        // a file's own coupling (`<mimic>`) is in its joints' coordinates.
        let multiplier = if c.source == "--differential" {
            -c.multiplier.abs() * (a1.y / a2.y).signum()
        } else {
            c.multiplier
        };
        let h1 = 0.4 * span / 2.0;
        let h2 = -(h1 * a1.y) / (multiplier * a2.y);
        let (x_p, y_mid, z_p) = (
            (p1.x + p2.x) / 2.0,
            (p1.y + p2.y) / 2.0,
            (p1.z + p2.z) / 2.0,
        );
        let center = Point3::new(x_p - 0.4 * span / 2.0, y_mid, z_p + h1);
        let d = 0.85 * span / 2.0;
        let bar = unique(format!(
            "differential_{}",
            crate::mechanism::ident(&jl.name)
        ));
        let pivot_angle = format!("q_{bar}");
        parts.push(PartSpec {
            name: bar.clone(),
            mass: ExprSrc::Number(0.0),
            com: None,
            doc: format!(
                "differential bar standing for {} (massless, added by the importer)",
                c.source
            ),
        });
        state.insert(
            &pivot_angle,
            StateVarSpec {
                default: 0.0,
                unit: "rad".into(),
                doc: "differential bar's angle (follows from the loop)".into(),
            },
        );
        joints.push(JointSpec {
            angle: Some(ExprSrc::Text(pivot_angle)),
            doc: "differential pivot (added by the importer)".into(),
            ..JointSpec::new(
                unique(format!("{bar}_pivot")),
                (part_names[gp].clone(), bar.clone()),
                pt(center),
                DofSpec::Revolute(Axis::Z),
            )
        });
        for (p, h, g, jn) in [(p1, h1, gl, &jl.name), (p2, h2, gf, &jf.name)] {
            let side = if p.y >= y_mid { 1.0 } else { -1.0 };
            let end = Point3::new(center.x, y_mid + side * d, center.z);
            let arm = Point3::new(p.x, end.y, p.z + h);
            let rod = unique(format!("diff_link_{}", crate::mechanism::ident(jn)));
            parts.push(PartSpec {
                name: rod.clone(),
                mass: ExprSrc::Number(0.0),
                com: None,
                doc: format!(
                    "rod from the differential bar to `{jn}` (massless, added by the importer)"
                ),
            });
            joints.push(JointSpec {
                doc: "ball at the bar (closes the differential loop)".into(),
                ..JointSpec::new(
                    unique(format!("{rod}_bar")),
                    (bar.clone(), rod.clone()),
                    pt(end),
                    DofSpec::Spherical,
                )
            });
            let along = arm - end;
            let mut angles = Vec::new();
            for (axis, k) in [(Dof::Ry, "pitch"), (Dof::Rz, "yaw")] {
                let v = format!("q_{rod}_{k}");
                state.insert(
                    &v,
                    StateVarSpec {
                        default: 0.0,
                        unit: "rad".into(),
                        doc: "rod angle at its rocker (follows from the loop)".into(),
                    },
                );
                angles.push(AngleSpec {
                    axis,
                    angle: ExprSrc::Text(v),
                });
            }
            joints.push(JointSpec {
                frame: Some(FrameSpec {
                    x: vec![num(along.x), num(along.y), num(along.z)],
                    y: vec![num(0.0), num(1.0), num(0.0)],
                }),
                angles,
                doc: "universal joint at the rocker's arm (the rod cannot spin)".into(),
                ..JointSpec::new(
                    unique(format!("{rod}_arm")),
                    (rod.clone(), part_names[g].clone()),
                    pt(arm),
                    DofSpec::Universal(Axis::Y, Axis::Z),
                )
            });
        }
        let independent = joints
            .iter()
            .find(|j| Some(&j.name) == joint_names[li].as_ref())
            .and_then(|j| j.angle.as_ref())
            .map(ExprSrc::text);
        if let Some(ind) = independent {
            loops.push(LoopSpec {
                name: format!("differential {} / {}", jl.name, jf.name),
                independent: vec![ind],
                doc: format!("written for {}", c.source),
            });
        }
        findings.push(Finding::note(format!(
            "{} couples `{}` to `{}` (ratio {multiplier} in the joints' angles): written as a differential bar with two rods",
            c.source, c.follower, c.leader
        )));
    }
}

/// Holds the written joint `follower` at `multiplier` times the angle of the written joint
/// `leader`, both held joints with an angle variable each; drops the follower's variable.
/// False (nothing changed) where either is not such a joint.
fn hold_after(
    joints: &mut [JointSpec],
    state: &mut NamedMap<StateVarSpec>,
    leader: &str,
    follower: &str,
    multiplier: f64,
) -> bool {
    let held_var = |j: &JointSpec| match (&j.dofs, &j.angle) {
        (DofSpec::Fixed, Some(ExprSrc::Text(v))) => Some(v.clone()),
        _ => None,
    };
    let Some(lead) = joints.iter().find(|j| j.name == leader).and_then(held_var) else {
        return false;
    };
    let Some(f) = joints.iter_mut().find(|j| j.name == follower) else {
        return false;
    };
    let Some(own) = held_var(f) else {
        return false;
    };
    f.angle = Some(ExprSrc::Text(format!("{multiplier:?} * {lead}")));
    state.0.retain(|(name, _)| *name != own);
    true
}

/// A part held only by two ball joints spins idly about the line through them: the ball that
/// is on the spanning tree becomes a universal joint across that line (the rod's spin is
/// held), with its two angles.
pub fn idle_rods(
    joints: &mut [JointSpec],
    chords: &[String],
    state: &mut NamedMap<StateVarSpec>,
    contacts: &[String],
    findings: &mut Vec<Finding>,
) {
    let parts: Vec<String> = joints
        .iter()
        .flat_map(|j| [j.parts.0.clone(), j.parts.1.clone()])
        .collect();
    for p in parts.iter().collect::<std::collections::BTreeSet<_>>() {
        if contacts.contains(p) {
            continue;
        }
        let on: Vec<usize> = (0..joints.len())
            .filter(|&i| joints[i].parts.0 == *p || joints[i].parts.1 == *p)
            .collect();
        let [i, k] = on.as_slice() else { continue };
        if !(joints[*i].dofs == DofSpec::Spherical && joints[*k].dofs == DofSpec::Spherical) {
            continue;
        }
        let (tree, other) = if chords.contains(&joints[*i].name) {
            (*k, *i)
        } else {
            (*i, *k)
        };
        let at = |j: &JointSpec| -> Option<Vector3<f64>> {
            let v: Option<Vec<f64>> = j
                .origin
                .iter()
                .map(|e| match e {
                    ExprSrc::Number(x) => Some(*x),
                    ExprSrc::Text(_) => None,
                })
                .collect();
            v.filter(|v| v.len() == 3)
                .map(|v| Vector3::new(v[0], v[1], v[2]))
        };
        let (Some(a), Some(b)) = (at(&joints[tree]), at(&joints[other])) else {
            continue;
        };
        let Some(along) = crate::mechanism::unit(b - a) else {
            continue;
        };
        let y = crate::build::perpendicular(along);
        let j = &mut joints[tree];
        j.frame = Some(FrameSpec {
            x: vec![num(along.x), num(along.y), num(along.z)],
            y: vec![num(y.x), num(y.y), num(y.z)],
        });
        j.dofs = DofSpec::Universal(Axis::Y, Axis::Z);
        if let Some(ExprSrc::Text(old)) = j.angle.take() {
            state.0.retain(|(n, _)| *n != old);
        }
        j.angle_axis = None;
        for (axis, k) in [(Dof::Ry, 1), (Dof::Rz, 2)] {
            let v = format!("q_{}_{k}", j.name);
            state.insert(
                &v,
                StateVarSpec {
                    default: 0.0,
                    unit: "rad".into(),
                    doc: format!("angle {k} of joint `{}` (follows from the loop)", j.name),
                },
            );
            j.angles.push(AngleSpec {
                axis,
                angle: ExprSrc::Text(v),
            });
        }
        j.doc.push_str(
            "; a ball in the file, written universal: the part between two balls would spin idly",
        );
        findings.push(Finding::note(format!("part `{p}` hangs between two ball joints and would spin idly about the line through them: joint `{}` is written as a universal joint across that line", j.name)));
    }
}

/// Which contacts carry lateral force: as the file says (a tread that slides along its axle
/// carries none), else the two wheels farthest apart along x, on opposite sides if possible,
/// so that their lateral forces hold both sideways motion and yaw.
pub fn lateral_pair(m: &Mechanism, a: &Assembly, t: &Isometry3<f64>) -> Vec<bool> {
    let flags: Vec<bool> = a
        .wheels
        .iter()
        .map(|w| m.link(&w.link).is_some_and(|l| l.lateral_free))
        .collect();
    if flags.iter().any(|f| *f) {
        return flags.iter().map(|f| !f).collect();
    }
    let c: Vec<Point3<f64>> = a.wheels.iter().map(|w| t * w.center).collect();
    let mut best = (f64::NEG_INFINITY, 0, 0);
    for i in 0..c.len() {
        for k in i + 1..c.len() {
            let score = (c[i].x - c[k].x).abs() + 1e-3 * (c[i].y - c[k].y).abs();
            if score > best.0 + 1e-9 {
                best = (score, i, k);
            }
        }
    }
    (0..c.len())
        .map(|i| c.len() < 2 || i == best.1 || i == best.2)
        .collect()
}
