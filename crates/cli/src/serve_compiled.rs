//! `serve ROVER.qsc`: the onboard allocator as a process. A line in is either a state,
//! `{"state": {"VAR": value, ...}, "values": [...], "id": ...}`, every field optional: `values`
//! gives every state variable in the model's order, `state` sets some of them by name (over
//! `values`, or over the compiled defaults); or what the rover senses, `{"joints": {"VAR":
//! angle, ..., "WHEEL_JOINT": encoder angle, ...}, "attitude": {"pitch": ..., "yaw": heading},
//! "id": ...}`: the joint angles and attitude by their state variables' names (the others keep
//! the last line's values; `yaw`, the body's heading, for a rover that turns, is kept from the
//! last line that gave it) and each wheel's encoder by its motor joint's name, the contact
//! angles then estimated from the motion since the last such line (the allocator's odometry;
//! `estimate` and `wheels` in the answer say which angles are this line's and which are held;
//! a state line starts the next sensed line's estimate afresh). The loops are closed from the
//! angles given, as the model file's `serve` does (`micros` includes the closure and the
//! estimate). A line out is `{"id", "status", "certified", "lower", "upper", "torques",
//! "normals", "lps", "pivots", "linearisations", "micros"}` (with `estimate`, `angles` and
//! `wheels` for a sensed line), or `{"id", "line", "error"}` for a line that is not a state.

use std::io::{self, BufRead};
use std::path::Path;
use std::time::Instant;

use miette::{IntoDiagnostic, Result};
use quasistatic::onboard::{Allocator, Estimate, Status, WheelEstimate, required_f64s};
use serde_json::{Map, Value, json};

use crate::Exit;
use crate::serve::Latency;

/// Largest compiled rover read, bytes.
const MAX_BYTES: u64 = 64 << 20;

/// The bytes of `path` when it is a compiled rover (it starts with the blob's magic).
pub fn read_compiled(path: &Path) -> Result<Option<Vec<u8>>> {
    let Ok(meta) = std::fs::metadata(path) else {
        return Ok(None);
    };
    if !meta.is_file() || meta.len() > MAX_BYTES {
        return Ok(None);
    }
    let bytes = std::fs::read(path).into_diagnostic()?;
    Ok(bytes
        .starts_with(&quasistatic::onboard::blob::MAGIC)
        .then_some(bytes))
}

/// The status's name in the JSON lines.
fn status_name(s: Status) -> &'static str {
    match s {
        Status::Optimal => "optimal",
        Status::Uncertified => "uncertified",
        Status::LastCertified => "last_certified",
        Status::Infeasible => "infeasible",
        Status::StateOpen => "state_open",
        Status::Degenerate => "degenerate",
        Status::NotEquilibrium => "not_equilibrium",
        Status::BadInput => "bad_input",
        Status::Failed => "failed",
    }
}

fn estimate_name(e: Estimate) -> &'static str {
    match e {
        Estimate::Estimated => "estimated",
        Estimate::Partial => "partial",
        Estimate::Standing => "standing",
        Estimate::Undetermined => "undetermined",
        Estimate::BadInput => "bad_input",
    }
}

fn wheel_name(e: WheelEstimate) -> &'static str {
    match e {
        WheelEstimate::Estimated => "estimated",
        WheelEstimate::Held => "held",
        WheelEstimate::Slipping => "slipping",
        WheelEstimate::Default => "default",
        WheelEstimate::NoAngle => "no_angle",
    }
}

/// The names the blob carries, by kind.
struct Names {
    states: Vec<String>,
    motors: Vec<String>,
    contacts: Vec<String>,
    /// Each contact's encoder joint (empty without one).
    encoders: Vec<String>,
    /// Per contact, the state variable of its angle, which the estimator writes (`None`
    /// when the angle is not a variable of its own).
    angles: Vec<Option<usize>>,
    /// Whether `yaw` is a state variable (otherwise, on a sensed line, the heading).
    yaw_is_state: bool,
}

fn names(a: &Allocator) -> Names {
    let text = String::from_utf8_lossy(a.names()).into_owned();
    let of = |kind: &str| {
        text.lines()
            .filter_map(|l| l.strip_prefix(kind).map(str::to_string))
            .collect()
    };
    let contacts: Vec<String> = of("contact:");
    let states: Vec<String> = of("state:");
    Names {
        yaw_is_state: states.iter().any(|v| v == "yaw"),
        states,
        motors: of("motor:"),
        encoders: of("encoder:"),
        angles: (0..contacts.len())
            .map(|i| a.contact_angle_variable(i))
            .collect(),
        contacts,
    }
}

