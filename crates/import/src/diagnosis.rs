//! The diagnosis of an imported mechanism: what every joint became and why, the wheels, the
//! Grübler count and the rank analysis (with the joints in a redundancy, the parts that move,
//! the relax suggestion when it is hyperstatic), masses and inertias that cannot be right,
//! wheels without a motor, an open differential, and the elements not imported.

use crate::build::Assembly;
use crate::error::Place;
use crate::mechanism::{Mechanism, Unsupported};
use crate::{Finding, JointRole};
use quasistatic_mobility::relax::{RelaxSettings, suggest};
use quasistatic_mobility::{MobilitySettings, analyse};
use quasistatic_model::Model;
use quasistatic_model::schema::ModelFile;
use serde::Serialize;
use std::fmt::Write as _;

/// What one joint of the description became.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointReport {
    /// Its name in the description.
    pub name: String,
    /// Its name in the model (none when merged into a part).
    pub model_name: Option<String>,
    /// Its type in the description.
    pub file_type: String,
    /// What it became.
    pub role: JointRole,
    /// True when it closes a loop.
    pub closes_loop: bool,
    /// Why.
    pub reason: String,
    /// Where it is defined.
    pub place: Place,
}

/// A wheel found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WheelReport {
    /// Its link.
    pub link: String,
    /// The model part it is in.
    pub part: String,
    /// Its radius, m.
    pub radius: f64,
    /// Where the radius comes from.
    pub radius_source: String,
    /// The joint it turns on, when it has a motor.
    pub motor: Option<String>,
}

/// The mobility of the imported model at its default state (flat ground).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MobilitySummary {
    /// Grübler's count, as printed.
    pub grubler: String,
    /// Grübler's `MO`.
    pub grubler_mobility: i64,
    /// The rank mobility with the wheels on the ground (a rover: 1, its rolling).
    pub mobility: usize,
    /// The degree of hyperstatism.
    pub hyperstatism: usize,
    /// The freedoms of the suspension, wheels in the air and wheel spins not counted.
    pub suspension_freedoms: Option<i64>,
    /// Joints in a redundancy (over-constrained).
    pub redundant_joints: Vec<String>,
    /// Parts in a mechanism mode (under-constrained when the mobility is above 1).
    pub moving_parts: Vec<String>,
    /// The rank analysis' findings in words.
    pub findings: Vec<String>,
    /// The first `relax` suggestion when hyperstatic: the changes that make it isostatic.
    pub relax: Vec<String>,
}

/// The diagnosis of an import.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnosis {
    /// The file imported.
    pub source: String,
    /// Its format.
    pub format: crate::Format,
    /// Every joint of the description.
    pub joints: Vec<JointReport>,
    /// The wheels.
    pub wheels: Vec<WheelReport>,
    /// The mobility, when the model could be analysed.
    pub mobility: Option<MobilitySummary>,
    /// Warnings and notes.
    pub findings: Vec<Finding>,
    /// Elements of the description not imported.
    pub unsupported: Vec<Unsupported>,
}

/// The joint, wheel and mass parts of the diagnosis.
pub fn describe(
    m: &Mechanism,
    a: &Assembly,
    joint_names: &[Option<String>],
    part_names: &[String],
    source: &str,
) -> Diagnosis {
    let joints = m
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| JointReport {
            name: j.name.clone(),
            model_name: joint_names[i].clone(),
            file_type: j.file_type.clone(),
            role: a.roles[i],
            closes_loop: a.chords[i],
            reason: a.reasons[i].clone(),
            place: j.place.clone(),
        })
        .collect::<Vec<_>>();
    let mut findings = Vec::new();
    let wheels = a
        .wheels
        .iter()
        .map(|w| {
            let motor = w
                .joint
                .as_ref()
                .filter(|jn| {
                    m.joints
                        .iter()
                        .zip(&a.roles)
                        .any(|(j, r)| &j.name == *jn && *r == JointRole::Motor)
                })
                .cloned();
            if motor.is_none() {
                findings.push(Finding::warning(
                    format!(
                        "wheel `{}` has no motor: it turns on no hinge the importer can drive",
                        w.link
                    ),
                    m.link(&w.link).map(|l| l.place.clone()),
                    "free its joint with --passive, or check that it is a wheel",
                ));
            }
            WheelReport {
                link: w.link.clone(),
                part: part_names[a.group_of[&w.link]].clone(),
                radius: w.radius,
                radius_source: w.radius_source.clone(),
                motor,
            }
        })
        .collect();
    masses(m, a, &mut findings);
    let mut unsupported = m.unsupported.clone();
    for l in &a.dropped {
        if let Some(link) = m.link(l) {
            unsupported.push(Unsupported {
                element: format!("link `{l}`"),
                note: "not connected to the root by any joint: left out".into(),
                place: link.place.clone(),
            });
        }
    }
    Diagnosis {
        source: source.to_string(),
        format: m.format,
        joints,
        wheels,
        mobility: None,
        findings,
        unsupported,
    }
}

