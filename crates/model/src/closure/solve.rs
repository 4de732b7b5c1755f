//! The numbers of the loop closure: Gauss-Newton on the dependent angles, the rank that decides
//! how many angles are independent, and the sensitivities of the dependent angles.

use super::jacobi::{JACOBI_MAX, Jacobi};
use super::{CLOSURE_TOLERANCE, ClosurePlan, LoopGroup};
use crate::error::ModelError;
use crate::model::{Model, State};

/// Residual (m, or the sine of an angle) the Newton iteration aims for; the check that a
/// state is closed ([`CLOSURE_TOLERANCE`]) is looser, so a closed state passes it with margin.
const TARGET: f64 = 1e-12;
/// Iteration limit of one closure.
const MAX_ITERATIONS: usize = 60;
/// Smallest singular value of the dependent angles' Jacobian, relative to the largest, of a
/// loop that is not at a dead point.
const SINGULAR: f64 = 1e-9;

/// The buffers of a closure check: kept by a caller that checks state after state (the
/// reduction's workspace), so that the check allocates nothing after the first state.
#[derive(Debug, Clone, Default)]
pub struct ClosureScratch {
    scratch: Vec<f64>,
    out: Vec<f64>,
}

/// The derivatives of a loop group's dependent angles with respect to its independent ones:
/// one row per dependent angle, one value per independent angle.
pub type Sensitivities = Vec<Vec<f64>>;

/// How a closure went.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ClosureReport {
    /// Gauss-Newton iterations over all groups.
    pub iterations: usize,
    /// Largest closure residual after the solve.
    pub residual: f64,
}

/// Why a loop group does not close.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClosureFailure {
    /// The iteration stalled with the loop still open by `residual`: the links cannot meet at
    /// the given independent angles.
    OutOfReach {
        /// The smallest residual reached.
        residual: f64,
    },
    /// The dependent angles are not determined: the loop is at (or near) a dead point.
    Singular,
}

/// Least squares by the SVD: the `n` unknowns minimising `|A x - b|` for the `m x n` matrix
/// `a` (column-major), with singular values below `SINGULAR` times the largest dropped. Also
/// returns the smallest singular value relative to the largest (0 when rank deficient).
pub(crate) fn least_squares(m: usize, n: usize, a: &[f64], b: &[f64]) -> (Vec<f64>, f64) {
    if n == 0 {
        return (Vec::new(), 1.0);
    }
    match Decomposition::new(m, n, a) {
        Some(d) => (d.solve(b), d.conditioning),
        None => (vec![0.0; n], 0.0),
    }
}

/// The SVD `A = U diag(sigma) V'` of a closure Jacobian (`k` columns in `u` and `v`): by
/// Jacobi rotations for the usual tiny ones ([`super::jacobi`]), by faer beyond.
struct Decomposition {
    m: usize,
    n: usize,
    u: Vec<f64>,
    sigma: Vec<f64>,
    v: Vec<f64>,
    /// Singular values at or below it are dropped.
    cut: f64,
    /// The smallest of the `min(m, n)` singular values relative to the largest (0 when
    /// `m < n`).
    conditioning: f64,
}

impl Decomposition {
    fn new(m: usize, n: usize, a: &[f64]) -> Option<Decomposition> {
        let (u, sigma, v) = if m <= JACOBI_MAX && n <= JACOBI_MAX {
            let j = Jacobi::new(m, n, a)?;
            (j.u, j.sigma, j.v)
        } else {
            // The workspace builds faer without rayon: these run sequentially.
            let mat = faer::Mat::<f64>::from_fn(m, n, |i, k| a[k * m + i]);
            let svd = mat.thin_svd().ok()?;
            let (su, ss, sv) = (svd.U(), svd.S().column_vector(), svd.V());
            let k = m.min(n);
            let u = (0..k)
                .flat_map(|c| (0..m).map(move |i| su[(i, c)]))
                .collect();
            let v = (0..k)
                .flat_map(|c| (0..n).map(move |i| sv[(i, c)]))
                .collect();
            (u, (0..k).map(|c| ss[c]).collect(), v)
        };
        let mut sorted = sigma.clone();
        sorted.sort_by(|x, y| y.total_cmp(x));
        let smax = sorted.first().copied().unwrap_or(0.0);
        let smin = sorted[..m.min(n)]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let conditioning = if m < n || !(smax > 0.0) {
            0.0
        } else {
            smin / smax
        };
        Some(Decomposition {
            m,
            n,
            u,
            sigma,
            v,
            cut: SINGULAR * smax,
            conditioning,
        })
    }

