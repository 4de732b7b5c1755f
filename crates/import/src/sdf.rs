//! SDFormat: models (nested ones too, their names scoped `outer::inner`), links, joints (loops
//! allowed), springs, and the `<gazebo>` extension of a URDF file, whose SDF links and joints
//! close the loops URDF cannot, and whose plugins couple or drive joints.

use crate::elem::{self, Elem};
use crate::error::ImportError;
use crate::mechanism::{Coupling, Drive, Format, Freedom, Joint, Link, Mechanism, Shape, unit};
use crate::pose::{inertia_moments, xyz_rpy};
use nalgebra::{Isometry3, Point3, Vector3};
use std::collections::HashMap;

/// Reads an `<sdf>` root (a model, or the first model of a world) into a mechanism.
pub fn read(root: &Elem) -> Result<Mechanism, ImportError> {
    if root.name != "sdf" {
        return Err(root.error(
            format!("the root element is <{}>, not <sdf>", root.name),
            "an SDFormat file's root element is <sdf>; use --format to read another format",
        ));
    }
    let mut models: Vec<&Elem> = root.all("model").collect();
    for w in root.all("world") {
        models.extend(
            w.all("model")
                .filter(|m| m.child("link").is_some() || m.child("model").is_some()),
        );
    }
    let model = models
        .iter()
        .copied()
        .max_by_key(|m| m.all("joint").count() + m.all("model").count())
        .ok_or_else(|| {
            root.error(
                "the file has no <model>",
                "an SDF rover is a <model> with links and joints",
            )
        })?;
    let mut m = Mechanism::new(model.attr("name").unwrap_or("model"), Format::Sdf);
    for other in models.iter().filter(|o| !std::ptr::eq(**o, model)) {
        m.skip(
            other,
            "another model of the file: only the one with the most joints is imported",
        );
    }
    let mut poses = HashMap::new();
    read_model(&mut m, model, Isometry3::identity(), "", &mut poses)?;
    Ok(m)
}