fn masses(m: &Mechanism, a: &Assembly, findings: &mut Vec<Finding>) {
    let linked: Vec<_> = m
        .links
        .iter()
        .filter(|l| a.group_of.contains_key(&l.name))
        .collect();
    let total: f64 = linked.iter().map(|l| l.mass.unwrap_or(0.0).max(0.0)).sum();
    if total <= 0.0 {
        findings.push(Finding::warning(
            "every mass is zero or missing: the rover has no weight, so every force is zero".into(),
            None,
            "give the masses with --mass LINK=KG (the body's and the wheels' at least)",
        ));
        return;
    }
    let span = {
        let xs: Vec<f64> = a.wheels.iter().map(|w| w.center.x).collect();
        let ys: Vec<f64> = a.wheels.iter().map(|w| w.center.y).collect();
        let range = |v: &[f64]| {
            v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                - v.iter().cloned().fold(f64::INFINITY, f64::min)
        };
        range(&xs).max(range(&ys)).max(0.1)
    };
    for l in linked {
        match l.mass {
            Some(x) if x < 0.0 || !x.is_finite() => findings.push(Finding::warning(
                format!("link `{}` has the mass {x} kg", l.name),
                Some(l.place.clone()),
                "fix it, or override it with --mass LINK=KG",
            )),
            Some(x) if x > 1e5 => findings.push(Finding::warning(
                format!("link `{}` has an implausible mass of {x} kg", l.name),
                Some(l.place.clone()),
                "fix it, or override it with --mass LINK=KG",
            )),
            None if !l.massless && l.inertia.is_none() && !l.shapes.is_empty() => findings.push(
                Finding::note(format!("link `{}` has no mass: taken as massless", l.name)),
            ),
            _ => {}
        }
        if let (Some(mass), Some(i)) = (l.mass.filter(|x| *x > 0.0), l.inertia) {
            if i[0] < -1e-12 || i[0] + i[1] < i[2] * (1.0 - 1e-6) - 1e-12 {
                findings.push(Finding::warning(format!("link `{}` has an inertia no body can have (principal moments {:.3e}, {:.3e}, {:.3e}: one exceeds the sum of the others)", l.name, i[0], i[1], i[2]), Some(l.place.clone()), "the statics does not use inertias, but the file's masses may be as wrong: check them"));
            } else if (i[2] / mass).sqrt() > span {
                findings.push(Finding::warning(format!("link `{}` has the inertia of a body larger than the rover ({:.3e} kg m^2 for {mass} kg: a radius of gyration of {:.2} m over a wheel span of {span:.2} m)", l.name, i[2], (i[2] / mass).sqrt()), Some(l.place.clone()), "its mass or inertia is likely scaled: check them, or override the mass with --mass LINK=KG"));
            }
        }
    }
}

