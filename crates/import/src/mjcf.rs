//! MJCF (MuJoCo): the body tree with its joints (several joints of a body make one joint of
//! several freedoms), inertials (or masses from the geoms' volumes), default classes, the
//! `equality` constraints (`connect` and `weld` close loops, `joint` couples two joints) and
//! the actuators (what drives a joint).

use crate::elem::{self, Elem};
use crate::error::ImportError;
use crate::mechanism::{Coupling, Drive, Format, Freedom, Joint, Link, Mechanism, Shape, unit};
use crate::pose::{from_xy, from_z, principal_moments};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use std::collections::HashMap;

/// Settings of the `<compiler>` that change how numbers read.
struct Compiler {
    degrees: bool,
    eulerseq: String,
}

/// A body's mass, centre of mass and principal moments, as far as the file gives them.
type Inertial = (Option<f64>, Point3<f64>, Option<[f64; 3]>);

/// Default attributes by class, then element name.
type Defaults = HashMap<String, HashMap<String, Vec<(String, String)>>>;

struct Reader<'a> {
    compiler: Compiler,
    defaults: Defaults,
    m: Mechanism,
    sites: HashMap<String, (String, Point3<f64>)>,
    joint_of_body: HashMap<String, String>,
    _root: &'a Elem,
}

/// Reads a `<mujoco>` root into a mechanism.
pub fn read(root: &Elem) -> Result<Mechanism, ImportError> {
    if root.name != "mujoco" {
        return Err(root.error(
            format!("the root element is <{}>, not <mujoco>", root.name),
            "an MJCF file's root element is <mujoco>; use --format to read another format",
        ));
    }
    let mut compiler = Compiler {
        degrees: true,
        eulerseq: "xyz".into(),
    };
    for c in root.all("compiler") {
        if let Some(a) = c.attr("angle") {
            compiler.degrees = a != "radian";
        }
        if let Some(s) = c.attr("eulerseq") {
            compiler.eulerseq = s.to_string();
        }
        if c.attr("coordinate") == Some("global") {
            return Err(c.error("global coordinates (MuJoCo 1.x) are not read", "convert the file with a current MuJoCo (`compile`), which writes local coordinates"));
        }
    }
    let mut defaults = Defaults::new();
    for d in root.all("default") {
        collect_defaults(d, "main", &HashMap::new(), &mut defaults);
    }
    let mut r = Reader {
        compiler,
        defaults,
        m: Mechanism::new(root.attr("model").unwrap_or("mujoco"), Format::Mjcf),
        sites: HashMap::new(),
        joint_of_body: HashMap::new(),
        _root: root,
    };
    for o in root.all("option") {
        if let Some(g) = o.attr("gravity") {
            let v = elem::numbers(o, "gravity", g, 3)?;
            r.m.gravity = Some(Vector3::new(v[0], v[1], v[2]));
        }
    }
    let world = root.child("worldbody").ok_or_else(|| {
        root.error(
            "the file has no <worldbody>",
            "an MJCF rover is a <body> in <worldbody>",
        )
    })?;
    let bodies: Vec<&Elem> = world.all("body").collect();
    let rover = bodies
        .iter()
        .copied()
        .find(|b| {
            b.child("freejoint").is_some() || b.all("joint").any(|j| j.attr("type") == Some("free"))
        })
        .or_else(|| bodies.iter().copied().max_by_key(|b| count_bodies(b)))
        .ok_or_else(|| {
            world.error(
                "<worldbody> has no <body>",
                "an MJCF rover is a <body> in <worldbody>",
            )
        })?;
    for b in bodies.iter().filter(|b| !std::ptr::eq(**b, rover)) {
        r.m.skip(
            b,
            "another body of the world: only the rover (the body with a free joint) is imported",
        );
    }
    r.body(rover, Isometry3::identity(), None, "main")?;
    for e in root.elems() {
        match e.name.as_str() {
            "equality" => r.equality(e)?,
            "actuator" => r.actuators(e),
            "compiler" | "option" | "default" | "worldbody" | "asset" | "visual" | "statistic"
            | "size" => {}
            _ => r.m.skip(e, "not a part of an MJCF mechanism"),
        }
    }
    Ok(r.m)
}

