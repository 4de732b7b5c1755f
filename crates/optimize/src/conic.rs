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
    /// Dual values of the cones' rows, three per cone, in order (in the cone: the first is at
    /// least the length of the other two).
    pub cone_duals: Vec<f64>,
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
        if !self.is_finite() {
            return failed(self.n);
        }
        let data = self.assemble();
        let Some(mut solver) = self.built_solver(&data, false) else {
            return failed(self.n);
        };
        solver.solve();
        self.read(&solver)
    }

    /// A clarabel solver for this program's `data`; `updatable` turns off what forbids data
    /// updates. `None` when clarabel refuses the data.
    fn built_solver(&self, data: &Assembled, updatable: bool) -> Option<DefaultSolver<f64>> {
        DefaultSolver::new(
            &data.p,
            &self.q,
            &data.a,
            &data.b,
            &data.cones,
            settings(updatable)?,
        )
        .ok()
    }

    fn is_finite(&self) -> bool {
        let finite = |rows: &[(Vec<f64>, f64)]| {
            rows.iter()
                .all(|(a, b)| b.is_finite() && a.iter().all(|x| x.is_finite()))
        };
        finite(&self.equalities)
            && finite(&self.inequalities)
            && self.cones.iter().all(|c| finite(c))
            && self.q.iter().all(|x| x.is_finite())
            && self.p.iter().flatten().flatten().all(|x| x.is_finite())
    }

    /// The shape that decides whether a built solver can take this program's data.
    fn shape(&self) -> Shape {
        Shape {
            n: self.n,
            equalities: self.equalities.len(),
            inequalities: self.inequalities.len(),
            cones: self.cones.len(),
            quadratic: self.p.is_some(),
        }
    }

    /// The rows of the constraint matrix in clarabel's order: equalities, inequalities, cones.
    fn rows(&self) -> impl Iterator<Item = &(Vec<f64>, f64)> {
        self.equalities
            .iter()
            .chain(&self.inequalities)
            .chain(self.cones.iter().flatten())
    }

    /// The values of `A` and `P` (upper triangle) on the sparsity pattern of `a` and `p`, for a
    /// solver built on them; `None` when this program has a nonzero outside the pattern.
    fn values_on(&self, a: &CscMatrix<f64>, p: &CscMatrix<f64>) -> Option<(Vec<f64>, Vec<f64>)> {
        let rows: Vec<&Vec<f64>> = self.rows().map(|(r, _)| r).collect();
        let at = |i: usize, j: usize| rows.get(i).and_then(|r| r.get(j)).copied().unwrap_or(0.0);
        let on = |m: &CscMatrix<f64>, value: &dyn Fn(usize, usize) -> f64| {
            let mut values = Vec::with_capacity(m.nzval.len());
            for j in 0..m.n {
                for &i in &m.rowval[m.colptr[j]..m.colptr[j + 1]] {
                    values.push(value(i, j));
                }
            }
            values
        };
        let a_values = on(a, &at);
        let nonzeros = rows
            .iter()
            .map(|r| r.iter().take(self.n).filter(|&&v| v != 0.0).count())
            .sum::<usize>();
        if a_values.iter().filter(|&&v| v != 0.0).count() != nonzeros {
            return None;
        }
        let p_values = match &self.p {
            None => Vec::new(),
            Some(dense) => {
                let pij = |i: usize, j: usize| dense.get(i).and_then(|r| r.get(j)).copied();
                let values = on(p, &|i, j| pij(i, j).unwrap_or(0.0));
                let upper = (0..self.n)
                    .flat_map(|i| (i..self.n).map(move |j| (i, j)))
                    .filter(|&(i, j)| pij(i, j).is_some_and(|v| v != 0.0))
                    .count();
                if values.iter().filter(|&&v| v != 0.0).count() != upper {
                    return None;
                }
                values
            }
        };
        Some((a_values, p_values))
    }

    /// clarabel's data, the explicit zeros dropped.
    fn assemble(&self) -> Assembled {
        let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
        let mut b = Vec::new();
        for (r, (a, bi)) in self.rows().enumerate() {
            for (j, &v) in a.iter().enumerate().take(self.n) {
                if v != 0.0 {
                    rows.push(r);
                    cols.push(j);
                    vals.push(v);
                }
            }
            b.push(*bi);
        }
        let a = CscMatrix::new_from_triplets(b.len(), self.n, rows, cols, vals);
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
        Assembled { p, a, b, cones }
    }

    /// The solution of a solver that has run on this program.
    fn read(&self, solver: &DefaultSolver<f64>) -> ConicSolution {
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
            cone_duals: sol
                .z
                .get(ne + ni..)
                .map(<[f64]>::to_vec)
                .unwrap_or_default(),
        }
    }
}

fn failed(n: usize) -> ConicSolution {
    ConicSolution {
        status: ConicStatus::Failed,
        x: vec![f64::NAN; n],
        objective: f64::NAN,
        inequality_duals: Vec::new(),
        cone_duals: Vec::new(),
    }
}

