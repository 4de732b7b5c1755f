//! The `optimize` command: optimal wheel torques at a state, with the outcome first, the
//! structural warnings (hyperstatism, mobility other than 1) and, when no valid torques exist,
//! the least-violation point instead of a meaningless optimum.

use miette::Result;
use quasistatic::model::State;
use quasistatic::optimize::{
    Chain, ChainReport, ChainStatus, ContactReport, ReportedPoint, SlipMeasure,
};
use quasistatic::{Error, Pipeline};
use serde_json::{Value, json};

use crate::out::{Out, outln};
use crate::{Common, Exit, Measure, load};

/// Stage objectives above this are not results (a start point far outside the feasible region).
const HUGE: f64 = 1e12;

pub fn optimize(
    c: &Common,
    chain: &str,
    measure: Option<Measure>,
    internal: bool,
    out: &mut Out,
) -> Result<Exit> {
    let (p, state) = load(c)?;
    let mut chain = load_chain(chain)?;
    if let Some(m) = measure {
        chain.settings.measure = m.into();
    }
    let mut warnings = structure_warnings(&p, &state);
    let report = p.optimize(&state, &chain)?;
    // The rank analysis already says when the model is hyperstatic; the library's own note on
    // indeterminate loop forces would repeat it.
    let hyperstatic = warnings.iter().any(|w| w.contains("hyperstatic"));
    warnings.extend(
        report
            .warnings
            .iter()
            .filter(|w| !(hyperstatic && w.contains("indeterminate")))
            .cloned(),
    );
    let code = exit_of(report.status);
    let internal_forces = if internal {
        Some(internal_table(&p, &state, &report)?)
    } else {
        None
    };
    let view = View {
        model: p.model().name(),
        measure: chain.settings.measure,
        report: &report,
        warnings: &warnings,
        internal: internal_forces.as_ref(),
        code,
    };
    if c.format.json {
        out.json(&view.json())?;
    } else {
        view.text(out);
    }
    Ok(code)
}

/// The exit status of a chain outcome; an outcome this program does not know is a failure.
fn exit_of(status: ChainStatus) -> Exit {
    match status {
        ChainStatus::Solved => Exit::Success,
        ChainStatus::Infeasible => Exit::Infeasible,
        ChainStatus::Failed | ChainStatus::NotConverged => Exit::Failed,
        // Outcomes added to the library later are failures too.
        _ => Exit::Failed,
    }
}

/// The outcome's name as in the JSON output (`solved`, `infeasible`, `not_converged`, ...).
/// The status as the JSON writes it (`solved`, `infeasible`, ...).
pub(crate) fn status_name(status: ChainStatus) -> String {
    match serde_json::to_value(status) {
        Ok(Value::String(s)) => s,
        _ => format!("{status:?}").to_lowercase(),
    }
}

/// Why there are no valid torques, in words.
fn no_torques_reason(report: &ChainReport) -> String {
    let name = status_name(report.status);
    match report.status {
        ChainStatus::Infeasible => {
            let mut s = "no torques satisfy the motor limits and positive normal forces".to_string();
            if let Some(inf) = &report.infeasibility {
                s.push_str(&format!(
                    " (least relative violation {:.6})",
                    inf.least_violation
                ));
            }
            s
        }
        ChainStatus::Failed => {
            "no stage of the chain found valid torques, although the constraints can be met (try --chain exact)".into()
        }
        ChainStatus::NotConverged => {
            "the rolling-resistance re-linearisation stopped before converging".into()
        }
        _ => format!("the optimisation ended as `{name}`"),
    }
}

/// Warnings about the model's structure at the state: forces it cannot determine, or a
/// mobility other than rolling forward. The rank analysis failing is itself a warning.
fn structure_warnings(p: &Pipeline, state: &State) -> Vec<String> {
    let report = match p.mobility(state) {
        Ok(r) => r,
        Err(e) => return vec![format!("mobility not checked: {e}")],
    };
    let r = &report.rank;
    let mut warnings = Vec::new();
    if r.hyperstatism > 0 {
        let joints = if r.redundant_joints.is_empty() {
            "some joints".to_string()
        } else {
            r.redundant_joints.join(", ")
        };
        warnings.push(format!(
            "the model is hyperstatic at this state (hyperstatism {}): the reactions of {joints} are not determined, and the torques are optimised over forces that the model cannot fully determine",
            r.hyperstatism
        ));
    }
    if r.mobility != 1 {
        let why = if r.mobility == 0 {
            "the robot is locked, there is no motion for the wheel torques to drive".to_string()
        } else {
            let parts = if r.moving_parts.is_empty() {
                String::new()
            } else {
                format!(" (moving parts: {})", r.moving_parts.join(", "))
            };
            format!(
                "the robot can move in {} independent ways{parts}, not only by rolling forward",
                r.mobility
            )
        };
        warnings.push(format!(
            "the mobility at this state is {}, not 1: {why}, so the torques may not describe the rover's motion",
            r.mobility
        ));
    }
    warnings
}

