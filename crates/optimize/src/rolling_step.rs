//! The rolling-resistance iteration's Newton step solved on the active set of the previous
//! linearisation's optimum, in the original unknowns, instead of as a torque problem of its
//! own with its LPs.
//!
//! A rolling torque `r_i = rho_i N_i + c_i` enters the reduced system `M U = R` through one
//! vector per wheel: `M(rho)` differs from `M(0)` by `-rho_i g_i` in the normal force's column
//! and `R(c)` from `R(0)` by `c_i g_i`, so that the system reads `M(0) U - sum_i g_i r_i =
//! R(0)`. The first linearisation (no resistance) gives `M(0)`, the tangent one `M_t`, and
//! their difference `g_i`. Where the exact Hertz-Foeppl torque `r_i = base_i N_i^1.5` keeps the
//! first optimum's active rows (the usual case: the rolling torque moves the normal forces by
//! about 1e-3 of themselves), its optimum solves
//!
//! ```text
//! M(0) U - sum_i g_i base_i N_i^1.5 = R(0),   held limits at their values,   T_i = sign_i mu N_i
//! ```
//!
//! in the columns left unknown and `mu`, which chord iterations on the tangent's Jacobian
//! solve to rounding. The answer is only where the next secant linearisation is made (which
//! then has it as its optimum, so the exact stage certifies it without a Dinkelbach LP): the
//! next linearisation is a torque problem of its own, solved and certified by the chain, and
//! a step whose active set does not hold (an inactive row violated) is refused, for the
//! caller to take the tangent linearisation as a problem of its own.

use crate::problem::Problem;
use quasistatic_statics::ReducedSystem;

/// Slack, relative to a row's scale, within which a row is active at the previous optimum.
const ACTIVE: f64 = 1e-9;

/// Chord iterations at most.
const ITERATIONS: usize = 8;

/// Relative step size at which the chord iterations stop.
const CONVERGED: f64 = 1e-10;

/// A column of `U` that the step does not solve for (held, or a level wheel's traction).
const KNOWN: usize = usize::MAX;

/// The columns of the step's square system (see [`ActiveSet::layout`]).
struct Layout {
    /// Per column of `U`, its place among the unknowns, or [`KNOWN`].
    index: Vec<usize>,
    /// Per column, the level wheel whose traction it is.
    level_of: Vec<Option<usize>>,
    /// Per column, the rolling contact whose normal force it is.
    rolling_of: Vec<Option<usize>>,
    /// The number of unknown columns (`mu` is the next unknown).
    k: usize,
}

/// The previous optimum and the rows active there, in the original unknowns `U`.
pub(crate) struct ActiveSet {
    /// The first linearisation's `M` (its sparse rows' starts and entries) and `R`.
    m0_start: Vec<usize>,
    m0: Vec<(usize, f64)>,
    r0: Vec<f64>,
    u: Vec<f64>,
    mu: f64,
    /// The columns of the active limits, held at their value: `(column, U[column])`.
    held: Vec<(usize, f64)>,
    /// Inactive limits, checked after the step: `(column, sign, true bound)`.
    free: Vec<(usize, f64, f64)>,
    /// Wheels at the level `mu`: `(tangential column, normal column, sign of the traction)`.
    level: Vec<(usize, usize, f64)>,
    /// Wheels below it, checked after the step: `(tangential column, normal column)`.
    below: Vec<(usize, usize)>,
}

