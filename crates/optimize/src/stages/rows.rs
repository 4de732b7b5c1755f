//! The rows and programs the LP-based stages share: the problem's constraints over `z`, the
//! artificial box that keeps an LP bounded when the torques do not bound `z`, and the level
//! program `ratio_i <= mu` of the exact, minimum-torque and slip-margin stages.

use crate::conic::ConicProgram;
use crate::problem::Problem;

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
pub(crate) fn box_rows(problem: &Problem, extra: usize, bound: f64) -> Vec<(Vec<f64>, f64)> {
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

/// Half-width of the artificial box on `z` when the torques do not bound the space.
pub(crate) const Z_BOX: f64 = 1e6;

/// Feasibility of `ratio_i <= mu` for all wheels: rows and cones over `(z, s)`.
/// `min s` subject to the constraints and `ratio_i <= mu` relaxed by `s * weights_i`
/// (no relaxation without weights), with `s >= s_lower` to keep the program bounded.
pub(crate) fn level_program(
    problem: &Problem,
    mu: f64,
    weights: Option<&[f64]>,
    s_lower: f64,
) -> ConicProgram {
    let n = problem.dim + 1;
    let mut q = vec![0.0; n];
    q[problem.dim] = 1.0;
    let mut p = ConicProgram::new(n, q);
    level_rows(problem, (mu, weights, s_lower), &mut p);
    p
}

/// Where [`level_rows`] writes the level program's rows: each solver's own storage.
pub(crate) trait LevelRows {
    /// The row `a . x <= b`.
    fn linear(&mut self, b: f64, a: &dyn Fn(usize) -> f64);
    /// The three rows of `b - a x` in the second-order cone (the bound first).
    fn cone(&mut self, b: [f64; 3], a: [&dyn Fn(usize) -> f64; 3]);
}

impl LevelRows for ConicProgram {
    fn linear(&mut self, b: f64, a: &dyn Fn(usize) -> f64) {
        self.inequalities.push(((0..self.n).map(a).collect(), b));
    }

    fn cone(&mut self, b: [f64; 3], a: [&dyn Fn(usize) -> f64; 3]) {
        let n = self.n;
        self.cones
            .push(std::array::from_fn(|j| ((0..n).map(a[j]).collect(), b[j])));
    }
}

/// The rows of [`level_program`] over `(z, s)`, in its order, for each solver to fill its
/// own storage with: first the linear rows `a . x <= b` (the
/// constraints, the artificial box where the torques do not bound `z`, `s >= s_lower`, and
/// `±T_i - mu N_i - w_i s <= 0` for each wheel without a friction cone), then per wheel with
/// one the three rows of `b - a x` in the cone (the bound
/// `mu N_i + w_i s`, `T_i`, `L_i`).
pub(crate) fn level_rows(
    problem: &Problem,
    (mu, weights, s_lower): (f64, Option<&[f64]>, f64),
    out: &mut impl LevelRows,
) {
    let d = problem.dim;
    let weight = |i: usize| weights.map_or(0.0, |w| w[i]);
    for c in &problem.constraints {
        out.linear(c.b, &|k| if k < d { c.a[k] } else { 0.0 });
    }
    if !problem.coordinates_bounded {
        for k in 0..d {
            for sign in [1.0, -1.0] {
                out.linear(Z_BOX, &|j| if j == k { sign } else { 0.0 });
            }
        }
    }
    out.linear(-s_lower, &|k| if k == d { -1.0 } else { 0.0 });
    for (i, w) in problem.wheels.iter().enumerate() {
        if problem.uses_cone(i) {
            continue;
        }
        let wi = weight(i);
        for sign in [1.0, -1.0] {
            out.linear(mu * w.normal.c0 - sign * w.tangential.c0, &|k| {
                if k < d {
                    sign * w.tangential.g[k] - mu * w.normal.g[k]
                } else {
                    -wi
                }
            });
        }
    }
    for (i, w) in problem.wheels.iter().enumerate() {
        if !problem.uses_cone(i) {
            continue;
        }
        let wi = weight(i);
        let bound = |k: usize| if k < d { -mu * w.normal.g[k] } else { -wi };
        let traction = |k: usize| if k < d { -w.tangential.g[k] } else { 0.0 };
        let side = |k: usize| match &w.lateral {
            Some(l) if k < d => -l.g[k],
            _ => 0.0,
        };
        let l0 = w.lateral.as_ref().map_or(0.0, |l| l.c0);
        out.cone(
            [mu * w.normal.c0, w.tangential.c0, l0],
            [&bound, &traction, &side],
        );
    }
}
