//! The exact stage: the global minimum of the slip measure with a certificate `[lower, upper]`.

use super::level::{LevelSolver, LpBackend};
use super::{
    Certificate, ChainState, EqualTorques, FixedPoint, Gradient, SettingError, Simplex, Stage,
    StageError, StageReport, StageScratch, StageSettings, StageStatus,
};
use crate::conic::ConicStatus;
use crate::dual::{BoundKind, LevelDual};
use crate::problem::Problem;
use serde::{Deserialize, Serialize};

/// Settings of the exact stage.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ExactSettings {
    /// Relative gap of the certificate.
    pub tolerance: f64,
    /// Absolute gap of the certificate.
    pub absolute_tolerance: f64,
    /// Largest number of conic solves.
    pub max_solves: usize,
    /// The LP solver (the friction cone's programs always go to clarabel).
    pub lp: LpBackend,
}

impl Default for ExactSettings {
    fn default() -> Self {
        ExactSettings {
            tolerance: 1e-6,
            absolute_tolerance: 1e-7,
            max_solves: 30,
            lp: LpBackend::Dense,
        }
    }
}

impl StageSettings for ExactSettings {
    /// Checks the settings: a positive relative tolerance, a non-negative absolute one, and at
    /// least two solves.
    fn validate(&self) -> Result<(), SettingError> {
        SettingError::positive("tolerance", self.tolerance)?;
        SettingError::check(
            self.absolute_tolerance >= 0.0,
            "absolute_tolerance",
            self.absolute_tolerance,
            "non-negative",
        )?;
        SettingError::check(
            self.max_solves >= 2,
            "max_solves",
            self.max_solves as f64,
            "at least 2",
        )
    }
}

/// Exact stage: the global minimum of `f` with a certificate `[lower, upper]`.
///
/// A Dinkelbach-type iteration for generalised fractional programs (Crouzeix, Ferland and
/// Schaible, 1985): with `mu_k = f(z_k)`, solve the LP (SOCP for the friction cone)
/// `min s` subject to `|T_i| - mu_k N_i <= s N_i(z_k)` and the constraints; its solution has a
/// smaller `f` unless `s = 0`, and convergence is superlinear. The upper bound is `f` at the
/// best point; the lower bound comes from an infeasibility certificate of
/// `|T_i| <= mu_lo N_i` just below it (or from `s`, when that is already tight).
#[derive(Debug, Clone, Default)]
pub struct Exact(pub ExactSettings);

/// A slip ratio below which a warm start is compared with the cold one (see `Exact::start`).
const NEAR_ZERO: f64 = 1e-6;

/// Where the exact stage starts, or why it cannot.
enum Start {
    /// A valid point.
    Point(Vec<f64>),
    /// This problem's optimum, known before any LP (see
    /// [`Relinearised::optimal`](super::Relinearised::optimal)).
    Optimal(Vec<f64>),
    /// No point satisfies the constraints (certified by the solver).
    Infeasible(String),
    /// No valid point was found, and infeasibility is not certified either.
    None(String),
}

