//! A small dense LP solver for the torque problem in solution-space coordinates:
//! `min c · x` subject to `A x <= b`, `x` free, a handful of variables and a few dozen rows.
//!
//! Hand-written on purpose: clarabel spends 100-200 µs on an LP of this size (a fifth of it
//! setup), the pure-Rust simplex crates 40-400 µs, while a dense active-set step is a few
//! hundred flops (measured in `/work/shared/STACK.md`, "Tiny LPs").
//!
//! The method is the primal active-set method (a primal simplex in the rows' coordinates that
//! may start from a point that is not a vertex): a working set of linearly independent active
//! rows, factorised afresh by Householder QR at every step (at `n <= 10` a refactorisation is
//! as cheap as an update and never loses accuracy), the projected steepest descent direction
//! on it, a ratio test over the other rows, and the multipliers of the working set once the
//! direction vanishes; the most negative multiplier leaves, or the lowest-indexed one after a
//! run of degenerate steps (Bland's rule, against cycling). Rows are scaled to unit length.
//!
//! A caller who knows a feasible point passes it as the start (the exact stage always does:
//! its previous point with the slack variable raised), together with the previous working
//! set, which then usually is optimal after a few pivots. Without one, a phase 1 (`min t`
//! subject to `A x - t <= b`, `t >= 0`) finds a feasible point or a Farkas certificate of
//! infeasibility.
//!
//! Every answer is checked before it is returned: [`LpStatus::Optimal`] only with primal
//! feasibility, dual feasibility (non-negative multipliers, `c + A' y = 0`) and the duality gap
//! all within [`DenseLpSettings::tolerance`]; [`LpStatus::Infeasible`] only with a verified
//! Farkas vector; [`LpStatus::Unbounded`] only with a verified descent ray. Anything else is
//! [`LpStatus::Undecided`] with the reason, and the caller falls back to clarabel.

mod active_set;
#[cfg(test)]
mod tests;

use active_set::Core;

/// `min c · x` subject to `a_i · x <= b_i`, stored densely (row-major) so that it can be
/// cleared and refilled without allocating.
#[derive(Debug, Clone, Default)]
pub struct DenseLp {
    n: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
}

impl DenseLp {
    /// An empty program over `n` variables with a zero objective.
    #[cfg(test)]
    pub fn new(n: usize) -> Self {
        let mut lp = DenseLp::default();
        lp.reset(n);
        lp
    }

    /// Clears the rows and the objective, keeping the storage, for a program over `n` variables.
    pub fn reset(&mut self, n: usize) {
        self.n = n;
        self.a.clear();
        self.b.clear();
        self.c.clear();
        self.c.resize(n, 0.0);
    }

    /// Sets the objective `c` (its first `n` entries; missing ones are zero).
    pub fn set_objective(&mut self, c: &[f64]) {
        for (k, ck) in self.c.iter_mut().enumerate() {
            *ck = c.get(k).copied().unwrap_or(0.0);
        }
    }

    /// Sets the objective to `x_k` (minimise variable `k`).
    pub fn set_unit_objective(&mut self, k: usize) {
        for (j, cj) in self.c.iter_mut().enumerate() {
            *cj = if j == k { 1.0 } else { 0.0 };
        }
    }

    /// Appends the row `a · x <= b` (the first `n` entries of `a`; missing ones are zero).
    pub fn push_row(&mut self, a: &[f64], b: f64) {
        for k in 0..self.n {
            self.a.push(a.get(k).copied().unwrap_or(0.0));
        }
        self.b.push(b);
    }

    /// Appends a row whose coefficients `f(k)` are computed per variable.
    pub fn push_row_with(&mut self, b: f64, f: impl Fn(usize) -> f64) {
        for k in 0..self.n {
            self.a.push(f(k));
        }
        self.b.push(b);
    }

    /// Number of variables.
    #[cfg(test)]
    pub fn variables(&self) -> usize {
        self.n
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.b.len()
    }

    /// Row `i`: its coefficients and bound.
    pub fn row(&self, i: usize) -> (&[f64], f64) {
        (&self.a[i * self.n..(i + 1) * self.n], self.b[i])
    }

    /// The objective.
    #[cfg(test)]
    pub fn objective(&self) -> &[f64] {
        &self.c
    }

    fn is_finite(&self) -> bool {
        self.a
            .iter()
            .chain(&self.b)
            .chain(&self.c)
            .all(|x| x.is_finite())
    }
}