/// What a line asks for.
enum Request {
    /// A state (`state` and `values`).
    State,
    /// Sensed joint angles and attitude, with the wheels' encoders and, if given, the heading
    /// (`attitude.yaw`).
    Sensed(Vec<f64>, Option<f64>),
}

/// `quasistatic serve ROVER.qsc`.
pub fn serve_compiled(path: &Path, blob: &[u8]) -> Result<Exit> {
    let load = |e: quasistatic::onboard::LoadError| miette::miette!("{}: {e}", path.display());
    let mut memory = vec![0.0; required_f64s(blob).map_err(load)?];
    let mut allocator = Allocator::new(blob, &mut memory).map_err(load)?;
    let names = names(&allocator);
    let mut defaults = vec![0.0; allocator.sizes().states];
    allocator.default_state(&mut defaults);
    let mut state = defaults.clone();
    let (mut torques, mut normals) = (
        vec![0.0; allocator.sizes().motors],
        vec![0.0; allocator.sizes().wheels],
    );
    let mut out = io::stdout().lock();
    let mut latency = Latency::default();
    // The heading of the last sensed line that gave one (a rover that never gives it drives
    // straight as far as the estimator knows).
    let mut heading = 0.0;
    for (k, line) in io::stdin().lock().lines().enumerate() {
        let line = line.into_diagnostic()?;
        if line.trim().is_empty() {
            continue;
        }
        let answer = match parse(&line, &names, &defaults, &mut state) {
            Err((id, error)) => {
                latency.errors += 1;
                json!({"id": id, "line": k + 1, "error": error})
            }
            Ok((id, request)) => {
                let t = Instant::now();
                // The loops closed from the angles given (an open loop is then `state_open`).
                allocator.close(&mut state);
                let estimate = match &request {
                    // A state breaks the sensed sequence: the next sensed line starts afresh.
                    Request::State => {
                        allocator.reset_estimate();
                        None
                    }
                    Request::Sensed(encoders, yaw) => {
                        heading = yaw.unwrap_or(heading);
                        Some(allocator.estimate_heading(&mut state, encoders, heading))
                    }
                };
                let r = allocator.allocate(&state, &mut torques, &mut normals);
                let micros = t.elapsed().as_secs_f64() * 1e6;
                latency.micros.push(micros);
                latency.solved += usize::from(r.status == Status::Optimal);
                let valid = matches!(
                    r.status,
                    Status::Optimal | Status::Uncertified | Status::LastCertified
                );
                let named = |keys: &[String], values: &[f64]| {
                    Value::Object(
                        keys.iter()
                            .zip(values)
                            .map(|(k, v)| (k.clone(), json!(v)))
                            .collect::<Map<_, _>>(),
                    )
                };
                let mut answer = json!({
                    "id": id,
                    "status": status_name(r.status),
                    "certified": r.certified,
                    "lower": r.certified.then_some(r.lower),
                    "upper": r.upper.is_finite().then_some(r.upper),
                    "torques": if valid { named(&names.motors, &torques) } else { Value::Null },
                    "normals": if r.status == Status::Optimal || r.status == Status::Uncertified { named(&names.contacts, &normals) } else { Value::Null },
                    "lps": r.lps,
                    "pivots": r.pivots,
                    "linearisations": r.linearisations,
                    "micros": micros,
                });
                if let (Some(e), Some(map)) = (estimate, answer.as_object_mut()) {
                    let angles: Vec<f64> = names
                        .angles
                        .iter()
                        .map(|k| k.map_or(f64::NAN, |k| state[k]))
                        .collect();
                    let wheels: Map<String, Value> = names
                        .contacts
                        .iter()
                        .enumerate()
                        .map(|(i, c)| (c.clone(), json!(wheel_name(allocator.wheel_estimate(i)))))
                        .collect();
                    map.insert("estimate".into(), json!(estimate_name(e.status)));
                    map.insert("angles".into(), named(&names.contacts, &angles));
                    map.insert("wheels".into(), Value::Object(wheels));
                }
                answer
            }
        };
        if !crate::serve::write_line(&mut out, &answer)? {
            break;
        }
    }
    crate::out::error_line(format_args!("{}", latency.summary()));
    Ok(Exit::Success)
}