fn count_bodies(b: &Elem) -> usize {
    1 + b.all("body").map(count_bodies).sum::<usize>()
}

fn collect_defaults(
    d: &Elem,
    class: &str,
    inherited: &HashMap<String, Vec<(String, String)>>,
    out: &mut Defaults,
) {
    let class = d.attr("class").unwrap_or(class).to_string();
    let mut mine = inherited.clone();
    for e in d.elems().filter(|e| e.name != "default") {
        let entry = mine.entry(e.name.clone()).or_default();
        for (k, v) in &e.attrs {
            entry.retain(|(k2, _)| k2 != k);
            entry.push((k.clone(), v.clone()));
        }
    }
    for sub in d.all("default") {
        collect_defaults(sub, &class, &mine, out);
    }
    out.insert(class, mine);
}

impl Reader<'_> {
    /// Attribute `name` of `e`, or its default through its class (or the body's childclass).
    fn get<'e>(&'e self, e: &'e Elem, name: &str, class: &str) -> Option<&'e str> {
        e.attr(name).or_else(|| {
            let c = e.attr("class").unwrap_or(class);
            self.defaults
                .get(c)
                .and_then(|d| d.get(&e.name))
                .and_then(|a| a.iter().find(|(k, _)| k == name))
                .map(|(_, v)| v.as_str())
        })
    }

    fn nums(
        &self,
        e: &Elem,
        name: &str,
        class: &str,
        n: usize,
    ) -> Result<Option<Vec<f64>>, ImportError> {
        self.get(e, name, class)
            .map(|t| elem::numbers(e, name, t, n))
            .transpose()
    }

    fn angle(&self, v: f64) -> f64 {
        if self.compiler.degrees {
            v.to_radians()
        } else {
            v
        }
    }

    /// The local frame of a body, geom, site or inertial.
    fn frame(&self, e: &Elem, class: &str) -> Result<Isometry3<f64>, ImportError> {
        let pos = self.nums(e, "pos", class, 3)?.unwrap_or(vec![0.0; 3]);
        let rot = if let Some(q) = self.nums(e, "quat", class, 4)? {
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
        } else if let Some(a) = self.nums(e, "axisangle", class, 4)? {
            let axis = unit(Vector3::new(a[0], a[1], a[2]))
                .ok_or_else(|| e.error("a zero `axisangle` axis", "give the axis a direction"))?;
            UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_unchecked(axis), self.angle(a[3]))
        } else if let Some(xy) = self.nums(e, "xyaxes", class, 6)? {
            from_xy(
                Vector3::new(xy[0], xy[1], xy[2]),
                Vector3::new(xy[3], xy[4], xy[5]),
            )
            .ok_or_else(|| e.error("`xyaxes` are parallel", "give two independent axes"))?
        } else if let Some(z) = self.nums(e, "zaxis", class, 3)? {
            from_z(Vector3::new(z[0], z[1], z[2]))
                .ok_or_else(|| e.error("a zero `zaxis`", "give the axis a direction"))?
        } else if let Some(eu) = self.nums(e, "euler", class, 3)? {
            let mut q = UnitQuaternion::identity();
            for (i, c) in self.compiler.eulerseq.chars().enumerate().take(3) {
                let axis = match c.to_ascii_lowercase() {
                    'x' => Vector3::x_axis(),
                    'y' => Vector3::y_axis(),
                    _ => Vector3::z_axis(),
                };
                let r = UnitQuaternion::from_axis_angle(&axis, self.angle(eu[i]));
                q = if c.is_ascii_lowercase() { q * r } else { r * q };
            }
            q
        } else {
            UnitQuaternion::identity()
        };
        Ok(Isometry3::from_parts(
            Translation3::new(pos[0], pos[1], pos[2]),
            rot,
        ))
    }

    fn body(
        &mut self,
        b: &Elem,
        parent_pose: Isometry3<f64>,
        parent: Option<&str>,
        class: &str,
    ) -> Result<(), ImportError> {
        let class = b.attr("childclass").unwrap_or(class).to_string();
        let name = b
            .attr("name")
            .map(str::to_string)
            .unwrap_or_else(|| format!("body_{}", b.pos.line));
        let pose = parent_pose * self.frame(b, &class)?;
        let gravcomp = b
            .attr("gravcomp")
            .and_then(|g| g.parse::<f64>().ok())
            .unwrap_or(0.0)
            >= 1.0;
        let joints: Vec<&Elem> = b
            .elems()
            .filter(|e| e.name == "joint" || e.name == "freejoint")
            .collect();
        // A massless body that only slides along its parent's hinge and carries the wheel's
        // geometry is the tread of a wheel whose contact takes no lateral force (this
        // project's own export writes wheels so): it is merged into the wheel.
        if let (Some(p), true, [j]) = (parent, gravcomp, joints.as_slice())
            && self.get(j, "type", &class) == Some("slide")
            && b.all("body").next().is_none()
        {
            let shapes = self.shapes(b, pose, &class)?;
            if let Some(wheel) = self.m.links.iter_mut().find(|l| l.name == p)
                && !shapes.is_empty()
            {
                wheel.shapes.extend(shapes);
                wheel.lateral_free = true;
                self.sites_of(b, pose, p, &class)?;
                return Ok(());
            }
        }
        let (mass, com, inertia) = self.inertial(b, pose, &class)?;
        let shapes = self.shapes(b, pose, &class)?;
        self.m.links.push(Link {
            name: name.clone(),
            mass: if gravcomp { Some(0.0) } else { mass },
            com,
            inertia,
            pose,
            shapes,
            massless: gravcomp,
            lateral_free: false,
            place: b.pos.place(),
        });
        self.sites_of(b, pose, &name, &class)?;
        if let Some(p) = parent {
            self.joint(b, &joints, pose, p, &name, &class)?;
        } else if let Some(j) = joints
            .iter()
            .find(|j| j.name == "joint" && self.get(j, "type", &class) != Some("free"))
        {
            self.m.skip(j, "a joint of the root body to the world: the rover stands on its wheels, so it is free");
        }
        for c in b.all("body") {
            self.body(c, pose, Some(&name), &class)?;
        }
        Ok(())
    }

    fn sites_of(
        &mut self,
        b: &Elem,
        pose: Isometry3<f64>,
        body: &str,
        class: &str,
    ) -> Result<(), ImportError> {
        for s in b.all("site") {
            if let Some(n) = s.attr("name") {
                let p = pose * self.frame(s, class)?;
                self.sites.insert(
                    n.to_string(),
                    (body.to_string(), Point3::from(p.translation.vector)),
                );
            }
        }
        Ok(())
    }

    fn inertial(
        &self,
        b: &Elem,
        pose: Isometry3<f64>,
        class: &str,
    ) -> Result<Inertial, ImportError> {
        if let Some(i) = b.child("inertial") {
            let f = pose * self.frame(i, class)?;
            let mass = elem::attr_number(i, "mass")?;
            let inertia = if let Some(d) = self.nums(i, "diaginertia", class, 3)? {
                Some(principal_moments(d[0], d[1], d[2], 0.0, 0.0, 0.0))
            } else {
                self.nums(i, "fullinertia", class, 6)?
                    .map(|f| principal_moments(f[0], f[1], f[2], f[3], f[4], f[5]))
            };
            return Ok((mass, Point3::from(f.translation.vector), inertia));
        }
        // No inertial: MuJoCo takes the mass from the geoms (their `mass`, or volume times
        // density, 1000 kg/m^3 by default).
        let (mut total, mut moment) = (0.0, Vector3::zeros());
        for g in b.all("geom") {
            let size = self
                .get(g, "size", class)
                .map(|t| {
                    t.split_whitespace()
                        .filter_map(|v| v.parse::<f64>().ok())
                        .collect::<Vec<_>>()
                })
                .unwrap_or_default();
            let s = |i: usize| size.get(i).copied().unwrap_or(0.0);
            let kind = self.get(g, "type", class).unwrap_or("sphere");
            let volume = match kind {
                "sphere" => 4.0 / 3.0 * std::f64::consts::PI * s(0).powi(3),
                "cylinder" => std::f64::consts::PI * s(0).powi(2) * 2.0 * s(1),
                "capsule" => std::f64::consts::PI * s(0).powi(2) * (2.0 * s(1) + 4.0 / 3.0 * s(0)),
                "box" => 8.0 * s(0) * s(1) * s(2),
                "ellipsoid" => 4.0 / 3.0 * std::f64::consts::PI * s(0) * s(1) * s(2),
                _ => 0.0,
            };
            let mass = match self
                .get(g, "mass", class)
                .and_then(|m| m.parse::<f64>().ok())
            {
                Some(m) => m,
                None => {
                    volume
                        * self
                            .get(g, "density", class)
                            .and_then(|d| d.parse::<f64>().ok())
                            .unwrap_or(1000.0)
                }
            };
            let c = pose * self.frame(g, class)?;
            total += mass;
            moment += c.translation.vector * mass;
        }
        let com = if total > 0.0 {
            Point3::from(moment / total)
        } else {
            Point3::from(pose.translation.vector)
        };
        Ok(((total > 0.0).then_some(total), com, None))
    }

    fn shapes(
        &self,
        b: &Elem,
        pose: Isometry3<f64>,
        class: &str,
    ) -> Result<Vec<Shape>, ImportError> {
        let mut out = Vec::new();
        for g in b.all("geom") {
            let kind = self.get(g, "type", class).unwrap_or("sphere");
            let size: Vec<f64> = self
                .get(g, "size", class)
                .map(|t| {
                    t.split_whitespace()
                        .filter_map(|v| v.parse().ok())
                        .collect()
                })
                .unwrap_or_default();
            let Some(&radius) = size.first() else {
                continue;
            };
            let (center, axis) = if let Some(ft) = self.nums(g, "fromto", class, 6)? {
                let (a, b2) = (
                    pose * Point3::new(ft[0], ft[1], ft[2]),
                    pose * Point3::new(ft[3], ft[4], ft[5]),
                );
                (
                    Point3::from((a.coords + b2.coords) / 2.0),
                    unit(b2 - a).unwrap_or(Vector3::z()),
                )
            } else {
                let f = pose * self.frame(g, class)?;
                (
                    Point3::from(f.translation.vector),
                    f.rotation * Vector3::z(),
                )
            };
            match kind {
                "sphere" => out.push(Shape::Sphere { radius, center }),
                "cylinder" | "capsule" => out.push(Shape::Cylinder {
                    radius,
                    axis,
                    center,
                }),
                _ => {}
            }
        }
        Ok(out)
    }

    fn joint(
        &mut self,
        b: &Elem,
        joints: &[&Elem],
        pose: Isometry3<f64>,
        parent: &str,
        child: &str,
        class: &str,
    ) -> Result<(), ImportError> {
        let mut hinges = Vec::new();
        let (mut slide, mut ball, mut free) = (None, false, false);
        let (mut limits, mut spring, mut origin) = (None, None, None);
        for j in joints {
            let kind = if j.name == "freejoint" {
                "free"
            } else {
                self.get(j, "type", class).unwrap_or("hinge")
            };
            let p = self.nums(j, "pos", class, 3)?.unwrap_or(vec![0.0; 3]);
            origin.get_or_insert(pose * Point3::new(p[0], p[1], p[2]));
            let a = self
                .nums(j, "axis", class, 3)?
                .unwrap_or(vec![0.0, 0.0, 1.0]);
            let axis = unit(pose.rotation * Vector3::new(a[0], a[1], a[2]))
                .ok_or_else(|| j.error("a zero joint axis", "give `axis` a direction"))?;
            if let Some(r) = self.nums(j, "range", class, 2)? {
                let (lo, hi) = if kind == "hinge" {
                    (self.angle(r[0]), self.angle(r[1]))
                } else {
                    (r[0], r[1])
                };
                if hi > lo && limits.is_none() && self.get(j, "limited", class) != Some("false") {
                    limits = Some((lo, hi));
                }
            }
            if let Some(k) = self
                .get(j, "stiffness", class)
                .and_then(|k| k.parse::<f64>().ok())
                .filter(|k| *k > 0.0)
            {
                let r = self
                    .get(j, "springref", class)
                    .and_then(|r| r.parse::<f64>().ok())
                    .unwrap_or(0.0);
                spring = Some((k, if kind == "hinge" { self.angle(r) } else { r }));
            }
            match kind {
                "hinge" => hinges.push(axis),
                "slide" => slide = Some(axis),
                "ball" => ball = true,
                "free" => free = true,
                other => {
                    return Err(j.error(
                        format!("joint of body `{child}` has the unknown type `{other}`"),
                        "MJCF joint types are hinge, slide, ball and free",
                    ));
                }
            }
        }
        let freedom = match (free, ball, hinges.len(), slide) {
            (true, ..) => Freedom::Free,
            (_, true, 0, s) => Freedom::Ball(s),
            (_, false, 0, None) => Freedom::Fixed,
            (_, false, 0, Some(s)) => Freedom::Slide(s),
            (_, false, 1, Some(s)) if hinges[0].cross(&s).norm() < 1e-9 => Freedom::Cylindrical(hinges[0]),
            (_, false, _, None) => Freedom::Hinges(hinges.clone()),
            _ => return Err(b.error(format!("the joints of body `{child}` combine freedoms the model language cannot write"), "give the body hinges only, a ball with at most one slide, or a hinge and a slide on one axis")),
        };
        // Several joints of one body (`x:Ry`, `x:Rz`) are one joint of the model.
        let names: Vec<&str> = joints.iter().filter_map(|j| j.attr("name")).collect();
        let name = match names.first() {
            Some(first) => {
                let base = first.split(':').next().unwrap_or(first);
                if names.iter().all(|n| n.split(':').next() == Some(base)) {
                    base.to_string()
                } else {
                    names.join("+")
                }
            }
            None => format!("{parent}_to_{child}"),
        };
        self.joint_of_body.insert(child.to_string(), name.clone());
        for n in &names {
            self.joint_of_body
                .insert(format!("joint:{n}"), name.clone());
        }
        let place = joints
            .first()
            .map(|j| j.pos.place())
            .unwrap_or_else(|| b.pos.place());
        self.m.joints.push(Joint {
            name,
            file_type: joints
                .iter()
                .map(|j| {
                    self.get(j, "type", class)
                        .unwrap_or(if j.name == "freejoint" {
                            "free"
                        } else {
                            "hinge"
                        })
                        .to_string()
                })
                .collect::<Vec<_>>()
                .join("+"),
            parent: parent.to_string(),
            child: child.to_string(),
            origin: origin.unwrap_or(Point3::from(pose.translation.vector)),
            axis: hinges.first().copied().or(slide),
            freedom,
            limits,
            effort: None,
            spring,
            closes_loop: false,
            drive: None,
            place,
        });
        Ok(())
    }

    fn equality(&mut self, eq: &Elem) -> Result<(), ImportError> {
        for e in eq.elems() {
            let name = e
                .attr("name")
                .map(str::to_string)
                .unwrap_or_else(|| format!("{}_{}", e.name, e.pos.line));
            if e.attr("active") == Some("false") {
                self.m.skip(e, "an inactive equality");
                continue;
            }
            match e.name.as_str() {
                "connect" | "weld" => {
                    let (b1, b2, at) = self.equality_ends(e)?;
                    self.m.joints.push(Joint {
                        name,
                        file_type: format!("equality {}", e.name),
                        parent: b1,
                        child: b2,
                        origin: at,
                        freedom: if e.name == "connect" {
                            Freedom::Ball(None)
                        } else {
                            Freedom::Fixed
                        },
                        axis: None,
                        limits: None,
                        effort: None,
                        spring: None,
                        closes_loop: true,
                        drive: None,
                        place: e.pos.place(),
                    });
                }
                "joint" => {
                    let j1 = e.attr("joint1").ok_or_else(|| {
                        e.error("<joint> equality without `joint1`", "add joint1=\"...\"")
                    })?;
                    let follower = self
                        .joint_of_body
                        .get(&format!("joint:{j1}"))
                        .cloned()
                        .unwrap_or(j1.to_string());
                    match e.attr("joint2") {
                        Some(j2) => {
                            let leader = self.joint_of_body.get(&format!("joint:{j2}")).cloned().unwrap_or(j2.to_string());
                            let coef = e.attr("polycoef").map(|t| elem::numbers(e, "polycoef", t, 5)).transpose()?.unwrap_or(vec![0.0, 1.0, 0.0, 0.0, 0.0]);
                            self.m.couplings.push(Coupling { follower, leader, multiplier: coef[1], source: "equality joint".into(), place: e.pos.place() });
                        }
                        None => self.m.skip(e, format!("joint `{j1}` held at a constant: it is imported as a free joint (lock it with --lock)")),
                    }
                }
                _ => self.m.skip(
                    e,
                    "an equality the importer does not read (connect, weld and joint are read)",
                ),
            }
        }
        Ok(())
    }

    /// The two bodies and the world point of a `connect` or `weld`.
    fn equality_ends(&self, e: &Elem) -> Result<(String, String, Point3<f64>), ImportError> {
        if let (Some(s1), Some(s2)) = (e.attr("site1"), e.attr("site2")) {
            let get = |s: &str| {
                self.sites.get(s).cloned().ok_or_else(|| {
                    e.error(
                        format!("site `{s}` is not defined"),
                        "name a <site> of the rover",
                    )
                })
            };
            let ((b1, p1), (b2, _)) = (get(s1)?, get(s2)?);
            return Ok((b1, b2, p1));
        }
        let b1 = e.attr("body1").ok_or_else(|| {
            e.error(
                format!("<{}> without `body1` or `site1`", e.name),
                "name the two bodies or sites it joins",
            )
        })?;
        let link1 = self.m.link(b1).ok_or_else(|| {
            e.error(
                format!("body `{b1}` is not defined"),
                "name a <body> of the rover",
            )
        })?;
        let b2 = e.attr("body2").unwrap_or("world");
        if self.m.link(b2).is_none() {
            return Err(e.error(
                format!("body `{b2}` is not a body of the rover"),
                "an equality to the world holds the rover in place: remove it",
            ));
        }
        let anchor = e
            .attr("anchor")
            .map(|t| elem::numbers(e, "anchor", t, 3))
            .transpose()?
            .unwrap_or(vec![0.0; 3]);
        let at = link1.pose * Point3::new(anchor[0], anchor[1], anchor[2]);
        Ok((b1.to_string(), b2.to_string(), at))
    }

    fn actuators(&mut self, a: &Elem) {
        for e in a.elems() {
            let Some(j) = e.attr("joint") else {
                self.m.skip(
                    e,
                    "an actuator on a site, tendon or body (an applied load) is not imported",
                );
                continue;
            };
            let name = self
                .joint_of_body
                .get(&format!("joint:{j}"))
                .cloned()
                .unwrap_or(j.to_string());
            let drive = match e.name.as_str() {
                "position" | "intvelocity" => Drive::Position,
                "motor" | "velocity" | "general" | "damper" => Drive::Velocity,
                _ => Drive::Actuated,
            };
            let gear = e
                .attr("gear")
                .and_then(|g| g.split_whitespace().next())
                .and_then(|g| g.parse::<f64>().ok())
                .unwrap_or(1.0)
                .abs();
            let range = e
                .attr("forcerange")
                .map(|r| (r, 1.0))
                .or(e.attr("ctrlrange").map(|r| (r, gear)));
            let effort = range.and_then(|(r, g)| {
                let v: Vec<f64> = r
                    .split_whitespace()
                    .filter_map(|x| x.parse().ok())
                    .collect();
                (v.len() == 2).then(|| v[0].abs().max(v[1].abs()) * g)
            });
            if let Some(joint) = self.m.joint_mut(&name) {
                joint.drive = Some(drive);
                if effort.is_some() {
                    joint.effort = effort;
                }
            } else {
                self.m.skip(
                    e,
                    format!("actuator on joint `{j}`, which is not a joint of the rover"),
                );
            }
        }
    }
}
