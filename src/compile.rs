//! Compiling a rover for the onboard allocator (`quasistatic compile`): everything per model
//! (the coefficient tape, the reduction's index maps, the closure's residual tapes, the
//! torque problem's columns, the motor limits and `n_min`) into one `.qsc` blob for
//! [`quasistatic_onboard::Allocator`].

use quasistatic_model::expr::{Func, TapeExport, TapeOp};
use quasistatic_model::kinematics::odometry::OdometryKinematics;
use quasistatic_model::{JointId, Model};
use quasistatic_onboard::blob::{NONE, Tag, write::Writer};
use quasistatic_statics::{ReductionPlan, RowExport, UnknownKind};

/// Why a model could not be compiled.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[non_exhaustive]
pub enum CompileError {
    /// The model uses something the onboard allocator does not compute.
    #[error("model `{model}` has {what}, which the onboard allocator does not compute")]
    #[diagnostic(help("{hint}"))]
    Unsupported {
        /// The model's name.
        model: String,
        /// What it uses.
        what: String,
        /// How to compile it anyway.
        hint: String,
    },
    /// A setting is out of range.
    #[error("{what} must be {expected}, got {value}")]
    Setting {
        /// The setting.
        what: &'static str,
        /// Its range.
        expected: &'static str,
        /// The value given.
        value: f64,
    },
}

/// The onboard allocator's settings, compiled into the blob.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompileSettings {
    /// Least normal force of a valid solution, N (the desktop chain's `n_min`, default 0.01).
    pub n_min: f64,
    /// Relative gap of a certificate: the proven lower bound is the ratio times `1 - gap`
    /// (widened up to 10,000 times where that fails). Default 1e-9.
    pub gap: f64,
    /// Bound on a free unknown that no motor limit bounds (default 1e6).
    pub z_box: f64,
    /// The contact-angle estimator's least travel, m: it estimates once some wheel has
    /// rolled this far since its last estimate (`None`: 1 % of the smallest wheel radius).
    pub min_travel: Option<f64>,
    /// The estimator's slip tolerance: a wheel whose rolling conditions miss by more than
    /// this fraction of the largest wheel travel is taken as slipping and keeps its last angle
    /// (default 0.05).
    pub slip_tolerance: f64,
}

impl Default for CompileSettings {
    fn default() -> Self {
        CompileSettings {
            n_min: 0.01,
            gap: 1e-9,
            z_box: 1e6,
            min_travel: None,
            slip_tolerance: 0.05,
        }
    }
}

fn op_code(op: TapeOp) -> u32 {
    use quasistatic_onboard::tape::*;
    match op {
        TapeOp::State => STATE,
        TapeOp::Neg => NEG,
        TapeOp::Add => ADD,
        TapeOp::Mul => MUL,
        TapeOp::Div => DIV,
        TapeOp::Pow => POW,
        TapeOp::Atan2 => ATAN2,
        TapeOp::Call(f) => {
            CALL + match f {
                Func::Sin => 0,
                Func::Cos => 1,
                Func::Tan => 2,
                Func::Asin => 3,
                Func::Acos => 4,
                Func::Atan => 5,
                Func::Sqrt => 6,
                Func::Abs => 7,
                Func::Exp => 8,
                Func::Ln => 9,
            }
        }
    }
}

fn code(tape: &TapeExport) -> Vec<u32> {
    tape.instrs
        .iter()
        .flat_map(|&(op, d, a, b)| [op_code(op), d, a, b])
        .collect()
}

fn u32s(v: impl IntoIterator<Item = usize>) -> Vec<u32> {
    v.into_iter().map(|x| x as u32).collect()
}