/// The mobility part: the rank analysis at the default state, the suspension's freedoms and
/// the relax suggestion.
pub fn mobility(model: &Model, file: &ModelFile, motors: usize, diagnosis: &mut Diagnosis) {
    let state = model.default_state();
    let report = match analyse(model, &state, &MobilitySettings::default()) {
        Ok(r) => r,
        Err(e) => {
            diagnosis.findings.push(Finding::warning(
                format!("the rank analysis failed at the default state: {e}"),
                None,
                "run `quasistatic mobility` on the model for the cause",
            ));
            return;
        }
    };
    let mut relax = Vec::new();
    if report.rank.hyperstatism > 0 {
        let settings = RelaxSettings {
            max: 1,
            ..RelaxSettings::default()
        };
        if let Ok(r) = suggest(model, &state, &settings) {
            if let Some(s) = r.suggestions.first() {
                relax = s
                    .changes
                    .iter()
                    .map(|c| {
                        format!(
                            "{}: {:?} -> {:?} ({})",
                            c.joint, c.from, c.to, c.explanation
                        )
                    })
                    .collect();
            } else if !r.note.is_empty() {
                relax.push(r.note.clone());
            }
        }
    }
    let mut free = file.clone();
    free.contacts.clear();
    let suspension =
        quasistatic_model::load_str(&free.to_ron().unwrap_or_default(), "<suspension>")
            .ok()
            .and_then(|m| analyse(&m, &m.default_state(), &MobilitySettings::default()).ok())
            .map(|r| r.rank.mobility as i64 - 6 - motors as i64);
    if report.rank.mobility > 1 {
        diagnosis.findings.push(Finding::warning(
            format!("the mechanism has {} freedoms with its wheels on the ground, a rover {}: it is under-constrained (parts that move: {})", report.rank.mobility, 1, report.rank.moving_parts.join(", ")),
            None,
            "close an open differential with --differential LEFT,RIGHT, or lock a joint nothing holds with --lock JOINT",
        ));
    }
    if report.rank.hyperstatism > 0 {
        diagnosis.findings.push(Finding::warning(format!("the mechanism is hyperstatic of degree {}: joints in a redundancy: {}", report.rank.hyperstatism, report.rank.redundant_joints.join(", ")), None, "`quasistatic relax` on the model writes the isostatic variant (the suggestion is in the diagnosis)"));
    }
    diagnosis.mobility = Some(MobilitySummary {
        grubler: report.grubler.formula.clone(),
        grubler_mobility: report.grubler.mobility,
        mobility: report.rank.mobility,
        hyperstatism: report.rank.hyperstatism,
        suspension_freedoms: suspension,
        redundant_joints: report.rank.redundant_joints.clone(),
        moving_parts: report.rank.moving_parts.clone(),
        findings: report.findings.clone(),
        relax,
    });
}

impl Diagnosis {
    /// The diagnosis as text, as the command line prints it.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "imported {} ({})", self.source, self.format.name());
        if let Some(mo) = &self.mobility {
            let _ = writeln!(s, "Grübler: {}", mo.grubler);
            let _ = writeln!(
                s,
                "rank: mobility {} with the wheels on the ground, hyperstatism {}",
                mo.mobility, mo.hyperstatism
            );
            if let Some(f) = mo.suspension_freedoms {
                let _ = writeln!(
                    s,
                    "suspension: {f} freedom(s) (wheels in the air, their spins not counted)"
                );
            }
            for f in &mo.findings {
                let _ = writeln!(s, "  {f}");
            }
            if !mo.relax.is_empty() {
                let _ = writeln!(s, "relax suggestion:");
                for r in &mo.relax {
                    let _ = writeln!(s, "  {r}");
                }
            }
        }
        let _ = writeln!(s, "wheels:");
        for w in &self.wheels {
            let _ = writeln!(
                s,
                "  {} (part {}): radius {} m from the {}, motor {}",
                w.link,
                w.part,
                w.radius,
                w.radius_source,
                w.motor.as_deref().unwrap_or("none")
            );
        }
        let _ = writeln!(s, "joints:");
        for j in &self.joints {
            let name = j
                .model_name
                .as_deref()
                .map(|n| format!(" as `{n}`"))
                .unwrap_or_default();
            let closes = if j.closes_loop { ", closes a loop" } else { "" };
            let _ = writeln!(
                s,
                "  {} ({}){name}: {}{closes}: {}",
                j.name,
                j.file_type,
                j.role.name(),
                j.reason
            );
        }
        for f in &self.findings {
            let at = f
                .place
                .as_ref()
                .map(|p| format!("{p}: "))
                .unwrap_or_default();
            let _ = writeln!(s, "{}: {at}{}", f.severity.name(), f.message);
            if !f.hint.is_empty() {
                let _ = writeln!(s, "  help: {}", f.hint);
            }
        }
        for u in &self.unsupported {
            let _ = writeln!(s, "not imported: {}: {} {}", u.place, u.element, u.note);
        }
        s
    }
}