impl ActiveSet {
    /// The rows active at `problem`'s optimum `z` (its unknowns `u`), with `reduced` its
    /// `M U = R` at no rolling resistance; `None` where the step does not apply: a friction
    /// cone (its active rows are not linear), an artificial bound of the LPs active, or an
    /// optimum of no slip.
    pub(crate) fn of(
        problem: &Problem,
        reduced: &ReducedSystem,
        z: &[f64],
        u: Vec<f64>,
    ) -> Option<ActiveSet> {
        let nw = problem.wheels.len();
        if (0..nw).any(|i| problem.uses_cone(i))
            || (!problem.coordinates_bounded
                && z.iter().any(|v| v.abs() > 0.5 * crate::stages::Z_BOX))
        {
            return None;
        }
        let mu = problem.objective(z);
        if reduced.cols() != u.len() || !(mu > 0.0 && mu.is_finite()) {
            return None;
        }
        let m0_start = reduced.row_start().to_vec();
        let m0 = reduced.entries().to_vec();
        let r0 = reduced.r().to_vec();
        let nc = problem.constraints.len();
        let (mut held, mut free) = (Vec::with_capacity(nc), Vec::with_capacity(nc));
        for c in &problem.constraints {
            if -c.excess(z) <= ACTIVE * c.scale.max(1e-12) {
                held.push((c.column, u[c.column]));
            } else {
                free.push((c.column, c.sign, c.bound));
            }
        }
        let (mut level, mut below) = (Vec::with_capacity(nw), Vec::with_capacity(nw));
        for w in &problem.wheels {
            let (t, n) = (u[w.tangential_col], u[w.normal_col]);
            if mu * n - t.abs() <= ACTIVE * (mu * n.abs() + t.abs()) {
                level.push((w.tangential_col, w.normal_col, t.signum()));
            } else {
                below.push((w.tangential_col, w.normal_col));
            }
        }
        Some(ActiveSet {
            m0_start,
            m0,
            r0,
            u,
            mu,
            held,
            free,
            level,
            below,
        })
    }

