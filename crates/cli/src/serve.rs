//! `serve`: the torque allocator as a process, for flight-software and ROS 2 bridges and for
//! tests. One JSON object per line in (a state), one per line out (the torques, the status,
//! the certificate and the time the step took), latency statistics on standard error at the
//! end of the input.
//!
//! A line in is `{"state": {"VAR": value, ...}, "from": "NAME", "id": ...}`, every field
//! optional: the values are set on the model's named state `from` (default: every variable
//! at its default) and the loops closed, as `--state` and `--set` do; `id` is echoed. A line
//! out is `{"id", "status", "certified", "lower", "upper", "max_ratio", "torques", "normals",
//! "micros"}` (`max_ratio` and the torques only when solved), or `{"id", "line", "error"}`
//! for a line that is not a state: a bad line is answered and the service goes on.

use std::io::{self, BufRead, ErrorKind, Write};
use std::time::Instant;

use miette::{IntoDiagnostic, Result};
use quasistatic::Pipeline;
use quasistatic::optimize::{Chain, ChainReport, ChainStatus};
use serde_json::{Map, Value, json};

use crate::optimize::status_name;
use crate::{Exit, Measure};

/// How many states were answered and how long each step took.
#[derive(Debug, Default)]
pub(crate) struct Latency {
    pub(crate) micros: Vec<f64>,
    pub(crate) solved: usize,
    pub(crate) errors: usize,
}

impl Latency {
    /// The statistics line written at the end: count, outcomes and percentiles of the time per
    /// step (state, closure and chain; not the JSON).
    pub(crate) fn summary(&mut self) -> String {
        let n = self.micros.len();
        if n == 0 {
            return format!("served 0 states ({} lines refused)", self.errors);
        }
        self.micros.sort_by(f64::total_cmp);
        let at = |q: f64| self.micros[((q * n as f64).ceil() as usize).clamp(1, n) - 1];
        format!(
            "served {n} states ({} solved, {} lines refused): µs per step p50 {:.1}, p99 {:.1}, p99.99 {:.1}, max {:.1}",
            self.solved,
            self.errors,
            at(0.5),
            at(0.99),
            at(0.9999),
            self.micros[n - 1]
        )
    }
}

/// `quasistatic serve`: answers every line of standard input on standard output.
pub fn serve(p: &Pipeline, mut chain: Chain, measure: Option<Measure>) -> Result<Exit> {
    if let Some(m) = measure {
        chain.settings.measure = m.into();
    }
    let stdin = io::stdin();
    let mut out = io::stdout().lock();
    let mut latency = Latency::default();
    for (k, line) in stdin.lock().lines().enumerate() {
        let line = line.into_diagnostic()?;
        if line.trim().is_empty() {
            continue;
        }
        let answer = answer(p, &chain, k + 1, &line, &mut latency);
        if !write_line(&mut out, &answer)? {
            break;
        }
    }
    crate::out::error_line(format_args!("{}", latency.summary()));
    Ok(Exit::Success)
}

/// Writes `answer` as one flushed line; false when the reader went away (the service then
/// ends, as a pipe's writer does).
pub(crate) fn write_line(out: &mut impl Write, answer: &Value) -> Result<bool> {
    let written = serde_json::to_writer(&mut *out, answer)
        .map_err(io::Error::from)
        .and_then(|()| out.write_all(b"\n"))
        .and_then(|()| out.flush());
    match written {
        Err(e) if e.kind() == ErrorKind::BrokenPipe => Ok(false),
        r => r.into_diagnostic().map(|()| true),
    }
}

/// The answer to line `number`: the step's result, or what is wrong with the line.
fn answer(p: &Pipeline, chain: &Chain, number: usize, line: &str, latency: &mut Latency) -> Value {
    let request: Value = match serde_json::from_str(line) {
        Ok(v) => v,
        Err(e) => return refused(&Value::Null, number, &format!("not JSON: {e}"), latency),
    };
    let id = request.get("id").cloned().unwrap_or(Value::Null);
    let Some(fields) = request.as_object() else {
        return refused(&id, number, "a line is a JSON object", latency);
    };
    if let Some(unknown) = fields
        .keys()
        .find(|k| !matches!(k.as_str(), "state" | "from" | "id"))
    {
        let text = format!("unknown field `{unknown}`: a line has `state`, `from` and `id`");
        return refused(&id, number, &text, latency);
    }
    let from = match fields.get("from") {
        None | Some(Value::Null) => None,
        Some(Value::String(name)) => Some(name.as_str()),
        Some(_) => return refused(&id, number, "`from` is a state's name", latency),
    };
    let mut values = Vec::new();
    match fields.get("state") {
        None | Some(Value::Null) => {}
        Some(Value::Object(vars)) => {
            for (name, v) in vars {
                let Some(x) = v.as_f64() else {
                    let text = format!("`{name}` is not a number");
                    return refused(&id, number, &text, latency);
                };
                values.push((name.as_str(), x));
            }
        }
        Some(_) => {
            let text = "`state` is an object of variable values, such as {\"theta\": 0.1}";
            return refused(&id, number, text, latency);
        }
    }
    let t = Instant::now();
    let report = p
        .state(from, &values)
        .and_then(|state| p.optimize(&state, chain));
    let micros = t.elapsed().as_secs_f64() * 1e6;
    match report {
        Ok(report) => {
            latency.micros.push(micros);
            latency.solved += usize::from(report.status == ChainStatus::Solved);
            result(&id, &report, micros)
        }
        Err(e) => refused(&id, number, &e.to_string(), latency),
    }
}

/// The result line of a step.
fn result(id: &Value, r: &ChainReport, micros: f64) -> Value {
    let solved = r.status == ChainStatus::Solved;
    let named = |pairs: Vec<(String, f64)>| {
        Value::Object(
            pairs
                .into_iter()
                .map(|(k, v)| (k, json!(v)))
                .collect::<Map<_, _>>(),
        )
    };
    let torques = named(r.torques.iter().map(|(k, v)| (k.clone(), *v)).collect());
    let normals = named(
        r.contacts
            .iter()
            .map(|c| (c.contact.clone(), c.normal))
            .collect(),
    );
    let reference = r.reference.as_ref();
    json!({
        "id": id,
        "status": status_name(r.status),
        "certified": solved && reference.is_some_and(|c| c.certified),
        "lower": reference.map(|c| c.lower),
        "upper": reference.map(|c| c.upper),
        "max_ratio": solved.then_some(r.max_ratio),
        "torques": if solved { torques } else { Value::Null },
        "normals": if solved { normals } else { Value::Null },
        "micros": micros,
    })
}

/// The answer to a line that is not a state (or whose state the model refuses).
fn refused(id: &Value, number: usize, error: &str, latency: &mut Latency) -> Value {
    latency.errors += 1;
    json!({"id": id, "line": number, "error": error})
}
