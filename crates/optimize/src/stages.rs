//! The optimiser stages: the paper's (equal torques, fixed point, simplex, gradient) and the
//! certified exact optimum, minimum torque and largest slip margin.

use crate::conic::{ConicProgram, ConicStatus};
use crate::problem::Problem;
use serde::{Deserialize, Serialize};

/// How a stage ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StageStatus {
    /// Produced a solution that satisfies every constraint.
    Solved,
    /// Produced a solution that violates a constraint (torque limit or positive normal force).
    Invalid,
    /// No torques satisfy the constraints.
    Infeasible,
    /// The iteration blew up or left the region where the normal forces are positive.
    Diverged,
    /// Stopped at its iteration limit.
    IterationLimit,
    /// Not run (its condition did not hold, or it had no start).
    Skipped,
    /// The solver failed numerically.
    Failed,
}

/// What one stage reports.
#[derive(Debug, Clone, Serialize)]
pub struct StageReport {
    /// Stage name.
    pub name: String,
    /// Status.
    pub status: StageStatus,
    /// `f` at the stage's result, if it produced one.
    pub objective: Option<f64>,
    /// Iterations (solver calls for the conic stages).
    pub iterations: usize,
    /// Wall time, microseconds.
    pub micros: f64,
    /// A remark (why it stopped, what it measured).
    pub note: String,
    /// Certificate `[lower, upper]` of the global optimum, from the exact stage.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bounds: Option<(f64, f64)>,
    /// The stage's point, if any.
    #[serde(skip)]
    pub point: Option<Vec<f64>>,
}

impl StageReport {
    /// A report with no point.
    pub fn new(name: &str, status: StageStatus, note: impl Into<String>) -> Self {
        StageReport {
            name: name.into(),
            status,
            objective: None,
            iterations: 0,
            micros: 0.0,
            note: note.into(),
            bounds: None,
            point: None,
        }
    }

    /// A report with a point, its status following from validity.
    pub fn with_point(
        name: &str,
        problem: &Problem,
        z: Vec<f64>,
        iterations: usize,
        note: impl Into<String>,
    ) -> Self {
        let valid = problem.is_valid(&z);
        let f = problem.objective(&z);
        StageReport {
            name: name.into(),
            status: if valid {
                StageStatus::Solved
            } else {
                StageStatus::Invalid
            },
            objective: f.is_finite().then_some(f),
            iterations,
            micros: 0.0,
            note: note.into(),
            bounds: None,
            point: Some(z),
        }
    }
}

/// Errors a stage raises (bad settings); "no solution" is a status, not an error.
#[derive(Debug, Clone, thiserror::Error)]
pub enum StageError {
    /// Invalid settings.
    #[error("stage `{stage}`: {message}")]
    Settings {
        /// Stage.
        stage: String,
        /// What is wrong.
        message: String,
    },
}

/// What the chain carries between stages.
#[derive(Debug, Clone, Default)]
pub struct ChainState {
    /// The current point `z` (the best valid one so far, or the latest when none is valid).
    pub current: Option<Vec<f64>>,
    /// True when `current` satisfies the constraints.
    pub current_valid: bool,
    /// The certified optimum `[lower, upper]`, once computed.
    pub reference: Option<(f64, f64)>,
}

/// A stage of an optimiser chain. Implement it to add your own.
pub trait Stage: Send + Sync {
    /// Name shown in reports.
    fn name(&self) -> &str;
    /// Runs on `problem`, reading and updating `state`.
    fn run(&self, problem: &Problem, state: &mut ChainState) -> Result<StageReport, StageError>;
}

fn settings_error(stage: &str, message: impl Into<String>) -> StageError {
    StageError::Settings {
        stage: stage.into(),
        message: message.into(),
    }
}

// ---------------------------------------------------------------------------------------------

/// Equal torques: every motor gives the same torque.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct EqualTorquesSettings {}

/// Equal-torques stage.
#[derive(Debug, Clone, Default)]
pub struct EqualTorques(pub EqualTorquesSettings);

impl Stage for EqualTorques {
    fn name(&self) -> &str {
        "equal_torques"
    }

