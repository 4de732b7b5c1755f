//! Import of rover descriptions — URDF, xacro, SDF and MJCF — into quasistatic models.
//!
//! The description is read into one intermediate [`Mechanism`] (links with mass and pose at
//! the zero configuration, joints with their freedoms, couplings, what the file actuates),
//! then written as a model: rigid groups of links (fixed and locked joints) become parts, a
//! continuous joint carrying a wheel gets a motor (the file's effort as its limit), a joint the
//! file actuates otherwise is locked (its servo holds it), a joint nothing actuates is passive,
//! loops (SDF, MJCF `equality`) become loop-closing joints, and a `<mimic>` or a known
//! differential plugin between two rocker pins becomes a differential linkage. The
//! [`Diagnosis`] says what each joint became, the mobility (Grübler and rank, with the relax
//! suggestion), masses that cannot be right, and what was not imported.
//!
//! ```
//! use quasistatic_import::{ImportSettings, import_str};
//! let urdf = r#"<robot name="cart">
//!   <link name="body"><inertial><mass value="10"/><origin xyz="0 0 0.2"/></inertial></link>
//!   <link name="wl"><collision><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.1" length="0.05"/></geometry></collision></link>
//!   <link name="wr"><collision><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.1" length="0.05"/></geometry></collision></link>
//!   <link name="caster"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
//!   <joint name="jl" type="continuous"><parent link="body"/><child link="wl"/><origin xyz="0 0.2 0.1"/><axis xyz="0 1 0"/><limit effort="3" velocity="1"/></joint>
//!   <joint name="jr" type="continuous"><parent link="body"/><child link="wr"/><origin xyz="0 -0.2 0.1"/><axis xyz="0 1 0"/><limit effort="3" velocity="1"/></joint>
//!   <joint name="jc" type="continuous"><parent link="body"/><child link="caster"/><origin xyz="0.4 0 0.05"/><axis xyz="0 1 0"/></joint>
//! </robot>"#;
//! let imported = import_str(urdf, std::path::Path::new("cart.urdf"), &ImportSettings::default()).unwrap();
//! assert_eq!(imported.diagnosis.wheels.len(), 3);
//! assert!(imported.text.contains("contact_wl"));
//! ```

pub mod build;
pub mod couple;
pub mod diagnosis;
pub mod elem;
pub mod error;
pub mod glob;
pub mod mechanism;
pub mod mjcf;
pub mod pose;
pub mod sdf;
pub mod urdf;
pub mod write;
pub mod xacro;

pub use diagnosis::Diagnosis;
pub use error::{ImportError, Place};
pub use mechanism::{Format, Mechanism};
pub use xacro::XacroSettings;

use quasistatic_model::schema::ModelFile;
use serde::Serialize;
use std::path::Path;

/// What a joint of the description becomes in the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum JointRole {
    /// Fixed in the file: its links are one part.
    Rigid,
    /// Held by a servo (or `--lock`): its links are one part, at the state's angle.
    Locked,
    /// Free: a joint with its angle, or one closing a loop.
    Passive,
    /// Turns a wheel, with a motor.
    Motor,
}

impl JointRole {
    /// The role in words.
    pub fn name(self) -> &'static str {
        match self {
            JointRole::Rigid => "rigid",
            JointRole::Locked => "locked",
            JointRole::Passive => "passive",
            JointRole::Motor => "motor",
        }
    }
}

/// How serious a finding is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Severity {
    /// Something the model or its numbers cannot be trusted for.
    Warning,
    /// A choice the importer made.
    Note,
}

impl Severity {
    /// The severity in words.
    pub fn name(self) -> &'static str {
        match self {
            Severity::Warning => "warning",
            Severity::Note => "note",
        }
    }
}

/// One finding of the diagnosis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Finding {
    /// Warning or note.
    pub severity: Severity,
    /// What.
    pub message: String,
    /// Where in the description, when it is about one element.
    pub place: Option<Place>,
    /// What to do about it.
    pub hint: String,
}

