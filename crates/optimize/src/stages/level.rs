//! The LPs of the exact stage on the dense solver, warm-started from step to step; its cone
//! programs (the friction cone) on the dense interior-point method; clarabel as the fallback
//! whenever either cannot decide.

use super::rows::{LevelRows, Z_BOX, box_rows, level_rows};
use crate::cone_ipm::ConeIpm;
use crate::conic::{ConicProgram, ConicSession, ConicStatus};
use crate::dense_lp::{DenseLp, DenseLpSolver, LpStatus};
use crate::problem::Problem;
use serde::{Deserialize, Serialize};

/// Which solvers the exact stage uses for its programs: the LPs of the paper's measure `|T|/N`
/// and the second-order cone programs of the friction cone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum LpBackend {
    /// The dense active-set solver for LPs, warm-started across the Dinkelbach steps, its
    /// answers checked (primal and dual feasibility, duality gap), and a dense interior-point
    /// method for cone programs, its answers within 1e-12 in primal residual (row by row),
    /// 1e-8 in dual residual and 1e-9 in gap; clarabel when either cannot decide.
    #[default]
    Dense,
    /// clarabel for every program (the cross-check).
    Clarabel,
}

/// The answer to one LP of the exact stage.
#[derive(Debug, Clone)]
pub(crate) struct LevelSolution {
    /// As clarabel's statuses; the dense solver gives `Solved` only with its checks passed.
    pub(crate) status: ConicStatus,
    /// The point `(z, s)`.
    pub(crate) x: Vec<f64>,
    /// The primal objective.
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) objective: f64,
    /// A lower bound on the optimum: the dual objective (clarabel: its objective, solved to
    /// its tolerance).
    pub(crate) lower: f64,
    /// The multipliers of the inequality rows, in the program's order (for an infeasible
    /// program: a Farkas vector), and of the cones' rows, three per cone: what
    /// [`crate::certify`] checks against the original unknowns.
    pub(crate) duals: Vec<f64>,
    /// See [`LevelSolution::duals`].
    pub(crate) cone_duals: Vec<f64>,
}

/// Solves the exact stage's LPs: per stage run one dense solver, its program storage and the
/// previous working set, and how many solves went where.
#[derive(Debug, Default)]
pub(crate) struct LevelSolver {
    backend: LpBackend,
    solver: DenseLpSolver,
    lp: DenseLp,
    start: Vec<f64>,
    working: Vec<usize>,
    /// clarabel, built for the first program of a stage run that goes to it and given new
    /// data for the next ones.
    session: ConicSession,
    /// The dense interior-point method for the cone programs.
    ipm: ConeIpm,
    /// LPs decided by the dense solver.
    pub(crate) dense: usize,
    /// Cone programs decided by the interior-point method.
    pub(crate) interior: usize,
    /// The interior-point method's iterations, over every program it took.
    pub(crate) interior_iterations: usize,
    /// Programs that went to clarabel (the clarabel backend, or fallbacks).
    pub(crate) clarabel: usize,
    /// Of those, the dense solvers' undecided cases.
    pub(crate) fallbacks: usize,
    /// Active-set steps of the dense solves.
    pub(crate) steps: usize,
}

impl LevelSolver {
    #[cfg(test)]
    /// A solver using `backend`.
    pub(crate) fn new(backend: LpBackend) -> Self {
        LevelSolver {
            backend,
            ..Default::default()
        }
    }

    /// Starts a stage run with `backend`: the counters and the working set cleared, the buffers
    /// kept.
    pub(crate) fn reset(&mut self, backend: LpBackend, keep_working: bool) {
        self.backend = backend;
        if !keep_working {
            self.working.clear();
        }
        self.session.clear();
        self.dense = 0;
        self.interior = 0;
        self.interior_iterations = 0;
        self.clarabel = 0;
        self.fallbacks = 0;
        self.steps = 0;
    }

    /// True when the dense solver may take `problem` (no friction cone in it).
    fn dense_applies(&self, problem: &Problem) -> bool {
        self.backend == LpBackend::Dense && (0..problem.wheels.len()).all(|i| !problem.uses_cone(i))
    }

