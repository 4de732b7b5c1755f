//! Contacts: each becomes a joint from the ground to its wheel.

use super::{At, Rule, Validator};
use crate::checks::ValueCheck;
use crate::dofs::{Dof, JointDofs};
use crate::error::{InvalidKind, ModelError};
use crate::model::{Body, Contact, Joint, MAX_COORDINATE, Part, PartId, Rolling, Vec3};
use crate::schema::{ContactSpec, ExprSrc, RollingSpec, Space};

impl Validator<'_> {
    /// Appends the contacts, in file order, to `joints`; `parts` give the default wheel centres.
    pub(super) fn contacts(
        &mut self,
        parts: &[Part],
        joints: &mut Vec<Joint>,
    ) -> Result<(), ModelError> {
        let spec = self.spec;
        for (k, cs) in spec.contacts.iter().enumerate() {
            self.own_angle(cs, &spec.contacts[..k])?;
            joints.push(self.contact(cs, parts)?);
        }
        Ok(())
    }

    /// A contact's angle that is a bare state variable must not be another contact's too: a
    /// terrain sets each contact's angle on its own (two contacts sharing one were placed with
    /// one wheel's angle and the other's forces off by newtons).
    fn own_angle(&self, cs: &ContactSpec, earlier: &[ContactSpec]) -> Result<(), ModelError> {
        let ExprSrc::Text(text) = &cs.angle else {
            return Ok(());
        };
        let variable = text.trim();
        if !self
            .spec
            .state
            .iter()
            .any(|(name, _)| name.as_str() == variable)
        {
            return Ok(());
        }
        let Some(other) = earlier
            .iter()
            .find(|o| matches!(&o.angle, ExprSrc::Text(t) if t.trim() == variable))
        else {
            return Ok(());
        };
        let name = cs.name.as_str();
        Err(self.invalid(
            InvalidKind::Structure,
            // The shared variable itself, as written in this contact.
            At::item_quoted("contacts", name, text),
            format!(
                "contacts `{}` and `{name}` share the contact angle `{variable}`",
                other.name
            ),
            format!(
                "each contact's angle is its own state variable: declare one for `{name}` (say `delta_{}`) in `state` and name it here",
                name.trim_start_matches("contact_")
            ),
        ))
    }

    fn contact(&mut self, cs: &ContactSpec, parts: &[Part]) -> Result<Joint, ModelError> {
        let name = cs.name.as_str();
        let at = At::item("contacts", name);
        self.check_name(name, at, "contact")?;
        let wheel = self.wheel(cs)?;
        let (radius, r) = self.constant_scalar(
            &cs.radius,
            At::item_key("contacts", name, "radius"),
            &format!("the radius of contact `{name}`"),
            Rule::Positive,
        )?;
        if r > MAX_COORDINATE {
            return Err(self.invalid(
                InvalidKind::BadValue,
                At::item_key("contacts", name, "radius"),
                format!("contact `{name}` has radius {r}"),
                format!(
                    "a wheel radius is a positive number of metres, at most {MAX_COORDINATE:e}"
                ),
            ));
        }
        self.checks.push(ValueCheck::AtMost(radius, MAX_COORDINATE));
        let angle = self.scalar(
            &cs.angle,
            At::item_key("contacts", name, "angle"),
            &format!("the contact angle of `{name}`"),
        )?;
        let center = match &cs.center {
            Some(c) => self.vector(
                c,
                At::item_key("contacts", name, "center"),
                &format!("the wheel centre of contact `{name}`"),
            )?,
            None => parts[wheel.0].com,
        };
        let axis = self.wheel_axis(cs)?;
        let rolling = match &cs.rolling {
            None => None,
            Some(r) => Some(self.rolling(name, r)?),
        };
        let space = self.spec.space;
        let dofs = match (space, cs.lateral) {
            (Space::Planar, _) => JointDofs::from_dofs(&[Dof::Ry]),
            (Space::Spatial, true) => JointDofs::SPHERICAL,
            (Space::Spatial, false) => JointDofs::SPHERICAL.with(Dof::Ty),
        };
        Ok(Joint {
            name: name.to_string(),
            parent: Body::Ground,
            child: Body::Part(wheel),
            origin: center,
            frame: self.identity(),
            dofs,
            motor: None,
            spring: None,
            coordinates: Vec::new(),
            range: None,
            contact: Some(Contact {
                wheel,
                radius,
                angle,
                lateral: cs.lateral && space == Space::Spatial,
                center,
                axis,
                rolling,
            }),
            doc: cs.doc.clone(),
        })
    }

    /// The wheel part of a contact.
    fn wheel(&self, cs: &ContactSpec) -> Result<PartId, ModelError> {
        let name = cs.name.as_str();
        match self.body(&cs.wheel, At::item_quoted("contacts", name, &cs.wheel))? {
            Body::Part(p) => Ok(p),
            Body::Ground => Err(self.invalid(
                InvalidKind::Structure,
                At::item("contacts", name),
                format!("contact `{name}` names the ground as its wheel"),
                "name the wheel part",
            )),
        }
    }

    /// The wheel axis of a contact: y unless given, and only given in spatial models.
    fn wheel_axis(&mut self, cs: &ContactSpec) -> Result<Vec3, ModelError> {
        let name = cs.name.as_str();
        let Some(a) = &cs.axis else {
            let [_, y, _] = self.identity();
            return Ok(y);
        };
        let at = At::item_key("contacts", name, "axis");
        if self.spec.space == Space::Planar {
            return Err(self.invalid(
                InvalidKind::Dofs,
                at,
                format!("contact `{name}` gives a wheel axis in a planar model"),
                "planar wheels turn about y: remove `axis`",
            ));
        }
        self.direction(a, at, &format!("the wheel axis of contact `{name}`"))
    }

    /// The rolling resistance data of contact `name`.
    fn rolling(&mut self, name: &str, r: &RollingSpec) -> Result<Rolling, ModelError> {
        let rat = At::item_key("contacts", name, "rolling");
        let mut data = |label: &str, src| {
            let what = format!("the rolling resistance of `{name}`: {label}");
            // Moduli are in Pa: allow them past the general magnitude bound.
            self.constant_scalar(src, rat, &what, Rule::Material)
                .map(|(e, _)| e)
        };
        Ok(Rolling {
            contact_length: data("contact_length", &r.contact_length)?,
            wheel_modulus: data("wheel_modulus", &r.wheel_modulus)?,
            ground_modulus: data("ground_modulus", &r.ground_modulus)?,
        })
    }
}
