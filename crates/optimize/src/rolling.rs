//! A chain's runs on linearised problems (see [`crate::run::optimize`]): the steps of a chain
//! on one problem, and the rolling-resistance loop that re-runs it with the Hertz-Foeppl
//! torque linearised at the normal forces found, a Newton step after the first run (on its
//! active set where that holds, see [`crate::rolling_step`]), then plain secant steps, damped
//! where they oscillate.

use crate::chain::{Chain, Condition, OptimizeError};
use crate::problem::Problem;
use crate::report::RollingReport;
use crate::stages::{
    ChainState, Exact, Relinearised, Stage, StageReport, StageScratch, StageStatus, accept,
};
use crate::workspace::Workspace;
use quasistatic_model::{Model, State};
use quasistatic_statics::ReductionPlan;
use std::time::Instant;

/// One linearised problem, solved (the problem itself stays in the workspace).
pub(crate) struct Solved {
    pub(crate) state: ChainState,
    pub(crate) reports: Vec<StageReport>,
}

/// Runs the steps of `chain` on `problem`; the chain, not the stages, decides what becomes
/// current, and only the built-in exact stage's certificate becomes the reference. The
/// certificates' lower bounds are not checked here: the caller confirms those of the last
/// problem it runs (`run::confirm_certificates`; the rolling-resistance linearisations before
/// it need none).
pub(crate) fn run_chain(
    problem: &Problem,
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
        state.reference = r.certificate.clone();
        // The reference answers "how good could it be"; its point does not replace the
        // chain's own answer.
        r.point = None;
        reports.push(r);
    }
    Ok((state, reports))
}

/// The chain run on the problem linearised at its own normal forces: the outcome, its
/// rolling-resistance iteration and the last coefficients.
pub(crate) struct Linearised {
    pub(crate) solved: Solved,
    pub(crate) rolling: Option<RollingReport>,
    pub(crate) rho: Vec<f64>,
}

