//! The least-violation program: the point that violates the constraints least, relatively.
//!
//! `min t` subject to `(a_c · z - b_c) / |a_c| <= t` for every constraint `c`: its optimum is
//! negative when the constraints admit a point with a uniform margin (the point is then the
//! most interior one), zero on the boundary, and positive, with the binding constraints as the
//! cause, when no point satisfies them all.

use crate::conic::{ConicProgram, ConicStatus};
use crate::problem::Problem;

/// The least-violation point of a problem.
#[derive(Debug, Clone)]
pub struct LeastViolation {
    /// The point.
    pub z: Vec<f64>,
    /// Its largest relative violation (negative: a margin; positive: infeasible).
    pub violation: f64,
    /// The constraints that bind at it (positive dual values).
    pub binding: Vec<String>,
    /// How the LP ended (solved, or solved to reduced accuracy only).
    pub status: ConicStatus,
}

/// Solves the least-violation program of `problem`; `None` when the solver gives no point.
///
/// The program is solved over rows normalised to unit length (`t` is then a distance in `z`),
/// which stays well conditioned when a limit is tiny or a spring huge; the reported violation is
/// the largest relative one at the point found.
pub fn least_violation(problem: &Problem) -> Option<LeastViolation> {
    let d = problem.dim;
    let mut q = vec![0.0; d + 1];
    q[d] = 1.0;
    let mut lp = ConicProgram::new(d + 1, q);
    let mut rows = Vec::with_capacity(problem.constraints.len());
    let length_of = |a: &[f64]| a.iter().map(|x| x * x).sum::<f64>().sqrt();
    let longest = problem
        .constraints
        .iter()
        .map(|c| length_of(&c.a))
        .fold(0.0f64, f64::max);
    for (k, c) in problem.constraints.iter().enumerate() {
        let length = length_of(&c.a);
        // A row without a direction is a fact about the state, not about z; so is a row whose
        // direction is rounding noise (below 1e-9 of the longest row), which normalised would
        // give the LP a bound of 1e10 or more. Its violation still counts in the result below.
        if !(length > 1e-9 * longest) {
            continue;
        }
        let mut a: Vec<f64> = c.a.iter().map(|x| x / length).collect();
        a.push(-1.0);
        lp.inequalities.push((a, c.b / length));
        rows.push(k);
    }
    // Keep the program bounded: a box on z, and a floor on t (a margin of the box is plenty).
    for k in 0..d {
        for s in [1.0, -1.0] {
            let mut a = vec![0.0; d + 1];
            a[k] = s;
            lp.inequalities.push((a, crate::stages::Z_BOX));
        }
    }
    let mut floor = vec![0.0; d + 1];
    floor[d] = -1.0;
    lp.inequalities.push((floor, crate::stages::Z_BOX));
    let sol = lp.solve();
    if !sol.status.has_point() || sol.x[..d].iter().any(|x| !x.is_finite()) {
        return None;
    }
    let z = sol.x[..d].to_vec();
    let violation = problem
        .constraints
        .iter()
        .map(|c| (c.a.iter().zip(&z).map(|(a, x)| a * x).sum::<f64>() - c.b) / c.scale.max(1e-300))
        .fold(f64::NEG_INFINITY, f64::max);
    let binding = rows
        .iter()
        .zip(&sol.inequality_duals)
        .filter(|&(_, &dual)| dual > 1e-7)
        .map(|(&k, _)| problem.constraints[k].name.clone())
        .collect();
    Some(LeastViolation {
        z,
        violation: if violation.is_finite() {
            violation
        } else {
            0.0
        },
        binding,
        status: sol.status,
    })
}