/// clarabel's settings; `updatable` turns off what forbids data updates (presolve and the
/// dropping of explicit zeros).
fn settings(updatable: bool) -> Option<clarabel::solver::DefaultSettings<f64>> {
    let mut builder = DefaultSettingsBuilder::default();
    builder.verbose(false).max_iter(200);
    if updatable {
        builder.presolve_enable(false).input_sparse_dropzeros(false);
    }
    builder.build().ok()
}

/// A program's data as clarabel takes it.
struct Assembled {
    p: CscMatrix<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Shape {
    n: usize,
    equalities: usize,
    inequalities: usize,
    cones: usize,
    quadratic: bool,
}

/// A built solver, the shape and the sparsity pattern (unscaled) of its program.
struct Built {
    shape: Shape,
    a: CscMatrix<f64>,
    p: CscMatrix<f64>,
    solver: DefaultSolver<f64>,
}

/// A clarabel solver built once and given new data for each program of the same shape whose
/// nonzeros fall on the first one's sparsity pattern (the Dinkelbach steps of one torque
/// problem change only coefficients): the KKT allocation, its ordering and the equilibration
/// are done once. Any other program builds a new solver.
#[derive(Default)]
pub struct ConicSession {
    built: Option<Built>,
    /// Programs solved on a solver built for an earlier one.
    pub reused: usize,
}

impl std::fmt::Debug for ConicSession {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ConicSession")
            .field("built", &self.built.as_ref().map(|b| b.shape))
            .field("reused", &self.reused)
            .finish()
    }
}

impl ConicSession {
    /// Forgets the built solver (the next program builds one).
    pub fn clear(&mut self) {
        self.built = None;
    }

    /// Solves `program`, on the built solver when it has the same shape.
    pub fn solve(&mut self, program: &ConicProgram) -> ConicSolution {
        if !program.is_finite() {
            return failed(program.n);
        }
        let shape = program.shape();
        if let Some(built) = &mut self.built
            && built.shape == shape
            && let Some((a, p)) = program.values_on(&built.a, &built.p)
        {
            let b: Vec<f64> = program.rows().map(|(_, b)| *b).collect();
            let solver = &mut built.solver;
            let updated = solver
                .update_P(&p)
                .and_then(|()| solver.update_q(&program.q))
                .and_then(|()| solver.update_A(&a))
                .and_then(|()| solver.update_b(&b));
            if updated.is_ok() {
                self.reused += 1;
                solver.solve();
                return program.read(solver);
            }
        }
        self.built = None;
        let data = program.assemble();
        let Some(mut solver) = program.built_solver(&data, true) else {
            return failed(program.n);
        };
        solver.solve();
        let solution = program.read(&solver);
        self.built = Some(Built {
            shape,
            a: data.a,
            p: data.p,
            solver,
        });
        solution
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

    /// A cone program of the exact stage's kind: `min s` subject to
    /// `||(x - c, y)|| <= mu (1 + x) + s`, `x, y` in a box; `mu` moves, as at each Dinkelbach
    /// step.
    fn level(mu: f64, c: f64) -> ConicProgram {
        let mut p = ConicProgram::new(3, vec![0.0, 0.0, 1.0]);
        p.inequalities = vec![
            (vec![1.0, 0.0, 0.0], 2.0),
            (vec![-1.0, 0.0, 0.0], 0.5),
            (vec![0.0, 1.0, 0.0], 2.0),
            (vec![0.0, -1.0, 0.0], 2.0),
            (vec![0.0, 0.0, -1.0], 10.0),
        ];
        p.cones = vec![[
            (vec![-mu, 0.0, -1.0], mu),
            (vec![-1.0, 0.0, 0.0], -c),
            (vec![0.0, -1.0, 0.0], 0.0),
        ]];
        p
    }

    #[test]
    fn a_session_reuses_its_solver_and_agrees_with_cold_solves() {
        let mut session = ConicSession::default();
        for (k, mu) in [0.5, 0.4, 0.3, 0.25, 0.0, 0.6].into_iter().enumerate() {
            let program = level(mu, 1.5);
            let cold = program.solve();
            let warm = session.solve(&program);
            assert_eq!(
                (warm.status, cold.status),
                (ConicStatus::Solved, ConicStatus::Solved)
            );
            assert!(
                (warm.objective - cold.objective).abs() < 1e-7,
                "mu = {mu}: {} against {}",
                warm.objective,
                cold.objective
            );
            // The first builds; mu = 0 leaves a pattern entry zero, still the same solver.
            assert_eq!(session.reused, k);
        }
        // A nonzero off the pattern (the cone's y row gains an x term) builds a new solver.
        let mut other = level(0.5, 1.5);
        other.cones[0][2].0[0] = 0.3;
        let warm = session.solve(&other);
        assert_eq!(session.reused, 5);
        assert!((warm.objective - other.solve().objective).abs() < 1e-7);
        // Another shape too; and a program that is not finite fails without touching it.
        let mut smaller = level(0.5, 1.5);
        smaller.inequalities.pop();
        assert_eq!(session.solve(&smaller).status, ConicStatus::Solved);
        assert_eq!(session.reused, 5);
        let mut bad = level(0.5, 1.5);
        bad.q[2] = f64::NAN;
        assert_eq!(session.solve(&bad).status, ConicStatus::Failed);
    }
}
