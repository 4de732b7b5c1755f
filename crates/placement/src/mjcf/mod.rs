//! MJCF export: a rover in its pose as a MuJoCo model, with its terrain and the optimal wheel
//! torques as the actuators' controls, so that a simulator can check the statics.
//!
//! Every part becomes a body at its world pose (its local frame is the part's nominal frame
//! moved by the pose, so centres of mass and joint origins keep their nominal coordinates), the
//! spanning-tree joints become MuJoCo joints (`hinge`, `slide`, `ball`; a fixed joint fuses the
//! two bodies' motion by having no joint), and the loop-closing joints become equality
//! constraints (`connect` for a ball, two `connect`s along the axis for a pin, `weld` for a
//! fixed joint). The tree is chosen here, not taken from the model: a joint that an equality
//! cannot express (a universal joint, a sliding ball) is kept in the tree, so that the loops
//! close through balls and pins. Wheels are spheres of the contact radius; a contact without
//! lateral force gets a light tread on a slide along the axle, so that MuJoCo's friction cannot
//! pass a lateral force to the wheel. Massless parts get a small mass with gravity
//! compensation, so that the statics is the model's.

mod ground;
mod joint_options;
mod pose;
mod tree;

use pose::{World, world};
pub use pose::{attitude, pose_on_ground};
use tree::{Tree, tree};

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use quasistatic_model::{Body, Dof, JointDofs, Model, PartId, Space, State};
use quasistatic_terrain::Terrain;
use std::collections::BTreeMap;
use std::fmt::Write;

/// MuJoCo's solver settings that make contact forces converge on the quasi-static ones
/// (measured on the shipped models): written into `<option>` and the default class.
pub const OPTION: &str = r#"timestep="1e-4" integrator="implicitfast" cone="elliptic" impratio="1" iterations="300" tolerance="1e-12" noslip_iterations="100""#;

/// Contact softness of the wheels, the terrain and the loop constraints.
const SOLVER: &str = r#"solref="0.001 1" solimp="0.99 0.999 0.0005""#;

/// Mass of a massless part, as a fraction of the lightest massive part (with gravity
/// compensation, so that it carries no weight).
const LIGHT_FRACTION: f64 = 0.1;

/// Mass of a tread, as a fraction of its wheel's.
const TREAD_FRACTION: f64 = 0.01;

/// The rover's world pose: its state (closed) and the root's rotation and translation
/// (`world = rotation * root + translation`).
#[derive(Debug, Clone)]
pub struct MjcfPose {
    /// The model's state.
    pub state: State,
    /// The root's world rotation.
    pub rotation: Matrix3<f64>,
    /// The root's world translation.
    pub translation: Vector3<f64>,
}

/// The ground the rover stands on.
#[derive(Debug, Clone)]
pub enum Ground<'a> {
    /// A terrain, rebuilt as geometry (planes, boxes, a height field).
    Terrain(&'a Terrain),
    /// A plane through `point` with the upward unit `normal` (world frame).
    Plane {
        /// A point of the plane.
        point: Vector3<f64>,
        /// Its upward unit normal.
        normal: Vector3<f64>,
    },
    /// One small pad per wheel contact (name, point, upward unit normal), tangent to the wheel
    /// there: the ground of a state whose contacts are not on one plane.
    Pads(Vec<(String, Vector3<f64>, Vector3<f64>)>),
}

/// What to export.
#[derive(Debug, Clone)]
pub struct MjcfRequest<'a> {
    /// The model.
    pub model: &'a Model,
    /// The pose.
    pub pose: &'a MjcfPose,
    /// The ground.
    pub ground: Ground<'a>,
    /// The motor torques by joint name (missing ones are 0), N m.
    pub torques: &'a BTreeMap<String, f64>,
    /// The ground's rolling-resistance couples on the wheels by contact name (`-rho N` about
    /// the axle), N m: applied at a site on the wheel by actuators named `rolling:CONTACT`.
    pub rolling: &'a BTreeMap<String, f64>,
    /// The chain the torques come from, for the file's comment.
    pub chain: &'a str,
    /// Friction coefficient of the wheels.
    pub mu: f64,
}