    /// `x = V diag(1/sigma) U' b` over the singular values kept.
    fn solve(&self, b: &[f64]) -> Vec<f64> {
        let (m, n) = (self.m, self.n);
        let mut x = vec![0.0; n];
        for (k, &sigma) in self.sigma.iter().enumerate() {
            if !(sigma > self.cut) {
                continue;
            }
            let ub: f64 = self.u[k * m..(k + 1) * m]
                .iter()
                .zip(b)
                .map(|(u, b)| u * b)
                .sum();
            let w = ub / sigma;
            for (xr, vr) in x.iter_mut().zip(&self.v[k * n..(k + 1) * n]) {
                *xr += w * vr;
            }
        }
        x
    }
}

/// Numerical rank of the `m x n` column-major matrix `a`.
pub(crate) fn rank(m: usize, n: usize, a: &[f64]) -> usize {
    if m == 0 || n == 0 {
        return 0;
    }
    let mat = faer::Mat::<f64>::from_fn(m, n, |i, k| a[k * m + i]);
    let Ok(s) = mat.singular_values() else {
        return 0;
    };
    let smax = s.iter().copied().fold(0.0f64, f64::max);
    s.iter()
        .filter(|&&x| x > SINGULAR * smax.max(1e-300))
        .count()
}

/// The residuals and the Jacobian (column-major, one column per variable) of a compiled group:
/// the tape's outputs, in a buffer reused from evaluation to evaluation.
#[derive(Default)]
struct Evaluation {
    out: Vec<f64>,
    equations: usize,
}

impl Evaluation {
    fn residuals(&self) -> &[f64] {
        &self.out[..self.equations]
    }

    fn jacobian(&self) -> &[f64] {
        &self.out[self.equations..]
    }
}

impl LoopGroup {
    fn evaluate(&self, values: &[f64]) -> Evaluation {
        let mut e = Evaluation::default();
        self.evaluate_into(values, &mut Vec::new(), &mut e);
        e
    }

    /// Evaluates the group's tape at `values` into `e` (registers in `scratch`).
    fn evaluate_into(&self, values: &[f64], scratch: &mut Vec<f64>, e: &mut Evaluation) {
        self.tape.scratch_into(scratch);
        e.out.resize(self.tape.len(), 0.0);
        self.tape.eval_into(values, scratch, &mut e.out);
        e.equations = self.equations;
    }

    /// The Jacobian columns of `vars` (a subset of the group's variables).
    fn columns(&self, e: &Evaluation, vars: &[usize]) -> Vec<f64> {
        let m = self.equations;
        let mut out = Vec::with_capacity(m * vars.len());
        for v in vars {
            if let Some(k) = self.variables.iter().position(|x| x == v) {
                out.extend_from_slice(&e.jacobian()[k * m..(k + 1) * m]);
            }
        }
        out
    }

    /// The group's compiled residuals as plain data (for a compiled rover): outputs are the
    /// [`LoopGroup::equations`] residuals, then for each variable of
    /// [`LoopGroup::variables`] its column of the Jacobian.
    pub fn export_tape(&self) -> crate::expr::TapeExport {
        self.tape.export()
    }

    /// Largest closure residual at `values`, evaluated in `buffers`.
    pub fn residual(&self, values: &[f64], buffers: &mut ClosureScratch) -> f64 {
        let ClosureScratch { scratch, out } = buffers;
        self.tape.scratch_into(scratch);
        out.resize(self.tape.len(), 0.0);
        self.tape.eval_into(values, scratch, out);
        max_abs(&out[..self.equations])
    }

