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
