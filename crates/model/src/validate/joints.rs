//! Joints with their frames, freedoms, angles, motors and springs.

use super::{At, Rule, Validator, norm3};
use crate::checks::ValueCheck;
use crate::dofs::{Dof, JointDofs};
use crate::error::{InvalidKind, ModelError};
use crate::kinematics::orthonormal_frame;
use crate::model::{Body, Coordinate, Joint, MAX_FRAME_COSINE, Motor, Spring, Vec3};
use crate::schema::{DofSpec, FrameSpec, JointSpec, Space, SpringSpec};
use std::collections::HashSet;

impl Validator<'_> {
    /// Checks that joints and contacts, which share one namespace, have distinct names.
    pub(super) fn joint_names(&self) -> Result<(), ModelError> {
        let spec = self.spec;
        let mut joint_names: HashSet<&str> = HashSet::new();
        for name in spec
            .joints
            .iter()
            .map(|j| j.name.as_str())
            .chain(spec.contacts.iter().map(|c| c.name.as_str()))
        {
            if !joint_names.insert(name) {
                let section = if spec.joints.iter().filter(|j| j.name == name).count() > 1 {
                    "joints"
                } else {
                    "contacts"
                };
                return Err(self.invalid_span(
                    InvalidKind::DuplicateName,
                    self.second_occurrence(section, name),
                    format!("duplicate joint or contact name `{name}`"),
                    "joints and contacts share one namespace: give each its own name",
                ));
            }
        }
        Ok(())
    }

    /// The joints of the `joints` section, in file order.
    pub(super) fn joints(&mut self) -> Result<Vec<Joint>, ModelError> {
        // The numbers 0 and 1 enter the pool here, before any joint.
        let identity = self.identity();
        let spec = self.spec;
        let mut joints = Vec::with_capacity(spec.joints.len() + spec.contacts.len());
        for js in &spec.joints {
            joints.push(self.joint(js, identity)?);
        }
        Ok(joints)
    }

    fn joint(&mut self, js: &JointSpec, identity: [Vec3; 3]) -> Result<Joint, ModelError> {
        let name = js.name.as_str();
        self.check_name(name, At::item("joints", name), "joint")?;
        let parent = self.body(&js.parts.0, At::item_quoted("joints", name, &js.parts.0))?;
        let child = self.body(&js.parts.1, At::item_quoted("joints", name, &js.parts.1))?;
        if parent == child {
            let what = if parent == Body::Ground {
                "connects the ground to itself"
            } else {
                "connects a part to itself"
            };
            return Err(self.invalid(
                InvalidKind::Structure,
                At::item_key("joints", name, "parts"),
                format!("joint `{name}` {what} (`{}`)", js.parts.0),
                "a joint connects two different parts",
            ));
        }
        let origin = self.vector(
            &js.origin,
            At::item_key("joints", name, "origin"),
            &format!("the origin of joint `{name}`"),
        )?;
        let frame = match &js.frame {
            None => identity,
            Some(f) => self.frame(name, f)?,
        };
        let dofs = self.joint_dofs(js)?;
        let coordinates = self.coordinates(name, dofs, js)?;
        let range = self.range(name, js, &coordinates)?;
        let motor = match &js.motor {
            None => None,
            Some(m) => {
                let axis = self.free_axis(name, dofs, m.axis, "motor")?;
                let (limit, _) = self.constant_scalar(
                    &m.limit,
                    At::item_key("joints", name, "motor"),
                    &format!("the motor limit of joint `{name}`"),
                    Rule::Positive,
                )?;
                Some(Motor { axis, limit })
            }
        };
        let spring = match &js.spring {
            None => None,
            Some(s) => Some(self.spring(name, dofs, s, &coordinates)?),
        };
        if let (Some(m), Some(s)) = (&motor, &spring)
            && m.axis == s.axis
        {
            return Err(self.invalid(
                InvalidKind::Dofs,
                At::item_key("joints", name, "spring"),
                format!(
                    "joint `{name}` has a motor and a spring on the same axis {}",
                    m.axis.name()
                ),
                "a motor torque is unknown and a spring torque known: put them on different axes or different joints",
            ));
        }
        Ok(Joint {
            name: name.to_string(),
            parent,
            child,
            origin,
            frame,
            dofs,
            motor,
            spring,
            coordinates,
            range,
            contact: None,
            doc: js.doc.clone(),
        })
    }

    /// The frame of joint `name`: its x and y must be non-zero and perpendicular, and in a
    /// planar model y must be the plane's normal.
    fn frame(&mut self, name: &str, f: &FrameSpec) -> Result<[Vec3; 3], ModelError> {
        let fat = At::item_key("joints", name, "frame");
        let what = format!("the frame of joint `{name}`");
        let x = self.direction(&f.x, fat, &what)?;
        let y = self.direction(&f.y, fat, &what)?;
        // Both are non-zero (checked by `direction`); they must be perpendicular: a frame is
        // not silently made orthogonal, since a typo such as `y: [1, 0, 0]` next to
        // `x: [1, 0, 0]` would otherwise give some frame.
        let (xv, yv) = (self.values(x), self.values(y));
        let cosine = (xv[0] * yv[0] + xv[1] * yv[1] + xv[2] * yv[2]) / (norm3(xv) * norm3(yv));
        if !(cosine.abs() <= MAX_FRAME_COSINE) {
            return Err(self.invalid(
                InvalidKind::Degenerate,
                fat,
                format!(
                    "{what} is not orthogonal: its x and y make an angle of {:.4} degrees",
                    cosine.clamp(-1.0, 1.0).acos().to_degrees()
                ),
                "give a y perpendicular to x, for example x: [1, 0, 0], y: [0, 1, 0]",
            ));
        }
        let frame = orthonormal_frame(&mut self.pool, x, y);
        let values: Vec<f64> = frame.iter().flatten().map(|&e| self.value(e)).collect();
        if values.iter().any(|v| !v.is_finite()) {
            return Err(self.invalid(
                InvalidKind::Degenerate,
                fat,
                format!("{what} is degenerate: its x and y are parallel or zero"),
                "give two independent directions",
            ));
        }
        if self.spec.space == Space::Planar && (values[4].abs() - 1.0).abs() > 1e-9 {
            return Err(self.invalid(
                InvalidKind::Dofs,
                fat,
                format!("{what} turns the y axis out of the normal of the x-z plane"),
                "in a planar model a frame's y must be [0, 1] direction or its opposite: give x in the plane and y = +-Y",
            ));
        }
        self.checks.push(ValueCheck::Frame {
            x,
            y,
            frame,
            planar: self.spec.space == Space::Planar,
        });
        Ok(frame)
    }

    /// The free axes of a joint: two different axes for a universal joint, and only the
    /// planar freedoms in a planar model.
    fn joint_dofs(&self, js: &JointSpec) -> Result<JointDofs, ModelError> {
        let name = js.name.as_str();
        let dofs = js.dofs.dofs();
        let dat = At::item_key("joints", name, "dofs");
        if let DofSpec::Universal(a, b) = js.dofs
            && a == b
        {
            return Err(self.invalid(
                InvalidKind::Dofs,
                dat,
                format!("joint `{name}` is a universal joint about the same axis twice"),
                "name two different axes",
            ));
        }
        if self.spec.space == Space::Planar
            && let Some(d) = dofs.free().find(|d| !Dof::PLANAR.contains(d))
        {
            return Err(self.invalid(
                InvalidKind::Dofs,
                dat,
                format!(
                    "joint `{name}` frees {}, which does not exist in a planar model",
                    d.name()
                ),
                "planar models move in the x-z plane: use Tx, Tz and Ry",
            ));
        }
        Ok(dofs)
    }

    /// The axis of the `what` (`angle`, `motor` or `spring`, also its key) of joint `name`:
    /// the `given` one, which must be free, or else the joint's only free axis or only free
    /// rotation.
    fn free_axis(
        &self,
        name: &str,
        dofs: JointDofs,
        given: Option<Dof>,
        what: &str,
    ) -> Result<Dof, ModelError> {
        let at = At::item_key("joints", name, what);
        match given {
            Some(d) if dofs.contains(d) => Ok(d),
            Some(d) => Err(self.invalid(
                InvalidKind::Dofs,
                at,
                format!(
                    "the {what} of joint `{name}` acts on {}, which the joint constrains",
                    d.name()
                ),
                format!("a {what} needs a free axis; joint `{name}` frees: {dofs}"),
            )),
            None => dofs.unique_coordinate().ok_or_else(|| {
                if dofs.count() == 0 {
                    self.invalid(
                        InvalidKind::Dofs,
                        at,
                        format!("joint `{name}` is fixed, so it cannot carry a {what}"),
                        "free an axis under `dofs`",
                    )
                } else {
                    self.invalid(
                        InvalidKind::Dofs,
                        at,
                        format!(
                            "the {what} of joint `{name}` needs an axis: the joint frees {dofs}"
                        ),
                        if what == "angle" {
                            format!(
                                "add `angle_axis: {}` (or another free axis) to the joint",
                                dofs.free().next().map(Dof::name).unwrap_or("Ry")
                            )
                        } else {
                            format!(
                                "add `axis: {}` (or another free axis) to the {what}",
                                dofs.free().next().map(Dof::name).unwrap_or("Ry")
                            )
                        },
                    )
                }
            }),
        }
    }

    /// The coordinates of joint `js`: its `angle` (about `angle_axis` or its only free axis)
    /// or its `angles`, each on a distinct free axis.
    fn coordinates(
        &mut self,
        name: &str,
        dofs: JointDofs,
        js: &crate::schema::JointSpec,
    ) -> Result<Vec<Coordinate>, ModelError> {
        let at = At::item_key("joints", name, "angle");
        if js.angle.is_some() && !js.angles.is_empty() {
            return Err(self.invalid(
                InvalidKind::Dofs,
                at,
                format!("joint `{name}` has both `angle` and `angles`"),
                "give one angle with `angle`, or several with `angles`",
            ));
        }
        let mut out: Vec<Coordinate> = Vec::new();
        if let Some(src) = &js.angle {
            // A fixed joint with an angle about a named axis is held there (a servo).
            let (axis, held) = match (dofs.count(), js.angle_axis) {
                (0, Some(axis)) => (axis, true),
                _ => (self.free_axis(name, dofs, js.angle_axis, "angle")?, false),
            };
            let value = self.scalar(src, at, &format!("the angle of joint `{name}`"))?;
            out.push(Coordinate { axis, value, held });
        }
        for a in &js.angles {
            let at = At::item_key("joints", name, "angles");
            let axis = self.free_axis(name, dofs, Some(a.axis), "angles")?;
            if out.iter().any(|c| c.axis == axis) {
                return Err(self.invalid(
                    InvalidKind::Dofs,
                    at,
                    format!("joint `{name}` has two angles about {}", axis.name()),
                    "give each free axis one angle at most",
                ));
            }
            let value = self.scalar(&a.angle, at, &format!("an angle of joint `{name}`"))?;
            out.push(Coordinate {
                axis,
                value,
                held: false,
            });
        }
        Ok(out)
    }

    /// The range of joint `js`'s angle: two numbers (or parameters), the first below the
    /// second, on a joint with one `angle`.
    fn range(
        &mut self,
        name: &str,
        js: &crate::schema::JointSpec,
        coordinates: &[Coordinate],
    ) -> Result<Option<(f64, f64)>, ModelError> {
        let Some((lo, hi)) = &js.range else {
            return Ok(None);
        };
        let at = At::item_key("joints", name, "range");
        if coordinates.len() != 1 || js.angle.is_none() {
            return Err(self.invalid(
                InvalidKind::Dofs,
                at,
                format!("joint `{name}` has a `range` but not one `angle`"),
                "a range bounds the joint's `angle`: give the joint an angle, or remove the range",
            ));
        }
        let mut bound = |src, which: &str| {
            let what = format!("the {which} end of the range of joint `{name}`");
            self.constant_scalar(src, at, &what, Rule::Finite)
        };
        let (lo, hi) = (bound(lo, "lower")?, bound(hi, "upper")?);
        let joint = self.spec.joints.iter().position(|j| j.name == name);
        let ((lo_e, lo), (hi_e, hi)) = (lo, hi);
        if !(lo < hi) {
            return Err(self.invalid(
                InvalidKind::BadValue,
                at,
                format!("the range of joint `{name}` is ({lo}, {hi}): its lower end is not below its upper end"),
                "give the range as (lower, upper)",
            ));
        }
        if let Some(joint) = joint {
            self.checks.push(ValueCheck::Range {
                joint,
                lo: lo_e,
                hi: hi_e,
            });
        }
        Ok(Some((lo, hi)))
    }

    /// The spring of joint `name`: a given torque, or a torsion spring about the joint's
    /// coordinate on the spring's axis when it has one (else about zero).
    fn spring(
        &mut self,
        name: &str,
        dofs: JointDofs,
        spec: &SpringSpec,
        coordinates: &[Coordinate],
    ) -> Result<Spring, ModelError> {
        let sat = At::item_key("joints", name, "spring");
        let what = format!("the spring of joint `{name}`");
        match spec {
            SpringSpec::Torque { axis, torque } => {
                let axis = self.free_axis(name, dofs, *axis, "spring")?;
                Ok(Spring {
                    axis,
                    torque: self.scalar(torque, sat, &what)?,
                })
            }
            SpringSpec::Torsion {
                axis,
                stiffness,
                rest,
                preload,
            } => {
                let axis = self.free_axis(name, dofs, *axis, "spring")?;
                let k = self.scalar(stiffness, sat, &what)?;
                let q0 = self.scalar(rest, sat, &what)?;
                let p = self.scalar(preload, sat, &what)?;
                let zero = self.pool.zero();
                let q = coordinates
                    .iter()
                    .find(|c| c.axis == axis)
                    .map(|c| c.value)
                    .unwrap_or(zero);
                let dq = self.pool.sub(q, q0);
                let kdq = self.pool.mul(k, dq);
                let t = self.pool.add(p, kdq);
                Ok(Spring {
                    axis,
                    torque: self.pool.neg(t),
                })
            }
        }
    }
}
