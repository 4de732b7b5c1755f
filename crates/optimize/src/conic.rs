//! A small dense conic program and its solution with clarabel; clarabel's types stay here.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT,
    SolverStatus, SupportedConeT, ZeroConeT,
};

/// `min 1/2 x'Px + q'x` subject to linear inequalities, equalities and second-order cones.
#[derive(Debug, Clone, Default)]
pub struct ConicProgram {
    /// Number of variables.
    pub n: usize,
    /// Linear objective.
    pub q: Vec<f64>,
    /// Dense quadratic term (upper triangle is used), if any.
    pub p: Option<Vec<Vec<f64>>>,
    /// `a · x = b`.
    pub equalities: Vec<(Vec<f64>, f64)>,
    /// `a · x <= b`.
    pub inequalities: Vec<(Vec<f64>, f64)>,
    /// Cones `||(a1 x - b1, a2 x - b2)|| <= a0 x - b0`... written as three affine rows `(a, b)`
    /// meaning `b_k - a_k · x` for k = 0 (the bound), 1, 2.
    pub cones: Vec<[(Vec<f64>, f64); 3]>,
}

/// What clarabel said. The "almost" outcomes (reduced accuracy) are kept apart: a point from
/// them is usable but certifies nothing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConicStatus {
    /// Optimal to full accuracy.
    Solved,
    /// Optimal to reduced accuracy only.
    AlmostSolved,
    /// No feasible point (with a certificate).
    Infeasible,
    /// Probably no feasible point (a certificate of reduced accuracy).
    AlmostInfeasible,
    /// Unbounded objective.
    Unbounded,
    /// Anything else (iteration limit, numerical trouble).
    Failed,
}

/// Solution.
#[derive(Debug, Clone)]
pub struct ConicSolution {
    /// Status.
    pub status: ConicStatus,
    /// Primal point.
    pub x: Vec<f64>,
    /// Objective value.
    pub objective: f64,
    /// Dual values of the inequalities, in order.
    pub inequality_duals: Vec<f64>,
    /// Interior-point iterations.
    pub iterations: u32,
}

impl ConicStatus {
    /// True when the solution has a usable point (solved, possibly to reduced accuracy).
    pub fn has_point(self) -> bool {
        matches!(self, ConicStatus::Solved | ConicStatus::AlmostSolved)
    }
}

impl ConicProgram {
    /// A program over `n` variables minimising `q · x`.
    pub fn new(n: usize, q: Vec<f64>) -> Self {
        ConicProgram {
            n,
            q,
            ..Default::default()
        }
    }