/// The `.qsc` blob of `model` (whose plan is `plan`) with `settings`.
///
/// ```
/// use quasistatic::compile::{CompileSettings, compile};
/// let model = quasistatic::model::load_str(quasistatic::model::examples::TWO_WHEELS, "two_wheels.ron")?;
/// let plan = quasistatic::statics::ReductionPlan::new(&model);
/// let blob = compile(&model, &plan, &CompileSettings::default())?;
/// assert!(quasistatic_onboard::required_f64s(&blob).is_ok());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn compile(
    model: &Model,
    plan: &ReductionPlan,
    settings: &CompileSettings,
) -> Result<Vec<u8>, CompileError> {
    for (what, value, expected) in [
        ("n_min", settings.n_min, "positive and finite"),
        ("the certificate gap", settings.gap, "in (0, 1e-4]"),
        (
            "the box of free unknowns",
            settings.z_box,
            "positive and finite",
        ),
        (
            "the estimator's least travel",
            settings.min_travel.unwrap_or(1.0),
            "positive and finite",
        ),
        (
            "the estimator's slip tolerance",
            settings.slip_tolerance,
            "positive and finite",
        ),
    ] {
        let ok =
            value > 0.0 && value.is_finite() && (what != "the certificate gap" || value <= 1e-4);
        if !ok {
            return Err(CompileError::Setting {
                what,
                expected,
                value,
            });
        }
    }
    plan.check_model(model)
        .map_err(|e| CompileError::Unsupported {
            model: model.name().to_string(),
            what: format!("a plan of another model ({e})"),
            hint: "build the plan from this model".into(),
        })?;
    let e = plan.export();
    let unknowns = &plan.equations().unknowns()[..e.interest];
    let mut w = Writer::new();
    w.u32s(
        Tag::Meta,
        &u32s([
            e.n_state,
            e.n_rolling,
            e.interest,
            e.total,
            e.com_out,
            e.joint_out,
            e.cond_out,
        ]),
    );
    w.f64s(
        Tag::Reals,
        &[
            settings.n_min,
            quasistatic_model::closure::CLOSURE_TOLERANCE,
            quasistatic_model::kinematics::DEGENERACY_LIMIT,
            settings.z_box,
            settings.gap,
        ],
    );
    w.f64s(Tag::TapeInit, &e.tape.init);
    w.u32s(Tag::TapeCode, &code(&e.tape));
    w.u32s(Tag::TapeOut, &e.tape.outputs);
    // Rolling resistance: the tape's inputs after the state are the coefficients `rho` of
    // the contacts with rolling data, in the plan's order.
    let rolling = plan.rolling_data();
    if !rolling.is_empty() {
        let bases: Vec<f64> = rolling.iter().map(|r| r.base()).collect();
        w.f64s(Tag::RollingBase, &bases);
        w.u32s(
            Tag::RollingNormal,
            &u32s(rolling.iter().map(|r| r.normal_col)),
        );
    }
    write_plan(&mut w, &e);
    let (motors, contacts) = write_problem(&mut w, model, unknowns, &e)?;
    write_closure(&mut w, model);
    let encoders = write_odometry(&mut w, model, &contacts, settings);
    write_names(&mut w, model, unknowns, &motors, &contacts, &encoders);
    Ok(w.finish())
}