/// Reads a line into `state`; its `id` and request, or the `id` and what is wrong.
fn parse(
    line: &str,
    names: &Names,
    defaults: &[f64],
    state: &mut [f64],
) -> std::result::Result<(Value, Request), (Value, String)> {
    let request: Value =
        serde_json::from_str(line).map_err(|e| (Value::Null, format!("not JSON: {e}")))?;
    let id = request.get("id").cloned().unwrap_or(Value::Null);
    let fail = |e: String| (id.clone(), e);
    let fields = request
        .as_object()
        .ok_or_else(|| fail("a line is a JSON object".into()))?;
    if let Some(unknown) = fields.keys().find(|k| {
        !matches!(
            k.as_str(),
            "state" | "values" | "id" | "joints" | "attitude"
        )
    }) {
        return Err(fail(format!(
            "unknown field `{unknown}`: a line has `state` and `values`, or `joints` and `attitude`, and an `id` (a compiled rover has no named states)"
        )));
    }
    let sensed = fields.contains_key("joints") || fields.contains_key("attitude");
    if sensed && (fields.contains_key("state") || fields.contains_key("values")) {
        return Err(fail(
            "a line is a state (`state`, `values`) or what the rover senses (`joints`, `attitude`), not both".into(),
        ));
    }
    if sensed {
        return parse_sensed(fields, names, state)
            .map(|(e, yaw)| (id.clone(), Request::Sensed(e, yaw)))
            .map_err(fail);
    }
    state.copy_from_slice(defaults);
    match fields.get("values") {
        None | Some(Value::Null) => {}
        Some(Value::Array(v)) if v.len() == state.len() => {
            for (s, x) in state.iter_mut().zip(v) {
                *s = x
                    .as_f64()
                    .ok_or_else(|| fail("`values` are numbers".into()))?;
            }
        }
        Some(_) => {
            return Err(fail(format!(
                "`values` is an array of the {} state variables in order: {}",
                state.len(),
                names.states.join(", ")
            )));
        }
    }
    match fields.get("state") {
        None | Some(Value::Null) => {}
        Some(Value::Object(vars)) => {
            for (name, v) in vars {
                state[variable(names, name).map_err(fail)?] = v
                    .as_f64()
                    .ok_or_else(|| fail(format!("`{name}` is not a number")))?;
            }
        }
        Some(_) => {
            return Err(fail(
                "`state` is an object of variable values, such as {\"pitch\": 0.1}".into(),
            ));
        }
    }
    Ok((id, Request::State))
}

/// The state variable `name`.
fn variable(names: &Names, name: &str) -> std::result::Result<usize, String> {
    names.states.iter().position(|n| n == name).ok_or_else(|| {
        format!(
            "no state variable `{name}`: the rover's are {}",
            names.states.join(", ")
        )
    })
}

/// A sensed line's joint angles and attitude into `state` (over the last line's values); the
/// wheels' encoder angles, in contact order.
fn parse_sensed(
    fields: &Map<String, Value>,
    names: &Names,
    state: &mut [f64],
) -> std::result::Result<(Vec<f64>, Option<f64>), String> {
    let mut encoders = vec![f64::NAN; names.contacts.len()];
    let mut yaw = None;
    for key in ["attitude", "joints"] {
        let vars = match fields.get(key) {
            None | Some(Value::Null) => continue,
            Some(Value::Object(vars)) => vars,
            Some(_) => {
                return Err(format!(
                    "`{key}` is an object of angles by name, such as {{\"pitch\": 0.1}}"
                ));
            }
        };
        for (name, v) in vars {
            let x = v
                .as_f64()
                .ok_or_else(|| format!("`{name}` is not a number"))?;
            if key == "joints"
                && let Some(i) = names.encoders.iter().position(|e| e == name)
            {
                encoders[i] = x;
                continue;
            }
            // The heading, unless the model has a state variable of that name.
            if key == "attitude" && name == "yaw" && !names.yaw_is_state {
                yaw = Some(x);
                continue;
            }
            let k = variable(names, name)?;
            if names.angles.contains(&Some(k)) {
                return Err(format!(
                    "`{name}` is a contact angle: on a sensed line the estimator gives it (send a `state` line to set it)"
                ));
            }
            state[k] = x;
        }
    }
    let missing: Vec<&str> = names
        .encoders
        .iter()
        .zip(&encoders)
        .filter(|(e, x)| !e.is_empty() && x.is_nan())
        .map(|(e, _)| e.as_str())
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "`joints` needs every wheel's encoder angle: missing {}",
            missing.join(", ")
        ));
    }
    // A wheel without an encoder: its value is not read.
    encoders
        .iter_mut()
        .filter(|x| x.is_nan())
        .for_each(|x| *x = 0.0);
    Ok((encoders, yaw))
}