/// Settings of the dense solver.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseLpSettings {
    /// Tolerance of the checks of an answer: primal infeasibility (on unit rows, relative to
    /// `max(1, |x|)`), the dual residual (relative to `|c|`) and the duality gap (relative to
    /// `1 + |c · x|`).
    pub tolerance: f64,
    /// Largest number of active-set steps per phase (0: `50 + 4 (rows + variables)`).
    pub max_iterations: usize,
}

impl Default for DenseLpSettings {
    fn default() -> Self {
        DenseLpSettings {
            tolerance: 1e-9,
            max_iterations: 0,
        }
    }
}

/// How a dense solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LpStatus {
    /// Optimal, with primal and dual certificates checked.
    Optimal,
    /// No feasible point: `y` is a checked Farkas vector (`y >= 0`, `A' y = 0`, `b · y < 0`).
    Infeasible,
    /// The objective is unbounded below: `ray` is a checked direction with `A ray <= 0` and
    /// `c · ray < 0`.
    Unbounded,
    /// The solver could not decide; see [`Undecided`]. Fall back to another solver.
    Undecided(Undecided),
}

/// Why the dense solver could not decide.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Undecided {
    /// A coefficient, bound, objective or start is NaN or infinite.
    NotFinite,
    /// The iteration limit was reached (cycling under degeneracy, or a large program).
    IterationLimit,
    /// The working set became numerically dependent (a badly scaled or degenerate program).
    Singular,
    /// The answer found failed its own checks (feasibility, dual residual or gap).
    CertificateFailed,
}

/// The checks behind an answer: each must be within the tolerance for it to be trusted.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LpCertificate {
    /// Largest violation of a unit-scaled row, relative to `max(1, |x|)`.
    pub primal_infeasibility: f64,
    /// `|c + A' y|`, relative to `|c|` (for infeasibility: `|A' y|` relative to `|y|_1`).
    pub dual_residual: f64,
    /// `|c · x + b · y|`, relative to `1 + |c · x|`.
    pub gap: f64,
}

/// The answer of a dense solve.
#[derive(Debug, Clone)]
pub struct LpSolution {
    /// Status.
    pub status: LpStatus,
    /// Primal point (the last iterate unless optimal).
    pub x: Vec<f64>,
    /// Multiplier of every row (optimal: the dual solution; infeasible: the Farkas vector).
    pub y: Vec<f64>,
    /// The unbounded ray, when unbounded.
    pub ray: Vec<f64>,
    /// `c · x`.
    pub objective: f64,
    /// `-b · y`, the dual objective: a lower bound on the optimum (up to the dual residual).
    pub dual_objective: f64,
    /// The checks.
    pub certificate: LpCertificate,
    /// Active-set steps, both phases.
    pub iterations: usize,
    /// The final working set (row indices): pass it as the next solve's hint.
    pub working_set: Vec<usize>,
}

impl Default for LpSolution {
    fn default() -> Self {
        LpSolution {
            status: LpStatus::Undecided(Undecided::NotFinite),
            x: Vec::new(),
            y: Vec::new(),
            ray: Vec::new(),
            objective: f64::NAN,
            dual_objective: f64::NAN,
            certificate: LpCertificate::default(),
            iterations: 0,
            working_set: Vec::new(),
        }
    }
}

/// The solver with its buffers: reuse one across solves and no solve allocates once the
/// buffers have grown to the program's size.
#[derive(Debug, Clone, Default)]
pub struct DenseLpSolver {
    /// Settings.
    pub settings: DenseLpSettings,
    core: Core,
    /// Row norms of the program.
    norms: Vec<f64>,
    /// The phase-1 program (one more variable and row).
    phase1: DenseLp,
    start: Vec<f64>,
    hint: Vec<usize>,
    solution: LpSolution,
}

impl DenseLpSolver {
    /// A solver with default settings.
    #[cfg(test)]
    pub fn new() -> Self {
        DenseLpSolver::default()
    }