impl Exact {
    /// A valid start: the chain's; else the cheap equal-torques and fixed-point pair when it is
    /// valid (it usually lands close to the optimum); else the simplex vertex after a few
    /// descent steps; else the least-violation point, which is valid whenever any point is.
    fn start(
        problem: &Problem,
        state: &ChainState,
        solves: &mut usize,
        level: &mut LevelSolver,
        scratch: &mut StageScratch,
    ) -> Result<Start, StageError> {
        if let Some(z) = state.valid_point() {
            return Ok(Start::Point(z.to_vec()));
        }
        // A re-linearisation may start from the optimum of the linearisation before, which
        // the small change of the rolling coefficients usually leaves valid and near the new
        // optimum. Where that optimum needs almost no friction (flat ground), the
        // equal-torques pair below may need none at all: the better of the two.
        let (previous, optimal) = match scratch.relinearised.take() {
            Some(r) => (Some(r.point), r.optimal),
            None => (None, false),
        };
        let warm = previous.clone().filter(|z| problem.is_valid(z));
        if let Some(w) = warm.as_ref().filter(|w| problem.objective(w) > NEAR_ZERO) {
            return Ok(if optimal {
                Start::Optimal(w.clone())
            } else {
                Start::Point(w.clone())
            });
        }
        // The previous linearisation's optimum, where it no longer keeps the constraints (a
        // torque limit it sat on moved with the rolling resistance): the valid point nearest
        // it on the segment from the cold start, no worse than that start (the measure is
        // quasi-convex), and usually a Dinkelbach step or two from the optimum.
        let better = |p: Vec<f64>| match (warm.as_ref(), previous.as_ref()) {
            (Some(w), _) if problem.objective(w) < problem.objective(&p) => w.clone(),
            (None, Some(stale)) => match pull_inside(problem, &p, stale) {
                Some(q) if problem.objective(&q) < problem.objective(&p) => q,
                _ => p,
            },
            _ => p,
        };
        let equal = EqualTorques::default().run(problem, &ChainState::default(), scratch)?;
        if let Some(p) = equal.point.filter(|p| problem.is_valid(p)) {
            let fixed = FixedPoint::default().run(
                problem,
                &ChainState::starting_at(problem, p.clone()),
                scratch,
            )?;
            let best = match fixed.point {
                Some(q)
                    if problem.is_valid(&q) && problem.objective(&q) <= problem.objective(&p) =>
                {
                    q
                }
                _ => p,
            };
            return Ok(Start::Point(better(best)));
        }
        if let Some(w) = warm {
            return Ok(Start::Point(w));
        }
        // The simplex vertex: on the dense solver when it decides (a vertex, or a checked
        // Farkas vector), else the simplex stage on clarabel.
        *solves += 1;
        let (status, point) = match level.simplex(problem) {
            Some(sol) if sol.status == ConicStatus::Solved => (StageStatus::Solved, Some(sol.x)),
            Some(sol) if sol.status == ConicStatus::Infeasible => (StageStatus::Infeasible, None),
            _ => {
                let simplex = Simplex::default().run(problem, &ChainState::default(), scratch)?;
                (simplex.status, simplex.point)
            }
        };
        match (status, point) {
            // A vertex the solver calls optimal may still sit outside the constraints, where
            // free contact forces (a wheel in a corner) leave the LP badly scaled: the
            // least-violation point below is then the start, not the invalid vertex.
            (StageStatus::Solved, Some(p)) if problem.is_valid(&p) => {
                // A simplex vertex can be far from the optimum (a wheel at N_min); a few cheap
                // descent steps save Dinkelbach iterations.
                let descended = Gradient::default()
                    .run(
                        problem,
                        &ChainState::starting_at(problem, p.clone()),
                        scratch,
                    )?
                    .point;
                return Ok(Start::Point(match descended {
                    Some(q)
                        if problem.is_valid(&q)
                            && problem.objective(&q) <= problem.objective(&p) =>
                    {
                        q
                    }
                    _ => p,
                }));
            }
            (StageStatus::Infeasible, _) => {
                return Ok(Start::Infeasible(
                    "no torques satisfy the limits and positive normal forces".into(),
                ));
            }
            _ => {}
        }
        // The simplex LP failed numerically: the least-violation LP is better conditioned and
        // lands inside the constraints (with the largest uniform margin) whenever they admit
        // a point.
        *solves += 1;
        Ok(match crate::violation::least_violation(problem) {
            Some(lv) if lv.status == ConicStatus::Solved && lv.violation > 1e-9 => {
                Start::Infeasible(format!(
                    "the least relative violation is {:.3e}",
                    lv.violation
                ))
            }
            Some(lv) if problem.is_valid(&lv.z) => Start::Point(lv.z),
            Some(lv) => Start::None(format!(
                "no valid start found (the least-violation point still violates by {:.3e})",
                lv.violation
            )),
            None => Start::None("no valid start found: the LP solver failed".into()),
        })
    }
}

impl Stage for Exact {
    fn name(&self) -> &str {
        "exact"
    }

    fn run(
        &self,
        problem: &Problem,
        state: &ChainState,
        scratch: &mut StageScratch,
    ) -> Result<StageReport, StageError> {
        self.0.check(self.name())?;
        // The dense solver's buffers are kept in the scratch from state to state; the stages
        // the start runs use the rest of it.
        let mut level = std::mem::take(&mut scratch.level);
        // A re-linearised problem keeps the LPs' last working set (the same rows, in order).
        level.reset(self.0.lp, scratch.relinearised.is_some());
        let report = self.run_with(problem, state, &mut level, scratch);
        scratch.level = level;
        report
    }
}

