//! Running a chain at one state: the rolling-resistance re-linearisation, the stages, the
//! chain's own check of every point, the final verification of a solution against the full
//! per-part equilibrium, and the report.

use crate::chain::{Chain, ChainSettings, Condition, OptimizeError};
use crate::problem::Problem;
use crate::stages::{
    Certificate, ChainState, Exact, Stage, StageReport, StageScratch, StageStatus, accept,
};
use crate::violation::least_violation;
use crate::workspace::{Current, Workspace};
use quasistatic_model::{Model, State};
use quasistatic_statics::{RecoveryScratch, ReducedSystem, ReductionPlan, StaticsError};
use serde::Serialize;
use std::time::Instant;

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

/// Runs the steps of `chain` on `problem`; the chain, not the stages, decides what becomes
/// current, and only the built-in exact stage's certificate becomes the reference.
fn run_chain(
    problem: &Problem,
    reduced: &ReducedSystem,
    chain: &Chain,
    with_reference: bool,
    scratch: &mut StageScratch,
) -> Result<(ChainState, Vec<StageReport>), OptimizeError> {
    let mut state = ChainState::default();
    let mut reports = Vec::new();
    // The forces the torques leave free (hyperstatic contacts), once per state.
    let stress = crate::redistribute::self_stress_basis(problem);
    for step in chain.steps() {
        let run = match step.when {
            Condition::Always => true,
            Condition::IfValid => state.current_valid(),
            Condition::IfInvalid => !state.current_valid(),
        };
        if !run {
            reports.push(StageReport::new(
                step.stage.name(),
                StageStatus::Skipped,
                format!("condition {:?} does not hold", step.when),
            ));
            continue;
        }
        let t = Instant::now();
        let mut r = step.stage.run(problem, &state, scratch)?;
        if !step.certifies
            && let Some(z) = &r.point
            && let Some(better) = crate::redistribute::redistribute(problem, &stress, z, scratch)
        {
            r.objective = Some(problem.objective(&better));
            if r.status == StageStatus::Invalid {
                r.status = StageStatus::Solved;
            }
            if !r.note.is_empty() {
                r.note.push_str("; ");
            }
            r.note
                .push_str("the contact forces its torques leave free chosen for the least slip");
            r.point = Some(better);
        }
        r.micros = t.elapsed().as_secs_f64() * 1e6;
        accept(problem, &mut state, &mut r);
        if step.certifies
            && let Some(c) = &mut r.certificate
        {
            crate::certify::confirm(reduced, problem, c);
            state.reference = Some(c.clone());
        } else if !step.certifies {
            r.certificate = None;
        }
        reports.push(r);
    }
    if with_reference && state.reference.is_none() {
        let t = Instant::now();
        let mut r = Exact::default().run(problem, &state, scratch)?;
        r.micros = t.elapsed().as_secs_f64() * 1e6;
        r.name = "exact (reference)".into();
        if let Some(c) = &mut r.certificate {
            crate::certify::confirm(reduced, problem, c);
        }
        state.reference = r.certificate.clone();
        // The reference answers "how good could it be"; its point does not replace the
        // chain's own answer.
        r.point = None;
        reports.push(r);
    }
    Ok((state, reports))
}

/// Builds the torque problem of a model at a state, with given rolling coefficients (see
/// [`Workspace::problem_at`] for the same without allocating from state to state).
pub fn problem_at(
    model: &Model,
    plan: &ReductionPlan,
    state: &State,
    rolling: &[f64],
    settings: &ChainSettings,
) -> Result<Problem, OptimizeError> {
    Ok(Workspace::new()
        .problem_at(model, plan, state, rolling, settings)?
        .clone())
}

/// Per contact with rolling data: its name, its base coefficient `0.15 sqrt(R / (l E))` with
/// `E = 2 E1 E2 / (E1 + E2)`, and the column of its normal force.
fn rolling_bases(plan: &ReductionPlan) -> Vec<(String, f64, usize)> {
    plan.rolling_data()
        .iter()
        .map(|r| {
            let e = 2.0 * r.wheel_modulus * r.ground_modulus / (r.wheel_modulus + r.ground_modulus);
            (
                r.contact.clone(),
                0.15 * (r.radius / (r.contact_length * e)).sqrt(),
                r.normal_col,
            )
        })
        .collect()
}

/// One linearised problem, solved (the problem itself stays in the workspace).
struct Solved {
    state: ChainState,
    reports: Vec<StageReport>,
}

