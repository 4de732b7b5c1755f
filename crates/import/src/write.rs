//! Writes the assembled mechanism as a model file: the nominal frame (x forward, y left, z up,
//! the origin on the ground under the wheels), parts with their masses, joints with frames,
//! freedoms, motors, springs and angles, the differentials that couplings stand for, the
//! contacts and the states a rover's questions need.

use crate::build::{Assembly, leftward, perpendicular};
use crate::mechanism::{Freedom, Mechanism, ident};
use crate::{Finding, JointRole};
use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use quasistatic_model::Dof;
use quasistatic_model::schema::{
    AngleSpec, Axis, ContactSpec, DofSpec, ExprSrc, FrameSpec, JointSpec, ModelFile, MotorSpec,
    NamedMap, PartSpec, RotationSpec, Space, SpringSpec, StateVarSpec,
};
use std::collections::BTreeSet;

/// Torque limit written for a driven wheel whose file gives no usable effort limit, N m.
pub const DEFAULT_TORQUE: f64 = 10.0;

fn round(v: f64) -> f64 {
    let r = (v * 1e9).round() / 1e9;
    if r == 0.0 { 0.0 } else { r }
}

fn num(v: f64) -> ExprSrc {
    ExprSrc::Number(round(v))
}

fn vec3(v: Vector3<f64>) -> Vec<ExprSrc> {
    vec![num(v.x), num(v.y), num(v.z)]
}

fn point(p: Point3<f64>) -> Vec<ExprSrc> {
    vec3(p.coords)
}

/// Frame and freedoms of an axis-like joint: the axis along a nominal axis when it is one.
fn axis_frame(a: Vector3<f64>) -> (Option<FrameSpec>, Axis) {
    for (k, e, axis) in [
        (0, Vector3::x(), Axis::X),
        (1, Vector3::y(), Axis::Y),
        (2, Vector3::z(), Axis::Z),
    ] {
        let d = a.dot(&e);
        if (d.abs() - 1.0).abs() < 1e-9 {
            if d > 0.0 {
                return (None, axis);
            }
            // Flip the frame so that its axis is the file's (a positive angle is the file's).
            let frame = match k {
                0 => (Vector3::new(-1.0, 0.0, 0.0), Vector3::new(0.0, -1.0, 0.0)),
                1 => (Vector3::x(), Vector3::new(0.0, -1.0, 0.0)),
                _ => (Vector3::x(), Vector3::new(0.0, -1.0, 0.0)),
            };
            return (
                Some(FrameSpec {
                    x: vec3(frame.0),
                    y: vec3(frame.1),
                }),
                axis,
            );
        }
    }
    let x = perpendicular(a);
    (
        Some(FrameSpec {
            x: vec3(x),
            y: vec3(a),
        }),
        Axis::Y,
    )
}

/// The frame with `y` along `a` and `z` along `b` (made orthogonal).
fn yz_frame(a: Vector3<f64>, b: Vector3<f64>) -> FrameSpec {
    let z = crate::mechanism::unit(b - a * a.dot(&b)).unwrap_or_else(|| perpendicular(a));
    FrameSpec {
        x: vec3(a.cross(&z)),
        y: vec3(a),
    }
}

/// The transform from the description's world frame to the nominal frame, and the findings
/// about it.
fn nominal(m: &Mechanism, a: &Assembly) -> (Isometry3<f64>, Option<String>) {
    let wheel_mean = a
        .wheels
        .iter()
        .map(|w| w.center.coords)
        .sum::<Vector3<f64>>()
        / a.wheels.len().max(1) as f64;
    let root_point = m
        .links
        .iter()
        .find(|l| a.group_of.get(&l.name) == Some(&0))
        .map(|l| l.pose.translation.vector)
        .unwrap_or(wheel_mean);
    let body = m
        .links
        .iter()
        .filter(|l| a.group_of.get(&l.name) == Some(&0) && l.mass.unwrap_or(0.0) > 0.0);
    let (mass, moment) = body.fold((0.0, Vector3::zeros()), |(s, mo), l| {
        (
            s + l.mass.unwrap_or(0.0),
            mo + l.com.coords * l.mass.unwrap_or(0.0),
        )
    });
    let above = if mass > 0.0 {
        moment / mass
    } else {
        root_point
    };
    let down = match m.gravity {
        Some(g) if g.norm() > 0.0 => g.z < 0.0,
        _ => above.z >= wheel_mean.z,
    };
    let (rotation, note) = if down {
        (UnitQuaternion::identity(), None)
    } else {
        (
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)),
            Some("the description's z axis points down (the body lies below the wheels' centres in +z): it is turned half a turn about x, so that y points left and z up".to_string()),
        )
    };
    let turned: Vec<(Vector3<f64>, f64)> = a
        .wheels
        .iter()
        .map(|w| (rotation * w.center.coords, w.radius))
        .collect();
    let n = turned.len().max(1) as f64;
    let cx = turned.iter().map(|(c, _)| c.x).sum::<f64>() / n;
    let cy = turned.iter().map(|(c, _)| c.y).sum::<f64>() / n;
    let ground = turned.iter().map(|(c, r)| c.z - r).sum::<f64>() / n;
    (
        Isometry3::from_parts(
            Translation3::new(-cx, -cy, -ground),
            UnitQuaternion::identity(),
        ) * Isometry3::from_parts(Translation3::identity(), rotation),
        note,
    )
}