/// `|T|/N`, infinite where `N <= 0` (the report's `ratio` is the chosen measure's).
fn traction_ratio(w: &ContactReport) -> f64 {
    if w.normal > 0.0 {
        w.tangential.abs() / w.normal
    } else {
        f64::INFINITY
    }
}

/// A number right-aligned in `width` with `prec` decimals, or `-` when it is not a result
/// (infinite, NaN or huge).
fn cell(v: f64, width: usize, prec: usize) -> String {
    if v.is_finite() && v.abs() <= HUGE {
        format!("{v:>width$.prec$}")
    } else {
        format!("{:>width$}", "-")
    }
}

type InternalTable = (Vec<(String, f64)>, f64);

fn internal_table(p: &Pipeline, state: &State, report: &ChainReport) -> Result<InternalTable> {
    let forces = p.internal_forces(state, report)?;
    let internal = forces
        .internal()
        .iter()
        .map(|f| (f.name.clone(), f.value))
        .collect();
    Ok((internal, forces.max_relative_residual))
}

/// A chain by name: `equal_torques`, `paper`, `exact`, or the path of a chain file (RON).
pub(crate) fn load_chain(spec: &str) -> Result<Chain> {
    match Chain::builtin(spec) {
        Some(chain) => Ok(chain),
        None => Ok(Chain::load_file(spec).map_err(|e| match e {
            // Unreadable (missing, not a regular file, too large): say what else to give.
            quasistatic::optimize::OptimizeError::ChainRead { .. } => miette::miette!(
                help = "give `equal_torques`, `paper`, `exact` or the path of a chain file",
                "{e}"
            ),
            e => miette::Report::from(Error::from(e)),
        })?),
    }
}

/// What `optimize` prints.
struct View<'a> {
    model: &'a str,
    measure: SlipMeasure,
    report: &'a ChainReport,
    warnings: &'a [String],
    internal: Option<&'a InternalTable>,
    code: Exit,
}