/// Runs `chain` on `model` at `state`.
///
/// When the model's contacts give rolling-resistance data, the Hertz-Foeppl torque
/// `M_r = 0.15 sqrt(R N^3 / (l E))` is linearised as `rho N` with
/// `rho = alpha 0.15 sqrt(R / (l E))`, `alpha = sqrt(N)`, and the chain is re-run until the
/// solution's normal forces are those the linearisation was made at (damped when the iteration
/// oscillates); a run that does not settle is reported as [`ChainStatus::NotConverged`], never
/// as solved. The reference is then the exact optimum of the problem linearised at its own
/// normal forces, computed the same way whatever the chain, so that every chain reports the
/// same bounds for a state.
///
/// A valid point is re-checked before it is called solved: the internal forces are recovered
/// and every part's equilibrium residual, every normal force and every torque limit checked
/// ([`ChainReport::verification`]).
pub fn optimize(
    model: &Model,
    plan: &ReductionPlan,
    state: &State,
    chain: &Chain,
) -> Result<ChainReport, OptimizeError> {
    optimize_in(&mut Workspace::new(), model, plan, state, chain)
}

/// [`optimize`] with the per-state buffers of `workspace` (reuse it for every state of a model:
/// the reduction, the solution space, the torque problem and the stages' solvers then allocate
/// nothing after the first state). [`optimize`] makes a fresh workspace for its one state.
pub fn optimize_in(
    workspace: &mut Workspace,
    model: &Model,
    plan: &ReductionPlan,
    state: &State,
    chain: &Chain,
) -> Result<ChainReport, OptimizeError> {
    chain.settings.validate()?;
    if model.motors().next().is_none() {
        return Err(OptimizeError::NoMotors(model.name().to_string()));
    }
    let bases = rolling_bases(plan);
    let mut rho = vec![0.0; bases.len()];
    // The normal forces the current linearisation was made at (none before the first).
    let mut linearised_at = vec![0.0; bases.len()];
    let mut rolling_report = None;
    let mut previous_change = f64::INFINITY;
    let mut iterations = 0;
    // The stages' buffers leave the workspace while its problems are lent to them (an error
    // drops them: the next state grows new ones).
    let mut scratch = workspace.take_stage_scratch();
    let solved = loop {
        let (problem, reduced) = workspace.build(model, plan, state, &rho, &chain.settings)?;
        // Without rolling resistance the reference is of this very problem; with it, the
        // intermediate linearisations need none (see below).
        let (cs, reports) = run_chain(
            problem,
            reduced,
            chain,
            chain.settings.reference && bases.is_empty(),
            &mut scratch,
        )?;
        iterations += 1;
        let solved = Solved { state: cs, reports };
        if bases.is_empty() {
            break solved;
        }
        let Some(z) = solved.state.valid_point() else {
            break solved;
        };
        let u = problem.unknowns(z);
        let normals: Vec<f64> = bases.iter().map(|(_, _, col)| u[*col].max(0.0)).collect();
        let scale = normals.iter().copied().fold(chain.settings.n_min, f64::max);
        let change = normals
            .iter()
            .zip(&linearised_at)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / scale;
        let converged = change <= chain.settings.rolling.tolerance;
        rolling_report = Some(RollingReport {
            iterations,
            change,
            converged,
            alpha: bases
                .iter()
                .zip(&linearised_at)
                .map(|((name, _, _), n)| (name.clone(), n.sqrt()))
                .collect(),
        });
        if converged || iterations >= chain.settings.rolling.iterations {
            break solved;
        }
        // A plain fixed-point step, or a damped one when the change stopped shrinking (the
        // solution jumping between two vertices of the torque polytope).
        let damped = iterations >= 3 && change > 0.5 * previous_change;
        for (at, n) in linearised_at.iter_mut().zip(&normals) {
            *at = if damped { 0.5 * (*at + n) } else { *n };
        }
        previous_change = change;
        rho = bases
            .iter()
            .zip(&linearised_at)
            .map(|((_, base, _), n)| base * n.sqrt())
            .collect();
    };
    workspace.put_stage_scratch(scratch);
    let converged = rolling_report.as_ref().is_none_or(|r| r.converged);
    let mut solved = solved;
    // With rolling resistance a chain's own certificate (an exact stage's) is of its last
    // linearisation; other chains get the exact chain's.
    let from_chain = solved.state.reference.is_some();
    if !bases.is_empty() && chain.settings.reference && !from_chain {
        solved.state.reference = Some(rolling_reference(model, plan, state, &chain.settings)?);
    }
    let Some(current) = workspace.current() else {
        return Err(StaticsError::Decomposition { rows: 0, cols: 0 }.into());
    };
    report(
        plan,
        current,
        solved,
        from_chain,
        &bases,
        rho,
        rolling_report,
        converged,
    )
}