impl Finding {
    /// A warning.
    pub fn warning(message: String, place: Option<Place>, hint: &str) -> Self {
        Finding {
            severity: Severity::Warning,
            message,
            place,
            hint: hint.to_string(),
        }
    }
    /// A note.
    pub fn note(message: String) -> Self {
        Finding {
            severity: Severity::Note,
            message,
            place: None,
            hint: String::new(),
        }
    }
}

/// The options of an import (the command line's flags).
#[derive(Debug, Clone, Default)]
pub struct ImportSettings {
    /// The format; guessed from the file name and root element when `None`.
    pub format: Option<Format>,
    /// The root link (the body); the tree's root by default.
    pub root: Option<String>,
    /// Globs naming the wheel links; found from the geometry when empty.
    pub wheels: Vec<String>,
    /// Globs of joints to make passive (a fixed or actuated joint freed).
    pub passive: Vec<String>,
    /// Globs of joints to lock.
    pub lock: Vec<String>,
    /// Pairs of rocker joints to couple by a differential (`q_right = -q_left`).
    pub differential: Vec<(String, String)>,
    /// Mass overrides, kg.
    pub masses: Vec<(String, f64)>,
    /// The wheels' radius when the geometry does not give it.
    pub radius: Option<f64>,
    /// xacro arguments and packages.
    pub xacro: XacroSettings,
}

/// An imported model: the model file, its text and the diagnosis.
#[derive(Debug, Clone)]
pub struct Imported {
    /// The model, as a model file.
    pub model: ModelFile,
    /// The model's RON text, headed by comments naming its source.
    pub text: String,
    /// What the importer found.
    pub diagnosis: Diagnosis,
}

/// Imports the description at `path`.
pub fn import_file(path: &Path, settings: &ImportSettings) -> Result<Imported, ImportError> {
    let text = elem::read_file(path)?;
    import_str(&text, path, settings)
}

/// Reads `text` (the file at `path`, for messages and includes) into a [`Mechanism`].
pub fn read_mechanism(
    text: &str,
    path: &Path,
    settings: &ImportSettings,
) -> Result<Mechanism, ImportError> {
    let name = path.display().to_string();
    let format = match settings.format {
        Some(f) => f,
        None => Format::guess(&name, text).ok_or_else(|| {
            ImportError::mechanism(
                format!("cannot tell the format of {name}"),
                "give it with --format urdf|xacro|sdf|mjcf",
            )
        })?,
    };
    let root = elem::parse(text, &name)?;
    match format {
        Format::Urdf => urdf::read(&root, Format::Urdf),
        Format::Xacro => {
            let expanded = xacro::expand(&root, path, &settings.xacro)?;
            let mut mechanism = urdf::read(&expanded.root, Format::Xacro)
                .map_err(|e| e.with_missing_packages(&expanded.missing))?;
            for (element, note) in &expanded.skipped {
                mechanism.skip(element, note.clone());
            }
            mechanism.missing_packages = expanded.missing;
            Ok(mechanism)
        }
        Format::Sdf => sdf::read(&root),
        Format::Mjcf => mjcf::read(&root),
    }
}

/// Imports `text`, the description at `path`.
pub fn import_str(
    text: &str,
    path: &Path,
    settings: &ImportSettings,
) -> Result<Imported, ImportError> {
    let m = read_mechanism(text, path, settings)?;
    let missing = m.missing_packages.clone();
    import_mechanism(m, path, settings).map_err(|e| e.with_missing_packages(&missing))
}