    /// `min s` subject to the constraints, `ratio_i <= mu` relaxed by `s * weights_i` and
    /// `s >= s_lower` (see [`level_program`](super::rows::level_program)), from the valid point `z`.
    pub(crate) fn level(
        &mut self,
        problem: &Problem,
        mu: f64,
        weights: &[f64],
        s_lower: f64,
        z: &[f64],
    ) -> LevelSolution {
        if self.dense_applies(problem) {
            self.fill_level(problem, mu, weights, s_lower);
            // A feasible start: z with the least s its rows allow.
            let d = problem.dim;
            self.start.clear();
            self.start.extend_from_slice(z);
            let mut s0 = s_lower;
            for i in 0..self.lp.rows() {
                let (a, b) = self.lp.row(i);
                if a[d] < 0.0 {
                    let az: f64 = a[..d].iter().zip(z).map(|(u, v)| u * v).sum();
                    s0 = s0.max((az - b) / -a[d]);
                }
            }
            self.start.push(s0);
            if let Some(sol) = self.dense_solve() {
                return sol;
            }
        }
        let cones = (0..problem.wheels.len()).any(|i| problem.uses_cone(i));
        if self.backend == LpBackend::Dense
            && cones
            && let Some(sol) = self.interior_solve(problem, mu, weights, s_lower, z)
        {
            return sol;
        }
        self.clarabel_solve(&super::rows::level_program(
            problem,
            mu,
            Some(weights),
            s_lower,
        ))
    }

    /// The cone program of [`level_program`](super::rows::level_program) (same rows, same
    /// order) on the interior-point method, filled in place, from `z` with the least `s` its
    /// rows allow; `None` when it cannot decide.
    fn interior_solve(
        &mut self,
        problem: &Problem,
        mu: f64,
        weights: &[f64],
        s_lower: f64,
        z: &[f64],
    ) -> Option<LevelSolution> {
        let d = problem.dim;
        let ipm = &mut self.ipm;
        ipm.begin(d + 1, |k| if k == d { 1.0 } else { 0.0 });
        // The rows come linear first, as the method wants them.
        level_rows(problem, (mu, Some(weights), s_lower), ipm);
        self.start.clear();
        self.start.extend_from_slice(z);
        self.start.push(0.0);
        let s0 = ipm.least_entry(&self.start, d, s_lower);
        self.start[d] = s0;
        let sol = ipm.solve_loaded(Some(&self.start));
        self.interior_iterations += ipm.iterations;
        let Some(sol) = sol else {
            self.fallbacks += 1;
            return None;
        };
        self.interior += 1;
        Some(LevelSolution {
            status: ConicStatus::Solved,
            lower: sol.objective.min(self.ipm.dual_objective),
            objective: sol.objective,
            x: sol.x,
            duals: sol.inequality_duals,
            cone_duals: sol.cone_duals,
        })
    }

    /// The simplex start: `max sum N_i` subject to the constraints (no start point known).
    pub(crate) fn simplex(&mut self, problem: &Problem) -> Option<LevelSolution> {
        if self.backend != LpBackend::Dense {
            return None;
        }
        let d = problem.dim;
        self.lp.reset(d);
        let mut q = vec![0.0; d];
        for w in &problem.wheels {
            for k in 0..d {
                q[k] -= w.normal.g[k];
            }
        }
        self.lp.set_objective(&q);
        for c in &problem.constraints {
            self.lp.push_row(&c.a, c.b);
        }
        for (a, b) in box_rows(problem, 0, Z_BOX) {
            self.lp.push_row(&a, b);
        }
        self.start.clear();
        self.start.resize(d, 0.0);
        let sol = self.solver.solve(&self.lp, None, &[]);
        self.steps += sol.iterations;
        match sol.status {
            LpStatus::Optimal => {
                self.dense += 1;
                Some(LevelSolution {
                    status: ConicStatus::Solved,
                    x: sol.x.clone(),
                    objective: sol.objective,
                    lower: sol.dual_objective,
                    duals: Vec::new(),
                    cone_duals: Vec::new(),
                })
            }
            LpStatus::Infeasible => {
                // A checked Farkas vector: no torques satisfy the constraints.
                self.dense += 1;
                Some(LevelSolution {
                    status: ConicStatus::Infeasible,
                    x: Vec::new(),
                    objective: f64::NAN,
                    lower: f64::INFINITY,
                    duals: Vec::new(),
                    cone_duals: Vec::new(),
                })
            }
            _ => None,
        }
    }