    fn run(&self, problem: &Problem, state: &mut ChainState) -> Result<StageReport, StageError> {
        let d = problem.dim;
        let k = problem.motors.len();
        if k == 0 {
            return Ok(StageReport::new(
                self.name(),
                StageStatus::Skipped,
                "the model has no motors",
            ));
        }
        // (m_i - m_0)(z) = 0 for i >= 1: rows g_i - g_0, rhs c0_0 - c0_i.
        let rows: Vec<Vec<f64>> = (1..k)
            .map(|i| {
                (0..d)
                    .map(|j| problem.motors[i].torque.g[j] - problem.motors[0].torque.g[j])
                    .collect()
            })
            .collect();
        let rhs: Vec<f64> = (1..k)
            .map(|i| problem.motors[0].torque.c0 - problem.motors[i].torque.c0)
            .collect();
        let z = if d == 0 {
            Vec::new()
        } else {
            min_norm_solve(&rows, &rhs, d)
        };
        let residual = rows
            .iter()
            .zip(&rhs)
            .map(|(r, b)| (r.iter().zip(&z).map(|(a, x)| a * x).sum::<f64>() - b).abs())
            .fold(0.0, f64::max);
        let scale = problem
            .motors
            .iter()
            .map(|m| m.torque.c0.abs())
            .fold(1.0, f64::max);
        if residual > 1e-8 * scale {
            return Ok(StageReport::new(
                self.name(),
                StageStatus::Infeasible,
                format!("no equal-torque equilibrium exists (residual {residual:.3e})"),
            ));
        }
        let mut report = StageReport::with_point(self.name(), problem, z.clone(), 1, "");
        if report.status == StageStatus::Invalid {
            let (_, names) = problem.violation(&z);
            report.note = format!("violates {}", names.join(", "));
        }
        accept(problem, state, &report);
        Ok(report)
    }
}

/// Accepts a stage's point into the chain state: a valid point replaces an invalid current one
/// or a worse valid one; an invalid point is kept only while nothing valid is known.
pub fn accept(problem: &Problem, state: &mut ChainState, report: &StageReport) {
    let Some(z) = &report.point else { return };
    let valid = problem.is_valid(z);
    let better = match (&state.current, state.current_valid) {
        (None, _) => true,
        (Some(_), false) => {
            valid
                || problem.objective(z)
                    <= state
                        .current
                        .as_ref()
                        .map(|c| problem.objective(c))
                        .unwrap_or(f64::INFINITY)
        }
        (Some(c), true) => valid && problem.objective(z) <= problem.objective(c),
    };
    if better {
        state.current = Some(z.clone());
        state.current_valid = valid;
    }
}

/// Least-squares solution of a small (possibly under- or over-determined) system; NaN when
/// the data are not finite.
fn min_norm_solve(rows: &[Vec<f64>], rhs: &[f64], d: usize) -> Vec<f64> {
    if d == 0 {
        return Vec::new();
    }
    if rows.is_empty() {
        return vec![0.0; d];
    }
    if rows.iter().flatten().chain(rhs).any(|x| !x.is_finite()) {
        return vec![f64::NAN; d];
    }
    quasistatic_statics::least_squares(rows, rhs, d)
}

// ---------------------------------------------------------------------------------------------

/// Settings of the fixed-point iteration (the paper's Fig. 8).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct FixedPointSettings {
    /// Iterations (the paper: twenty are sufficient).
    pub iterations: usize,
    /// Converged when the torques change by less than this (relative).
    pub tolerance: f64,
}

impl Default for FixedPointSettings {
    fn default() -> Self {
        FixedPointSettings {
            iterations: 20,
            tolerance: 1e-9,
        }
    }
}

impl FixedPointSettings {
    /// Checks the settings: at least one iteration, a positive tolerance.
    pub fn validate(&self) -> Result<(), String> {
        if self.iterations == 0 || !(self.tolerance > 0.0) {
            return Err(format!(
                "iterations is {} and tolerance {}: iterations must be at least 1 and tolerance positive",
                self.iterations, self.tolerance
            ));
        }
        Ok(())
    }
}

/// Fixed-point stage: forces from the torques, an average friction coefficient from the forces,
/// tractions `mu N_i` from it, torques from the tractions, again.
#[derive(Debug, Clone, Default)]
pub struct FixedPoint(pub FixedPointSettings);

impl Stage for FixedPoint {
    fn name(&self) -> &str {
        "fixed_point"
    }