    /// Solves for the dependent angles in `values` (warm-started from their values there) by
    /// Gauss-Newton with a backtracking step; returns the iterations.
    pub fn close(&self, values: &mut [f64]) -> Result<usize, ClosureFailure> {
        self.close_to(values).map(|(iterations, _, _)| iterations)
    }

    /// [`LoopGroup::close`], also returning the residual at the closed angles and the
    /// evaluation there (the last one, so that the caller need not evaluate the tape again).
    fn close_to(&self, values: &mut [f64]) -> Result<(usize, f64, Evaluation), ClosureFailure> {
        let m = self.equations;
        let n = self.dependent.len();
        let mut e = self.evaluate(values);
        // The backtracking's trials, in buffers kept over the iterations.
        let mut trial = Evaluation::default();
        let mut registers = Vec::new();
        let mut norm = max_abs(e.residuals());
        if !norm.is_finite() {
            return Err(ClosureFailure::OutOfReach { residual: norm });
        }
        for it in 0..MAX_ITERATIONS {
            let jd = self.columns(&e, &self.dependent);
            let (step, conditioning) = least_squares(m, n, &jd, e.residuals());
            if norm <= TARGET {
                if conditioning < SINGULAR {
                    return Err(ClosureFailure::Singular);
                }
                return Ok((it, norm, e));
            }
            let start: Vec<f64> = self.dependent.iter().map(|&d| values[d]).collect();
            let mut t = 1.0;
            let mut improved = false;
            for _ in 0..30 {
                for (k, &d) in self.dependent.iter().enumerate() {
                    values[d] = start[k] - t * step[k];
                }
                self.evaluate_into(values, &mut registers, &mut trial);
                let trial_norm = max_abs(trial.residuals());
                if trial_norm < norm {
                    std::mem::swap(&mut e, &mut trial);
                    norm = trial_norm;
                    improved = true;
                    break;
                }
                t *= 0.5;
            }
            if !improved {
                for (k, &d) in self.dependent.iter().enumerate() {
                    values[d] = start[k];
                }
                if conditioning < SINGULAR {
                    return Err(ClosureFailure::Singular);
                }
                return Err(ClosureFailure::OutOfReach { residual: norm });
            }
        }
        if norm <= TARGET {
            return Ok((MAX_ITERATIONS, norm, e));
        }
        Err(ClosureFailure::OutOfReach { residual: norm })
    }

    /// The derivatives of the dependent angles with respect to the independent ones at a closed
    /// state: `dependent.len()` rows of `independent.len()` values,
    /// `-J_dependent^+ J_independent`.
    pub fn sensitivity(&self, values: &[f64]) -> Sensitivities {
        self.sensitivity_at(&self.evaluate(values))
    }

    /// [`LoopGroup::sensitivity`] from the evaluation at the closed state.
    fn sensitivity_at(&self, e: &Evaluation) -> Sensitivities {
        let m = self.equations;
        let n = self.dependent.len();
        let jd = self.columns(e, &self.dependent);
        let mut out = vec![vec![0.0; self.independent.len()]; n];
        // One decomposition for every independent angle's column.
        let Some(d) = (n > 0).then(|| Decomposition::new(m, n, &jd)).flatten() else {
            return out;
        };
        for (c, &ind) in self.independent.iter().enumerate() {
            let x = d.solve(&self.columns(e, &[ind]));
            for r in 0..n {
                out[r][c] = -x[r];
            }
        }
        out
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| {
        if x.is_nan() || a.is_nan() {
            f64::NAN
        } else {
            a.max(x.abs())
        }
    })
}