/// The import of a mechanism read from the description at `path` (see [`import_str`]).
fn import_mechanism(
    mut m: Mechanism,
    path: &Path,
    settings: &ImportSettings,
) -> Result<Imported, ImportError> {
    let mut overridden = Vec::new();
    for (link, kg) in &settings.masses {
        let l = m
            .links
            .iter_mut()
            .find(|l| &l.name == link)
            .ok_or_else(|| {
                ImportError::mechanism(
                    format!("--mass names `{link}`, which is not a link of the description"),
                    "name a link (see the diagnosis' parts)",
                )
            })?;
        if !(kg.is_finite() && *kg >= 0.0) {
            return Err(ImportError::mechanism(
                format!("--mass {link}={kg}: a mass is a non-negative number of kg"),
                "give the mass in kg",
            ));
        }
        overridden.push(Finding::note(format!(
            "mass of `{link}` set to {kg} kg by --mass (the file has {})",
            l.mass.map(|x| format!("{x} kg")).unwrap_or("none".into())
        )));
        l.mass = Some(*kg);
        l.massless = false;
    }
    for (left, right) in &settings.differential {
        for j in [left, right] {
            if !m.joints.iter().any(|x| &x.name == j) {
                return Err(ImportError::mechanism(
                    format!("--differential names `{j}`, which is not a joint of the description"),
                    "name the two rocker joints: --differential LEFT,RIGHT",
                ));
            }
        }
        let place = m
            .joints
            .iter()
            .find(|x| &x.name == left)
            .map(|x| x.place.clone())
            .unwrap_or(Place {
                file: path.display().to_string(),
                line: 1,
                column: 1,
            });
        m.couplings.push(mechanism::Coupling {
            follower: right.clone(),
            leader: left.clone(),
            multiplier: -1.0,
            source: "--differential".into(),
            place,
        });
    }
    mark_loops(&mut m);
    // The wheels come from the wheel joints, which freeing a fixed pivot leaves as they are.
    let wheels = build::wheels(&m, settings)?;
    for note in build::passive_axes(&mut m, &wheels, settings) {
        overridden.push(Finding::note(note));
    }
    let assembly = build::assemble(&m, wheels, settings)?;
    let source = path
        .file_name()
        .map(|f| f.to_string_lossy().to_string())
        .unwrap_or_else(|| path.display().to_string());
    let written = write::write(&m, &assembly, &source);
    let mut diagnosis = diagnosis::describe(
        &m,
        &assembly,
        &written.joint_names,
        &written.part_names,
        &path.display().to_string(),
    );
    diagnosis.findings.extend(overridden);
    diagnosis.findings.extend(written.findings);
    let body = written.file.to_ron().map_err(|e| ImportError::Model {
        message: e.to_string(),
        text: String::new(),
    })?;
    let model = quasistatic_model::load_str(&body, &source).map_err(|e| ImportError::Model {
        message: e.to_string(),
        text: body.clone(),
    })?;
    let motors = assembly
        .roles
        .iter()
        .zip(&written.joint_names)
        .filter(|(r, n)| **r == JointRole::Motor && n.is_some())
        .count();
    diagnosis::mobility(&model, &written.file, motors, &mut diagnosis);
    let text = format!("{}{body}", header(&diagnosis, &source));
    Ok(Imported {
        model: written.file,
        text,
        diagnosis,
    })
}

/// The comment lines at the top of an imported model.
fn header(d: &Diagnosis, source: &str) -> String {
    let mut s = format!(
        "// Imported by `quasistatic import` from {source} ({}).\n",
        d.format.name()
    );
    if let Some(mo) = &d.mobility {
        s.push_str(&format!(
            "// Grübler: {}; rank mobility {}, hyperstatism {}",
            mo.grubler, mo.mobility, mo.hyperstatism
        ));
        if let Some(f) = mo.suspension_freedoms {
            s.push_str(&format!("; suspension freedoms {f}"));
        }
        s.push_str(".\n");
    }
    for f in d
        .findings
        .iter()
        .filter(|f| f.severity == Severity::Warning)
    {
        s.push_str(&format!("// warning: {}\n", f.message.replace('\n', " ")));
    }
    s
}

/// Marks as loop-closing every joint whose child already hangs from another joint (SDF loops).
fn mark_loops(m: &mut Mechanism) {
    let mut seen = std::collections::HashSet::new();
    for j in m.joints.iter_mut() {
        if j.closes_loop {
            continue;
        }
        if !seen.insert(j.child.clone()) {
            j.closes_loop = true;
        }
    }
}