    fn run(&self, problem: &Problem, state: &mut ChainState) -> Result<StageReport, StageError> {
        self.0
            .validate()
            .map_err(|m| settings_error(self.name(), m))?;
        let Some(mut z) = state.current.clone() else {
            return Ok(StageReport::new(
                self.name(),
                StageStatus::Skipped,
                "no start point",
            ));
        };
        let d = problem.dim;
        let start = problem.objective(&z);
        let mut iterations = 0;
        let mut converged = false;
        for _ in 0..self.0.iterations {
            iterations += 1;
            let n: Vec<f64> = problem.wheels.iter().map(|w| w.normal.at(&z)).collect();
            let t: Vec<f64> = problem.wheels.iter().map(|w| w.tangential.at(&z)).collect();
            let sum_n: f64 = n.iter().sum();
            if !(sum_n > 0.0) || n.iter().any(|x| !x.is_finite()) {
                let mut r = StageReport::with_point(
                    self.name(),
                    problem,
                    z,
                    iterations,
                    "the normal forces lost their sign",
                );
                r.status = StageStatus::Diverged;
                return Ok(r);
            }
            let mu = t.iter().sum::<f64>() / sum_n;
            // Least squares: T_i(z) = mu * N_i (the previous forces).
            let rows: Vec<Vec<f64>> = problem
                .wheels
                .iter()
                .map(|w| w.tangential.g.clone())
                .collect();
            let rhs: Vec<f64> = problem
                .wheels
                .iter()
                .zip(&n)
                .map(|(w, ni)| mu * ni - w.tangential.c0)
                .collect();
            let next = min_norm_solve(&rows, &rhs, d);
            let change = next
                .iter()
                .zip(&z)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            let scale = z.iter().map(|x| x.abs()).fold(1.0, f64::max);
            z = next;
            if z.iter().any(|x| !x.is_finite()) {
                break;
            }
            if change <= self.0.tolerance * scale {
                converged = true;
                break;
            }
        }
        let f = problem.objective(&z);
        let mut report = StageReport::with_point(self.name(), problem, z.clone(), iterations, "");
        if !f.is_finite() || f > start * (1.0 + 1e-9) + 1e-12 {
            report.status = StageStatus::Diverged;
            report.note = format!("f went from {start:.6} to {f:.6}");
        } else if report.status == StageStatus::Invalid {
            report.note = format!(
                "ignores the constraints: violates {}",
                problem.violation(&z).1.join(", ")
            );
        } else if !converged {
            report.status = StageStatus::IterationLimit;
        }
        if report.status != StageStatus::Diverged {
            accept(problem, state, &report);
        }
        Ok(report)
    }
}

// ---------------------------------------------------------------------------------------------

/// Settings of the simplex stage.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SimplexSettings {}

/// Simplex stage: a valid start maximising the sum of the normal forces (an LP).
#[derive(Debug, Clone, Default)]
pub struct Simplex(pub SimplexSettings);

/// The constraints of `problem` as LP rows over `z` (plus `extra` zero columns).
pub fn constraint_rows(problem: &Problem, extra: usize) -> Vec<(Vec<f64>, f64)> {
    problem
        .constraints
        .iter()
        .map(|c| {
            let mut a = c.a.clone();
            a.extend(std::iter::repeat_n(0.0, extra));
            (a, c.b)
        })
        .collect()
}

/// A box `|z_k| <= bound` keeping the LPs bounded when the torques do not bound `z`.
fn box_rows(problem: &Problem, extra: usize, bound: f64) -> Vec<(Vec<f64>, f64)> {
    let d = problem.dim;
    let mut rows = Vec::new();
    if problem.coordinates_bounded {
        return rows;
    }
    for k in 0..d {
        for s in [1.0, -1.0] {
            let mut a = vec![0.0; d + extra];
            a[k] = s;
            rows.push((a, bound));
        }
    }
    rows
}

const Z_BOX: f64 = 1e6;

impl Stage for Simplex {
    fn name(&self) -> &str {
        "simplex"
    }

    fn run(&self, problem: &Problem, state: &mut ChainState) -> Result<StageReport, StageError> {
        let d = problem.dim;
        let mut q = vec![0.0; d];
        for w in &problem.wheels {
            for k in 0..d {
                q[k] -= w.normal.g[k];
            }
        }
        let mut lp = ConicProgram::new(d, q);
        lp.inequalities = constraint_rows(problem, 0);
        lp.inequalities.extend(box_rows(problem, 0, Z_BOX));
        let sol = lp.solve();
        let report = match sol.status {
            ConicStatus::Solved => {
                let mut r = StageReport::with_point(self.name(), problem, sol.x, 1, "");
                r.note = format!(
                    "sum N = {:.6}",
                    problem
                        .wheels
                        .iter()
                        .map(|w| w.normal.at(r.point.as_deref().unwrap_or(&[])))
                        .sum::<f64>()
                );
                r
            }
            ConicStatus::Infeasible => StageReport::new(
                self.name(),
                StageStatus::Infeasible,
                "no torques satisfy the limits and positive normal forces",
            ),
            _ => StageReport::new(
                self.name(),
                StageStatus::Failed,
                "the LP solver did not converge",
            ),
        };
        accept(problem, state, &report);
        Ok(report)
    }
}

// ---------------------------------------------------------------------------------------------

/// Settings of the gradient stage.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct GradientSettings {
    /// Largest number of descent steps.
    pub iterations: usize,
    /// Ratios within this (relative) of the maximum count as active at a kink.
    pub active_tolerance: f64,
    /// Stop when the steepest-descent direction is shorter than this.
    pub tolerance: f64,
}

impl Default for GradientSettings {
    fn default() -> Self {
        GradientSettings {
            iterations: 200,
            active_tolerance: 1e-3,
            tolerance: 1e-10,
        }
    }
}

impl GradientSettings {
    /// Checks the settings: at least one iteration, positive tolerances.
    pub fn validate(&self) -> Result<(), String> {
        if self.iterations == 0 || !(self.active_tolerance > 0.0) || !(self.tolerance > 0.0) {
            return Err(
                "iterations must be at least 1, active_tolerance and tolerance positive".into(),
            );
        }
        Ok(())
    }
}