/// The rank of a group's Jacobian at `values`, and the dependent angles: those declared
/// (`declared_independent` given) or chosen greedily from the last declared variable back, so
/// that the first declared angles (those nearest the body, usually) stay independent.
pub(crate) fn choose(
    model: &Model,
    variables: &[usize],
    group: &LoopGroup,
    declared_independent: Option<&[usize]>,
) -> Result<(Vec<usize>, Vec<usize>), (usize, usize)> {
    let mut values: Vec<f64> = model.state.iter().map(|v| v.default).collect();
    for &v in variables {
        values[v] = 0.0;
    }
    let e = group.evaluate(&values);
    let m = group.equations;
    let full = rank(m, variables.len(), e.jacobian());
    match declared_independent {
        Some(ind) => {
            let dep: Vec<usize> = variables
                .iter()
                .copied()
                .filter(|v| !ind.contains(v))
                .collect();
            let jd = group.columns(&e, &dep);
            if dep.len() != full || rank(m, dep.len(), &jd) != full {
                return Err((full, variables.len() - full));
            }
            Ok((ind.to_vec(), dep))
        }
        None => {
            let mut dep: Vec<usize> = Vec::new();
            for &v in variables.iter().rev() {
                if dep.len() == full {
                    break;
                }
                let mut trial = dep.clone();
                trial.push(v);
                let jd = group.columns(&e, &trial);
                if rank(m, trial.len(), &jd) == trial.len() {
                    dep = trial;
                }
            }
            dep.sort();
            let ind = variables
                .iter()
                .copied()
                .filter(|v| !dep.contains(v))
                .collect();
            Ok((ind, dep))
        }
    }
}

impl ClosurePlan {
    /// Closes every loop group at `state`: the dependent angles are solved for (starting from
    /// their values in `state`), the independent ones are kept. A loop that cannot close is an
    /// error naming the loop and its joints, and `state` keeps its values.
    pub fn close(&self, model: &Model, state: &mut State) -> Result<ClosureReport, ModelError> {
        self.close_each(model, state, |_, _| {})
    }

    /// [`ClosurePlan::close`], also returning each group's sensitivities at the closed state
    /// ([`LoopGroup::sensitivity`], in the order of [`ClosurePlan::groups`]), from the
    /// closure's last evaluation instead of a new one.
    pub fn close_with_sensitivities(
        &self,
        model: &Model,
        state: &mut State,
    ) -> Result<(ClosureReport, Vec<Sensitivities>), ModelError> {
        let mut sensitivities = Vec::with_capacity(self.groups.len());
        let report =
            self.close_each(model, state, |g, e| sensitivities.push(g.sensitivity_at(e)))?;
        Ok((report, sensitivities))
    }

    /// Closes the groups in order, handing each group's last evaluation to `each`.
    fn close_each(
        &self,
        model: &Model,
        state: &mut State,
        mut each: impl FnMut(&LoopGroup, &Evaluation),
    ) -> Result<ClosureReport, ModelError> {
        model.check_values(state)?;
        let mut report = ClosureReport::default();
        let mut values = state.values.clone();
        for g in &self.groups {
            match g.close_to(&mut values) {
                Ok((it, residual, e)) => {
                    report.iterations += it;
                    report.residual = report.residual.max(residual);
                    each(g, &e);
                }
                Err(failure) => return Err(failure_error(model, g, failure, &values)),
            }
        }
        state.values = values;
        state.closed = (report.residual <= CLOSURE_TOLERANCE)
            .then(|| (model.fingerprint(), self.angles_hash(&state.values)));
        Ok(report)
    }

    /// A hash of the loops' angles in `values`: what the closure depends on (a state's other
    /// variables, such as its attitude and contact angles, may change without opening a loop).
    fn angles_hash(&self, values: &[f64]) -> u64 {
        let angles = self.groups.iter().flat_map(|g| g.variables.iter());
        crate::parts::values_hash(angles.map(|&v| values.get(v).copied().unwrap_or(f64::NAN)))
    }

    /// The largest closure residual at `state` (0 without moving loops).
    pub fn residual(&self, state: &State) -> f64 {
        let mut buffers = ClosureScratch::default();
        self.groups
            .iter()
            .map(|g| g.residual(&state.values, &mut buffers))
            .fold(
                0.0,
                |a: f64, x| if x.is_nan() { f64::NAN } else { a.max(x) },
            )
    }