impl Exact {
    fn run_with(
        &self,
        problem: &Problem,
        state: &ChainState,
        level: &mut LevelSolver,
        scratch: &mut StageScratch,
    ) -> Result<StageReport, StageError> {
        let s = &self.0;
        let d = problem.dim;
        let provisional = scratch.provisional;
        let mut solves = 0;
        let (mut z, optimal) = match Exact::start(problem, state, &mut solves, level, scratch)? {
            Start::Point(z) => (z, false),
            Start::Optimal(z) => (z, true),
            Start::Infeasible(note) => {
                return Ok(StageReport {
                    iterations: solves,
                    ..StageReport::new(self.name(), StageStatus::Infeasible, note)
                });
            }
            Start::None(note) => {
                return Ok(StageReport {
                    iterations: solves,
                    ..StageReport::new(self.name(), StageStatus::Failed, note)
                });
            }
        };
        // True while every solve behind the bounds reached full accuracy.
        let mut accurate = true;
        let mut mu = problem.objective(&z);
        let mut lower = 0.0f64;
        // The dual solutions behind `lower`, for the chain to check in the original unknowns:
        // the best Dinkelbach step's and the separation's.
        let mut descent: Option<LevelDual> = None;
        let mut separation: Option<LevelDual> = None;
        let evidence =
            |mu: f64,
             weights: &[f64],
             s_lower: f64,
             kind: BoundKind,
             sol: &super::level::LevelSolution,
             claimed: f64| { evidence(s, (mu, weights, s_lower), kind, sol, claimed) };
        let gap_ok = |lo: f64, hi: f64| hi - lo <= s.tolerance * hi + s.absolute_tolerance;
        let n_min = problem.n_min.max(1e-12);
        // A start that is this problem's optimum (the rolling iteration's Newton step solved
        // it, to rounding): the separation alone certifies it, without a Dinkelbach LP; where
        // it does not, the iteration below runs.
        if optimal && !provisional && mu > s.absolute_tolerance && s.max_solves > 0 {
            solves += 1;
            if let Some((mu_lo, dual, true)) = self.separate(problem, level, mu, &z, true) {
                return Ok(self.report(
                    problem,
                    level,
                    z,
                    solves,
                    (mu_lo.max(0.0).min(mu), mu),
                    (StageStatus::Solved, true, false),
                    vec![dual],
                ));
            }
        }
        let mut status = StageStatus::IterationLimit;
        while solves < s.max_solves {
            if mu <= s.absolute_tolerance {
                lower = 0.0;
                status = StageStatus::Solved;
                break;
            }
            // Normalising by the current normal forces makes the iteration superlinear near the
            // optimum (Crouzeix-Ferland-Schaible); any positive weights keep it correct.
            let weights: Vec<f64> = problem.wheels.iter().map(|w| w.normal.at(&z)).collect();
            let s_lower = -(1.0 + mu);
            let sol = level.level(problem, mu, &weights, s_lower, &z);
            solves += 1;
            if !sol.status.has_point() {
                break;
            }
            // The lower bound uses the dual objective (a bound by weak duality).
            let sk = sol.lower.min(0.0);
            // `mu + s wmax / n_min` bounds the optimum from below, but only when `s` is the true
            // minimum: not when the artificial bound `s >= s_lower` is active, nor when the
            // solve reached reduced accuracy only.
            // A provisional linearisation keeps the bound only to stop at it (no evidence).
            if sol.status == ConicStatus::Solved && sk > s_lower * (1.0 - 1e-9) {
                let wmax = weights.iter().copied().fold(0.0, f64::max);
                let bound = mu + sk * wmax / n_min;
                if bound > lower {
                    lower = bound;
                    descent = (!provisional)
                        .then(|| evidence(mu, &weights, s_lower, BoundKind::Descent, &sol, bound));
                }
            }
            let mut candidate: Vec<f64> = sol.x[..d].to_vec();
            if !problem.is_valid(&candidate) {
                // An LP point a rounding outside the constraints (badly scaled states): the
                // valid point of the segment from z nearest to it, no worse than either end.
                if let Some(inside) = pull_inside(problem, &z, &candidate) {
                    candidate = inside;
                }
            }
            let fc = problem.objective(&candidate);
            if problem.is_valid(&candidate) && fc < mu {
                let improvement = mu - fc;
                z = candidate;
                mu = fc;
                if improvement <= s.tolerance * mu + s.absolute_tolerance {
                    status = StageStatus::Solved;
                    break;
                }
            } else {
                status = StageStatus::Solved;
                break;
            }
            if gap_ok(lower, mu) {
                status = StageStatus::Solved;
                break;
            }
        }
        // Certify the lower bound by infeasibility just below mu. Also when a Dinkelbach step
        // already closed the gap: that bound is `mu + s w_max / n_min`, whose factor (up to 1e4)
        // turns the rounding slack of the check in the original unknowns into a gap, while
        // the separation's bound is `mu_lo` itself once proven.
        if mu > s.absolute_tolerance && solves < s.max_solves + 1 && !provisional {
            let needed = !gap_ok(lower, mu);
            solves += 1;
            if let Some((mu_lo, dual, full)) = self.separate(problem, level, mu, &z, needed) {
                lower = lower.max(mu_lo);
                separation = Some(dual);
                accurate &= full;
            }
        }
        lower = lower.max(0.0).min(mu);
        let duals = descent.into_iter().chain(separation).collect();
        Ok(self.report(
            problem,
            level,
            z,
            solves,
            (lower, mu),
            (status, accurate, provisional),
            duals,
        ))
    }

