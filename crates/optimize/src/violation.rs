//! The least-violation program: the point that violates the constraints least, relatively.
//!
//! `min t` subject to `a_c · z - b_c <= t scale_c` for every constraint `c`: its optimum is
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
pub fn least_violation(problem: &Problem) -> Option<LeastViolation> {
    let d = problem.dim;
    let mut q = vec![0.0; d + 1];
    q[d] = 1.0;
    let mut lp = ConicProgram::new(d + 1, q);
    for c in &problem.constraints {
        let mut a = c.a.clone();
        a.push(-c.scale.max(1e-12));
        lp.inequalities.push((a, c.b));
    }
    // Keep the program bounded: a box on z, and t >= -1 (a margin of the whole scale is plenty).
    for k in 0..d {
        for s in [1.0, -1.0] {
            let mut a = vec![0.0; d + 1];
            a[k] = s;
            lp.inequalities.push((a, crate::stages::Z_BOX));
        }
    }
    let mut floor = vec![0.0; d + 1];
    floor[d] = -1.0;
    lp.inequalities.push((floor, 1.0));
    let sol = lp.solve();
    if !sol.status.has_point() || sol.x.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let binding = problem
        .constraints
        .iter()
        .zip(&sol.inequality_duals)
        .filter(|&(_, &dual)| dual > 1e-7)
        .map(|(c, _)| c.name.clone())
        .collect();
    Some(LeastViolation {
        z: sol.x[..d].to_vec(),
        violation: sol.x[d],
        binding,
        status: sol.status,
    })
}
