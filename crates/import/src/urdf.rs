//! URDF (after xacro expansion): links, joints (`<mimic>` as a coupling), transmissions and
//! `ros2_control` blocks (what the file actuates), and the `<gazebo>` extensions that matter to
//! a mechanism: SDF links and joints that close loops, springs, mimic and drive plugins.

use crate::elem::{self, Elem};
use crate::error::ImportError;
use crate::mechanism::{Coupling, Drive, Format, Freedom, Joint, Link, Mechanism, Shape, unit};
use crate::pose::{inertia_moments, xyz_rpy};
use crate::sdf;
use nalgebra::{Isometry3, Point3, Vector3};
use std::collections::HashMap;

/// A link as written: its inertial and shapes in its own frame.
struct RawLink<'a> {
    elem: &'a Elem,
    mass: Option<f64>,
    com: Point3<f64>,
    inertia: Option<[f64; 3]>,
    /// (kind, radius, local pose of the shape).
    shapes: Vec<(bool, f64, Isometry3<f64>)>,
}

/// Reads a URDF robot element into a mechanism.
pub fn read(robot: &Elem, format: Format) -> Result<Mechanism, ImportError> {
    if robot.name != "robot" {
        return Err(robot.error(
            format!("the root element is <{}>, not <robot>", robot.name),
            "a URDF file's root element is <robot>; use --format to read another format",
        ));
    }
    let mut m = Mechanism::new(robot.attr("name").unwrap_or("robot"), format);
    let mut raw = Vec::new();
    for l in robot.all("link") {
        raw.push(raw_link(l)?);
    }
    let index: HashMap<&str, usize> = raw
        .iter()
        .enumerate()
        .filter_map(|(i, l)| l.elem.attr("name").map(|n| (n, i)))
        .collect();
    // The joint tree: each child's joint, and the joint's pose in its parent.
    let mut parent_of: HashMap<&str, (&str, Isometry3<f64>, &Elem)> = HashMap::new();
    for j in robot.all("joint") {
        let name = j
            .attr("name")
            .ok_or_else(|| j.error("a <joint> without a name", "add `name=\"...\"`"))?;
        let link_of = |tag: &str| -> Result<&str, ImportError> {
            let e = j.child(tag).ok_or_else(|| {
                j.error(
                    format!("joint `{name}` has no <{tag}>"),
                    format!("add <{tag} link=\"...\"/>"),
                )
            })?;
            let l = e.attr("link").ok_or_else(|| {
                e.error(
                    format!("<{tag}> of joint `{name}` has no `link`"),
                    "add `link=\"...\"`",
                )
            })?;
            if !index.contains_key(l) {
                return Err(e.error(
                    format!("joint `{name}` names link `{l}`, which is not defined"),
                    format!("define <link name=\"{l}\"> or fix the name"),
                ));
            }
            Ok(l)
        };
        let (parent, child) = (link_of("parent")?, link_of("child")?);
        if parent_of.contains_key(child) {
            return Err(j.error(
                format!("link `{child}` is the child of two joints"),
                "URDF describes a tree: close loops in SDF (a <gazebo> block or an .sdf file) or in MJCF",
            ));
        }
        parent_of.insert(child, (parent, origin(j)?, j));
    }
    // World poses by walking up to the root (depth bounded by the number of links).
    let mut poses: HashMap<&str, Isometry3<f64>> = HashMap::new();
    for l in &raw {
        let Some(name) = l.elem.attr("name") else {
            continue;
        };
        let mut chain = Vec::new();
        let mut at = name;
        while let Some((p, pose, _)) = parent_of.get(at) {
            if poses.contains_key(at) || chain.len() > raw.len() {
                break;
            }
            chain.push((at, *pose));
            at = p;
        }
        if chain.len() > raw.len() {
            return Err(l.elem.error(
                format!("the joints above link `{name}` form a cycle"),
                "URDF describes a tree",
            ));
        }
        let mut pose = poses.get(at).copied().unwrap_or_else(Isometry3::identity);
        poses.entry(at).or_insert(pose);
        for (n, p) in chain.into_iter().rev() {
            pose *= p;
            poses.insert(n, pose);
        }
    }
    for l in &raw {
        let name = l.elem.attr("name").unwrap_or_default();
        let pose = poses.get(name).copied().unwrap_or_else(Isometry3::identity);
        m.links.push(world_link(l, name, pose));
    }
    for j in robot.all("joint") {
        joint(&mut m, j, &poses)?;
    }
    for e in robot.elems() {
        match e.name.as_str() {
            "link" | "joint" | "material" => {}
            "transmission" => transmission(&mut m, e),
            "ros2_control" => ros2_control(&mut m, e),
            "gazebo" => sdf::gazebo_extension(&mut m, e, &poses)?,
            _ => m.skip(e, "not a part of a URDF mechanism"),
        }
    }
    Ok(m)
}