    /// Solves with clarabel.
    pub fn solve(&self) -> ConicSolution {
        let failed = |n: usize| ConicSolution {
            status: ConicStatus::Failed,
            x: vec![f64::NAN; n],
            objective: f64::NAN,
            inequality_duals: Vec::new(),
            iterations: 0,
        };
        let finite = |rows: &[(Vec<f64>, f64)]| {
            rows.iter()
                .all(|(a, b)| b.is_finite() && a.iter().all(|x| x.is_finite()))
        };
        if !(finite(&self.equalities)
            && finite(&self.inequalities)
            && self.cones.iter().all(|c| finite(c))
            && self.q.iter().all(|x| x.is_finite()))
        {
            return failed(self.n);
        }
        let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
        let mut b = Vec::new();
        let mut r = 0;
        let push = |a: &[f64],
                    bi: f64,
                    rows: &mut Vec<usize>,
                    cols: &mut Vec<usize>,
                    vals: &mut Vec<f64>,
                    b: &mut Vec<f64>,
                    r: &mut usize| {
            for (j, &v) in a.iter().enumerate() {
                if v != 0.0 {
                    rows.push(*r);
                    cols.push(j);
                    vals.push(v);
                }
            }
            b.push(bi);
            *r += 1;
        };
        for (a, bi) in &self.equalities {
            push(a, *bi, &mut rows, &mut cols, &mut vals, &mut b, &mut r);
        }
        for (a, bi) in &self.inequalities {
            push(a, *bi, &mut rows, &mut cols, &mut vals, &mut b, &mut r);
        }
        for cone in &self.cones {
            for (a, bi) in cone {
                push(a, *bi, &mut rows, &mut cols, &mut vals, &mut b, &mut r);
            }
        }
        let a = CscMatrix::new_from_triplets(r, self.n, rows, cols, vals);
        let p = match &self.p {
            None => CscMatrix::zeros((self.n, self.n)),
            Some(p) => {
                let (mut pr, mut pc, mut pv) = (Vec::new(), Vec::new(), Vec::new());
                for (i, row) in p.iter().enumerate() {
                    for (j, &v) in row.iter().enumerate() {
                        if j >= i && v != 0.0 {
                            pr.push(i);
                            pc.push(j);
                            pv.push(v);
                        }
                    }
                }
                CscMatrix::new_from_triplets(self.n, self.n, pr, pc, pv)
            }
        };
        let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
        if !self.equalities.is_empty() {
            cones.push(ZeroConeT(self.equalities.len()));
        }
        if !self.inequalities.is_empty() {
            cones.push(NonnegativeConeT(self.inequalities.len()));
        }
        for _ in &self.cones {
            cones.push(SecondOrderConeT(3));
        }
        let Ok(settings) = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(200)
            .build()
        else {
            return failed(self.n);
        };
        let Ok(mut solver) = DefaultSolver::new(&p, &self.q, &a, &b, &cones, settings) else {
            return failed(self.n);
        };
        solver.solve();
        let sol = &solver.solution;
        let status = match sol.status {
            SolverStatus::Solved => ConicStatus::Solved,
            SolverStatus::AlmostSolved => ConicStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible => ConicStatus::Infeasible,
            SolverStatus::AlmostPrimalInfeasible => ConicStatus::AlmostInfeasible,
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                ConicStatus::Unbounded
            }
            _ => ConicStatus::Failed,
        };
        let ne = self.equalities.len();
        let ni = self.inequalities.len();
        ConicSolution {
            status,
            x: sol.x.clone(),
            objective: sol.obj_val,
            inequality_duals: sol
                .z
                .get(ne..ne + ni)
                .map(<[f64]>::to_vec)
                .unwrap_or_default(),
            iterations: sol.iterations,
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_small_lp_and_detects_infeasibility() {
        // min -x - y s.t. x + 2y <= 4, 3x + y <= 6, x, y >= 0  -> (1.6, 1.2)
        let mut lp = ConicProgram::new(2, vec![-1.0, -1.0]);
        lp.inequalities = vec![
            (vec![1.0, 2.0], 4.0),
            (vec![3.0, 1.0], 6.0),
            (vec![-1.0, 0.0], 0.0),
            (vec![0.0, -1.0], 0.0),
        ];
        let s = lp.solve();
        assert_eq!(s.status, ConicStatus::Solved);
        assert!((s.x[0] - 1.6).abs() < 1e-6 && (s.x[1] - 1.2).abs() < 1e-6);
        lp.inequalities.push((vec![-1.0, -1.0], -10.0));
        assert_eq!(lp.solve().status, ConicStatus::Infeasible);
    }

    #[test]
    fn solves_a_second_order_cone() {
        // min t s.t. ||(x - 3, y - 4)|| <= t  -> t = 0 at (3,4); add x = 0, y = 0 -> t = 5.
        let mut p = ConicProgram::new(3, vec![0.0, 0.0, 1.0]);
        p.equalities = vec![(vec![1.0, 0.0, 0.0], 0.0), (vec![0.0, 1.0, 0.0], 0.0)];
        p.cones = vec![[
            (vec![0.0, 0.0, -1.0], 0.0),
            (vec![-1.0, 0.0, 0.0], -3.0),
            (vec![0.0, -1.0, 0.0], -4.0),
        ]];
        let s = p.solve();
        assert_eq!(s.status, ConicStatus::Solved);
        assert!((s.objective - 5.0).abs() < 1e-6, "{}", s.objective);
    }
}