/// A `<pose>` child (`x y z roll pitch yaw`), identity when absent, relative to `relative_to`
/// (a frame in `poses`) or else to `base`.
fn pose_of(
    e: &Elem,
    base: Isometry3<f64>,
    poses: &HashMap<String, Isometry3<f64>>,
    prefix: &str,
) -> Result<Isometry3<f64>, ImportError> {
    let Some(p) = e.child("pose") else {
        return Ok(base);
    };
    let v = elem::numbers(p, "pose", &p.text(), 6)?;
    let local = xyz_rpy([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
    let base = match p
        .attr("relative_to")
        .or(p.attr("frame"))
        .filter(|s| !s.is_empty())
    {
        Some(frame) => *poses
            .get(&format!("{prefix}{frame}"))
            .or_else(|| poses.get(frame))
            .ok_or_else(|| {
                p.error(
                    format!("pose relative to `{frame}`, which is not a link defined before it"),
                    "name a link of the model defined above",
                )
            })?,
        None => base,
    };
    Ok(base * local)
}

fn read_model(
    m: &mut Mechanism,
    model: &Elem,
    parent: Isometry3<f64>,
    prefix: &str,
    poses: &mut HashMap<String, Isometry3<f64>>,
) -> Result<(), ImportError> {
    let base = pose_of(model, parent, poses, prefix)?;
    for e in model.elems() {
        match e.name.as_str() {
            "link" => {
                let link = link(e, base, poses, prefix)?;
                poses.insert(link.name.clone(), link.pose);
                m.links.push(link);
            }
            "model" => {
                let name = e.attr("name").unwrap_or("model");
                read_model(m, e, base, &format!("{prefix}{name}::"), poses)?;
            }
            _ => {}
        }
    }
    for e in model.elems() {
        match e.name.as_str() {
            "joint" => joint(m, e, poses, prefix)?,
            "plugin" => plugin(m, e),
            "link" | "model" | "pose" | "static" | "self_collide" | "allow_auto_disable"
            | "enable_wind" | "frame" => {}
            _ => m.skip(e, "not a part of an SDF mechanism"),
        }
    }
    Ok(())
}

/// An SDF `<link>` whose pose is relative to `base` (the model frame).
pub fn link(
    e: &Elem,
    base: Isometry3<f64>,
    poses: &HashMap<String, Isometry3<f64>>,
    prefix: &str,
) -> Result<Link, ImportError> {
    let name = format!(
        "{prefix}{}",
        e.attr("name")
            .ok_or_else(|| e.error("a <link> without a name", "add name=\"...\""))?
    );
    let pose = pose_of(e, base, poses, prefix)?;
    let (mut mass, mut com, mut inertia) = (None, Point3::from(pose.translation.vector), None);
    if let Some(i) = e.child("inertial") {
        let ip = pose_of(i, pose, poses, prefix)?;
        com = Point3::from(ip.translation.vector);
        if let Some(me) = i.child("mass") {
            mass = Some(elem::number(me, "mass", &me.text())?);
        }
        if let Some(t) = i.child("inertia") {
            let g = |k: &str| -> Result<f64, ImportError> {
                t.child(k)
                    .map(|c| elem::number(c, k, &c.text()))
                    .transpose()
                    .map(|v| v.unwrap_or(0.0))
            };
            inertia = Some(inertia_moments(g)?);
        }
    }
    let mut shapes = Vec::new();
    for c in e.geometry_sources() {
        let cp = pose_of(c, pose, poses, prefix)?;
        let Some(g) = c.child("geometry") else {
            continue;
        };
        let center = Point3::from(cp.translation.vector);
        if let Some(r) = g.child("cylinder").and_then(|cy| cy.child("radius")) {
            shapes.push(Shape::Cylinder {
                radius: elem::number(r, "radius", &r.text())?,
                axis: cp.rotation * Vector3::z(),
                center,
            });
        } else if let Some(r) = g.child("sphere").and_then(|s| s.child("radius")) {
            shapes.push(Shape::Sphere {
                radius: elem::number(r, "radius", &r.text())?,
                center,
            });
        }
    }
    Ok(Link {
        name,
        mass,
        com,
        inertia,
        pose,
        shapes,
        massless: false,
        lateral_free: false,
        place: e.pos.place(),
    })
}

/// An `<axis>`: its direction (world frame), limits, effort and spring.
type AxisData = (
    Vector3<f64>,
    Option<(f64, f64)>,
    Option<f64>,
    Option<(f64, f64)>,
);

fn axis_of(
    e: &Elem,
    tag: &str,
    frame: &Isometry3<f64>,
    parent_model: &Isometry3<f64>,
) -> Result<Option<AxisData>, ImportError> {
    let Some(a) = e.child(tag) else {
        return Ok(None);
    };
    let xyz = match a.child("xyz") {
        Some(x) => {
            let v = elem::numbers(x, "xyz", &x.text(), 3)?;
            Vector3::new(v[0], v[1], v[2])
        }
        None => Vector3::z(),
    };
    let in_model = a
        .child_text("use_parent_model_frame")
        .is_some_and(|t| t == "true" || t == "1")
        || a.child("xyz")
            .and_then(|x| x.attr("expressed_in"))
            .is_some_and(|f| f == "__model__");
    let world = if in_model {
        parent_model.rotation * xyz
    } else {
        frame.rotation * xyz
    };
    let world =
        unit(world).ok_or_else(|| a.error("a zero joint axis", "give <xyz> a direction"))?;
    let (mut limits, mut effort, mut spring) = (None, None, None);
    if let Some(l) = a.child("limit") {
        let get = |k: &str| {
            l.child(k)
                .map(|c| elem::number(c, k, &c.text()))
                .transpose()
        };
        let (lo, hi) = (get("lower")?, get("upper")?);
        if let (Some(lo), Some(hi)) = (lo, hi) {
            limits = (lo.abs() < 1e6 && hi.abs() < 1e6 && hi > lo).then_some((lo, hi));
        }
        effort = get("effort")?;
    }
    if let Some(d) = a.child("dynamics") {
        let k = d
            .child("spring_stiffness")
            .map(|c| elem::number(c, "spring_stiffness", &c.text()))
            .transpose()?;
        let r = d
            .child("spring_reference")
            .map(|c| elem::number(c, "spring_reference", &c.text()))
            .transpose()?;
        spring = k.filter(|k| *k > 0.0).map(|k| (k, r.unwrap_or(0.0)));
    }
    Ok(Some((world, limits, effort, spring)))
}

/// An SDF `<joint>`; `poses` holds the links' world poses (names scoped by `prefix`).
pub fn joint(
    m: &mut Mechanism,
    e: &Elem,
    poses: &HashMap<String, Isometry3<f64>>,
    prefix: &str,
) -> Result<(), ImportError> {
    let name = format!(
        "{prefix}{}",
        e.attr("name")
            .ok_or_else(|| e.error("a <joint> without a name", "add name=\"...\""))?
    );
    let kind = e.attr("type").ok_or_else(|| {
        e.error(
            format!("joint `{name}` has no type"),
            "add type=\"revolute\", \"ball\", \"fixed\", ...",
        )
    })?;
    let end = |tag: &str| -> Result<String, ImportError> {
        let t = e.child(tag).ok_or_else(|| {
            e.error(
                format!("joint `{name}` has no <{tag}>"),
                format!("add <{tag}>LINK</{tag}>"),
            )
        })?;
        let l = t.text();
        if l == "world" {
            return Ok(l);
        }
        let scoped = format!("{prefix}{l}");
        if poses.contains_key(&scoped) {
            Ok(scoped)
        } else if poses.contains_key(&l) {
            Ok(l)
        } else {
            Err(t.error(
                format!("joint `{name}` names link `{l}`, which is not defined"),
                format!("define <link name=\"{l}\"> or fix the name"),
            ))
        }
    };
    let (parent, child) = (end("parent")?, end("child")?);
    if parent == "world" || child == "world" {
        m.skip(
            e,
            format!("joint `{name}` attaches the model to the world; a rover stands on its wheels"),
        );
        return Ok(());
    }
    let child_pose = poses
        .get(&child)
        .copied()
        .unwrap_or_else(Isometry3::identity);
    let frame = pose_of(e, child_pose, poses, prefix)?;
    let model = Isometry3::identity();
    let a1 = axis_of(e, "axis", &frame, &model)?;
    let a2 = axis_of(e, "axis2", &frame, &model)?;
    let first = a1
        .as_ref()
        .map(|a| a.0)
        .unwrap_or_else(|| frame.rotation * Vector3::z());
    let freedom = match kind {
        "revolute" | "continuous" => Freedom::Hinges(vec![first]),
        "revolute2" | "universal" => Freedom::Hinges(vec![
            first,
            a2.as_ref()
                .map(|a| a.0)
                .unwrap_or_else(|| frame.rotation * Vector3::y()),
        ]),
        "prismatic" => Freedom::Slide(first),
        "ball" => Freedom::Ball(None),
        "fixed" => Freedom::Fixed,
        "screw" => {
            m.skip(e, format!("screw joint `{name}` is imported as a cylindrical joint (its pitch coupling is dropped)"));
            Freedom::Cylindrical(first)
        }
        other => {
            return Err(e.error(format!("joint `{name}` has the unknown type `{other}`"), "SDF joint types read are revolute, continuous, revolute2, universal, prismatic, ball, screw and fixed"));
        }
    };
    let (limits, effort, spring) = a1.map(|a| (a.1, a.2, a.3)).unwrap_or((None, None, None));
    m.joints.push(Joint {
        name,
        file_type: kind.to_string(),
        parent,
        child,
        origin: Point3::from(frame.translation.vector),
        freedom,
        axis: Some(first),
        limits: if kind == "continuous" { None } else { limits },
        effort,
        spring,
        closes_loop: false,
        drive: None,
        place: e.pos.place(),
    });
    Ok(())
}

/// Known plugins: mimic-joint plugins become couplings, drive plugins mark their joints
/// driven; any other plugin is recorded as not imported.
pub fn plugin(m: &mut Mechanism, p: &Elem) {
    let file = format!(
        "{} {}",
        p.attr("filename").unwrap_or(""),
        p.attr("name").unwrap_or("")
    )
    .to_ascii_lowercase();
    if let (Some(leader), Some(follower)) = (
        p.child_text("joint"),
        p.child_text("mimicJoint").or(p.child_text("mimic_joint")),
    ) {
        let multiplier = p
            .child_text("multiplier")
            .and_then(|t| t.parse().ok())
            .unwrap_or(1.0);
        m.couplings.push(Coupling {
            follower,
            leader,
            multiplier,
            source: format!("plugin `{}`", p.attr("name").unwrap_or("")),
            place: p.pos.place(),
        });
        return;
    }
    if file.contains("differential") || file.contains("diff_link") {
        let joints: Vec<String> = p
            .elems()
            .filter(|c| c.name.to_ascii_lowercase().contains("joint"))
            .map(Elem::text)
            .collect();
        if joints.len() >= 2 {
            m.couplings.push(Coupling {
                follower: joints[1].clone(),
                leader: joints[0].clone(),
                multiplier: -1.0,
                source: format!("differential plugin `{}`", p.attr("name").unwrap_or("")),
                place: p.pos.place(),
            });
            return;
        }
    }
    if file.contains("drive")
        || file.contains("skid")
        || file.contains("steer")
        || file.contains("ackermann")
    {
        for c in p.elems() {
            let tag = c.name.to_ascii_lowercase();
            if !tag.contains("joint") {
                continue;
            }
            let drive = if tag.contains("steer") {
                Drive::Position
            } else {
                Drive::Velocity
            };
            for name in c.text().split([',', ' ']).filter(|s| !s.is_empty()) {
                if let Some(j) = m.joint_mut(name) {
                    j.drive = Some(drive.clone());
                }
            }
        }
        return;
    }
    m.skip(p, "a simulator plugin that does not change the mechanism");
}

/// The `<gazebo>` blocks of a URDF file: SDF links and joints (loops), springs of joints
/// (`springStiffness`), plugins. `urdf_poses` holds the URDF links' world poses; the SDF
/// poses inside are in the model frame, the root link's.
pub fn gazebo_extension(
    m: &mut Mechanism,
    g: &Elem,
    urdf_poses: &HashMap<&str, Isometry3<f64>>,
) -> Result<(), ImportError> {
    let mut poses: HashMap<String, Isometry3<f64>> = urdf_poses
        .iter()
        .map(|(k, v)| (k.to_string(), *v))
        .collect();
    if let Some(r) = g.attr("reference") {
        let stiffness = g
            .child_text("springStiffness")
            .and_then(|t| t.parse::<f64>().ok());
        if let (Some(k), Some(j)) = (stiffness.filter(|k| *k > 0.0), m.joint_mut(r)) {
            let rest = g
                .child_text("springReference")
                .and_then(|t| t.parse().ok())
                .unwrap_or(0.0);
            j.spring = Some((k, rest));
        }
        for c in g.elems() {
            if matches!(c.name.as_str(), "sensor" | "plugin") {
                m.skip(c, format!("a simulator {} on `{r}`", c.name));
            }
        }
        return Ok(());
    }
    for e in g.elems() {
        if e.name == "link" {
            let l = link(e, Isometry3::identity(), &poses, "")?;
            poses.insert(l.name.clone(), l.pose);
            m.links.push(l);
        }
    }
    for e in g.elems() {
        match e.name.as_str() {
            "link" => {}
            "joint" => joint(m, e, &poses, "")?,
            "plugin" => plugin(m, e),
            _ => m.skip(e, "a simulator setting that does not change the mechanism"),
        }
    }
    Ok(())
}