/// Everything written, with the names the model uses.
pub struct Written {
    /// The model file.
    pub file: ModelFile,
    /// The model's part name of every group.
    pub part_names: Vec<String>,
    /// The model's name for every joint of the description (rigid ones merged: none).
    pub joint_names: Vec<Option<String>>,
    /// What writing found.
    pub findings: Vec<Finding>,
}

/// Writes the model.
pub fn write(m: &Mechanism, a: &Assembly, source: &str) -> Written {
    let (t, note) = nominal(m, a);
    let mut findings: Vec<Finding> = note.into_iter().map(Finding::note).collect();
    let mut used = BTreeSet::new();
    let mut unique = |base: String| {
        let mut name = base.clone();
        let mut k = 2;
        while !used.insert(name.clone()) {
            name = format!("{base}_{k}");
            k += 1;
        }
        name
    };
    // Parts: named after their heaviest link (the first link when none has mass).
    let link = |n: &str| m.link(n);
    let mut part_names = Vec::new();
    let mut parts = Vec::new();
    for links in &a.groups {
        let heaviest = links
            .iter()
            .filter_map(|n| link(n))
            .filter(|l| l.mass.unwrap_or(0.0) > 0.0)
            .max_by(|x, y| x.mass.unwrap_or(0.0).total_cmp(&y.mass.unwrap_or(0.0)));
        let named = heaviest
            .map(|l| l.name.clone())
            .or_else(|| {
                links
                    .iter()
                    .find(|n| {
                        !matches!(n.as_str(), "world" | "ground" | "map" | "odom")
                            && !n.contains("footprint")
                    })
                    .cloned()
            })
            .unwrap_or_else(|| links[0].clone());
        let name = unique(ident(&named));
        let (mut mass, mut moment) = (0.0, Vector3::zeros());
        for l in links.iter().filter_map(|n| link(n)) {
            let lm = l.mass.unwrap_or(0.0).max(0.0);
            mass += lm;
            moment += (t * l.com).coords * lm;
        }
        let doc = if links.len() > 1 {
            format!("links {}", links.join(", "))
        } else {
            String::new()
        };
        parts.push(PartSpec {
            name: name.clone(),
            mass: num(mass),
            com: (mass > 0.0).then(|| vec3(moment / mass)),
            doc,
        });
        part_names.push(name);
    }
    let mut parameters = NamedMap::default();
    parameters.insert("g", ExprSrc::Number(9.81));
    let mut state = NamedMap::default();
    let var = |doc: String, unit: &str| StateVarSpec {
        default: 0.0,
        unit: unit.into(),
        doc,
    };
    state.insert(
        "pitch",
        var("body pitch, positive raises the front".into(), "rad"),
    );
    state.insert(
        "roll",
        var("body roll, positive lowers the right side".into(), "rad"),
    );
    let mut joints = Vec::new();
    let mut joint_names = Vec::new();
    let radii: BTreeSet<u64> = a.wheels.iter().map(|w| round(w.radius).to_bits()).collect();
    let limits: BTreeSet<u64> = m
        .joints
        .iter()
        .zip(&a.roles)
        .filter(|(_, r)| **r == JointRole::Motor)
        .map(|(j, _)| motor_limit(j.effort).0.to_bits())
        .collect();
    if limits.len() == 1 {
        parameters.insert(
            "max_trq",
            num(f64::from_bits(*limits.iter().next().unwrap_or(&0))),
        );
    }
    for (ji, j) in m.joints.iter().enumerate() {
        let role = a.roles[ji];
        let (Some(&gp), Some(&gc)) = (a.group_of.get(&j.parent), a.group_of.get(&j.child)) else {
            joint_names.push(None);
            continue;
        };
        if role == JointRole::Rigid || gp == gc {
            joint_names.push(None);
            continue;
        }
        let name = unique(ident(&j.name));
        joint_names.push(Some(name.clone()));
        let chord = a.chords[ji];
        let freedom = match (&j.freedom, j.axis) {
            (Freedom::Fixed, Some(axis)) if role == JointRole::Passive && !j.closes_loop => {
                Freedom::Hinges(vec![axis])
            }
            (f, _) => f.clone(),
        };
        let mut spec = JointSpec {
            doc: format!("{} `{}` ({})", m.format.name(), j.name, j.file_type),
            ..JointSpec::new(
                name.clone(),
                (part_names[gp].clone(), part_names[gc].clone()),
                point(t * j.origin),
                DofSpec::Fixed,
            )
        };
        if let Some((lo, hi)) = j.limits {
            spec.doc.push_str(&format!(
                "; range [{}, {}] in the file",
                round(lo),
                round(hi)
            ));
        }
        let angle_var = format!("q_{name}");
        // A locked joint is held at the state's angle (written `dofs: Fixed` with its angle).
        let holds = role == JointRole::Locked;
        let moves = (role == JointRole::Passive && !chord) || holds;
        let ctx = FreedomContext {
            m,
            a,
            ji,
            t: &t,
            role,
            moves,
            angle_var: &angle_var,
        };
        set_freedom(&mut spec, freedom, &ctx, &mut state);
        if holds {
            hold(&mut spec, &mut state, &angle_var, &j.name);
        }
        // The file's limits bound a moving hinge's or slider's angle (the frame keeps the
        // file's sign, and the nominal pose is the file's zero), where they contain it.
        if let Some((lo, hi)) = j.limits
            && spec.angle.is_some()
            && role != JointRole::Motor
            && matches!(spec.dofs, DofSpec::Revolute(_) | DofSpec::Prismatic(_))
            && lo < 0.0
            && 0.0 < hi
        {
            spec.range = Some((num(lo), num(hi)));
        }
        if role == JointRole::Motor {
            let (limit, ok) = motor_limit(j.effort);
            if !ok {
                findings.push(Finding::warning(format!("wheel joint `{}` has no usable effort limit ({}): its motor gets {DEFAULT_TORQUE} N m", j.name, j.effort.map(|e| format!("{e:.3e}")).unwrap_or("none".into())), Some(j.place.clone()), "set the real torque limit with --param max_trq=... or edit the model"));
            }
            spec.motor = Some(MotorSpec {
                axis: None,
                limit: if limits.len() == 1 {
                    ExprSrc::Text("max_trq".into())
                } else {
                    num(limit)
                },
            });
        }
        if let (Some((k, rest)), DofSpec::Revolute(_) | DofSpec::Prismatic(_)) =
            (j.spring, &spec.dofs)
        {
            spec.spring = Some(SpringSpec::Torsion {
                axis: None,
                stiffness: num(k),
                rest: num(rest),
                preload: ExprSrc::Number(0.0),
            });
        }
        joints.push(spec);
    }
    let mut loops = Vec::new();
    crate::couple::differentials(
        m,
        a,
        &t,
        &part_names,
        &joint_names,
        &mut parts,
        &mut joints,
        &mut state,
        &mut loops,
        &mut findings,
        &mut unique,
    );
    // Contacts.
    let mut contacts = Vec::new();
    let lateral = crate::couple::lateral_pair(m, a, &t);
    let mut states_slope = NamedMap::default();
    states_slope.insert("pitch", 0.1745);
    for (wi, w) in a.wheels.iter().enumerate() {
        let part = &part_names[a.group_of[&w.link]];
        let cname = unique(format!("contact_{}", ident(&w.link)));
        let delta = format!("delta_{}", ident(&w.link));
        state.insert(
            &delta,
            var(
                format!(
                    "contact angle of wheel `{}` from the downward vertical, positive ahead",
                    w.link
                ),
                "rad",
            ),
        );
        states_slope.insert(&delta, 0.1745);
        let radius = if radii.len() == 1 {
            parameters.insert("r", num(w.radius));
            ExprSrc::Text("r".into())
        } else {
            num(w.radius)
        };
        let axis = leftward(t.rotation * w.axis);
        contacts.push(ContactSpec {
            name: cname,
            wheel: part.clone(),
            radius,
            angle: ExprSrc::Text(delta),
            lateral: lateral[wi],
            center: Some(point(t * w.center)),
            axis: ((axis - Vector3::y()).norm() > 1e-9).then(|| vec3(axis)),
            rolling: None,
            doc: format!("wheel `{}`, radius from the {}", w.link, w.radius_source),
        });
    }
    let chords: Vec<String> = joint_names
        .iter()
        .zip(&a.chords)
        .filter(|(_, c)| **c)
        .filter_map(|(n, _)| n.clone())
        .collect();
    let wheel_parts: Vec<String> = contacts.iter().map(|c| c.wheel.clone()).collect();
    crate::couple::idle_rods(
        &mut joints,
        &chords,
        &mut state,
        &wheel_parts,
        &mut findings,
    );
    let mut states = NamedMap::default();
    states.insert("flat", NamedMap::default());
    states.insert("slope10", states_slope);
    let mut side = NamedMap::default();
    side.insert("roll", 0.1745);
    states.insert("side_slope10", side);
    let file = ModelFile {
        name: ident(&m.name),
        description: format!(
            "imported from {source} ({}) by quasistatic import",
            m.format.name()
        ),
        space: Space::Spatial,
        gravity: Some(vec![
            ExprSrc::Number(0.0),
            ExprSrc::Number(0.0),
            ExprSrc::Text("-g".into()),
        ]),
        parameters,
        state,
        states,
        root: Some(part_names[0].clone()),
        attitude: vec![
            RotationSpec {
                axis: vec![
                    ExprSrc::Number(0.0),
                    ExprSrc::Number(-1.0),
                    ExprSrc::Number(0.0),
                ],
                angle: ExprSrc::Text("pitch".into()),
            },
            RotationSpec {
                axis: vec![
                    ExprSrc::Number(1.0),
                    ExprSrc::Number(0.0),
                    ExprSrc::Number(0.0),
                ],
                angle: ExprSrc::Text("roll".into()),
            },
        ],
        parts,
        joints,
        contacts,
        loops,
    };
    Written {
        file,
        part_names,
        joint_names,
        findings,
    }
}