fn origin(e: &Elem) -> Result<Isometry3<f64>, ImportError> {
    let Some(o) = e.child("origin") else {
        return Ok(Isometry3::identity());
    };
    let xyz = o
        .attr("xyz")
        .map(|t| elem::numbers(o, "xyz", t, 3))
        .transpose()?
        .unwrap_or(vec![0.0; 3]);
    let rpy = o
        .attr("rpy")
        .map(|t| elem::numbers(o, "rpy", t, 3))
        .transpose()?
        .unwrap_or(vec![0.0; 3]);
    Ok(xyz_rpy([xyz[0], xyz[1], xyz[2]], [rpy[0], rpy[1], rpy[2]]))
}

fn raw_link(l: &Elem) -> Result<RawLink<'_>, ImportError> {
    if l.attr("name").is_none() {
        return Err(l.error("a <link> without a name", "add `name=\"...\"`"));
    }
    let (mut mass, mut com, mut inertia) = (None, Point3::origin(), None);
    if let Some(i) = l.child("inertial") {
        let o = origin(i)?;
        com = Point3::from(o.translation.vector);
        if let Some(me) = i.child("mass") {
            mass = elem::attr_number(me, "value")?;
        }
        if let Some(t) = i.child("inertia") {
            let g = |k: &str| elem::attr_number(t, k).map(|v| v.unwrap_or(0.0));
            inertia = Some(inertia_moments(g)?);
        }
    }
    let mut shapes = Vec::new();
    for c in l.geometry_sources() {
        let o = origin(c)?;
        let Some(g) = c.child("geometry") else {
            continue;
        };
        if let Some(cy) = g.child("cylinder") {
            if let Some(r) = elem::attr_number(cy, "radius")? {
                shapes.push((true, r, o));
            }
        } else if let Some(s) = g.child("sphere")
            && let Some(r) = elem::attr_number(s, "radius")?
        {
            shapes.push((false, r, o));
        }
    }
    Ok(RawLink {
        elem: l,
        mass,
        com,
        inertia,
        shapes,
    })
}

fn world_link(l: &RawLink, name: &str, pose: Isometry3<f64>) -> Link {
    let shapes = l
        .shapes
        .iter()
        .map(|&(cyl, radius, local)| {
            let p = pose * local;
            let center = Point3::from(p.translation.vector);
            if cyl {
                Shape::Cylinder {
                    radius,
                    axis: p.rotation * Vector3::z(),
                    center,
                }
            } else {
                Shape::Sphere { radius, center }
            }
        })
        .collect();
    Link {
        name: name.to_string(),
        mass: l.mass,
        com: pose * l.com,
        inertia: l.inertia,
        pose,
        shapes,
        massless: false,
        lateral_free: false,
        place: l.elem.pos.place(),
    }
}

