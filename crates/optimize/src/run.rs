//! Running a chain at one state: the rolling-resistance re-linearisation, the stages, the
//! chain's own check of every point, the final verification of a solution against the full
//! per-part equilibrium, and the report.

use crate::chain::{Chain, ChainSettings, OptimizeError};
use crate::problem::Problem;
use crate::rolling::Solved;
use crate::stages::{Certificate, ChainState, StageReport, StageStatus};
use crate::violation::least_violation;
use crate::workspace::{Current, Workspace};
use quasistatic_model::{Model, State};
use quasistatic_statics::{RecoveryScratch, ReducedSystem, ReductionPlan, StaticsError};

// The report's types, also under this module's path as before they had a file of their own.
pub use crate::report::{
    ChainReport, ChainStatus, ContactReport, Infeasibility, ReportedPoint, RollingReport,
    Verification,
};

/// Checks the lower bounds of a chain's run against `reduced` ([`crate::certify::confirm`]):
/// each certifying step's certificate and the reference run after the steps, the chain's
/// reference being the last of them.
fn confirm_certificates(
    reduced: &ReducedSystem,
    problem: &Problem,
    chain: &Chain,
    solved: &mut Solved,
) {
    let steps = chain.steps();
    let mut last = None;
    for (i, r) in solved.reports.iter_mut().enumerate() {
        // A report past the steps is the reference `run_chain` ran.
        if steps.get(i).is_none_or(|s| s.certifies)
            && let Some(c) = &mut r.certificate
        {
            crate::certify::confirm(reduced, problem, c);
            last = Some(c.clone());
        }
    }
    if let Some(c) = last {
        solved.state.reference = Some(c);
    }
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
fn rolling_bases(plan: &ReductionPlan) -> Vec<(&str, f64, usize)> {
    plan.rolling_data()
        .iter()
        .map(|r| (r.contact.as_str(), r.base(), r.normal_col))
        .collect()
}

/// Runs `chain` on `model` at `state`.
///
/// When the model's contacts give rolling-resistance data, the Hertz-Foeppl torque
/// `M_r = 0.15 sqrt(R N^3 / (l E))` is linearised as `rho N` with
/// `rho = alpha 0.15 sqrt(R / (l E))`, `alpha = sqrt(N)`, and the chain is re-run until the
/// solution's normal forces are those the linearisation was made at: after the first run
/// (without resistance) one Newton step, the torque's tangent at the normal forces found
/// (with the traction measure, solved on the first optimum's active set with the exact
/// torques where that holds, see `rolling_step`), then plain steps, damped when the iteration
/// oscillates. A run that does not settle is reported as [`ChainStatus::NotConverged`], never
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
    // The stages' buffers leave the workspace while its problems are lent to them (an error
    // drops them: the next state grows new ones).
    let mut scratch = workspace.take_stage_scratch();
    let mut run = |warm: bool| {
        crate::rolling::linearise(
            workspace,
            &mut scratch,
            model,
            plan,
            state,
            chain,
            &bases,
            warm,
        )
    };
    // Warm starts save most of a linearisation's work; where they do not settle (an optimum
    // on a face of the torque polytope, whose point can jump from one linearisation to the
    // next), the linearisations run again each from its own start.
    let mut linearised = run(!bases.is_empty())?;
    if linearised.rolling.as_ref().is_some_and(|r| !r.converged) {
        linearised = run(false)?;
    }
    scratch.relinearised = None;
    scratch.provisional = false;
    workspace.put_stage_scratch(scratch);
    let crate::rolling::Linearised {
        solved,
        rolling: rolling_report,
        rho,
    } = linearised;
    let converged = rolling_report.as_ref().is_none_or(|r| r.converged);
    let mut solved = solved;
    if let Some(current) = workspace.current() {
        confirm_certificates(current.reduced, current.problem, chain, &mut solved);
    }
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
    bases: &[(&str, f64, usize)],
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
    bases: &[(&str, f64, usize)],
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
