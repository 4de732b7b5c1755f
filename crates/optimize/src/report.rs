//! What a chain's run reports: the outcome, the torques and contact forces of the reported
//! point, the rolling-resistance iteration, the verification against the full per-part
//! equilibrium, and why a run failed (`ChainReport::reason`).

use crate::stages::{Certificate, StageReport, StageStatus};
use serde::Serialize;

/// Overall outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum ChainStatus {
    /// A valid solution was found and verified: it satisfies the limits, `N_i >= n_min`, and
    /// the equilibrium of every part with the internal forces recovered.
    Solved,
    /// The rolling-resistance linearisation stopped before the normal forces settled: the
    /// point is valid for the last linearisation only, and nothing about it is certified.
    NotConverged,
    /// No torques satisfy the limits and positive normal forces.
    Infeasible,
    /// No stage produced a valid, verified solution although one may exist.
    Failed,
}

/// Which point a report describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum ReportedPoint {
    /// The chain's solution.
    Solution,
    /// The point that violates the constraints least (an infeasible or failed run): not a
    /// solution, shown to say how far from feasible the state is.
    LeastViolation,
    /// The chain's best point, which violates a constraint or failed verification.
    BestInvalid,
}

/// Forces at one wheel.
#[derive(Debug, Clone, Serialize)]
#[non_exhaustive]
pub struct ContactReport {
    /// Wheel part.
    pub wheel: String,
    /// Contact.
    pub contact: String,
    /// Normal force.
    pub normal: f64,
    /// Traction.
    pub tangential: f64,
    /// Lateral force, where carried.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lateral: Option<f64>,
    /// Slip ratio of the chain's measure.
    pub ratio: f64,
    /// The friction-cone ratio `sqrt(T^2 + L^2) / N`, where the contact carries a lateral force.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cone_ratio: Option<f64>,
    /// Linear rolling-resistance coefficient used (torque `-rho N`), if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rolling_coefficient: Option<f64>,
}

/// Why a problem is infeasible.
#[derive(Debug, Clone, Serialize)]
#[non_exhaustive]
pub struct Infeasibility {
    /// The largest relative violation at the least-violation point, the point that minimises
    /// the largest violation (negative: every constraint holds with that margin).
    pub least_violation: f64,
    /// Constraints that bind at the least violation.
    pub binding: Vec<String>,
    /// Torques at the least violation.
    pub torques: Vec<(String, f64)>,
}

/// Rolling-resistance iteration outcome.
#[derive(Debug, Clone, Serialize)]
#[non_exhaustive]
pub struct RollingReport {
    /// Linearisations solved.
    pub iterations: usize,
    /// Largest difference between the solution's normal forces and those of the linearisation,
    /// relative to the largest normal force, in the last one.
    pub change: f64,
    /// True when `change` met the tolerance.
    pub converged: bool,
    /// Final alpha per contact (the square root of the normal force it was linearised at).
    pub alpha: Vec<(String, f64)>,
}

/// The re-check of a solution against the full model.
#[derive(Debug, Clone, Serialize)]
#[non_exhaustive]
pub struct Verification {
    /// Largest per-part equilibrium residual with every internal force recovered, relative to
    /// the largest term of its equation (and to 1 N).
    pub max_relative_residual: f64,
    /// Smallest normal force.
    pub min_normal: f64,
    /// Largest motor torque as a fraction of its limit.
    pub max_torque_fraction: f64,
    /// True when the residual is below 1e-6 and every `N_i >= n_min` and `|m| <= limit` holds
    /// (to rounding: the optimiser keeps its constraints a margin inside these bounds).
    pub passed: bool,
}