impl View<'_> {
    fn solved(&self) -> bool {
        self.report.status == ChainStatus::Solved
    }

    fn json(&self) -> Value {
        let r = self.report;
        let torques: serde_json::Map<String, Value> = r
            .torques
            .iter()
            .map(|(k, v)| (k.clone(), json!(v)))
            .collect();
        let contacts: serde_json::Map<String, Value> = r
            .contacts
            .iter()
            .map(|w| {
                let mut o = json!({"contact": w.contact, "normal": w.normal, "tangential": w.tangential, "ratio": w.ratio});
                if let Some(l) = w.lateral {
                    o["lateral"] = json!(l);
                }
                if let Some(cone) = w.cone_ratio {
                    o["cone_ratio"] = json!(cone);
                }
                if let Some(rc) = w.rolling_coefficient {
                    o["rolling_coefficient"] = json!(rc);
                }
                (w.wheel.clone(), o)
            })
            .collect();
        let mut v = json!({
            "model": self.model,
            "status": status_name(r.status),
            "exit_code": self.code as u8,
            "measure": self.measure.name(),
            "warnings": self.warnings,
            "max_ratio": self.solved().then_some(r.max_ratio),
            "torques": torques,
            "contacts": contacts,
            "stages": r.stages,
            "point": r.point,
            "reference": r.reference,
            "infeasibility": r.infeasibility,
            "rolling": r.rolling,
            "verification": r.verification,
        });
        if let Some((forces, worst)) = self.internal {
            v["internal"] = json!(
                forces
                    .iter()
                    .map(|(n, x)| json!({"name": n, "value": x}))
                    .collect::<Vec<_>>()
            );
            v["max_relative_residual"] = json!(worst);
        }
        v
    }

    fn text(&self, out: &mut Out) {
        let r = self.report;
        outln!(out, "status: {}", status_name(r.status));
        outln!(
            out,
            "model {}, slip measure {}",
            self.model,
            self.measure.name()
        );
        for w in self.warnings {
            outln!(out, "warning: {w}");
        }
        if self.solved() {
            let label = if self.measure == SlipMeasure::FrictionCone {
                "max sqrt(T^2 + L^2)/N"
            } else {
                "max |T|/N"
            };
            outln!(out, "{label} = {:.6}", r.max_ratio);
        }
        if let Some(c) = &r.reference {
            let what = if c.certified {
                "certified optimum"
            } else {
                "bounds on the optimum (not certified)"
            };
            let note = if c.note.is_empty() {
                String::new()
            } else {
                format!(" ({})", c.note)
            };
            outln!(
                out,
                "{what} in [{}, {}]{note}",
                cell(c.lower, 0, 6),
                cell(c.upper, 0, 6)
            );
        }
        if !self.solved() {
            outln!(out, "no valid torques: {}", no_torques_reason(r));
            if let Some(inf) = &r.infeasibility {
                let binding = if inf.binding.is_empty() {
                    "-".to_string()
                } else {
                    inf.binding.join(", ")
                };
                if inf.least_violation > 1e-9 {
                    outln!(out, "least-violation point (violates: {binding}):");
                } else {
                    outln!(
                        out,
                        "least-violation point (meets every constraint; binding: {binding}):"
                    );
                }
            }
            if r.point == ReportedPoint::BestInvalid {
                outln!(out, "last candidate of the chain (not valid):");
            }
        }
        self.contact_table(out);
        self.torque_table(out, &r.torques);
        self.stage_table(out);
        if let Some(roll) = &r.rolling {
            outln!(
                out,
                "rolling resistance: {} linearisation(s), last change {:.2e}{}",
                roll.iterations,
                roll.change,
                if roll.converged {
                    ""
                } else {
                    " (not converged)"
                }
            );
        }
        if let Some(v) = &r.verification {
            outln!(
                out,
                "verification: {} (largest relative per-part residual {:.1e}, smallest N {:.4}, largest torque {:.1}% of its limit)",
                if v.passed { "passed" } else { "FAILED" },
                v.max_relative_residual,
                v.min_normal,
                100.0 * v.max_torque_fraction
            );
        }
        if let Some((forces, worst)) = self.internal {
            outln!(
                out,
                "internal joint forces (largest relative per-part residual {worst:.2e}):"
            );
            for (n, x) in forces {
                outln!(out, "  {n:<32} {x:>12.5}");
            }
        }
    }

    fn contact_table(&self, out: &mut Out) {
        let contacts = &self.report.contacts;
        let cone = contacts.iter().any(|w| w.lateral.is_some());
        let cone_head = if cone {
            format!(" {:>11}", "√(T²+L²)/N")
        } else {
            String::new()
        };
        outln!(
            out,
            "{:<20} {:>10} {:>10} {:>10} {:>9}{cone_head}",
            "wheel",
            "N",
            "T",
            "L",
            "|T|/N"
        );
        for w in contacts {
            let l = w
                .lateral
                .map_or_else(|| format!("{:>10}", "-"), |l| cell(l, 10, 4));
            let cone_cell = if cone {
                let c = w
                    .cone_ratio
                    .map_or_else(|| format!("{:>11}", "-"), |c| cell(c, 11, 5));
                format!(" {c}")
            } else {
                String::new()
            };
            outln!(
                out,
                "{:<20} {} {} {l} {}{cone_cell}",
                w.wheel,
                cell(w.normal, 10, 4),
                cell(w.tangential, 10, 4),
                cell(traction_ratio(w), 9, 5)
            );
        }
    }

    fn torque_table(&self, out: &mut Out, torques: &[(String, f64)]) {
        outln!(out, "{:<20} {:>10}", "motor", "torque");
        for (j, t) in torques {
            outln!(out, "{j:<20} {}", cell(*t, 10, 5));
        }
    }

    fn stage_table(&self, out: &mut Out) {
        outln!(
            out,
            "{:<20} {:<16} {:>12} {:>6} {:>10}  note",
            "stage",
            "status",
            "f",
            "iter",
            "µs"
        );
        for s in &self.report.stages {
            let f = s
                .objective
                .map_or_else(|| format!("{:>12}", "-"), |f| cell(f, 12, 6));
            outln!(
                out,
                "{:<20} {:<16} {f} {:>6} {:>10.1}  {}",
                s.name,
                s.status.as_str(),
                s.iterations,
                s.micros,
                s.note
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_results_print_as_a_dash() {
        assert_eq!(cell(0.5, 8, 3), "   0.500");
        assert_eq!(cell(f64::INFINITY, 4, 1), "   -");
        assert_eq!(cell(f64::NAN, 4, 1), "   -");
        assert_eq!(cell(3e12, 4, 1), "   -");
        assert_eq!(cell(-3e12, 4, 1), "   -");
    }

    #[test]
    fn statuses_have_their_json_names_and_codes() {
        assert_eq!(status_name(ChainStatus::Solved), "solved");
        assert_eq!(status_name(ChainStatus::Infeasible), "infeasible");
        assert_eq!(exit_of(ChainStatus::Solved), Exit::Success);
        assert_eq!(exit_of(ChainStatus::Infeasible), Exit::Infeasible);
        assert_eq!(exit_of(ChainStatus::Failed), Exit::Failed);
    }
}