/// The reference of a model with rolling resistance: the exact chain's own converged optimum.
fn rolling_reference(
    model: &Model,
    plan: &ReductionPlan,
    state: &State,
    settings: &ChainSettings,
) -> Result<Certificate, OptimizeError> {
    let mut exact = Chain::exact();
    exact.settings = ChainSettings {
        reference: false,
        ..settings.clone()
    };
    let r = optimize(model, plan, state, &exact)?;
    Ok(match (r.status, r.reference) {
        (ChainStatus::Solved, Some(c)) => c,
        (_, Some(mut c)) => {
            c.certified = false;
            c.note = join(&c.note, &format!("the exact chain ended {:?}", r.status));
            c
        }
        (status, None) => Certificate {
            lower: 0.0,
            upper: f64::INFINITY,
            certified: false,
            note: format!("the exact chain found no optimum (it ended {status:?})"),
            duals: Vec::new(),
        },
    })
}

/// Decides the status, verifies a solution and writes the report.
#[allow(clippy::too_many_arguments)]
fn report(
    plan: &ReductionPlan,
    current: Current<'_>,
    solved: Solved,
    from_chain: bool,
    bases: &[(String, f64, usize)],
    rho: Vec<f64>,
    rolling: Option<RollingReport>,
    converged: bool,
) -> Result<ChainReport, OptimizeError> {
    let Solved { state: cs, reports } = solved;
    let Current {
        problem,
        reduced,
        full,
        recovery,
    } = current;
    let mut warnings = Vec::new();
    if reduced.loop_rank_deficit() > 0 {
        warnings.push(format!(
            "the loop forces are indeterminate at this state (rank deficit {}): the model is hyperstatic there, so its internal forces are one choice among many",
            reduced.loop_rank_deficit()
        ));
    }
    if problem.dim == 0 {
        warnings.push(
            "the torques are determined by the equilibrium alone (a solution space of dimension 0): there is nothing to optimise".into(),
        );
    }
    let mut reference = cs.reference.clone();
    if !bases.is_empty()
        && let Some(c) = &mut reference
    {
        // A reference from `rolling_reference` carries its own note already.
        if !converged && from_chain {
            c.certified = false;
            c.note = join(
                &c.note,
                "the rolling-resistance linearisation did not converge",
            );
        } else if from_chain {
            c.note = join(
                &c.note,
                "bounds the optimum with rolling resistance linearised at the optimum's own normal forces",
            );
        }
    }
    if !converged {
        warnings.push(
            "the rolling-resistance linearisation did not converge: the torques balance the last linearisation only".into(),
        );
    }
    let Outcome {
        mut status,
        mut point,
        z,
        mut infeasibility,
    } = outcome(problem, &cs, &reports, converged, &mut warnings);
    let u = problem.unknowns(&z);
    let verification = if point == ReportedPoint::Solution {
        let v = verify(plan, reduced, problem, &z, &u, full, recovery)?;
        if !v.passed {
            warnings.push(format!(
                "the solution failed verification (residual {:.2e}, smallest N {:.3e}, largest torque {:.3} of its limit): not reported as solved",
                v.max_relative_residual, v.min_normal, v.max_torque_fraction
            ));
            status = ChainStatus::Failed;
            point = ReportedPoint::BestInvalid;
            infeasibility = None;
        }
        Some(v)
    } else {
        None
    };
    let contacts = contact_reports(problem, &z, bases, &rho);
    Ok(ChainReport {
        status,
        point,
        max_ratio: problem.objective(&z),
        torques: problem
            .motors
            .iter()
            .map(|m| (m.joint.clone(), m.torque.at(&z)))
            .collect(),
        contacts,
        stages: reports,
        reference,
        unknowns: u,
        infeasibility,
        rolling,
        verification,
        warnings,
        rolling_coefficients: rho,
    })
}

/// The status and the point a report describes, before verification.
struct Outcome {
    status: ChainStatus,
    point: ReportedPoint,
    z: Vec<f64>,
    infeasibility: Option<Infeasibility>,
}

