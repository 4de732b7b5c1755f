//! `serve ROVER.qsc`: the onboard allocator as a process. A line in is
//! `{"state": {"VAR": value, ...}, "values": [...], "id": ...}`, every field optional: `values`
//! gives every state variable in the model's order, `state` sets some of them by name (over
//! `values`, or over the compiled defaults); the loops are closed from the angles given, as
//! the model file's `serve` does (`micros` includes it). A line out is `{"id", "status", "certified", "lower",
//! "upper", "torques", "normals", "lps", "micros"}`, or `{"id", "line", "error"}` for a line
//! that is not a state.

use std::io::{self, BufRead};
use std::path::Path;
use std::time::Instant;

use miette::{IntoDiagnostic, Result};
use quasistatic::onboard::{Allocator, Status, required_f64s};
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

/// The names the blob carries, by kind.
struct Names {
    states: Vec<String>,
    motors: Vec<String>,
    contacts: Vec<String>,
}

fn names(a: &Allocator) -> Names {
    let text = String::from_utf8_lossy(a.names()).into_owned();
    let of = |kind: &str| {
        text.lines()
            .filter_map(|l| l.strip_prefix(kind).map(str::to_string))
            .collect()
    };
    Names {
        states: of("state:"),
        motors: of("motor:"),
        contacts: of("contact:"),
    }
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
    for (k, line) in io::stdin().lock().lines().enumerate() {
        let line = line.into_diagnostic()?;
        if line.trim().is_empty() {
            continue;
        }
        let answer = match parse(&line, &names.states, &defaults, &mut state) {
            Err((id, error)) => {
                latency.errors += 1;
                json!({"id": id, "line": k + 1, "error": error})
            }
            Ok(id) => {
                let t = Instant::now();
                // The loops closed from the angles given (an open loop is then `state_open`).
                allocator.close(&mut state);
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
                json!({
                    "id": id,
                    "status": status_name(r.status),
                    "certified": r.certified,
                    "lower": r.certified.then_some(r.lower),
                    "upper": r.upper.is_finite().then_some(r.upper),
                    "torques": if valid { named(&names.motors, &torques) } else { Value::Null },
                    "normals": if r.status == Status::Optimal || r.status == Status::Uncertified { named(&names.contacts, &normals) } else { Value::Null },
                    "lps": r.lps,
                    "micros": micros,
                })
            }
        };
        if !crate::serve::write_line(&mut out, &answer)? {
            break;
        }
    }
    crate::out::error_line(format_args!("{}", latency.summary()));
    Ok(Exit::Success)
}

/// Reads a line's state into `state`; its `id`, or the `id` and what is wrong.
fn parse(
    line: &str,
    names: &[String],
    defaults: &[f64],
    state: &mut [f64],
) -> std::result::Result<Value, (Value, String)> {
    let request: Value =
        serde_json::from_str(line).map_err(|e| (Value::Null, format!("not JSON: {e}")))?;
    let id = request.get("id").cloned().unwrap_or(Value::Null);
    let fail = |e: String| (id.clone(), e);
    let fields = request
        .as_object()
        .ok_or_else(|| fail("a line is a JSON object".into()))?;
    if let Some(unknown) = fields
        .keys()
        .find(|k| !matches!(k.as_str(), "state" | "values" | "id"))
    {
        return Err(fail(format!(
            "unknown field `{unknown}`: a line has `state`, `values` and `id` (a compiled rover has no named states)"
        )));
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
                names.join(", ")
            )));
        }
    }
    match fields.get("state") {
        None | Some(Value::Null) => {}
        Some(Value::Object(vars)) => {
            for (name, v) in vars {
                let k = names.iter().position(|n| n == name).ok_or_else(|| {
                    fail(format!(
                        "no state variable `{name}`: the rover's are {}",
                        names.join(", ")
                    ))
                })?;
                state[k] = v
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
    Ok(id)
}