    /// Whether no point reaches just below `mu`: the level program at `mu_lo` with unit
    /// weights, whose positive optimum (or infeasibility) proves `min f > mu_lo`. Its bound,
    /// dual and whether the solve reached full accuracy; `None` when it proves nothing (or
    /// only at reduced accuracy where the bound is not `needed`).
    fn separate(
        &self,
        problem: &Problem,
        level: &mut LevelSolver,
        mu: f64,
        z: &[f64],
        needed: bool,
    ) -> Option<(f64, LevelDual, bool)> {
        let s = &self.0;
        let mu_lo = (mu * (1.0 - 0.5 * s.tolerance) - 0.5 * s.absolute_tolerance).max(0.0);
        // With unit weights, s* is the least uniform violation of `ratio_i <= mu_lo`: a
        // positive optimum (or infeasibility) proves that no point reaches mu_lo.
        let ones = vec![1.0; problem.wheels.len()];
        let sol = level.level(problem, mu_lo, &ones, -(1.0 + mu_lo), z);
        let force_scale = problem
            .wheels
            .iter()
            .map(|w| w.normal.c0.abs())
            .fold(1e-9, f64::max);
        let proves = match sol.status {
            ConicStatus::Infeasible | ConicStatus::AlmostInfeasible => true,
            ConicStatus::Solved | ConicStatus::AlmostSolved => sol.lower > 1e-9 * force_scale,
            _ => false,
        };
        // A reduced-accuracy answer proves nothing; it matters only where the Dinkelbach
        // bound does not already close the gap.
        let full = matches!(sol.status, ConicStatus::Solved | ConicStatus::Infeasible);
        if !(proves && (full || needed)) {
            return None;
        }
        let kind = if sol.status.has_point() {
            BoundKind::Separation
        } else {
            BoundKind::Farkas
        };
        let dual = evidence(s, (mu_lo, &ones, -(1.0 + mu_lo)), kind, &sol, mu_lo);
        Some((mu_lo, dual, full))
    }