    /// Checks that `state` is closed (within [`CLOSURE_TOLERANCE`]).
    pub fn check(&self, model: &Model, state: &State) -> Result<(), ModelError> {
        self.check_in(model, state, &mut ClosureScratch::default())
    }

    /// [`ClosurePlan::check`] in the buffers of `buffers` (kept by a caller that checks state
    /// after state, such as the reduction's workspace, so that the check allocates nothing).
    pub fn check_in(
        &self,
        model: &Model,
        state: &State,
        buffers: &mut ClosureScratch,
    ) -> Result<(), ModelError> {
        // A state this model's closure closed, unchanged since: closed by construction.
        if self.groups.is_empty()
            || state.closed == Some((model.fingerprint(), self.angles_hash(&state.values)))
        {
            return Ok(());
        }
        for g in &self.groups {
            let r = g.residual(&state.values, buffers);
            if !(r <= CLOSURE_TOLERANCE) {
                return Err(ModelError::state(
                    format!(
                        "{} is open by {r:.3e} in this state (joints {})",
                        g.label(model),
                        g.joint_names(model)
                    ),
                    format!(
                        "the angles {} follow from the loop: close the state first (Pipeline::set and the command line do; in the library call Model::close)",
                        names(model, &g.dependent)
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The state variables' names, quoted and joined.
pub(crate) fn names(model: &Model, vars: &[usize]) -> String {
    let v: Vec<String> = vars
        .iter()
        .map(|&k| format!("`{}`", model.state[k].name))
        .collect();
    v.join(", ")
}

fn failure_error(
    model: &Model,
    g: &LoopGroup,
    failure: ClosureFailure,
    values: &[f64],
) -> ModelError {
    let given: Vec<String> = g
        .independent
        .iter()
        .map(|&k| format!("{} = {}", model.state[k].name, values[k]))
        .collect();
    let given = if given.is_empty() {
        String::new()
    } else {
        format!(" at {}", given.join(", "))
    };
    match failure {
        ClosureFailure::OutOfReach { residual } => ModelError::state(
            format!(
                "{} cannot close{given}: its links stay apart by {residual:.3e} (joints {})",
                g.label(model),
                g.joint_names(model)
            ),
            "the independent angles are out of the loop's reach: choose values nearer its nominal pose",
        ),
        ClosureFailure::Singular => ModelError::state(
            format!(
                "{} is at a dead point{given}: its angles {} are not determined (joints {})",
                g.label(model),
                names(model, &g.dependent),
                g.joint_names(model)
            ),
            "move the independent angles away from the dead point",
        ),
    }
}

impl Model {
    /// Checks that every value of a state is a finite number and that its kinematic loops are
    /// closed ([`ClosurePlan::check`](crate::closure::plan::ClosurePlan::check)).
    pub fn check_state(&self, state: &State) -> Result<(), ModelError> {
        self.check_state_in(state, &mut ClosureScratch::default())
    }

    /// [`Model::check_state`] in the closure check's buffers `buffers` (see
    /// [`ClosurePlan::check_in`](crate::closure::plan::ClosurePlan::check_in)).
    pub fn check_state_in(
        &self,
        state: &State,
        buffers: &mut ClosureScratch,
    ) -> Result<(), ModelError> {
        self.check_values(state)?;
        self.closure.check_in(self, state, buffers)
    }

    /// Solves the kinematic loops at `state` for their dependent angles (see
    /// [`ClosurePlan::close`](crate::closure::plan::ClosurePlan::close)).
    pub fn close(&self, state: &mut State) -> Result<ClosureReport, ModelError> {
        self.closure.close(self, state)
    }

    /// [`Model::close`], also returning each loop group's sensitivities at the closed state
    /// (see
    /// [`ClosurePlan::close_with_sensitivities`](crate::closure::plan::ClosurePlan::close_with_sensitivities)).
    pub fn close_with_sensitivities(
        &self,
        state: &mut State,
    ) -> Result<(ClosureReport, Vec<Sensitivities>), ModelError> {
        self.closure.close_with_sensitivities(self, state)
    }
}