/// Gradient stage: steepest descent of `f = max_i ratio_i` from a valid start, inside the
/// constraints. At a kink the direction is minus the shortest vector in the convex hull of the
/// active ratios' gradients, projected on the active constraints; steps stop at the
/// constraint boundary and are accepted only when `f` decreases.
#[derive(Debug, Clone, Default)]
pub struct Gradient(pub GradientSettings);

impl Stage for Gradient {
    fn name(&self) -> &str {
        "gradient"
    }

    fn run(&self, problem: &Problem, state: &mut ChainState) -> Result<StageReport, StageError> {
        let s = &self.0;
        s.validate().map_err(|m| settings_error(self.name(), m))?;
        let (Some(z0), true) = (state.current.clone(), state.current_valid) else {
            return Ok(StageReport::new(
                self.name(),
                StageStatus::Skipped,
                "no valid start point",
            ));
        };
        let d = problem.dim;
        let mut z = z0;
        let mut f = problem.objective(&z);
        let mut iterations = 0;
        let mut status = StageStatus::IterationLimit;
        let mut note = String::new();
        if d == 0 || f == 0.0 {
            let mut r = StageReport::with_point(self.name(), problem, z, 0, "already optimal");
            r.status = StageStatus::Solved;
            accept(problem, state, &r);
            return Ok(r);
        }
        for _ in 0..s.iterations {
            iterations += 1;
            let ratios: Vec<f64> = (0..problem.wheels.len())
                .map(|i| problem.ratio(i, &z))
                .collect();
            let active: Vec<usize> = (0..ratios.len())
                .filter(|&i| ratios[i] >= f * (1.0 - s.active_tolerance))
                .collect();
            let grads: Vec<Vec<f64>> = active
                .iter()
                .map(|&i| problem.ratio_gradient(i, &z))
                .collect();
            // Active constraints (within a small relative slack) bound the direction: the
            // steepest descent direction of a max of functions inside a polyhedral cone is
            // minus the shortest vector of conv(active gradients) + cone(active normals).
            let near: Vec<Vec<f64>> = problem
                .constraints
                .iter()
                .filter(|c| c.b - dot(&c.a, &z) <= 1e-9 * c.scale.max(1.0))
                .map(|c| {
                    let n = norm(&c.a).max(1e-300);
                    c.a.iter().map(|x| x / n).collect()
                })
                .collect();
            let h = min_norm_hull_plus_cone(&grads, &near);
            let hn = norm(&h);
            if hn <= s.tolerance * f.max(1e-12) {
                status = StageStatus::Solved;
                note = "stationary: no descent direction inside the constraints".into();
                break;
            }
            let dir: Vec<f64> = h.iter().map(|x| -x / hn).collect();
            // Largest feasible step.
            let mut alpha_max = f64::INFINITY;
            for c in &problem.constraints {
                let rate = dot(&c.a, &dir);
                if rate > 1e-15 {
                    alpha_max = alpha_max.min(((c.b - dot(&c.a, &z)) / rate).max(0.0));
                }
            }
            let scale = z.iter().map(|x| x.abs()).fold(1.0, f64::max);
            let mut alpha = alpha_max.min(scale);
            let mut moved = false;
            for _ in 0..60 {
                let trial: Vec<f64> = z.iter().zip(&dir).map(|(a, b)| a + alpha * b).collect();
                let ft = problem.objective(&trial);
                if ft < f - 1e-4 * alpha * hn && problem.is_valid(&trial) {
                    z = trial;
                    f = ft;
                    moved = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !moved {
                status = StageStatus::Solved;
                note = "no decrease along the steepest-descent direction".into();
                break;
            }
        }
        let mut r = StageReport::with_point(self.name(), problem, z, iterations, note);
        if r.status == StageStatus::Solved {
            r.status = status;
        }
        accept(problem, state, &r);
        Ok(r)
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// The shortest vector `sum_i w_i g_i + sum_c u_c a_c` with `w` on the unit simplex and
/// `u >= 0` (accelerated projected gradient on the weights).
fn min_norm_hull_plus_cone(gs: &[Vec<f64>], cone: &[Vec<f64>]) -> Vec<f64> {
    let k = gs.len();
    // Unit vectors: the cone is scale-free, and unit gradients keep the problem well
    // conditioned when one ratio is much steeper than another (near N_i = N_min); the result
    // still decreases every active ratio.
    let unit = |v: &Vec<f64>| {
        let n = norm(v);
        if n > 0.0 {
            v.iter().map(|x| x / n).collect()
        } else {
            v.clone()
        }
    };
    let owned: Vec<Vec<f64>> = gs.iter().chain(cone).map(unit).collect();
    let vs: Vec<&Vec<f64>> = owned.iter().collect();
    let m = vs.len();
    if k == 0 {
        return Vec::new();
    }
    if let Some(h) = min_norm_by_supports(&vs, k) {
        return h;
    }
    let d = gs[0].len();
    let gram: Vec<Vec<f64>> = (0..m)
        .map(|i| (0..m).map(|j| dot(vs[i], vs[j])).collect())
        .collect();
    let lip = (0..m)
        .map(|i| gram[i].iter().map(|x| x.abs()).sum::<f64>())
        .fold(1e-300, f64::max);
    let project = |w: &mut Vec<f64>| {
        let simplex = project_simplex(&w[..k]);
        w[..k].copy_from_slice(&simplex);
        for x in &mut w[k..] {
            *x = x.max(0.0);
        }
    };
    let mut w = vec![0.0; m];
    for x in &mut w[..k] {
        *x = 1.0 / k as f64;
    }
    let mut y = w.clone();
    let mut t = 1.0f64;
    for _ in 0..2000 {
        let grad: Vec<f64> = (0..m).map(|i| dot(&gram[i], &y)).collect();
        let mut next: Vec<f64> = y.iter().zip(&grad).map(|(yi, gi)| yi - gi / lip).collect();
        project(&mut next);
        let t_next = 0.5 * (1.0 + (1.0 + 4.0 * t * t).sqrt());
        let change = next
            .iter()
            .zip(&w)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        y = next
            .iter()
            .zip(&w)
            .map(|(a, b)| a + (t - 1.0) / t_next * (a - b))
            .collect();
        w = next;
        t = t_next;
        if change <= 1e-12 {
            break;
        }
    }
    (0..d)
        .map(|j| (0..m).map(|i| w[i] * vs[i][j]).sum())
        .collect()
}

/// The exact shortest vector of conv(vs[..k]) + cone(vs[k..]) for small sets: tries supports
/// by increasing size, solves the equality-constrained least-norm problem on each, and returns
/// the first non-negative solution that meets the optimality conditions
/// (`v_j · h >= |h|²` for the hull, `v_j · h >= 0` for the cone). None for large sets.
fn min_norm_by_supports(vs: &[&Vec<f64>], k: usize) -> Option<Vec<f64>> {
    let m = vs.len();
    if m > 10 || k == 0 {
        return None;
    }
    let d = vs[0].len();
    let gram: Vec<Vec<f64>> = (0..m)
        .map(|i| (0..m).map(|j| dot(vs[i], vs[j])).collect())
        .collect();
    let hull_mask = (1u32 << k) - 1;
    let mut supports: Vec<u32> = (1..(1u32 << m)).filter(|s| s & hull_mask != 0).collect();
    // At a stationary point every vector is in the support: try the full set first.
    supports.sort_by_key(|s| (*s != (1u32 << m) - 1, s.count_ones()));
    for support in supports {
        let idx: Vec<usize> = (0..m).filter(|j| support >> j & 1 == 1).collect();
        let n = idx.len();
        // KKT system [G e; e' 0] [w; lambda] = [0; 1], e = 1 on hull members.
        let mut a = vec![vec![0.0; n + 2]; n + 1];
        for (r, &i) in idx.iter().enumerate() {
            for (c, &j) in idx.iter().enumerate() {
                a[r][c] = gram[i][j];
            }
            let e = if i < k { 1.0 } else { 0.0 };
            a[r][n] = e;
            a[n][r] = e;
        }
        a[n][n + 1] = 1.0;
        let Some(sol) = solve_dense(a) else { continue };
        let w = &sol[..n];
        if w.iter().any(|x| *x < -1e-12) {
            continue;
        }
        let h: Vec<f64> = (0..d)
            .map(|c| idx.iter().zip(w).map(|(&j, wj)| wj * vs[j][c]).sum())
            .collect();
        let hh = dot(&h, &h);
        let slack = 1e-10 * (1.0 + hh);
        let optimal = (0..m).all(|j| {
            let vh = dot(vs[j], &h);
            if j < k {
                vh >= hh - slack
            } else {
                vh >= -slack
            }
        });
        if optimal {
            return Some(h);
        }
    }
    None
}

/// Solves the square system given as rows `[A | b]` by Gaussian elimination with partial
/// pivoting; None when it is (numerically) singular.
fn solve_dense(mut a: Vec<Vec<f64>>) -> Option<Vec<f64>> {
    let n = a.len();
    let scale = a
        .iter()
        .flat_map(|r| r[..n].iter())
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    for col in 0..n {
        let p = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[p][col].abs() <= 1e-12 * scale {
            return None;
        }
        a.swap(col, p);
        for r in 0..n {
            if r != col {
                let f = a[r][col] / a[col][col];
                if f != 0.0 {
                    for c in col..=n {
                        a[r][c] -= f * a[col][c];
                    }
                }
            }
        }
    }
    Some((0..n).map(|i| a[i][n] / a[i][i]).collect())
}

fn project_simplex(v: &[f64]) -> Vec<f64> {
    let mut u = v.to_vec();
    u.sort_by(|a, b| b.partial_cmp(a).unwrap_or(std::cmp::Ordering::Equal));
    let mut css = 0.0;
    let mut theta = 0.0;
    for (i, ui) in u.iter().enumerate() {
        css += ui;
        let t = (css - 1.0) / (i + 1) as f64;
        if ui - t > 0.0 {
            theta = t;
        }
    }
    v.iter().map(|x| (x - theta).max(0.0)).collect()
}

// ---------------------------------------------------------------------------------------------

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
}

impl Default for ExactSettings {
    fn default() -> Self {
        ExactSettings {
            tolerance: 1e-6,
            absolute_tolerance: 1e-7,
            max_solves: 30,
        }
    }
}

impl ExactSettings {
    /// Checks the settings: a positive relative tolerance, a non-negative absolute one, and at
    /// least two solves.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.tolerance > 0.0) || !(self.absolute_tolerance >= 0.0) || self.max_solves < 2 {
            return Err("tolerance must be positive, absolute_tolerance non-negative and max_solves at least 2".into());
        }
        Ok(())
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

impl Exact {
    /// Feasibility of `ratio_i <= mu` for all wheels: rows and cones over `(z, s)`.
    /// `min s` subject to the constraints and `ratio_i <= mu` relaxed by `s * weights_i`
    /// (no relaxation without weights), with `s >= s_lower` to keep the program bounded.
    fn level_program(
        problem: &Problem,
        mu: f64,
        weights: Option<&[f64]>,
        s_lower: f64,
    ) -> ConicProgram {
        let d = problem.dim;
        let n = d + 1;
        let mut q = vec![0.0; n];
        q[d] = 1.0;
        let mut p = ConicProgram::new(n, q);
        p.inequalities = constraint_rows(problem, 1);
        p.inequalities.extend(box_rows(problem, 1, Z_BOX));
        let mut lower = vec![0.0; n];
        lower[d] = -1.0;
        p.inequalities.push((lower, -s_lower));
        for (i, w) in problem.wheels.iter().enumerate() {
            let wi = weights.map(|w| w[i]).unwrap_or(0.0);
            // bound row: mu N_i(z) + s wi - |.| >= 0 ; written as b - a x with a = -(mu gN, wi), b = mu c0N.
            let mut a0: Vec<f64> = w.normal.g.iter().map(|x| -mu * x).collect();
            a0.push(-wi);
            let b0 = mu * w.normal.c0;
            if problem.uses_cone(i) {
                let l = w
                    .lateral
                    .as_ref()
                    .map(|l| (l.g.clone(), l.c0))
                    .unwrap_or((vec![0.0; d], 0.0));
                let mut a1: Vec<f64> = w.tangential.g.iter().map(|x| -x).collect();
                a1.push(0.0);
                let mut a2: Vec<f64> = l.0.iter().map(|x| -x).collect();
                a2.push(0.0);
                p.cones.push([(a0, b0), (a1, w.tangential.c0), (a2, l.1)]);
            } else {
                // ±T(z) - mu N(z) - s wi <= 0.
                for sign in [1.0, -1.0] {
                    let mut a: Vec<f64> = (0..d)
                        .map(|k| sign * w.tangential.g[k] - mu * w.normal.g[k])
                        .collect();
                    a.push(-wi);
                    p.inequalities
                        .push((a, mu * w.normal.c0 - sign * w.tangential.c0));
                }
            }
        }
        p
    }
}

impl Stage for Exact {
    fn name(&self) -> &str {
        "exact"
    }

    fn run(&self, problem: &Problem, state: &mut ChainState) -> Result<StageReport, StageError> {
        let s = &self.0;
        s.validate().map_err(|m| settings_error(self.name(), m))?;
        let d = problem.dim;
        let mut solves = 0;
        // A valid start: the chain's; else the cheap equal-torques and fixed-point pair when
        // it is valid (it usually lands close to the optimum); else the simplex's.
        let cheap = || -> Option<Vec<f64>> {
            let mut tmp = ChainState::default();
            EqualTorques::default().run(problem, &mut tmp).ok()?;
            if tmp.current_valid {
                FixedPoint::default().run(problem, &mut tmp).ok()?;
            }
            tmp.current.filter(|_| tmp.current_valid)
        };
        let mut z = match (&state.current, state.current_valid) {
            (Some(z), true) => z.clone(),
            _ if let Some(z) = cheap() => z,
            _ => {
                let mut tmp = ChainState::default();
                let r = Simplex::default().run(problem, &mut tmp)?;
                solves += 1;
                match (r.status, r.point) {
                    (StageStatus::Solved, Some(p)) => {
                        // A simplex vertex can be far from the optimum (a wheel at N_min);
                        // a few cheap descent steps save Dinkelbach iterations.
                        let mut warm = ChainState {
                            current: Some(p.clone()),
                            current_valid: true,
                            reference: None,
                        };
                        let descended = Gradient::default()
                            .run(problem, &mut warm)
                            .ok()
                            .and_then(|r| r.point);
                        match descended {
                            Some(q)
                                if problem.is_valid(&q)
                                    && problem.objective(&q) <= problem.objective(&p) =>
                            {
                                q
                            }
                            _ => p,
                        }
                    }
                    (StageStatus::Infeasible, _) => {
                        return Ok(StageReport {
                            iterations: solves,
                            ..StageReport::new(
                                self.name(),
                                StageStatus::Infeasible,
                                "no torques satisfy the limits and positive normal forces",
                            )
                        });
                    }
                    _ => {
                        return Ok(StageReport {
                            iterations: solves,
                            ..StageReport::new(
                                self.name(),
                                StageStatus::Failed,
                                "no valid start found",
                            )
                        });
                    }
                }
            }
        };
        let mut mu = problem.objective(&z);
        let mut lower = 0.0f64;
        let gap_ok = |lo: f64, hi: f64| hi - lo <= s.tolerance * hi + s.absolute_tolerance;
        let n_min = problem.n_min.max(1e-12);
        let mut status = StageStatus::IterationLimit;
        while solves < s.max_solves {
            if mu <= s.absolute_tolerance {
                lower = 0.0;
                status = StageStatus::Solved;
                break;
            }
            // Normalising by the current normal forces makes the iteration superlinear near the
            // optimum (Crouzeix-Ferland-Schaible); any positive weights keep it correct.
            let normals: Vec<f64> = problem.wheels.iter().map(|w| w.normal.at(&z)).collect();
            let weights = normals;
            let sol = Exact::level_program(problem, mu, Some(&weights), -(1.0 + mu)).solve();
            solves += 1;
            if sol.status != ConicStatus::Solved {
                break;
            }
            let sk = sol.objective.min(0.0);
            let wmax = weights.iter().copied().fold(0.0, f64::max);
            lower = lower.max(mu + sk * wmax / n_min);
            let candidate: Vec<f64> = sol.x[..d].to_vec();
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
        // Certify the lower bound by infeasibility just below mu, unless already tight.
        if !gap_ok(lower, mu) && solves < s.max_solves + 1 {
            let mu_lo = (mu * (1.0 - 0.5 * s.tolerance) - 0.5 * s.absolute_tolerance).max(0.0);
            // With unit weights, s* is the least uniform violation of `ratio_i <= mu_lo`: a
            // positive optimum (or infeasibility) proves that no point reaches mu_lo.
            let ones = vec![1.0; problem.wheels.len()];
            let sol = Exact::level_program(problem, mu_lo, Some(&ones), -(1.0 + mu_lo)).solve();
            solves += 1;
            let force_scale = problem
                .wheels
                .iter()
                .map(|w| w.normal.c0.abs())
                .fold(1e-9, f64::max);
            match sol.status {
                ConicStatus::Infeasible => lower = lower.max(mu_lo),
                ConicStatus::Solved if sol.objective > 1e-9 * force_scale => {
                    lower = lower.max(mu_lo)
                }
                _ => {}
            }
        }
        lower = lower.max(0.0).min(mu);
        let mut r = StageReport::with_point(
            self.name(),
            problem,
            z,
            solves,
            format!("certified within [{lower:.9}, {mu:.9}]"),
        );
        if r.status == StageStatus::Solved && !gap_ok(lower, mu) {
            // The point is valid but the bounds do not meet the tolerance: say so.
            r.status = if status == StageStatus::Solved {
                StageStatus::IterationLimit
            } else {
                status
            };
            r.note.push_str(" (gap above tolerance)");
        }
        r.bounds = Some((lower, mu));
        state.reference = Some((lower, mu));
        accept(problem, state, &r);
        Ok(r)
    }
}

// ---------------------------------------------------------------------------------------------

/// Settings of the minimum-torque stage.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
#[derive(Default)]
pub struct MinTorqueSettings {
    /// Largest admissible slip ratio; `None` uses 1.1 times the certified optimum.
    pub mu_max: Option<f64>,
}

impl MinTorqueSettings {
    /// Checks the settings: `mu_max`, when given, is a non-negative number.
    pub fn validate(&self) -> Result<(), String> {
        match self.mu_max {
            Some(m) if !(m >= 0.0 && m.is_finite()) => {
                Err(format!("mu_max is {m}, it must be a non-negative number"))
            }
            _ => Ok(()),
        }
    }
}

/// Minimum total torque (`sum m_i^2`, a proxy of power) with the slip ratio kept below `mu_max`.
#[derive(Debug, Clone, Default)]
pub struct MinTorque(pub MinTorqueSettings);

impl Stage for MinTorque {
    fn name(&self) -> &str {
        "min_torque"
    }

    fn run(&self, problem: &Problem, state: &mut ChainState) -> Result<StageReport, StageError> {
        let d = problem.dim;
        let mut solves = 0;
        self.0
            .validate()
            .map_err(|m| settings_error(self.name(), m))?;
        let mu_max = match self.0.mu_max {
            Some(m) => m,
            None => {
                if state.reference.is_none() {
                    let mut tmp = state.clone();
                    let r = Exact::default().run(problem, &mut tmp)?;
                    solves += r.iterations;
                    state.reference = tmp.reference;
                }
                match state.reference {
                    Some((_, hi)) => hi * 1.1 + 1e-9,
                    None => {
                        return Ok(StageReport::new(
                            self.name(),
                            StageStatus::Infeasible,
                            "no feasible slip ratio",
                        ));
                    }
                }
            }
        };
        // Objective sum (c0 + g z)^2 = z' (sum g g') z + 2 (sum c0 g) z + const.
        let mut p = vec![vec![0.0; d]; d];
        let mut q = vec![0.0; d];
        for m in &problem.motors {
            for i in 0..d {
                q[i] += 2.0 * m.torque.c0 * m.torque.g[i];
                for j in 0..d {
                    p[i][j] += 2.0 * m.torque.g[i] * m.torque.g[j];
                }
            }
        }
        let mut prog = Exact::level_program(problem, mu_max, None, -1.0);
        // Reuse the level set rows over (z, s) with s fixed to zero.
        prog.q = q.into_iter().chain([0.0]).collect();
        let mut pp = p
            .into_iter()
            .map(|row| row.into_iter().chain([0.0]).collect::<Vec<_>>())
            .collect::<Vec<_>>();
        pp.push(vec![0.0; d + 1]);
        prog.p = Some(pp);
        let mut fix = vec![0.0; d + 1];
        fix[d] = 1.0;
        prog.equalities.push((fix, 0.0));
        let sol = prog.solve();
        solves += 1;
        let report = match sol.status {
            ConicStatus::Solved => {
                let z = sol.x[..d].to_vec();
                let total: f64 = problem.motors.iter().map(|m| m.torque.at(&z).powi(2)).sum();
                let mut r = StageReport::with_point(
                    self.name(),
                    problem,
                    z,
                    solves,
                    format!("sum m^2 = {total:.6} with f <= {mu_max:.6}"),
                );
                r.iterations = solves;
                r
            }
            ConicStatus::Infeasible => StageReport::new(
                self.name(),
                StageStatus::Infeasible,
                format!("no torques keep f <= {mu_max}"),
            ),
            _ => StageReport::new(
                self.name(),
                StageStatus::Failed,
                "the QP solver did not converge",
            ),
        };
        // The minimum-torque point answers another question: report it, do not make it current.
        Ok(report)
    }
}

/// Settings of the slip-margin stage.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SlipMarginSettings {
    /// The known friction coefficient.
    pub mu: f64,
}

impl Default for SlipMarginSettings {
    fn default() -> Self {
        SlipMarginSettings { mu: 0.6 }
    }
}

impl SlipMarginSettings {
    /// Checks the settings: `mu` is a positive number.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.mu > 0.0 && self.mu.is_finite()) {
            return Err(format!("mu is {}, it must be a positive number", self.mu));
        }
        Ok(())
    }
}

/// Largest slip margin for a known friction coefficient: maximise `min_i (mu N_i - |T_i|)`.
#[derive(Debug, Clone, Default)]
pub struct SlipMargin(pub SlipMarginSettings);

impl Stage for SlipMargin {
    fn name(&self) -> &str {
        "slip_margin"
    }