    /// The dense solve of `self.lp` from `self.start`, warm-started with the previous working
    /// set; `None` when it cannot decide (the caller falls back to clarabel).
    fn dense_solve(&mut self) -> Option<LevelSolution> {
        let sol = self
            .solver
            .solve(&self.lp, Some(&self.start), &self.working);
        self.steps += sol.iterations;
        if sol.status != LpStatus::Optimal {
            self.fallbacks += 1;
            return None;
        }
        self.dense += 1;
        self.working.clear();
        self.working.extend_from_slice(&sol.working_set);
        Some(LevelSolution {
            status: ConicStatus::Solved,
            x: sol.x.clone(),
            objective: sol.objective,
            lower: sol.dual_objective.min(sol.objective),
            duals: sol.y.clone(),
            cone_duals: Vec::new(),
        })
    }

    fn clarabel_solve(&mut self, program: &ConicProgram) -> LevelSolution {
        self.clarabel += 1;
        let sol = self.session.solve(program);
        LevelSolution {
            status: sol.status,
            objective: sol.objective,
            lower: sol.objective,
            x: sol.x,
            duals: sol.inequality_duals,
            cone_duals: sol.cone_duals,
        }
    }

    /// The rows of [`level_program`](super::rows::level_program) (same order, so that working sets carry over)
    /// into the dense program, for the traction measure.
    fn fill_level(&mut self, problem: &Problem, mu: f64, weights: &[f64], s_lower: f64) {
        let d = problem.dim;
        let lp = &mut self.lp;
        lp.reset(d + 1);
        // Only called without friction cones (`dense_applies`): every row is linear.
        level_rows(problem, (mu, Some(weights), s_lower), lp);
        lp.set_unit_objective(d);
    }
}

impl LevelRows for DenseLp {
    fn linear(&mut self, b: f64, a: &dyn Fn(usize) -> f64) {
        self.push_row_with(b, a);
    }

    /// The dense solver takes LPs only (see `LevelSolver::dense_applies`).
    fn cone(&mut self, _: [f64; 3], _: [&dyn Fn(usize) -> f64; 3]) {}
}

impl LevelRows for ConeIpm {
    fn linear(&mut self, b: f64, a: &dyn Fn(usize) -> f64) {
        self.push_linear(b, a);
    }