/// The reduction's index maps: the parts and their pools, the rows, the loop groups.
fn write_plan(w: &mut Writer, e: &quasistatic_statics::PlanExport) {
    // Parts and their pools.
    let (mut parts, mut columns, mut own, mut children, mut maps, mut skip, mut kept) =
        (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
    for p in &e.parts {
        let start = |v: &Vec<u32>| v.len() as u32;
        let head = [
            p.part as u32,
            p.constant as u32,
            p.joint.map_or(NONE, |j| j as u32),
            start(&columns),
            p.columns.len() as u32,
            start(&own),
            2 * p.own.len() as u32,
            start(&children),
            2 * p.children.len() as u32,
            start(&skip),
            p.skip.len() as u32,
            start(&kept),
            p.kept.len() as u32,
        ];
        parts.extend_from_slice(&head);
        columns.extend(u32s(p.columns.iter().copied()));
        own.extend(p.own.iter().flat_map(|&(o, s)| [o as u32, s as u32]));
        for (child, map) in &p.children {
            children.extend([*child as u32, maps.len() as u32]);
            maps.extend(map.iter().map(|s| s.map_or(NONE, |s| s as u32)));
        }
        skip.extend(u32s(p.skip.iter().copied()));
        kept.extend(u32s(p.kept.iter().copied()));
    }
    for (t, v) in [
        (Tag::Parts, &parts),
        (Tag::Columns, &columns),
        (Tag::Own, &own),
        (Tag::Children, &children),
        (Tag::Maps, &maps),
        (Tag::Skip, &skip),
        (Tag::Kept, &kept),
    ] {
        w.u32s(t, v);
    }
    w.u32s(Tag::AccOffset, &u32s(e.acc_offset.iter().copied()));
    let rows: Vec<u32> = e
        .rows
        .iter()
        .flat_map(|r| match *r {
            RowExport::Joint { pos, joint, dof } => [0, pos as u32, joint as u32, dof as u32],
            RowExport::Global { pos, k } => [1, pos as u32, k as u32, 0],
        })
        .collect();
    w.u32s(Tag::Rows, &rows);
    w.u32s(Tag::Plain, &u32s(e.plain_rows.iter().copied()));
    let (mut groups, mut pool) = (vec![], vec![]);
    for g in &e.groups {
        for list in [&g.rows, &g.chords, &g.ucols] {
            groups.extend([pool.len() as u32, list.len() as u32]);
            pool.extend(u32s(list.iter().copied()));
        }
    }
    w.u32s(Tag::Groups, &groups);
    w.u32s(Tag::GroupPool, &pool);
    w.u32s(Tag::Active, &u32s(e.active.iter().copied()));
}

/// The torque problem: wheels by their normal force's column (its normal, tangential and
/// lateral columns), motors in column order with their limits; the motor columns and the
/// contacts' names.
fn write_problem(
    w: &mut Writer,
    model: &Model,
    unknowns: &[quasistatic_statics::Unknown],
    e: &quasistatic_statics::PlanExport,
) -> Result<(Vec<usize>, Vec<String>), CompileError> {
    // The torque problem: wheels by their normal force's column, motors in column order.
    w.u32s(
        Tag::Torque,
        &unknowns
            .iter()
            .map(|u| u32::from(u.kind == UnknownKind::Torque))
            .collect::<Vec<_>>(),
    );
    let column = |joint: &str, kind: UnknownKind| {
        unknowns
            .iter()
            .position(|u| u.joint == joint && u.kind == kind)
            .map_or(NONE, |c| c as u32)
    };
    let mut wheels = vec![];
    let mut contacts = vec![];
    for u in unknowns.iter().filter(|u| u.kind == UnknownKind::Normal) {
        wheels.extend([
            column(&u.joint, UnknownKind::Normal),
            column(&u.joint, UnknownKind::Tangential),
            column(&u.joint, UnknownKind::Lateral),
        ]);
        contacts.push(u.joint.clone());
    }
    if wheels.chunks(3).any(|w| w[1] == NONE) {
        return Err(CompileError::Unsupported {
            model: model.name().to_string(),
            what: "a contact without a tangential force".into(),
            hint: "every contact needs its rolling direction constrained".into(),
        });
    }
    w.u32s(Tag::Wheels, &wheels);
    let motors: Vec<usize> = (0..e.interest)
        .filter(|&c| unknowns[c].kind == UnknownKind::Torque)
        .collect();
    w.u32s(Tag::Motors, &u32s(motors.iter().copied()));
    w.f64s(Tag::Limits, &e.motor_limits);
    Ok((motors, contacts))
}

/// The closure's residual tapes, one after the other.
fn write_closure(w: &mut Writer, model: &Model) {
    let (mut loops, mut init, mut lcode, mut lout, mut vars) =
        (vec![], vec![], vec![], vec![], vec![]);
    for g in &model.closure().groups {
        let t = g.export_tape();
        let c = code(&t);
        let (v0, d0) = (vars.len(), vars.len() + g.variables.len());
        vars.extend(u32s(g.variables.iter().copied()));
        // The dependent angles as places among the variables (their Jacobian columns).
        vars.extend(u32s(
            g.dependent
                .iter()
                .filter_map(|d| g.variables.iter().position(|v| v == d)),
        ));
        loops.extend(u32s([
            init.len(),
            t.init.len(),
            lcode.len(),
            c.len(),
            lout.len(),
            t.outputs.len(),
            g.equations,
            v0,
            g.variables.len(),
            d0,
            vars.len() - d0,
        ]));
        init.extend_from_slice(&t.init);
        lcode.extend(c);
        lout.extend_from_slice(&t.outputs);
    }
    w.u32s(Tag::Loops, &loops);
    w.f64s(Tag::LoopInit, &init);
    w.u32s(Tag::LoopCode, &lcode);
    w.u32s(Tag::LoopOut, &lout);
    w.u32s(Tag::LoopVars, &vars);
}

/// The contact-angle estimator's kinematics tape, its wheels (in the order of `contacts`)
/// and its settings; returns each wheel's encoder joint name (empty without one).
fn write_odometry(
    w: &mut Writer,
    model: &Model,
    contacts: &[String],
    settings: &CompileSettings,
) -> Vec<String> {
    let joints = model.joints();
    let ids: Vec<JointId> = contacts
        .iter()
        .filter_map(|c| joints.iter().position(|j| &j.name == c).map(JointId))
        .collect();
    let odo = OdometryKinematics::new(model, &ids);
    let t = odo.tape.export();
    w.f64s(Tag::OdoInit, &t.init);
    w.u32s(Tag::OdoCode, &code(&t));
    w.u32s(Tag::OdoOut, &t.outputs);
    let mut wheels = vec![];
    let mut names = vec![];
    for wheel in &odo.wheels {
        let sign = match wheel.encoder {
            Some((_, s)) if s > 0.0 => 1,
            Some(_) => 2,
            None => 0,
        };
        wheels.extend([wheel.angle.map_or(NONE, |k| k as u32), sign]);
        names.push(
            wheel
                .encoder
                .map_or(String::new(), |(j, _)| joints[j.0].name.clone()),
        );
    }
    w.u32s(Tag::OdoWheels, &wheels);
    let smallest = model
        .contacts()
        .map(|(_, c)| model.constant_value(c.radius))
        .filter(|r| r.is_finite() && *r > 0.0)
        .fold(f64::INFINITY, f64::min);
    let travel = settings.min_travel.unwrap_or(if smallest.is_finite() {
        0.01 * smallest
    } else {
        1e-3
    });
    w.f64s(Tag::OdoReals, &[travel, settings.slip_tolerance]);
    names
}

/// The names (model, state variables, motors, contacts, each contact's encoder joint) and the
/// closed default state.
fn write_names(
    w: &mut Writer,
    model: &Model,
    unknowns: &[quasistatic_statics::Unknown],
    motors: &[usize],
    contacts: &[String],
    encoders: &[String],
) {
    let mut names = model.name().to_string();
    for v in model.state_variables() {
        names.push_str(&format!("\nstate:{}", v.name));
    }
    for &c in motors {
        names.push_str(&format!("\nmotor:{}", unknowns[c].joint));
    }
    for c in contacts {
        names.push_str(&format!("\ncontact:{c}"));
    }
    for e in encoders {
        names.push_str(&format!("\nencoder:{e}"));
    }
    w.bytes(Tag::Names, names.as_bytes());
    // The defaults with their loops closed (as every other state the allocator takes).
    let mut defaults = model.default_state();
    if model.close(&mut defaults).is_err() {
        defaults = model.default_state();
    }
    w.f64s(Tag::Defaults, &defaults.values);
}