/// Why a model cannot be exported.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MjcfError {
    /// A joint closes a loop that no spanning tree avoids, and MuJoCo's equality constraints
    /// cannot express its freedoms.
    #[error(
        "joint `{joint}` closes a kinematic loop with freedoms {dofs} that MuJoCo's equality constraints cannot express (only a ball, a pin or a fixed joint)"
    )]
    Loop {
        /// The joint.
        joint: String,
        /// Its free axes.
        dofs: String,
    },
    /// A joint to the ground that is not a wheel contact.
    #[error("joint `{0}` holds a part to the ground: the export supports wheel contacts only")]
    GroundJoint(String),
    /// The friction coefficient is not a positive number.
    #[error("the friction coefficient is {0}: give a positive number")]
    Friction(f64),
    /// The state's pose cannot be evaluated.
    #[error("the pose cannot be evaluated: {0}")]
    Evaluation(#[source] quasistatic_model::ModelError),
    /// The pose is not finite.
    #[error("the pose is not finite: check the state and the placement")]
    NotFinite,
    /// The model has no wheel contact to stand on.
    #[error("the model has no wheel contact")]
    NoContact,
    /// The rover has no placement at the station.
    #[error("the rover has no placement at s = {station}: {status}{}", reason.as_ref().map(|r| format!(" ({r})")).unwrap_or_default())]
    NoPlacement {
        /// The station, m.
        station: f64,
        /// The position's status.
        status: crate::PositionStatus,
        /// The position's message, where it has one.
        reason: Option<String>,
    },
    /// The climbing configuration asked for lifts wheels, a pose the export does not have.
    #[error("the climbing configuration at s = {station} lifts {}, a pose the export does not have: export the rover holding still", lifted.join(", "))]
    ClimbLifts {
        /// The station, m.
        station: f64,
        /// The contacts it lifts.
        lifted: Vec<String>,
    },
    /// The climbing configuration asked for where no wheel is in a corner.
    #[error(
        "no wheel is in a corner at s = {station}, so there is no climbing configuration: drop the climbing option"
    )]
    NoCorner {
        /// The station, m.
        station: f64,
    },
    /// The chain gave no solved torques at the station.
    #[error("the `{chain}` chain has no solved torques at s = {station}: {}", status.map_or("no result", |s| s.as_str()))]
    NoTorquesAt {
        /// The chain's name.
        chain: String,
        /// The station, m.
        station: f64,
        /// Its status there, if it ran.
        status: Option<crate::StrategyStatus>,
    },
    /// The chain gave no solved torques at the state.
    #[error("the `{chain}` chain has no solved torques at this state: {status:?}")]
    NoTorques {
        /// The chain's name.
        chain: String,
        /// Its status.
        status: quasistatic_optimize::ChainStatus,
    },
    /// The terrain has a kind the export cannot build as geometry.
    #[error("terrain `{terrain}` has a kind the MJCF export does not know")]
    TerrainKind {
        /// The terrain's description.
        terrain: String,
    },
}

/// A number with full precision, in exponent form when very small or large.
fn num(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-4..1e7).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A vector with full precision.
fn vec3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

/// MuJoCo's quaternion (w x y z) of a rotation matrix.
fn quat(r: &Matrix3<f64>) -> String {
    let q = UnitQuaternion::from_matrix(r);
    format!("{} {} {} {}", num(q.w), num(q.i), num(q.j), num(q.k))
}

/// An XML-safe name.
fn name(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            '<' | '>' | '&' | '"' | '\'' => '_',
            c => c,
        })
        .collect()
}

/// A comment's text without `--`.
fn comment(s: &str) -> String {
    s.replace("--", "- -")
}