    fn run(&self, problem: &Problem, _state: &mut ChainState) -> Result<StageReport, StageError> {
        self.0
            .validate()
            .map_err(|m| settings_error(self.name(), m))?;
        let mu = self.0.mu;
        let d = problem.dim;
        // Margin e: |T_i| + e <= mu N_i; maximise e, i.e. minimise -e. Reuse the level program
        // with unit weights: |T_i| - mu N_i <= s, minimise s, margin = -s.
        let weights = vec![1.0; problem.wheels.len()];
        // The margin is bounded by the largest normal force; the bound on s only keeps the
        // program bounded when the torques do not bound the space.
        let prog = Exact::level_program(problem, mu, Some(&weights), -1e9);
        let sol = prog.solve();
        let report = match sol.status {
            ConicStatus::Solved => {
                let z = sol.x[..d].to_vec();
                StageReport::with_point(
                    self.name(),
                    problem,
                    z,
                    1,
                    format!("slip margin {:.6} N at mu = {mu}", -sol.objective),
                )
            }
            ConicStatus::Infeasible => StageReport::new(
                self.name(),
                StageStatus::Infeasible,
                "no torques satisfy the limits and positive normal forces",
            ),
            _ => StageReport::new(
                self.name(),
                StageStatus::Failed,
                "the LP solver did not converge",
            ),
        };
        Ok(report)
    }
}
