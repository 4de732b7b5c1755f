//! The rolling-resistance iteration's Newton step solved on the active set of the previous
//! linearisation's optimum, in the original unknowns, instead of as a torque problem of its
//! own with its LPs.
//!
//! The tangent linearisation of the Hertz-Foeppl torque changes the reduced system `M U = R`
//! (the normal forces' columns and the constants) and nothing else. Where its optimum keeps
//! the previous optimum's active rows (the usual case: the rolling torque moves the normal
//! forces by about 1e-3 of themselves), that optimum solves the square system
//!
//! ```text
//! M_t U = R_t,   sign_j U[c_j] = held_j (active limits),   sign_i T_i - mu N_i = 0 (wheels at mu)
//! ```
//!
//! in `(U, mu)`, bilinear only in `mu N_i`. It is solved by chord iterations on the Jacobian
//! at the previous optimum (one factorisation; each iteration gains the size of the change).
//! Its answer is only where the next secant linearisation is made: the next linearisation is
//! a torque problem of its own, solved and certified by the chain, and a step whose active
//! set does not hold (an inactive row violated) is refused, for the caller to take the
//! tangent linearisation as a problem of its own.

use crate::problem::Problem;
use quasistatic_statics::ReducedSystem;

/// Slack, relative to a row's scale, within which a row is active at the previous optimum.
const ACTIVE: f64 = 1e-9;

/// Chord iterations at most.
const ITERATIONS: usize = 8;

/// Relative step size at which the chord iterations stop.
const CONVERGED: f64 = 1e-13;

/// The previous optimum and the rows active there, in the original unknowns `U`.
pub(crate) struct ActiveSet {
    u: Vec<f64>,
    mu: f64,
    /// Active limits `sign U[column] <= ...`, held at their value: `(column, sign, value)`.
    held: Vec<(usize, f64, f64)>,
    /// Inactive limits, checked after the step: `(column, sign, true bound)`.
    free: Vec<(usize, f64, f64)>,
    /// Wheels at the level `mu`: `(tangential column, normal column, sign of the traction)`.
    level: Vec<(usize, usize, f64)>,
    /// Wheels below it, checked after the step: `(tangential column, normal column)`.
    below: Vec<(usize, usize)>,
    /// Per wheel its normal, tangential and lateral columns (the contact forces' order).
    wheels: Vec<(usize, usize, Option<usize>)>,
}

impl ActiveSet {
    /// The rows active at `problem`'s optimum `z`; `None` where the step does not apply: a
    /// friction cone (its active rows are not linear), an artificial bound of the LPs active,
    /// or an optimum of no slip.
    pub(crate) fn of(problem: &Problem, z: &[f64]) -> Option<ActiveSet> {
        let nw = problem.wheels.len();
        if (0..nw).any(|i| problem.uses_cone(i))
            || (!problem.coordinates_bounded
                && z.iter().any(|v| v.abs() > 0.5 * crate::stages::Z_BOX))
        {
            return None;
        }
        let u = problem.unknowns(z);
        let mu = problem.objective(z);
        if !(mu > 0.0 && mu.is_finite()) {
            return None;
        }
        let mut held = Vec::new();
        let mut free = Vec::new();
        for c in &problem.constraints {
            if -c.excess(z) <= ACTIVE * c.scale.max(1e-12) {
                held.push((c.column, c.sign, c.sign * u[c.column]));
            } else {
                free.push((c.column, c.sign, c.bound));
            }
        }
        let mut level = Vec::new();
        let mut below = Vec::new();
        for w in &problem.wheels {
            let (t, n) = (u[w.tangential_col], u[w.normal_col]);
            if mu * n - t.abs() <= ACTIVE * (mu * n.abs() + t.abs()) {
                level.push((w.tangential_col, w.normal_col, t.signum()));
            } else {
                below.push((w.tangential_col, w.normal_col));
            }
        }
        let wheels = problem
            .wheels
            .iter()
            .map(|w| (w.normal_col, w.tangential_col, w.lateral_col))
            .collect();
        Some(ActiveSet {
            u,
            mu,
            held,
            free,
            level,
            below,
            wheels,
        })
    }