/// The text being built, with the keyframe's qpos and the actuators.
struct Writer<'a> {
    request: &'a MjcfRequest<'a>,
    world: World,
    tree: Tree,
    xml: String,
    qpos: Vec<f64>,
    actuators: Vec<(String, String, f64)>,
    notes: Vec<String>,
    light: f64,
    /// Sites to put into bodies other than the one being written: (part, element).
    sites: Vec<(PartId, String)>,
}

impl Writer<'_> {
    fn model(&self) -> &Model {
        self.request.model
    }

    /// The part's mass as exported, and whether it is a stand-in for a massless part.
    fn mass(&self, p: PartId) -> (f64, bool) {
        let m = self.model().constant_value(self.model().parts()[p.0].mass);
        if m > 0.0 {
            (m, false)
        } else {
            (self.light, true)
        }
    }

    /// A sphere's inertia about its centre for a part: the model gives none, and the statics
    /// needs none; the radius is the part's reach (its farthest joint or wheel rim).
    fn inertia(&self, p: PartId, com: &Vector3<f64>, mass: f64) -> f64 {
        let (r, t) = self.world.parts[p.0];
        let com_w = r * com + t;
        let mut reach: f64 = 0.02;
        for (j, joint) in self.model().joints().iter().enumerate() {
            if joint.parent == Body::Part(p) || joint.child == Body::Part(p) {
                reach = reach.max((self.world.origins[j] - com_w).norm());
            }
        }
        0.4 * mass * reach * reach
    }

    fn body(&mut self, p: PartId, depth: usize) -> Result<(), MjcfError> {
        let model = self.request.model;
        let pad = "  ".repeat(depth);
        let part = &model.parts()[p.0];
        let (r, t) = self.world.parts[p.0];
        let (pos, rot) = match self.tree.parent[p.0] {
            Some((q, _)) => {
                let (rq, tq) = self.world.parts[q.0];
                (rq.transpose() * (t - tq), rq.transpose() * r)
            }
            None => (t, r),
        };
        let com = Vector3::from(
            part.com
                .map(|e| model.value_at(e, &self.request.pose.state)),
        );
        let (mass, light) = self.mass(p);
        let _ = writeln!(
            self.xml,
            r#"{pad}<body name="{}" pos="{}" quat="{}"{}>"#,
            name(&part.name),
            vec3(&pos),
            quat(&rot),
            if light { r#" gravcomp="1""# } else { "" }
        );
        let i = self.inertia(p, &com, mass);
        if light {
            let _ = writeln!(
                self.xml,
                "{pad}  <!-- massless in the model: a stand-in mass with gravity compensation -->"
            );
        }
        let _ = writeln!(
            self.xml,
            r#"{pad}  <inertial pos="{}" mass="{}" diaginertia="{i} {i} {i}"/>"#,
            vec3(&com),
            num(mass),
            i = num(i)
        );
        match self.tree.parent[p.0] {
            Some((_, j)) => self.joints(p, j, &pad),
            None => self.root(&pad),
        }
        self.wheels(p, &pad);
        for c in self.tree.children[p.0].clone() {
            self.body(c, depth + 1)?;
        }
        let _ = writeln!(self.xml, "{pad}</body>");
        Ok(())
    }

    /// The root's freedoms: a free joint, or for a planar model slides along x and z and a
    /// hinge about y (the rover stays in the x-z plane).
    fn root(&mut self, pad: &str) {
        let (r, t) = self.world.parts[self.model().root().0];
        if self.model().space() == Space::Planar {
            let _ = writeln!(
                self.xml,
                r#"{pad}  <joint name="root_x" type="slide" axis="{}"/>"#,
                vec3(&(r.transpose() * Vector3::x()))
            );
            let _ = writeln!(
                self.xml,
                r#"{pad}  <joint name="root_z" type="slide" axis="{}"/>"#,
                vec3(&(r.transpose() * Vector3::z()))
            );
            let _ = writeln!(
                self.xml,
                r#"{pad}  <joint name="root_pitch" type="hinge" axis="{}"/>"#,
                vec3(&(r.transpose() * Vector3::y()))
            );
            self.qpos.extend([0.0; 3]);
        } else {
            let _ = writeln!(self.xml, r#"{pad}  <freejoint name="root"/>"#);
            let q = UnitQuaternion::from_matrix(&r);
            self.qpos.extend([t.x, t.y, t.z, q.w, q.i, q.j, q.k]);
        }
    }

    /// The MuJoCo joints of tree joint `j` in the body of part `p`; axes point so that a
    /// positive generalised force is the model's positive torque or force on its second part.
    fn joints(&mut self, p: PartId, j: usize, pad: &str) {
        let model = self.request.model;
        let joint = &model.joints()[j];
        let (r, t) = self.world.parts[p.0];
        let sign = if joint.child == Body::Part(p) {
            1.0
        } else {
            -1.0
        };
        let anchor = r.transpose() * (self.world.origins[j] - t);
        let free: Vec<Dof> = joint.dofs.free().collect();
        let single = free.len() == 1;
        let label = |d: Dof| {
            if single {
                name(&joint.name)
            } else {
                format!("{}:{}", name(&joint.name), d.name())
            }
        };
        let ball = [Dof::Rx, Dof::Ry, Dof::Rz]
            .iter()
            .all(|d| joint.dofs.contains(*d));
        for &d in &free {
            if d.is_rotation() && ball {
                continue;
            }
            let axis = r.transpose() * self.world.axes[j][d.axis()] * sign;
            let kind = if d.is_rotation() { "hinge" } else { "slide" };
            let extra = self.spring(j, d) + &self.range(j, d, sign);
            let _ = writeln!(
                self.xml,
                r#"{pad}  <joint name="{}" type="{kind}" pos="{}" axis="{}"{extra}/>"#,
                label(d),
                vec3(&anchor),
                vec3(&axis)
            );
            self.qpos.push(0.0);
            if let Some(m) = &joint.motor
                && m.axis == d
            {
                let limit = model.constant_value(m.limit);
                let torque = self
                    .request
                    .torques
                    .get(&joint.name)
                    .copied()
                    .unwrap_or(0.0);
                self.actuators.push((
                    name(&joint.name),
                    format!(
                        r#"joint="{}" gear="1" ctrlrange="{} {limit}""#,
                        label(d),
                        -limit
                    ),
                    torque,
                ));
            }
        }
        if ball {
            let _ = writeln!(
                self.xml,
                r#"{pad}  <joint name="{}" type="ball" pos="{}"/>"#,
                name(&joint.name),
                vec3(&anchor)
            );
            self.qpos.extend([1.0, 0.0, 0.0, 0.0]);
            if joint.spring.is_some() || joint.motor.is_some() {
                self.notes.push(format!(
                    "joint {}: a spring or motor on a ball joint is not exported",
                    joint.name
                ));
            }
        }
        if free.is_empty() {
            let _ = writeln!(
                self.xml,
                "{pad}  <!-- fixed joint {}: no freedom, the bodies move together -->",
                comment(&joint.name)
            );
        }
    }

    /// The wheels carried by part `p`: a sphere of the contact radius (on a tread sliding
    /// along the axle when the contact carries no lateral force), and a site at the wheel
    /// centre whose axes are the model's contact frame (x tangent, y axle, z normal).
    fn wheels(&mut self, p: PartId, pad: &str) {
        let model = self.request.model;
        let r = self.world.parts[p.0].0;
        for (j, contact) in model.contacts() {
            if contact.wheel != p {
                continue;
            }
            let joint = &model.joints()[j.0];
            let state = &self.request.pose.state;
            let centre = Vector3::from(contact.center.map(|e| model.value_at(e, state)));
            let radius = model.value_at(contact.radius, state);
            let [tangent, axle, _] = self.world.axes[j.0];
            // The measuring site sits on the wheel's carrier, which does not spin.
            let carrier = self.tree.parent[p.0].map_or(p, |(q, _)| q);
            let (rc, tc) = self.world.parts[carrier.0];
            let centre_w = r * centre + self.world.parts[p.0].1;
            self.sites.push((
                carrier,
                format!(
                    r#"<site name="{}" pos="{}" xyaxes="{} {}" size="{}"/>"#,
                    name(&joint.name),
                    vec3(&(rc.transpose() * (centre_w - tc))),
                    vec3(&(rc.transpose() * tangent)),
                    vec3(&(rc.transpose() * axle)),
                    num(0.2 * radius)
                ),
            ));
            let la = r.transpose() * axle;
            if let Some(&couple) = self.request.rolling.get(&joint.name) {
                let site = format!("rolling:{}", name(&joint.name));
                let _ = writeln!(
                    self.xml,
                    r#"{pad}  <site name="{site}" pos="{}" xyaxes="{} {}" size="{}"/>"#,
                    vec3(&centre),
                    vec3(&(r.transpose() * tangent)),
                    vec3(&la),
                    num(0.1 * radius)
                );
                self.actuators.push((
                    site.clone(),
                    format!(r#"site="{site}" gear="0 0 0 0 1 0""#),
                    couple,
                ));
            }
            let (shift, rho) = self.sphere(centre_w, axle, self.world.origins[j.0], radius);
            let sphere = format!(
                r#"<geom name="{}" class="wheel" type="sphere" size="{}" pos="{}"/>"#,
                name(&joint.name),
                num(rho),
                vec3(&(centre + shift * la))
            );
            if contact.lateral || model.space() == Space::Planar {
                let _ = writeln!(self.xml, "{pad}  {sphere}");
                continue;
            }
            let (mass, _) = self.mass(p);
            let m = TREAD_FRACTION * mass;
            let i = 0.4 * m * radius * radius;
            let _ = writeln!(
                self.xml,
                r#"{pad}  <body name="tread:{0}" gravcomp="1">
{pad}    <!-- no lateral force at this contact: the tread slides freely along the axle -->
{pad}    <inertial pos="{1}" mass="{m}" diaginertia="{i} {i} {i}"/>
{pad}    <joint name="tread:{0}" type="slide" pos="{1}" axis="{2}"/>
{pad}    {sphere}
{pad}  </body>"#,
                name(&joint.name),
                vec3(&centre),
                vec3(&la),
                m = num(m),
                i = num(i)
            );
            self.qpos.push(0.0);
        }
    }

    /// The sphere that touches the ground where the model's rim does: shifted by `s` along
    /// the axle `a` with radius `rho`, so that the line from the contact point `p` to its centre
    /// is normal to the ground there (for a tilted wheel a sphere at the wheel centre would
    /// touch below the centre, off the wheel plane). On a plane the line is along its normal;
    /// on a profile extruded along y, across y (faces and edges alike); on a height field the
    /// sphere stays at the centre.
    fn sphere(&self, c: Vector3<f64>, a: Vector3<f64>, p: Vector3<f64>, r: f64) -> (f64, f64) {
        let d = c - p;
        // `s` minimises |P (d + s a)| for the projector P onto the directions the line must
        // not have.
        let along = |normal: &Vector3<f64>| {
            let pd = d - normal * normal.dot(&d);
            let pa = a - normal * normal.dot(&a);
            -pd.dot(&pa) / pa.norm_squared()
        };
        let s = match &self.request.ground {
            Ground::Plane { normal, .. } => along(normal),
            Ground::Pads(pads) => pads
                .iter()
                .min_by(|x, y| (x.1 - p).norm().total_cmp(&(y.1 - p).norm()))
                .map_or(0.0, |(_, _, normal)| along(normal)),
            Ground::Terrain(t) => match t.surface() {
                quasistatic_terrain::Surface::Plane { .. } => {
                    let (pd, pa) = (Vector3::new(d.x, d.y, 0.0), Vector3::new(a.x, a.y, 0.0));
                    -pd.dot(&pa) / pa.norm_squared()
                }
                quasistatic_terrain::Surface::Grid { .. } => 0.0,
                _ => -d.y / a.y,
            },
        };
        if !s.is_finite() || s.abs() > r {
            return (0.0, r);
        }
        (s, (d + s * a).norm())
    }

    /// The loop-closing joints as equality constraints between sites on their two parts.
    fn chords(&mut self) -> String {
        let model = self.request.model;
        let mut eq = String::new();
        for &j in &self.tree.chords.clone() {
            let joint = &model.joints()[j];
            let (Some(a), Some(b)) = (joint.parent.part(), joint.child.part()) else {
                continue;
            };
            let jn = name(&joint.name);
            if joint.spring.is_some() || joint.motor.is_some() {
                self.notes.push(format!(
                    "joint {} closes a loop: its spring or motor is not exported",
                    joint.name
                ));
            }
            let origin = self.world.origins[j];
            let mut points = vec![origin];
            if joint.dofs == JointDofs::FIXED {
                let _ = writeln!(
                    eq,
                    r#"    <weld name="{jn}" body1="{}" body2="{}"/>"#,
                    name(&model.parts()[a.0].name),
                    name(&model.parts()[b.0].name)
                );
                continue;
            }
            if joint.dofs != JointDofs::SPHERICAL {
                // A pin: a second point along its axis leaves only the rotation about it.
                let d = joint.dofs.free().next().map_or(1, Dof::axis);
                points.push(origin + 0.1 * self.world.axes[j][d]);
            }
            for (k, x) in points.iter().enumerate() {
                let s1 = format!("{jn}:{k}:1");
                let s2 = format!("{jn}:{k}:2");
                for (part, s) in [(a, &s1), (b, &s2)] {
                    let (r, t) = self.world.parts[part.0];
                    self.sites.push((
                        part,
                        format!(
                            r#"<site name="{s}" pos="{}" size="0.005"/>"#,
                            vec3(&(r.transpose() * (x - t)))
                        ),
                    ));
                }
                let _ = writeln!(
                    eq,
                    r#"    <connect name="{jn}:{k}" site1="{s1}" site2="{s2}"/>"#
                );
            }
        }
        eq
    }

    /// Puts the pending sites into their bodies, after each body's opening tag.
    fn place_sites(&mut self) {
        let model = self.request.model;
        for (part, site) in std::mem::take(&mut self.sites) {
            let tag = format!(r#"<body name="{}" "#, name(&model.parts()[part.0].name));
            if let Some(at) = self.xml.find(&tag)
                && let Some(end) = self.xml[at..].find('\n')
            {
                let indent = self.xml[..at].rsplit('\n').next().map_or(0, str::len) + 2;
                let at = at + end + 1;
                self.xml
                    .insert_str(at, &format!("{}{site}\n", " ".repeat(indent)));
            }
        }
    }
}

/// The MJCF text of a rover in its pose on its ground, with the torques as the controls of
/// the keyframe `qs_pose` (and in a comment).
///
/// Errors when a loop cannot be closed by MuJoCo's equality constraints, when a part is held
/// to the ground by a joint other than a wheel contact, when `mu` is not positive, and when
/// the pose or the terrain cannot be built.
pub fn to_mjcf(request: &MjcfRequest) -> Result<String, MjcfError> {
    let model = request.model;
    if !(request.mu > 0.0 && request.mu.is_finite()) {
        return Err(MjcfError::Friction(request.mu));
    }
    let world = world(model, request.pose)?;
    let tree = tree(model)?;
    let lightest = model
        .parts()
        .iter()
        .map(|p| model.constant_value(p.mass))
        .filter(|m| *m > 0.0)
        .fold(f64::INFINITY, f64::min);
    let light = if lightest.is_finite() {
        LIGHT_FRACTION * lightest
    } else {
        1e-3
    };
    let mut w = Writer {
        request,
        world,
        tree,
        xml: String::new(),
        qpos: Vec::new(),
        actuators: Vec::new(),
        notes: Vec::new(),
        light,
        sites: Vec::new(),
    };
    w.body(model.root(), 2)?;
    let equality = w.chords();
    w.place_sites();
    let radii: BTreeMap<String, f64> = model
        .contacts()
        .map(|(j, c)| {
            let r = model.value_at(c.radius, &request.pose.state);
            (model.joints()[j.0].name.clone(), r)
        })
        .collect();
    let (ground_xml, assets) = ground::geometry(&request.ground, &radii)?;
    let g = Vector3::from(model.gravity().map(|c| model.constant_value(c)));
    let mut out = String::new();
    let _ = writeln!(out, r#"<mujoco model="{}">"#, name(model.name()));
    header(&mut out, request, &w);
    let _ = writeln!(out, r#"  <compiler angle="radian" autolimits="true"/>"#);
    let _ = writeln!(out, r#"  <option {OPTION} gravity="{}"/>"#, vec3(&g));
    let _ = writeln!(
        out,
        r#"  <default>
    <geom contype="0" conaffinity="0" condim="3" {SOLVER} friction="{mu} 0 0"/>
    <equality {SOLVER}/>
    <default class="wheel"><geom contype="1" conaffinity="0" priority="1"/></default>
    <default class="ground"><geom contype="0" conaffinity="1" rgba="0.6 0.6 0.5 1"/></default>
  </default>"#,
        mu = request.mu
    );
    if !assets.is_empty() {
        let _ = writeln!(out, "  <asset>\n{assets}  </asset>");
    }
    let _ = writeln!(out, "  <worldbody>\n{ground_xml}{}  </worldbody>", w.xml);
    if !equality.is_empty() {
        let _ = writeln!(out, "  <equality>\n{equality}  </equality>");
    }
    let mut ctrl = Vec::new();
    if !w.actuators.is_empty() {
        let _ = writeln!(out, "  <actuator>");
        for (n, attrs, value) in &w.actuators {
            let _ = writeln!(out, r#"    <motor name="{n}" {attrs}/>"#);
            ctrl.push(*value);
        }
        let _ = writeln!(out, "  </actuator>");
    }
    let list = |v: &[f64]| v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(" ");
    let _ = writeln!(
        out,
        r#"  <keyframe>
    <key name="qs_pose" qpos="{}"{}/>
  </keyframe>
</mujoco>"#,
        list(&w.qpos),
        if ctrl.is_empty() {
            String::new()
        } else {
            format!(r#" ctrl="{}""#, list(&ctrl))
        }
    );
    Ok(out)
}

/// The file's opening comment: where it comes from, the torques and the notes.
fn header(out: &mut String, request: &MjcfRequest, w: &Writer) {
    let model = request.model;
    let _ = writeln!(
        out,
        "  <!-- {} exported by quasistatic in its pose; load the keyframe qs_pose for the pose and",
        comment(model.name())
    );
    let _ = writeln!(
        out,
        "       the torques of the `{}` chain as the controls:",
        comment(request.chain)
    );
    for (joint, torque) in request.torques {
        let _ = writeln!(out, "         {} = {} N m", comment(joint), num(*torque));
    }
    let _ = writeln!(
        out,
        "       Inertias are spheres of each part's reach (the model has none; its statics needs none).\n       Wheel spheres are shifted along the axle (and sized) to touch the ground where the model's rims do.\n       The contact sites' axes are the model's contact frame: x traction, y axle (lateral), z normal."
    );
    if !request.rolling.is_empty() {
        let _ = writeln!(
            out,
            "       The actuators rolling:CONTACT apply the ground's rolling-resistance couples (-rho N) to the wheels."
        );
    }
    for note in &w.notes {
        let _ = writeln!(out, "       Note: {}", comment(note));
    }
    let _ = writeln!(out, "  -->");
}