    /// Solves `lp`. `start`, if given, should be feasible (a start that violates a row beyond
    /// the tolerance is improved by a phase 1 first); `hint` lists rows to try first as the
    /// working set (those active at the start and independent are kept), typically the previous
    /// solve's [`LpSolution::working_set`].
    ///
    /// Complexity: per step `O(n^2 k + m n)` for `n` variables, `m` rows and `k <= n` working
    /// rows; warm-started solves of the exact stage take a few steps.
    pub fn solve(&mut self, lp: &DenseLp, start: Option<&[f64]>, hint: &[usize]) -> &LpSolution {
        let (n, m) = (lp.n, lp.rows());
        let tol = self.settings.tolerance;
        let max_iter = if self.settings.max_iterations == 0 {
            50 + 4 * (m + n)
        } else {
            self.settings.max_iterations
        };
        let sol = &mut self.solution;
        sol.x.clear();
        sol.x.resize(n, 0.0);
        sol.y.clear();
        sol.y.resize(m, 0.0);
        sol.ray.clear();
        sol.working_set.clear();
        sol.iterations = 0;
        sol.objective = f64::NAN;
        sol.dual_objective = f64::NAN;
        sol.certificate = LpCertificate::default();
        if !lp.is_finite() || start.is_some_and(|s| s.iter().any(|x| !x.is_finite())) {
            sol.status = LpStatus::Undecided(Undecided::NotFinite);
            return &self.solution;
        }
        // Unit rows; a row without a direction either always holds or proves infeasibility.
        active_set::row_norms(lp, &mut self.norms);
        for i in 0..m {
            let b = lp.b[i];
            if self.norms[i] == 0.0 && b < -tol * (1.0 + b.abs()) {
                sol.y[i] = 1.0;
                sol.status = LpStatus::Infeasible;
                sol.certificate.gap = -b;
                return &self.solution;
            }
        }
        self.start.clear();
        match start {
            Some(s) => self
                .start
                .extend((0..n).map(|k| s.get(k).copied().unwrap_or(0.0))),
            None => self.start.resize(n, 0.0),
        }
        self.hint.clear();
        self.hint.extend_from_slice(hint);
        let violation = max_violation(lp, &self.norms, &self.start);
        if start.is_none() || violation > tol * scale_of(&self.start) {
            // Phase 1: min t subject to a_i x - t <= b_i (unit rows), t >= 0, from the start.
            build_phase1(lp, &self.norms, &mut self.phase1);
            let t0 = violation.max(0.0) * 1.01 + tol;
            self.start.push(t0);
            let p1 = &self.phase1;
            let outcome = self
                .core
                .run(p1, None, &self.start, &self.hint, (max_iter, tol));
            sol.iterations += self.core.iterations;
            match outcome {
                Ok(active_set::Ended::Optimal) => {}
                Ok(active_set::Ended::Unbounded) => {
                    // min t >= 0 cannot be unbounded: a numerical failure.
                    sol.status = LpStatus::Undecided(Undecided::Singular);
                    return &self.solution;
                }
                Err(e) => {
                    sol.status = LpStatus::Undecided(e);
                    return &self.solution;
                }
            }
            let t = self.core.x[n];
            if t > tol * scale_of(&self.core.x[..n]) {
                return infeasible(&mut self.solution, &self.core, lp, &self.norms, tol);
            }
            self.start.clear();
            self.start.extend_from_slice(&self.core.x[..n]);
            self.hint.clear();
            self.hint
                .extend(self.core.working.iter().copied().filter(|&i| i < m));
        }
        let outcome = self.core.run(
            lp,
            Some(&self.norms),
            &self.start,
            &self.hint,
            (max_iter, tol),
        );
        let sol = &mut self.solution;
        sol.iterations += self.core.iterations;
        sol.x.copy_from_slice(&self.core.x[..n]);
        sol.objective = dot(&lp.c, &sol.x);
        match outcome {
            Ok(active_set::Ended::Optimal) => optimal(sol, &self.core, lp, &self.norms, tol),
            Ok(active_set::Ended::Unbounded) => unbounded(sol, &self.core, lp, &self.norms, tol),
            Err(e) => sol.status = LpStatus::Undecided(e),
        }
        &self.solution
    }
}

/// Fills in and checks an optimal answer from the core's working set and multipliers.
fn optimal(sol: &mut LpSolution, core: &Core, lp: &DenseLp, norms: &[f64], tol: f64) {
    debug_assert_eq!(norms.len(), core.norms.len());
    let n = lp.n;
    for (&i, &yi) in core.working.iter().zip(&core.y) {
        // The core's multipliers belong to unit rows; `y_i a_i` is the same with the row's own.
        sol.y[i] = yi.max(0.0) / core.norms[i];
    }
    sol.working_set.extend_from_slice(&core.working);
    let c_scale = lp.c.iter().fold(0.0f64, |a, x| a.max(x.abs())).max(1e-300);
    let mut residual = 0.0f64;
    for k in 0..n {
        let r: f64 = lp.c[k]
            + core
                .working
                .iter()
                .map(|&i| sol.y[i] * lp.a[i * n + k])
                .sum::<f64>();
        residual = residual.max(r.abs());
    }
    let dual_objective = -core
        .working
        .iter()
        .map(|&i| sol.y[i] * lp.b[i])
        .sum::<f64>();
    sol.dual_objective = dual_objective;
    sol.certificate = LpCertificate {
        primal_infeasibility: max_violation(lp, norms, &sol.x).max(0.0) / scale_of(&sol.x),
        dual_residual: residual / c_scale,
        gap: (sol.objective - dual_objective).abs() / (1.0 + sol.objective.abs()),
    };
    let c = &sol.certificate;
    sol.status = if c.primal_infeasibility <= tol && c.dual_residual <= tol && c.gap <= tol {
        LpStatus::Optimal
    } else {
        LpStatus::Undecided(Undecided::CertificateFailed)
    };
}