    /// The optimum of `reduced` (the next linearisation's `M U = R`) on this active set: its
    /// unknowns `U`, or `None` where the system is not square and regular there, the
    /// iterations do not settle, or a row left inactive is violated at the answer.
    pub(crate) fn solve(&self, reduced: &ReducedSystem) -> Option<Vec<f64>> {
        let nu = self.u.len();
        let m = reduced.rows();
        if reduced.cols() != nu {
            return None;
        }
        let mut u = self.u.clone();
        // The held columns keep their value and the level wheels' tractions are `sign mu N`:
        // what is left unknown is the other columns and `mu`, `m` of them where the system is
        // square (dependent equilibrium rows, a loop's, leave it to the tangent problem).
        const KNOWN: usize = usize::MAX;
        let mut index = vec![0; nu];
        for &(c, sign, value) in &self.held {
            index[c] = KNOWN;
            u[c] = sign * value;
        }
        for &(t, _, _) in &self.level {
            if index[t] == KNOWN {
                return None;
            }
            index[t] = KNOWN;
        }
        let mut k = 0;
        for i in index.iter_mut().filter(|i| **i != KNOWN) {
            *i = k;
            k += 1;
        }
        let n = k + 1;
        if n != m {
            return None;
        }
        let mut a = vec![0.0; m * nu];
        for (i, row) in a.chunks_exact_mut(nu).enumerate() {
            for &(c, v) in reduced.row(i) {
                row[c] += v;
            }
        }
        // The Jacobian at the previous optimum over the unknown columns and `mu`.
        let mut lu = vec![0.0; n * n];
        for (row, j) in a.chunks_exact(nu).zip(lu.chunks_exact_mut(n)) {
            for (c, &v) in row.iter().enumerate() {
                if index[c] != KNOWN {
                    j[index[c]] += v;
                }
            }
            for &(t, nc, sign) in &self.level {
                if index[nc] != KNOWN {
                    j[index[nc]] += row[t] * sign * self.mu;
                }
                j[k] += row[t] * sign * self.u[nc];
            }
        }
        let pivots = lu_factor(&mut lu, n)?;
        let mut mu = self.mu;
        let traction = |u: &mut [f64], mu: f64| {
            for &(t, nc, sign) in &self.level {
                u[t] = sign * mu * u[nc];
            }
        };
        traction(&mut u, mu);
        let mut step = vec![0.0; n];
        let scale = u.iter().fold(1e-12f64, |a, v| a.max(v.abs()));
        for _ in 0..ITERATIONS {
            for ((r, row), rhs) in step.iter_mut().zip(a.chunks_exact(nu)).zip(reduced.r()) {
                *r = row.iter().zip(&u).map(|(a, x)| a * x).sum::<f64>() - rhs;
            }
            lu_solve(&lu, &pivots, &mut step);
            if !step.iter().all(|v| v.is_finite()) {
                return None;
            }
            for (x, i) in u.iter_mut().zip(&index) {
                if *i != KNOWN {
                    *x -= step[*i];
                }
            }
            mu -= step[k];
            traction(&mut u, mu);
            let size = step[..k].iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if size <= CONVERGED * scale && step[k].abs() <= CONVERGED * mu.abs() {
                return self.holds(&u, mu).then_some(u);
            }
        }
        None
    }

    /// Whether the rows left inactive still hold at `(u, mu)` (to the rounding of the rows
    /// held active), so that the active set is the optimum's.
    fn holds(&self, u: &[f64], mu: f64) -> bool {
        mu > 0.0
            && self
                .free
                .iter()
                .all(|&(c, sign, bound)| sign * u[c] <= bound + ACTIVE * (1.0 + bound.abs()))
            && self.below.iter().all(|&(t, nc)| {
                u[nc] > 0.0 && u[t].abs() <= mu * u[nc] * (1.0 + ACTIVE) + ACTIVE * u[nc]
            })
    }

    /// The contact forces of `u`, as [`crate::run`]'s re-linearisations start from them:
    /// per wheel its normal and tangential forces, and its lateral one where it has one.
    pub(crate) fn contact_forces(&self, u: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(3 * self.wheels.len());
        for &(n, t, l) in &self.wheels {
            out.push(u[n]);
            out.push(u[t]);
            if let Some(l) = l {
                out.push(u[l]);
            }
        }
        out
    }
}

/// LU factorisation with partial pivoting of the row-major `n x n` matrix `a`, in place; the
/// row chosen at each step, or `None` where a pivot is negligible against its column (a
/// singular system). Hand-written for these 20-odd unknowns: faer's column-pivoted QR and its
/// solves cost about 200,000 instructions per step on the rocker-bogie (callgrind), more than
/// the LPs the step replaces; this is about a tenth of it.
fn lu_factor(a: &mut [f64], n: usize) -> Option<Vec<usize>> {
    let size = a.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    let mut pivots = Vec::with_capacity(n);
    for k in 0..n {
        let p = (k..n).max_by(|&i, &j| a[i * n + k].abs().total_cmp(&a[j * n + k].abs()))?;
        if !(a[p * n + k].abs() > 1e-13 * size) {
            return None;
        }
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
        }
        pivots.push(p);
        let (top, below) = a.split_at_mut((k + 1) * n);
        let row_k = &top[k * n..];
        let pivot = row_k[k];
        for row in below.chunks_exact_mut(n) {
            let f = row[k] / pivot;
            row[k] = f;
            if f != 0.0 {
                for (x, r) in row[k + 1..].iter_mut().zip(&row_k[k + 1..]) {
                    *x -= f * r;
                }
            }
        }
    }
    Some(pivots)
}

/// Solves `A x = b` in place with the factors of [`lu_factor`].
fn lu_solve(lu: &[f64], pivots: &[usize], b: &mut [f64]) {
    let n = pivots.len();
    for (k, &p) in pivots.iter().enumerate() {
        b.swap(k, p);
    }
    for (i, row) in lu.chunks_exact(n).enumerate() {
        let v: f64 = row[..i].iter().zip(&b[..i]).map(|(l, x)| l * x).sum();
        b[i] -= v;
    }
    for (i, row) in lu.chunks_exact(n).enumerate().rev() {
        let v: f64 = row[i + 1..]
            .iter()
            .zip(&b[i + 1..])
            .map(|(u, x)| u * x)
            .sum();
        b[i] = (b[i] - v) / row[i];
    }
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::{lu_factor, lu_solve};

    #[test]
    fn the_lu_solves_square_systems_and_refuses_singular_ones() {
        // A deterministic pseudo-random 21 x 21 system with a known solution.
        let n = 21;
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let a: Vec<f64> = (0..n * n).map(|_| next()).collect();
        let x: Vec<f64> = (0..n).map(|_| next()).collect();
        let mut b: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| a[i * n + j] * x[j]).sum())
            .collect();
        let mut lu = a.clone();
        let pivots = lu_factor(&mut lu, n).expect("a random matrix is regular");
        lu_solve(&lu, &pivots, &mut b);
        for (got, want) in b.iter().zip(&x) {
            assert!((got - want).abs() < 1e-10, "{got} against {want}");
        }
        // Two equal rows: singular.
        let mut singular = a;
        let (first, rest) = singular.split_at_mut(n);
        rest[..n].copy_from_slice(first);
        assert!(lu_factor(&mut singular, n).is_none());
    }
}
