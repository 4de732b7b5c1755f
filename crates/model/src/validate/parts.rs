//! Parts: their names (checked before the joints, which name them) and their masses and
//! centres of mass (after the joints, which give a massless part its default centre).

use super::{At, Rule, Validator};
use crate::error::{InvalidKind, ModelError};
use crate::expr::did_you_mean;
use crate::model::{Body, Joint, Part, PartId};

impl Validator<'_> {
    /// Checks the part names and records them for [`Validator::body`].
    pub(super) fn part_names(&mut self) -> Result<(), ModelError> {
        let spec = self.spec;
        if spec.parts.is_empty() {
            return Err(self.invalid(
                InvalidKind::Structure,
                At::Key("parts"),
                "the model has no parts",
                "add at least the body under `parts`",
            ));
        }
        for (i, p) in spec.parts.iter().enumerate() {
            let at = At::item("parts", &p.name);
            self.check_name(&p.name, at, "part")?;
            if p.name == "ground" {
                return Err(self.invalid(
                    InvalidKind::BadName,
                    at,
                    "`ground` is the implicit fixed part",
                    "rename the part; joints may name `ground` directly",
                ));
            }
            if self.part_index.insert(&p.name, PartId(i)).is_some() {
                return Err(self.invalid_span(
                    InvalidKind::DuplicateName,
                    self.second_occurrence("parts", &p.name),
                    format!("duplicate part name `{}`", p.name),
                    "every part needs its own name",
                ));
            }
        }
        Ok(())
    }

    /// The body a joint or contact names: `ground` or a part.
    pub(super) fn body(&self, name: &str, at: At) -> Result<Body, ModelError> {
        if name == "ground" {
            return Ok(Body::Ground);
        }
        match self.part_index.get(name) {
            Some(&p) => Ok(Body::Part(p)),
            None => {
                let mut candidates: Vec<&str> = self.part_index.keys().copied().collect();
                candidates.sort_unstable();
                candidates.push("ground");
                let help = self.part_suggestion(name, &candidates);
                Err(self.invalid(
                    InvalidKind::UnknownName,
                    at,
                    format!("unknown part `{name}`"),
                    help,
                ))
            }
        }
    }

    /// The hint for an unknown part `name`. The nearest name by edit distance can be the
    /// wrong one (`bogy` is one edit from `body`, two from `bogie`); a misspelt part name in
    /// a joint usually leaves the meant part connected by no joint at all, so a close name
    /// among those parts comes first, and the nearest overall is named beside it.
    fn part_suggestion(&self, name: &str, candidates: &[&str]) -> String {
        let joined = |part: &str| {
            self.spec
                .joints
                .iter()
                .any(|j| j.parts.0 == part || j.parts.1 == part)
        };
        let loose = |c: &str| {
            let limit = (name.chars().count().max(c.chars().count()) / 2).max(1);
            strsim::levenshtein(name, c) <= limit
        };
        let unjoined = candidates
            .iter()
            .copied()
            .filter(|c| *c != "ground" && !joined(c) && loose(c))
            .min_by_key(|c| strsim::levenshtein(name, c));
        match (unjoined, did_you_mean(name, candidates.iter().copied())) {
            (Some(u), Some(n)) if u != n => {
                format!("did you mean `{u}`? no joint connects it yet (`{n}` is also close)")
            }
            (Some(u), _) => format!("did you mean `{u}`? no joint connects it yet"),
            (None, Some(n)) => format!("did you mean `{n}`?"),
            (None, None) => format!("the parts are: {}", candidates.join(", ")),
        }
    }

    /// The parts with their masses and centres of mass; a massless part without a centre gets
    /// the origin of its first joint.
    pub(super) fn parts(&mut self, joints: &[Joint]) -> Result<Vec<Part>, ModelError> {
        let mut parts = Vec::new();
        for (i, p) in self.spec.parts.iter().enumerate() {
            let (mass, m) = self.constant_scalar(
                &p.mass,
                At::item_key("parts", &p.name, "mass"),
                &format!("the mass of part `{}`", p.name),
                Rule::NonNegative,
            )?;
            let com = match &p.com {
                Some(c) => self.vector(
                    c,
                    At::item_key("parts", &p.name, "com"),
                    &format!("the centre of mass of part `{}`", p.name),
                )?,
                None => {
                    let body = Body::Part(PartId(i));
                    let first = joints.iter().find(|j| j.parent == body || j.child == body);
                    match first {
                        Some(j) if m == 0.0 => j.origin,
                        _ if m == 0.0 => [self.pool.zero(); 3],
                        _ => {
                            return Err(self.invalid(
                                InvalidKind::BadValue,
                                At::item("parts", &p.name),
                                format!("part `{}` has a mass but no centre of mass", p.name),
                                "add `com: [x, y, z]` (planar: `[x, z]`)",
                            ));
                        }
                    }
                }
            };
            parts.push(Part {
                name: p.name.clone(),
                mass,
                com,
                doc: p.doc.clone(),
            });
        }
        Ok(parts)
    }
}