/// Checks the core's ray: no row blocks it and it descends.
fn unbounded(sol: &mut LpSolution, core: &Core, lp: &DenseLp, norms: &[f64], tol: f64) {
    let n = lp.n;
    sol.ray.extend_from_slice(&core.d[..n]);
    let length = norm(&sol.ray).max(1e-300);
    let blocked = (0..lp.rows())
        .filter(|&i| norms[i] > 0.0)
        .any(|i| dot(lp.row(i).0, &sol.ray) / (norms[i] * length) > tol);
    let descends = dot(&lp.c, &sol.ray) < -tol * length * norm(&lp.c);
    sol.status = if !blocked && descends {
        LpStatus::Unbounded
    } else {
        LpStatus::Undecided(Undecided::CertificateFailed)
    };
}

/// Fills in and checks a Farkas vector from the phase-1 multipliers.
fn infeasible<'a>(
    sol: &'a mut LpSolution,
    core: &Core,
    lp: &DenseLp,
    norms: &[f64],
    tol: f64,
) -> &'a LpSolution {
    let (n, m) = (lp.n, lp.rows());
    sol.x.copy_from_slice(&core.x[..n]);
    for (&i, &yi) in core.working.iter().zip(&core.y) {
        // The core ran on the phase-1 rows `(a_i / |a_i|, -1)`, of length `core.norms[i]`.
        if i < m && norms[i] > 0.0 {
            sol.y[i] = yi.max(0.0) / (core.norms[i] * norms[i]);
        }
    }
    // Checked on unit rows: y' A = 0 and y' b < 0 prove that no x satisfies A x <= b.
    let y1: f64 = (0..m).map(|i| sol.y[i] * norms[i]).sum();
    let mut residual = 0.0f64;
    for k in 0..n {
        let r: f64 = (0..m).map(|i| sol.y[i] * lp.a[i * n + k]).sum();
        residual = residual.max(r.abs());
    }
    let yb: f64 = (0..m).map(|i| sol.y[i] * lp.b[i]).sum();
    sol.certificate = LpCertificate {
        primal_infeasibility: core.x[n],
        dual_residual: residual / y1.max(1e-300),
        gap: -yb / y1.max(1e-300),
    };
    sol.dual_objective = f64::INFINITY;
    let c = &sol.certificate;
    sol.status = if y1 > 0.0 && c.dual_residual <= tol && c.gap > tol {
        LpStatus::Infeasible
    } else {
        LpStatus::Undecided(Undecided::CertificateFailed)
    };
    sol
}

/// The phase-1 program of `lp` over `(x, t)`: unit rows `a_i x - t <= b_i` and `-t <= 0`,
/// minimising `t`.
fn build_phase1(lp: &DenseLp, norms: &[f64], out: &mut DenseLp) {
    let n = lp.n;
    out.reset(n + 1);
    out.c[n] = 1.0;
    for i in 0..lp.rows() {
        let (a, b) = lp.row(i);
        if norms[i] > 0.0 {
            out.push_row_with(b / norms[i], |k| if k < n { a[k] / norms[i] } else { -1.0 });
        } else {
            // Keeps the row numbering; the row never binds.
            out.push_row_with(1.0, |_| 0.0);
        }
    }
    out.push_row_with(0.0, |k| if k == n { -1.0 } else { 0.0 });
}

/// Largest violation `(a_i x - b_i) / |a_i|` over the rows with a direction.
fn max_violation(lp: &DenseLp, norms: &[f64], x: &[f64]) -> f64 {
    (0..lp.rows())
        .filter(|&i| norms[i] > 0.0)
        .map(|i| {
            let (a, b) = lp.row(i);
            (dot(a, x) - b) / norms[i]
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

fn scale_of(x: &[f64]) -> f64 {
    x.iter().fold(1.0f64, |a, v| a.max(v.abs()))
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}