/// What [`set_freedom`] needs to know about the joint.
struct FreedomContext<'a> {
    m: &'a Mechanism,
    a: &'a Assembly,
    ji: usize,
    t: &'a Isometry3<f64>,
    role: JointRole,
    moves: bool,
    angle_var: &'a str,
}

/// The frame, freedoms and angles of a joint from its freedoms in the description.
/// Turns a hinge or slide written by [`set_freedom`] into a fixed joint held at its angle (the
/// servo's), its state variable saying so.
fn hold(spec: &mut JointSpec, state: &mut NamedMap<StateVarSpec>, angle_var: &str, joint: &str) {
    let axis = match spec.dofs {
        DofSpec::Revolute(a) => a.rotation(),
        DofSpec::Prismatic(a) => a.translation(),
        _ => return,
    };
    spec.dofs = DofSpec::Fixed;
    spec.angle_axis = Some(axis);
    spec.range = None;
    if let Some((_, v)) = state.0.iter_mut().find(|(name, _)| name == angle_var) {
        v.doc = format!("angle at which a servo holds joint `{joint}` (locked: no freedom)");
    }
}

fn set_freedom(
    spec: &mut JointSpec,
    freedom: Freedom,
    ctx: &FreedomContext,
    state: &mut NamedMap<StateVarSpec>,
) {
    let FreedomContext {
        m,
        a,
        ji,
        t,
        role,
        moves,
        angle_var,
    } = *ctx;
    let j = &m.joints[ji];
    let angle_var = angle_var.to_string();
    let var = |doc: String, unit: &str| StateVarSpec {
        default: 0.0,
        unit: unit.into(),
        doc,
    };
    match freedom {
        Freedom::Hinges(axes) if axes.len() == 1 => {
            let mut axis = t.rotation * axes[0];
            if role == JointRole::Motor {
                // A motor's positive torque drives forward about the left-pointing axle.
                axis = leftward(axis);
            }
            let (frame, k) = axis_frame(axis);
            spec.frame = frame;
            spec.dofs = DofSpec::Revolute(k);
            if moves {
                spec.angle = Some(ExprSrc::Text(angle_var.clone()));
                state.insert(
                    &angle_var,
                    var(format!("angle of joint `{}`", j.name), "rad"),
                );
            }
        }
        Freedom::Hinges(axes) if axes.len() == 2 => {
            spec.frame = Some(yz_frame(t.rotation * axes[0], t.rotation * axes[1]));
            spec.dofs = DofSpec::Universal(Axis::Y, Axis::Z);
            if moves {
                for (k, axis) in [(1, Dof::Ry), (2, Dof::Rz)] {
                    let v = format!("{angle_var}_{k}");
                    spec.angles.push(AngleSpec {
                        axis,
                        angle: ExprSrc::Text(v.clone()),
                    });
                    state.insert(&v, var(format!("angle {k} of joint `{}`", j.name), "rad"));
                }
            }
        }
        Freedom::Hinges(_) | Freedom::Ball(_) => {
            // The frame's axes: the nominal ones, or z along a ball's slide.
            let axes = match freedom {
                Freedom::Ball(Some(s)) => {
                    let s = t.rotation * s;
                    let x = perpendicular(s);
                    spec.frame = Some(FrameSpec {
                        x: vec3(x),
                        y: vec3(s.cross(&x)),
                    });
                    spec.dofs = DofSpec::SphericalSlider(Axis::Z);
                    [x, s.cross(&x), s]
                }
                _ => {
                    spec.dofs = DofSpec::Spherical;
                    [Vector3::x(), Vector3::y(), Vector3::z()]
                }
            };
            if moves {
                // A ball on the spanning tree moves its loop about the axis of the pins
                // beside it (a suspension's plane), which its angle follows.
                let near = loop_axis(m, a, ji)
                    .map(|v| t.rotation * v)
                    .unwrap_or(Vector3::y());
                let k = (0..3)
                    .max_by(|&p, &q| {
                        axes[p]
                            .dot(&near)
                            .abs()
                            .total_cmp(&axes[q].dot(&near).abs())
                    })
                    .unwrap_or(1);
                spec.angle = Some(ExprSrc::Text(angle_var.clone()));
                spec.angle_axis = Some([Dof::Rx, Dof::Ry, Dof::Rz][k]);
                state.insert(
                    &angle_var,
                    var(
                        format!(
                            "angle of joint `{}` about its {} axis",
                            j.name,
                            ["x", "y", "z"][k]
                        ),
                        "rad",
                    ),
                );
            }
        }
        Freedom::Slide(s) | Freedom::Cylindrical(s) => {
            let (frame, k) = axis_frame(t.rotation * s);
            spec.frame = frame;
            spec.dofs = if matches!(freedom, Freedom::Slide(_)) {
                DofSpec::Prismatic(k)
            } else {
                DofSpec::Cylindrical(k)
            };
            if moves && matches!(freedom, Freedom::Slide(_)) {
                spec.angle = Some(ExprSrc::Text(angle_var.clone()));
                state.insert(
                    &angle_var,
                    var(format!("travel of joint `{}`", j.name), "m"),
                );
            }
        }
        Freedom::Planar(nrm) => {
            let nrm = t.rotation * nrm;
            let x = perpendicular(nrm);
            spec.frame = Some(FrameSpec {
                x: vec3(x),
                y: vec3(nrm.cross(&x)),
            });
            spec.dofs = DofSpec::Dofs(vec![Dof::Tx, Dof::Ty, Dof::Rz]);
        }
        Freedom::Fixed | Freedom::Free => spec.dofs = DofSpec::Fixed,
    }
}

/// The axis of a passive single-hinge joint on either link of joint `ji` (world frame).
fn loop_axis(m: &Mechanism, a: &Assembly, ji: usize) -> Option<Vector3<f64>> {
    let j = &m.joints[ji];
    let groups = [a.group_of.get(&j.parent), a.group_of.get(&j.child)];
    m.joints.iter().enumerate().find_map(|(k, o)| {
        let touches = groups.contains(&a.group_of.get(&o.parent))
            || groups.contains(&a.group_of.get(&o.child));
        match (&o.freedom, a.roles[k]) {
            (Freedom::Hinges(h), JointRole::Passive) if k != ji && touches && h.len() == 1 => {
                Some(h[0])
            }
            _ => None,
        }
    })
}

/// The torque limit of a wheel motor from the file's effort, and whether the file's was used.
pub fn motor_limit(effort: Option<f64>) -> (f64, bool) {
    match effort {
        Some(e) if e > 0.0 && e <= 1e6 => (round(e), true),
        _ => (DEFAULT_TORQUE, false),
    }
}