/// A valid point is the solution; without one, the least-violation LP decides between
/// infeasible and failed and gives the point to show.
fn outcome(
    problem: &Problem,
    cs: &ChainState,
    reports: &[StageReport],
    converged: bool,
    warnings: &mut Vec<String>,
) -> Outcome {
    let (status, point, z, infeasibility) = match cs.valid_point() {
        Some(z) => (
            if converged {
                ChainStatus::Solved
            } else {
                ChainStatus::NotConverged
            },
            ReportedPoint::Solution,
            z.to_vec(),
            None,
        ),
        None => {
            let lv = least_violation(problem);
            // Infeasibility is decided by the least-violation LP, whose optimum certifies it.
            // Only when that LP fails do the simplex's and the exact stage's infeasibility
            // certificates count: other stages' "infeasible" is about their own subproblem
            // (equal torques, a slip bound), not about the torque problem.
            let proven = match &lv {
                Some(l) if l.status == crate::conic::ConicStatus::Solved => l.violation > 1e-9,
                _ => reports.iter().any(|r| {
                    r.status == StageStatus::Infeasible
                        && matches!(r.name.as_str(), "simplex" | "exact")
                }),
            };
            let status = if proven {
                ChainStatus::Infeasible
            } else {
                ChainStatus::Failed
            };
            if status == ChainStatus::Failed && lv.as_ref().is_some_and(|l| problem.is_valid(&l.z))
            {
                warnings.push("the chain's stages found no valid point, but one exists (the least-violation point is valid): the exact chain finds the optimum".into());
            }
            match lv {
                Some(l) => {
                    let inf = Infeasibility {
                        least_violation: l.violation,
                        binding: l.binding,
                        torques: problem
                            .motors
                            .iter()
                            .map(|m| (m.joint.clone(), m.torque.at(&l.z)))
                            .collect(),
                    };
                    (status, ReportedPoint::LeastViolation, l.z, Some(inf))
                }
                None => {
                    // The LP gave no point (extreme numbers): say why at the chain's best point.
                    let z = cs
                        .current()
                        .map(<[f64]>::to_vec)
                        .unwrap_or_else(|| vec![0.0; problem.dim]);
                    let (worst, binding) = problem.violation(&z);
                    let inf = Infeasibility {
                        least_violation: worst,
                        binding,
                        torques: problem
                            .motors
                            .iter()
                            .map(|m| (m.joint.clone(), m.torque.at(&z)))
                            .collect(),
                    };
                    (status, ReportedPoint::BestInvalid, z, Some(inf))
                }
            }
        }
    };
    Outcome {
        status,
        point,
        z,
        infeasibility,
    }
}

/// The forces at every wheel at `z`.
fn contact_reports(
    problem: &Problem,
    z: &[f64],
    bases: &[(String, f64, usize)],
    rho: &[f64],
) -> Vec<ContactReport> {
    problem
        .wheels
        .iter()
        .enumerate()
        .map(|(i, w)| {
            let (n, t) = (w.normal.at(z), w.tangential.at(z));
            let lateral = w.lateral.as_ref().map(|l| l.at(z));
            ContactReport {
                wheel: w.part.clone(),
                contact: w.contact.clone(),
                normal: n,
                tangential: t,
                lateral,
                ratio: problem.ratio(i, z),
                cone_ratio: lateral.map(|l| {
                    if n > 0.0 {
                        t.hypot(l) / n
                    } else {
                        f64::INFINITY
                    }
                }),
                rolling_coefficient: bases
                    .iter()
                    .position(|(name, _, _)| *name == w.contact)
                    .map(|k| rho[k]),
            }
        })
        .collect()
}

/// Re-checks a solution against the full model: recovers every internal force and evaluates
/// every part's equilibrium, the normal forces and the torque limits.
fn verify(
    plan: &ReductionPlan,
    reduced: &ReducedSystem,
    problem: &Problem,
    z: &[f64],
    u: &[f64],
    x: &mut Vec<f64>,
    recovery: &mut RecoveryScratch,
) -> Result<Verification, OptimizeError> {
    plan.recover_into(reduced, u, x, recovery)?;
    let max_relative_residual = plan.max_relative_residual(reduced, x)?;
    let min_normal = problem
        .wheels
        .iter()
        .map(|w| w.normal.at(z))
        .fold(f64::INFINITY, |a, b| {
            if b.is_nan() {
                f64::NEG_INFINITY
            } else {
                a.min(b)
            }
        });
    let max_torque_fraction = problem
        .motors
        .iter()
        .map(|m| m.torque.at(z).abs() / m.limit)
        .fold(
            0.0,
            |a: f64, b| if b.is_nan() { f64::INFINITY } else { a.max(b) },
        );
    // The constraint rows are kept a margin inside the true bounds, so a valid point meets
    // them exactly (to rounding).
    let passed = max_relative_residual <= 1e-6
        && problem.is_valid(z)
        && min_normal >= problem.n_min * (1.0 - 1e-12)
        && max_torque_fraction <= 1.0 + 1e-12
        && u.iter().all(|v| v.is_finite());
    Ok(Verification {
        max_relative_residual,
        min_normal,
        max_torque_fraction,
        passed,
    })
}

fn join(a: &str, b: &str) -> String {
    if a.is_empty() {
        b.to_string()
    } else {
        format!("{a}; {b}")
    }
}