/// Runs `chain` at `state` until the rolling-resistance linearisation settles (see
/// [`crate::run::optimize`]); without rolling data, once. With `warm`, each linearisation's
/// exact stage may start from the optimum of the one before (`StageScratch::relinearised`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn linearise(
    workspace: &mut Workspace,
    scratch: &mut StageScratch,
    model: &Model,
    plan: &ReductionPlan,
    state: &State,
    chain: &Chain,
    bases: &[(&str, f64, usize)],
    warm: bool,
) -> Result<Linearised, OptimizeError> {
    let mut rho = vec![0.0; bases.len()];
    // The constant terms of a tangent linearisation (zero for a secant one).
    let mut offsets = vec![0.0; bases.len()];
    // Whether the current linearisation is a tangent (Newton) one: its solution only says
    // where the next secant linearisation is made, and is never the answer.
    let mut tangent = false;
    // The normal forces the current secant linearisation was made at (none before the first).
    let mut linearised_at = vec![0.0; bases.len()];
    let mut rolling = None;
    let mut previous_change = f64::INFINITY;
    let mut damping = false;
    let mut iterations = 0;
    // Where the next linearisation starts: the last optimum's contact forces, or the Newton
    // step's unknowns.
    let mut previous: Option<Restart> = None;
    let solved = loop {
        // Re-linearisations change the rolling torques only: the reduction updates them.
        let (problem, reduced) = workspace.build(
            model,
            plan,
            state,
            &rho,
            &chain.settings,
            (iterations > 0).then_some(&offsets[..]),
        )?;
        scratch.relinearised = previous
            .take()
            .filter(|_| warm)
            .and_then(|start| match start {
                Restart::Forces(forces) => {
                    matching_forces(problem, &forces).map(|point| Relinearised {
                        point,
                        optimal: false,
                    })
                }
                Restart::Unknowns(u) => free_coordinates(problem, &u).map(|point| Relinearised {
                    point,
                    optimal: true,
                }),
            });
        // The first linearisation (at no rolling resistance, a change of 1 from it) and the
        // tangent ones are never the answer.
        scratch.provisional = !bases.is_empty()
            && (tangent || (iterations == 0 && chain.settings.rolling.tolerance < 1.0));
        // Without rolling resistance the reference is of this very problem; with it, the
        // intermediate linearisations need none, and the certificates are confirmed once
        // the last is known (by the caller).
        let (cs, reports) = run_chain(
            problem,
            chain,
            chain.settings.reference && bases.is_empty(),
            scratch,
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
        previous = Some(Restart::Forces(contact_forces(problem, z)));
        if tangent {
            // The Newton step's normal forces: the next secant linearisation is made there.
            tangent = false;
            linearised_at.clone_from(&normals);
            offsets.fill(0.0);
            rho = secant(bases, &linearised_at);
            continue;
        }
        let scale = normals.iter().copied().fold(chain.settings.n_min, f64::max);
        let change = normals
            .iter()
            .zip(&linearised_at)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / scale;
        let converged = change <= chain.settings.rolling.tolerance;
        rolling = Some(RollingReport {
            iterations,
            change,
            converged,
            alpha: bases
                .iter()
                .zip(&linearised_at)
                .map(|((name, _, _), n)| (name.to_string(), n.sqrt()))
                .collect(),
        });
        if converged || iterations >= chain.settings.rolling.iterations {
            break solved;
        }
        // The next step: after the first linearisation (no rolling resistance), a Newton
        // step, a tangent linearisation `M_r(n) + M_r'(n) (N - n)` of the Hertz-Foeppl torque
        // at the normal forces just found, whose solution is within the square of the change
        // of the fixed point (its rate is the rolling torque's effect on the normal forces,
        // 1e-3 on the shipped rovers: a plain step then leaves a few 1e-6, the Newton step
        // 1e-7, and three linearisations settle instead of four). After it, plain steps (a
        // Newton step costs two linearisations, a plain one gains three digits); damped ones
        // once the change stops shrinking (the solution jumping between two vertices of the
        // torque polytope, or between points of a face of optima), and damping stays: a step
        // from a point between two vertices jumps back to one of them.
        damping |= iterations >= 3 && change > 0.5 * previous_change;
        // (A Newton step needs a secant linearisation after it: the answer is never a tangent one.)
        let plain = iterations > 1 || iterations + 1 >= chain.settings.rolling.iterations;
        previous_change = change;
        if damping || plain {
            for (at, n) in linearised_at.iter_mut().zip(&normals) {
                *at = if damping { 0.5 * (*at + n) } else { *n };
            }
            rho = secant(bases, &linearised_at);
        } else {
            for (((r, c), (_, base, _)), &n) in
                rho.iter_mut().zip(&mut offsets).zip(bases).zip(&normals)
            {
                // M_r = base N^1.5: slope 1.5 base sqrt(n), value base n^1.5 at n.
                *r = 1.5 * base * n.sqrt();
                *c = -0.5 * base * n * n.sqrt();
            }
            // The Newton step on this optimum's active set where it holds, to the exact
            // torques' optimum (no torque problem of its own, see `rolling_step`); otherwise
            // the tangent linearisation's problem.
            let active = crate::rolling_step::ActiveSet::of(problem, reduced, z, u);
            let step = active.and_then(|active| {
                let reduced = workspace
                    .relinearise(model, plan, state, &rho, &offsets)
                    .ok()?;
                let rolling: Vec<_> = bases
                    .iter()
                    .zip(rho.iter().zip(&offsets))
                    .map(|((_, base, col), (&r, &c))| (*col, *base, r, c))
                    .collect();
                let u = active.solve(reduced, &rolling)?;
                let n: Vec<f64> = bases.iter().map(|(_, _, col)| u[*col]).collect();
                n.iter()
                    .all(|v| *v > 0.0 && v.is_finite())
                    .then_some((n, u))
            });
            match step {
                Some((n, u)) => {
                    iterations += 1;
                    linearised_at = n;
                    offsets.fill(0.0);
                    rho = secant(bases, &linearised_at);
                    // The step's point balances the next linearisation exactly: it starts
                    // there (its coordinates are its free unknowns), not near it.
                    previous = Some(Restart::Unknowns(u));
                }
                None => tangent = true,
            }
        }
    };
    // The answer's rolling coefficients are those of its secant linearisation.
    let rho = secant(bases, &linearised_at);
    Ok(Linearised {
        solved,
        rolling,
        rho,
    })
}

/// The secant rolling coefficients `rho_i = base_i sqrt(n_i)` at the normal forces `n`: the
/// Hertz-Foeppl torque `base N^1.5` is `rho N` at `N = n`.
fn secant(bases: &[(&str, f64, usize)], n: &[f64]) -> Vec<f64> {
    bases
        .iter()
        .zip(n)
        .map(|((_, base, _), n)| base * n.sqrt())
        .collect()
}

/// Where a re-linearisation starts.
enum Restart {
    /// Near the previous optimum's contact forces (see [`matching_forces`]).
    Forces(Vec<f64>),
    /// At these unknowns of interest, which balance the new linearisation.
    Unknowns(Vec<f64>),
}

/// The coordinates of `problem` of the unknowns `u`: the values of its free unknowns (see
/// [`quasistatic_statics::SolutionSpace::basis`]); `None` where `u` does not have them.
fn free_coordinates(problem: &Problem, u: &[f64]) -> Option<Vec<f64>> {
    let z: Vec<f64> = problem
        .space
        .free
        .iter()
        .map(|&f| u.get(f).copied())
        .collect::<Option<_>>()?;
    (z.len() == problem.dim && z.iter().all(|v| v.is_finite())).then_some(z)
}

/// The contact forces of `problem` at `z`: per wheel its normal and tangential forces, and its
/// lateral one where it has one.
fn contact_forces(problem: &Problem, z: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(3 * problem.wheels.len());
    for w in &problem.wheels {
        out.push(w.normal.at(z));
        out.push(w.tangential.at(z));
        if let Some(l) = &w.lateral {
            out.push(l.at(z));
        }
    }
    out
}

/// The coordinates of `problem` whose contact forces are nearest `forces` (least squares; see
/// [`contact_forces`]): where a re-linearisation starts. The rolling resistance moves the
/// torques that balance given forces, not the forces the optimum wants, so the previous
/// optimum's forces (not its torques, which the free coordinates may be) land next to the new
/// optimum. `None` where the problem's wheels do not match `forces` or the result is not
/// finite.
fn matching_forces(problem: &Problem, forces: &[f64]) -> Option<Vec<f64>> {
    let d = problem.dim;
    let mut rows: Vec<&[f64]> = Vec::with_capacity(forces.len());
    let mut rhs = Vec::with_capacity(forces.len());
    let mut f = forces.iter();
    for w in &problem.wheels {
        for a in [Some(&w.normal), Some(&w.tangential), w.lateral.as_ref()]
            .into_iter()
            .flatten()
        {
            rows.push(&a.g);
            rhs.push(f.next()? - a.c0);
        }
    }
    if f.next().is_some() || d == 0 {
        return None;
    }
    let mut ls = quasistatic_statics::LeastSquares::default();
    ls.refactor(rows.iter().copied(), d);
    let mut z = vec![0.0; d];
    ls.solve(&rhs, &mut z);
    z.iter().all(|v| v.is_finite()).then_some(z)
}