    fn cone(&mut self, b: [f64; 3], a: [&dyn Fn(usize) -> f64; 3]) {
        self.push_cone(b, a);
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    //! Agreement of the dense solver with clarabel on the exact stage's own LPs, over random
    //! states of every shipped model.

    use super::*;
    use crate::chain::ChainSettings;
    use crate::run::problem_at;
    use crate::violation::least_violation;
    use quasistatic_model::{Model, State};
    use quasistatic_statics::ReductionPlan;

    const MODELS: [&str; 4] = ["three_wheels", "shrimp", "shrimp_rigid", "rocker_bogie"];

    fn load(name: &str) -> (Model, ReductionPlan) {
        let path = format!("{}/../../models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
        let model = quasistatic_model::load_file(&path).expect("a shipped model loads");
        let plan = ReductionPlan::new(&model);
        (model, plan)
    }

    use quasistatic_testkit::Rng;

    /// A random closed state: contact angles within 0.4 rad, the rest within 0.2.
    fn random_state(model: &Model, rng: &mut Rng) -> Option<State> {
        let mut state = model.default_state();
        let dependent: Vec<usize> = model.closure().dependent().collect();
        for (k, var) in model.state_variables().iter().enumerate() {
            if !dependent.contains(&k) {
                let range = if var.name.starts_with("delta") {
                    0.4
                } else {
                    0.2
                };
                model
                    .set(&mut state, &var.name, range * rng.symmetric())
                    .ok()?;
            }
        }
        model.close(&mut state).ok()?;
        Some(state)
    }

    /// Solves every program the exact stage would (the levels at `f(z)`, just below it and at
    /// half of it, weighted and unweighted) with both solvers from a valid `z`; returns how
    /// many LPs agreed and the disagreements.
    fn compare(problem: &Problem, z: &[f64]) -> (usize, usize, Vec<String>) {
        let mut agreed = 0;
        let mut defects = Vec::new();
        let mu0 = problem.objective(z);
        let normals: Vec<f64> = problem.wheels.iter().map(|w| w.normal.at(z)).collect();
        let ones = vec![1.0; problem.wheels.len()];
        let mut dense = LevelSolver::new(LpBackend::Dense);
        for mu in [mu0, mu0 * (1.0 - 1e-6), 0.5 * mu0] {
            for weights in [&normals, &ones] {
                let s_lower = -(1.0 + mu);
                let decided = dense.dense + dense.interior;
                let a = dense.level(problem, mu, weights, s_lower, z);
                if dense.dense + dense.interior == decided {
                    // Went to clarabel: not a comparison (counted by the caller).
                    continue;
                }
                let b =
                    LevelSolver::new(LpBackend::Clarabel).level(problem, mu, weights, s_lower, z);
                if b.status != ConicStatus::Solved {
                    continue;
                }
                if a.status != ConicStatus::Solved {
                    defects.push(format!(
                        "mu {mu}: the fallback did not solve ({:?})",
                        a.status
                    ));
                    continue;
                }
                let scale = 1.0 + b.objective.abs();
                // Below clarabel's answer with a point that keeps every row: clarabel stopped
                // short (its reduced accuracy on a badly scaled state), not a defect.
                let better = a.objective < b.objective
                    && feasible(
                        &super::super::rows::level_program(problem, mu, Some(weights), s_lower),
                        &a.x,
                    );
                if !better
                    && ((a.objective - b.objective).abs() > 1e-6 * scale
                        || a.lower > b.objective + 1e-6 * scale)
                {
                    defects.push(format!(
                        "mu {mu}: dense {} (lower {}), clarabel {}",
                        a.objective, a.lower, b.objective
                    ));
                } else {
                    agreed += 1;
                }
            }
        }
        (agreed, dense.fallbacks, defects)
    }

    /// True when `x` keeps every row of `program` to 1e-9 of the row's size.
    fn feasible(program: &ConicProgram, x: &[f64]) -> bool {
        let value = |(a, b): &(Vec<f64>, f64)| {
            let ax: f64 = a.iter().zip(x).map(|(u, v)| u * v).sum();
            let size = 1.0 + b.abs() + a.iter().zip(x).map(|(u, v)| (u * v).abs()).sum::<f64>();
            (b - ax, size)
        };
        program.inequalities.iter().all(|r| {
            let (slack, size) = value(r);
            slack >= -1e-9 * size
        }) && program.cones.iter().all(|c| {
            let (t, size) = value(&c[0]);
            let (u, _) = value(&c[1]);
            let (v, _) = value(&c[2]);
            t - u.hypot(v) >= -1e-9 * size
        })
    }

    fn agreement(states_per_model: usize) -> usize {
        let settings = ChainSettings::default();
        let (mut total, mut fallbacks) = (0, 0);
        let mut defects = Vec::new();
        for (m, name) in MODELS.iter().enumerate() {
            let (model, plan) = load(name);
            let rolling = vec![0.0; plan.rolling_inputs()];
            let mut rng = Rng::new(0x5EED_0000 + m as u64);
            let mut compared = 0;
            for _ in 0..4 * states_per_model {
                if compared == states_per_model {
                    break;
                }
                let Some(state) = random_state(&model, &mut rng) else {
                    continue;
                };
                let Ok(problem) = problem_at(&model, &plan, &state, &rolling, &settings) else {
                    continue;
                };
                let Some(lv) = least_violation(&problem) else {
                    continue;
                };
                if !problem.is_valid(&lv.z) || problem.dim == 0 {
                    continue;
                }
                compared += 1;
                let (agreed, undecided, d) = compare(&problem, &lv.z);
                total += agreed;
                fallbacks += undecided;
                defects.extend(d.into_iter().map(|d| format!("{name}: {d}")));
            }
            assert!(
                compared * 2 >= states_per_model,
                "{name}: only {compared} states compared"
            );
        }
        // The dense solver decides nearly all of them (a fallback is correct, only slower).
        assert!(
            fallbacks * 100 <= total,
            "{fallbacks} fallbacks for {total} dense LPs"
        );
        assert!(
            defects.is_empty(),
            "{} disagreements: {:#?}",
            defects.len(),
            &defects[..defects.len().min(10)]
        );
        total
    }

    #[test]
    fn dense_and_clarabel_agree_on_the_exact_stage_lps_of_every_shipped_model() {
        // 4 models x 40 states x 6 LPs: a few seconds in CI.
        let agreed = agreement(40);
        assert!(agreed >= 4 * 40 * 6 / 2, "only {agreed} LPs compared");
    }

    /// The exhaustive run: `cargo test --release -p quasistatic-optimize -- --ignored`.
    #[test]
    #[ignore]
    fn dense_and_clarabel_agree_over_thousands_of_states() {
        let agreed = agreement(1000);
        eprintln!("{agreed} LPs agreed");
        assert!(agreed >= 4 * 1000 * 6 / 2, "only {agreed} LPs compared");
    }
}