/// The result of a chain run: the outcome, the torques and forces of the reported point, the
/// stage trace, the certificate and the verification.
///
/// ```
/// use quasistatic_model::examples::TWO_WHEELS;
/// use quasistatic_optimize::{Chain, ChainStatus, ReportedPoint, optimize};
/// let model = quasistatic_model::load_str(TWO_WHEELS, "two_wheels.ron")?;
/// let plan = quasistatic_statics::ReductionPlan::new(&model);
/// let report = optimize(&model, &plan, &model.state(Some("slope"))?, &Chain::exact())?;
/// assert_eq!((report.status, report.point), (ChainStatus::Solved, ReportedPoint::Solution));
/// let front = report.contact("wheel_front").expect("a wheel of the model");
/// assert!(front.normal > 0.0 && front.ratio <= report.max_ratio + 1e-12);
/// let torque = report.torque("axle_rear").expect("a motor of the model");
/// assert!(torque.abs() <= 2.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Serialize)]
#[non_exhaustive]
pub struct ChainReport {
    /// Outcome.
    pub status: ChainStatus,
    /// Which point the numbers below describe.
    pub point: ReportedPoint,
    /// `f` at the reported point; a result only when the status is solved.
    pub max_ratio: f64,
    /// Torques per motor joint.
    pub torques: Vec<(String, f64)>,
    /// Forces per wheel.
    pub contacts: Vec<ContactReport>,
    /// Stage trace.
    pub stages: Vec<StageReport>,
    /// Bounds on the optimum, when computed; see [`Certificate::certified`].
    pub reference: Option<Certificate>,
    /// The unknowns of interest `U` of the reported point (in the reduced system's order).
    pub unknowns: Vec<f64>,
    /// Why it is infeasible or failed, when it is.
    pub infeasibility: Option<Infeasibility>,
    /// Rolling resistance, when the model has it.
    pub rolling: Option<RollingReport>,
    /// The re-check of a solution.
    pub verification: Option<Verification>,
    /// What the user should know: an indeterminate (hyperstatic) state, a torque space of
    /// dimension zero, an unconverged linearisation.
    pub warnings: Vec<String>,
    /// Rolling coefficients used for the final reduction (pass to `reduce_with` to recover the
    /// internal forces of this solution).
    #[serde(skip)]
    pub rolling_coefficients: Vec<f64>,
}

impl ChainReport {
    /// The torque of motor joint `joint`.
    pub fn torque(&self, joint: &str) -> Option<f64> {
        self.torques
            .iter()
            .find(|(j, _)| j == joint)
            .map(|(_, t)| *t)
    }

    /// The forces at the wheel part `wheel` (or the contact of that name).
    pub fn contact(&self, wheel: &str) -> Option<&ContactReport> {
        self.contacts
            .iter()
            .find(|c| c.wheel == wheel || c.contact == wheel)
    }

    /// `max_ratio` when the status is solved.
    pub fn solution_ratio(&self) -> Option<f64> {
        (self.status == ChainStatus::Solved).then_some(self.max_ratio)
    }

    /// Why the chain gave no solution, in one line; `None` when it is solved.
    ///
    /// Infeasible: the constraints that bind at the least-violation point (the proof that no
    /// torques exist). Failed: what each of the chain's stages that ran found wrong with its
    /// point (the constraints it violates, a divergence, a failed verification). Not
    /// converged: the rolling-resistance linearisation.
    pub fn reason(&self) -> Option<String> {
        /// Constraints named in a reason; the rest are counted.
        const NAMED: usize = 3;
        let listed = |names: &[String]| {
            let mut text = names[..names.len().min(NAMED)].join(", ");
            if names.len() > NAMED {
                text.push_str(&format!(" and {} more", names.len() - NAMED));
            }
            text
        };
        match self.status {
            ChainStatus::Solved => None,
            ChainStatus::NotConverged => Some(
                "the rolling-resistance linearisation did not settle, so the torques balance only its last step".into(),
            ),
            ChainStatus::Infeasible => Some(match &self.infeasibility {
                Some(inf) if !inf.binding.is_empty() => format!(
                    "no torques within the motor limits keep every wheel loaded: {} bind",
                    listed(&inf.binding)
                ),
                _ => "no torques within the motor limits keep every wheel loaded".into(),
            }),
            ChainStatus::Failed => {
                let mut why: Vec<String> = self
                    .stages
                    .iter()
                    .filter(|r| !r.name.ends_with("(reference)"))
                    .filter(|r| !matches!(r.status, StageStatus::Solved | StageStatus::Skipped))
                    .map(|r| {
                        let note = r.note.strip_prefix("violates ").map_or_else(
                            || r.note.clone(),
                            |names| {
                                let names: Vec<String> =
                                    names.split(", ").map(String::from).collect();
                                format!("violates {}", listed(&names))
                            },
                        );
                        if note.is_empty() {
                            format!("{} {}", r.name, r.status)
                        } else {
                            format!("{} {} ({note})", r.name, r.status)
                        }
                    })
                    .collect();
                for w in &self.warnings {
                    if w.contains("failed verification") {
                        why.push(w.clone());
                    } else if w.contains("one exists") {
                        why.push("valid torques exist (the exact chain finds them)".into());
                    }
                }
                Some(if why.is_empty() {
                    "no stage produced a valid point".into()
                } else {
                    why.join("; ")
                })
            }
        }
    }
}