    /// The optimum with the exact Hertz-Foeppl torques on this active set, from the tangent
    /// linearisation's `M_t U = R_t` (`reduced`) and per rolling contact its normal force's
    /// column, its base and the tangent's `(rho, c)`: its unknowns `U`, or `None` where the
    /// system is not square and regular there, the tangent does not differ from the first
    /// linearisation by the rolling torques alone, the iterations do not settle, or a row left
    /// inactive is violated at the answer.
    pub(crate) fn solve(
        &self,
        reduced: &ReducedSystem,
        rolling: &[(usize, f64, f64, f64)],
    ) -> Option<Vec<f64>> {
        let nu = self.u.len();
        let m = reduced.rows();
        if reduced.cols() != nu
            || reduced.row_start() != self.m0_start.as_slice()
            || m != self.r0.len()
            || rolling.is_empty()
        {
            return None;
        }
        let nr = rolling.len();
        let mut u = self.u.clone();
        let Layout {
            index,
            level_of,
            rolling_of,
            k,
        } = self.layout(nu, rolling)?;
        for &(c, value) in &self.held {
            u[c] = value;
        }
        let n = k + 1;
        if n != m {
            return None;
        }
        // g_i, row by row (the tangent's rolling coefficients over the first's, none), and
        // the Jacobian at the previous optimum over the unknown columns and `mu`.
        let mut g = vec![0.0; m * nr];
        let mut lu = vec![0.0; n * n];
        let (start, entries) = (reduced.row_start(), reduced.entries());
        for i in 0..m {
            let gi = &mut g[i * nr..(i + 1) * nr];
            for (&(c0, v0), &(c, v)) in self.m0[start[i]..start[i + 1]]
                .iter()
                .zip(&entries[start[i]..start[i + 1]])
            {
                if c0 != c {
                    return None;
                }
                if let Some(r) = rolling_of[c] {
                    gi[r] += (v0 - v) / rolling[r].2;
                }
                let j = &mut lu[i * n..(i + 1) * n];
                if index[c] != KNOWN {
                    j[index[c]] += v;
                } else if let Some(l) = level_of[c] {
                    let (_, nc, sign) = self.level[l];
                    if index[nc] != KNOWN {
                        j[index[nc]] += v * sign * self.mu;
                    }
                    j[k] += v * sign * self.u[nc];
                }
            }
        }
        // The constants must have moved by `sum c_i g_i` and nothing else.
        let size = self.r0.iter().fold(1e-12f64, |s, v| s.max(v.abs()));
        let consistent = g.chunks_exact(nr).enumerate().all(|(i, gi)| {
            let moved: f64 = gi.iter().zip(rolling).map(|(x, r)| x * r.3).sum();
            (reduced.r()[i] - self.r0[i] - moved).abs() <= 1e-9 * size
        });
        if !consistent {
            return None;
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
        // Per rolling contact, the tangent's torque less the exact one at the current forces.
        let mut excess = vec![0.0; nr];
        for _ in 0..ITERATIONS {
            for (e, &(col, base, rho, c)) in excess.iter_mut().zip(rolling) {
                let f = u[col];
                if !(f > 0.0) {
                    return None;
                }
                *e = rho * f + c - base * f * f.sqrt();
            }
            for (i, r) in step.iter_mut().enumerate() {
                let tangent: f64 = entries[start[i]..start[i + 1]]
                    .iter()
                    .map(|&(c, a)| a * u[c])
                    .sum();
                let gi = &g[i * nr..(i + 1) * nr];
                let rolled: f64 = gi.iter().zip(&excess).map(|(g, e)| g * e).sum();
                *r = tangent - reduced.r()[i] + rolled;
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

    /// Which columns of `U` stay unknown (the square system's order) and which are a level
    /// wheel's traction or a rolling contact's normal force; `None` where a traction is also
    /// held or a rolling coefficient is not positive.
    fn layout(&self, nu: usize, rolling: &[(usize, f64, f64, f64)]) -> Option<Layout> {
        // The held columns keep their value and the level wheels' tractions are `sign mu N`:
        // what is left unknown is the other columns and `mu`, `m` of them where the system is
        // square (dependent equilibrium rows, a loop's, leave it to the tangent problem).
        let mut index = vec![0; nu];
        for &(c, _) in &self.held {
            index[c] = KNOWN;
        }
        let mut level_of = vec![None; nu];
        for (l, &(t, _, _)) in self.level.iter().enumerate() {
            if index[t] == KNOWN {
                return None;
            }
            index[t] = KNOWN;
            level_of[t] = Some(l);
        }
        let mut rolling_of = vec![None; nu];
        for (r, &(col, _, rho, _)) in rolling.iter().enumerate() {
            if !(rho > 0.0) || col >= nu {
                return None;
            }
            rolling_of[col] = Some(r);
        }
        let mut k = 0;
        for i in index.iter_mut().filter(|i| **i != KNOWN) {
            *i = k;
            k += 1;
        }
        Some(Layout {
            index,
            level_of,
            rolling_of,
            k,
        })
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
}

/// LU factorisation with partial pivoting of the row-major `n x n` matrix `a`, in place; the
/// row chosen at each step, or `None` where a pivot is negligible against the largest entry
/// (a singular system). Hand-written for these 15-odd unknowns: faer's column-pivoted QR and
/// its solves cost about 200,000 instructions per step on the rocker-bogie (callgrind), more
/// than the LPs the step replaces; this is about a tenth of it.
fn lu_factor(a: &mut [f64], n: usize) -> Option<Vec<usize>> {
    let size = a.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    let mut pivots = Vec::with_capacity(n);
    for k in 0..n {
        let (mut p, mut best) = (k, a[k * n + k].abs());
        for i in k + 1..n {
            let v = a[i * n + k].abs();
            if v > best {
                (p, best) = (i, v);
            }
        }
        if !(best > 1e-13 * size) {
            return None;
        }
        if p != k {
            let (upper, lower) = a.split_at_mut(p * n);
            upper[k * n..(k + 1) * n].swap_with_slice(&mut lower[..n]);
        }
        pivots.push(p);
        let (top, below) = a.split_at_mut((k + 1) * n);
        let row_k = &top[k * n + k..];
        let inverse = 1.0 / row_k[0];
        for row in below.chunks_exact_mut(n) {
            let f = row[k] * inverse;
            row[k] = f;
            if f != 0.0 {
                for (x, r) in row[k + 1..].iter_mut().zip(&row_k[1..]) {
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