    /// The stage's report: the point, its bounds and whether they are certified.
    #[allow(clippy::too_many_arguments)]
    fn report(
        &self,
        problem: &Problem,
        level: &LevelSolver,
        z: Vec<f64>,
        solves: usize,
        (lower, mu): (f64, f64),
        (status, accurate, provisional): (StageStatus, bool, bool),
        duals: Vec<LevelDual>,
    ) -> StageReport {
        let s = &self.0;
        let gap = mu - lower <= s.tolerance * mu + s.absolute_tolerance;
        if provisional {
            // Only its point is used (where the next linearisation is made): no note to write.
            let mut r = StageReport::with_point(
                self.name(),
                problem,
                z,
                solves,
                "the optimum of a provisional linearisation (no lower bound certified)",
            );
            // (A provisional optimum certifies no bound: only a Dinkelbach iteration that did
            // not end says more than "solved" there.)
            if r.status == StageStatus::Solved && !gap && status != StageStatus::Solved {
                r.status = status;
            }
            r.certificate = Some(Certificate {
                lower,
                upper: mu,
                certified: false,
                note: "a provisional linearisation: no lower bound certified".into(),
                duals,
            });
            return r;
        }
        let mut r = StageReport::with_point(
            self.name(),
            problem,
            z,
            solves,
            format!("certified within [{lower:.9}, {mu:.9}]"),
        );
        let solvers = format!(
            "; LPs: {} dense ({} steps), {} interior-point ({} iterations), {} clarabel{}",
            level.dense,
            level.steps,
            level.interior,
            level.interior_iterations,
            level.clarabel,
            if level.fallbacks > 0 {
                format!(" ({} the dense solvers could not decide)", level.fallbacks)
            } else {
                String::new()
            }
        );
        let mut note = String::new();
        if !accurate {
            r.note = format!("bounds [{lower:.9}, {mu:.9}], not certified");
            note = "a solve behind the bounds reached reduced accuracy only".into();
        }
        if r.status == StageStatus::Solved && !gap {
            // The point is valid but the bounds do not meet the tolerance: say so.
            r.status = if status == StageStatus::Solved {
                StageStatus::IterationLimit
            } else {
                status
            };
            r.note = format!("bounds [{lower:.9}, {mu:.9}], gap above tolerance");
            if note.is_empty() {
                note = "the gap is above the tolerance".into();
            }
        }
        r.note.push_str(&solvers);
        r.certificate = Some(Certificate {
            lower,
            upper: mu,
            certified: accurate && gap,
            note,
            duals,
        });
        r
    }
}

/// The dual data behind a bound, for the chain's check ([`crate::certify`]).
fn evidence(
    s: &ExactSettings,
    (mu, weights, s_lower): (f64, &[f64], f64),
    kind: BoundKind,
    sol: &super::level::LevelSolution,
    claimed: f64,
) -> LevelDual {
    LevelDual {
        mu,
        weights: weights.to_vec(),
        s_lower,
        kind,
        inequalities: sol.duals.clone(),
        cones: sol.cone_duals.clone(),
        claimed,
        tolerance: s.tolerance,
        absolute_tolerance: s.absolute_tolerance,
    }
}

/// The point `z + t (target - z)` with the largest `t` in `[0, 1]` that keeps the problem's
/// constraints, for a valid `z`: the constraints are half-spaces, so `t` is the least of their
/// ratios (backed off until the point tests valid). The slip measure is quasi-convex, so the
/// point is no worse than the worse of the two ends. `None` when no `t > 0` is found.
///
/// A constraint counts as kept within half its validity band ([`VALID_TOLERANCE`]): a valid
/// `z` may itself lie a rounding past a bound it sits on (a torque at its limit), and the
/// exact bound then left no `t > 0` at all.
fn pull_inside(problem: &Problem, z: &[f64], target: &[f64]) -> Option<Vec<f64>> {
    let dot = |a: &[f64], x: &[f64]| a.iter().zip(x).map(|(u, v)| u * v).sum::<f64>();
    let mut t = 1.0f64;
    for c in &problem.constraints {
        let (from, to) = (dot(&c.a, z), dot(&c.a, target));
        let bound = c.b + 0.5 * crate::problem::VALID_TOLERANCE * c.scale.max(1e-12);
        if to > bound && to > from {
            t = t.min(((bound - from) / (to - from)).max(0.0));
        }
    }
    let at = |t: f64| -> Vec<f64> { z.iter().zip(target).map(|(a, b)| a + t * (b - a)).collect() };
    for _ in 0..20 {
        if !(t > 0.0) {
            return None;
        }
        let p = at(t);
        if problem.is_valid(&p) {
            return Some(p);
        }
        t *= 0.5;
    }
    None
}