fn joint(
    m: &mut Mechanism,
    j: &Elem,
    poses: &HashMap<&str, Isometry3<f64>>,
) -> Result<(), ImportError> {
    let name = j.attr("name").unwrap_or_default();
    let kind = j.attr("type").ok_or_else(|| j.error(format!("joint `{name}` has no type"), "add type=\"revolute\", \"continuous\", \"prismatic\", \"fixed\", \"floating\" or \"planar\""))?;
    let child = j
        .child("child")
        .and_then(|c| c.attr("link"))
        .unwrap_or_default();
    let parent = j
        .child("parent")
        .and_then(|c| c.attr("link"))
        .unwrap_or_default();
    let pose = poses
        .get(child)
        .copied()
        .unwrap_or_else(Isometry3::identity);
    let axis_local = match j.child("axis").and_then(|a| a.attr("xyz").map(|t| (a, t))) {
        Some((a, t)) => {
            let v = elem::numbers(a, "xyz", t, 3)?;
            Vector3::new(v[0], v[1], v[2])
        }
        None => Vector3::x(),
    };
    // A fixed joint needs no axis, and exporters write `0 0 0` for it (SolidWorks' does): only
    // a joint that moves about or along its axis needs a direction.
    let direction = unit(pose.rotation * axis_local);
    let axis = match (direction, kind) {
        (Some(a), _) => a,
        (None, "fixed" | "floating") => Vector3::x(),
        (None, _) => {
            return Err(j.error(
                format!("joint `{name}` has a zero axis"),
                "give <axis xyz=\"...\"> a direction",
            ));
        }
    };
    let freedom = match kind {
        "revolute" | "continuous" => Freedom::Hinges(vec![axis]),
        "prismatic" => Freedom::Slide(axis),
        "fixed" => Freedom::Fixed,
        "floating" => Freedom::Free,
        "planar" => Freedom::Planar(axis),
        other => {
            return Err(j.error(
                format!("joint `{name}` has the unknown type `{other}`"),
                "URDF joint types are revolute, continuous, prismatic, fixed, floating and planar",
            ));
        }
    };
    let (mut limits, mut effort) = (None, None);
    if let Some(l) = j.child("limit") {
        effort = elem::attr_number(l, "effort")?;
        if kind == "revolute" || kind == "prismatic" {
            let lo = elem::attr_number(l, "lower")?.unwrap_or(0.0);
            let hi = elem::attr_number(l, "upper")?.unwrap_or(0.0);
            limits = (lo.abs() < 1e6 && hi.abs() < 1e6 && hi > lo).then_some((lo, hi));
        }
    }
    if let Some(mi) = j.child("mimic") {
        let leader = mi.attr("joint").ok_or_else(|| {
            mi.error(
                format!("<mimic> of joint `{name}` names no joint"),
                "add joint=\"...\"",
            )
        })?;
        m.couplings.push(Coupling {
            follower: name.to_string(),
            leader: leader.to_string(),
            multiplier: elem::attr_number(mi, "multiplier")?.unwrap_or(1.0),
            source: "<mimic>".into(),
            place: mi.pos.place(),
        });
    }
    // The axis is kept for a fixed joint too: the hinge it turns about when freed by --passive
    // (none where the file gives a zero one).
    let file_axis = (j.child("axis").is_some() && direction.is_some()).then_some(axis);
    m.joints.push(Joint {
        name: name.to_string(),
        file_type: kind.to_string(),
        parent: parent.to_string(),
        child: child.to_string(),
        origin: Point3::from(pose.translation.vector),
        freedom,
        axis: file_axis,
        limits,
        effort,
        spring: None,
        closes_loop: false,
        drive: None,
        place: j.pos.place(),
    });
    Ok(())
}

fn mark(m: &mut Mechanism, joint: &str, drive: Drive) {
    if let Some(j) = m.joint_mut(joint) {
        // A position interface wins: a joint a servo holds is locked.
        if j.drive != Some(Drive::Position) {
            j.drive = Some(drive);
        }
    }
}

fn transmission(m: &mut Mechanism, t: &Elem) {
    for j in t.all("joint") {
        let Some(name) = j.attr("name") else { continue };
        let iface = j.child_text("hardwareInterface").unwrap_or_default();
        let drive = if iface.contains("Position") {
            Drive::Position
        } else if iface.contains("Velocity") || iface.contains("Effort") {
            Drive::Velocity
        } else {
            Drive::Actuated
        };
        mark(m, name, drive);
    }
    // The older form names the joint in a `<joint>` child's text or a `joint` attribute.
    if let Some(name) = t.attr("joint") {
        mark(m, name, Drive::Actuated);
    }
}

fn ros2_control(m: &mut Mechanism, r: &Elem) {
    for j in r.all("joint") {
        let Some(name) = j.attr("name") else { continue };
        let commands: Vec<&str> = j
            .all("command_interface")
            .filter_map(|c| c.attr("name"))
            .collect();
        if commands.is_empty() {
            continue;
        }
        let drive = if commands.contains(&"position") {
            Drive::Position
        } else {
            Drive::Velocity
        };
        mark(m, name, drive);
    }
}
