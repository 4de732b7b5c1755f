//! A dense primal-dual interior-point method for the exact stage's small cone programs: a
//! linear objective, linear inequalities and three-dimensional second-order cones (the
//! friction cones `||(T, L)|| <= mu N`), over a handful of variables.
//!
//! Hand-written because a measurement asked for it: on a 1,000-station Shrimp traversal,
//! clarabel's solves of these programs (about 7 variables, 30 rows, 2 cones) were half of the
//! run, most of it setup and sparse factorisations sized for programs a thousand times larger.
//! Here a step is one dense Householder triangularisation of the scaled `m x n` rows, and the
//! buffers are kept from program to program (the traversal: 3.19 to 2.09 billion
//! instructions with the other changes of its session).
//!
//! The method is the infeasible-start path-following one with Nesterov-Todd scaling and
//! Mehrotra's predictor-corrector (as in Vandenberghe's CVXOPT notes), on rows scaled to unit
//! length; the corrector's direction is refined against both rows of the KKT system. It
//! answers only when the primal residual ([`PRIMAL_TOLERANCE`], row by row), the dual one
//! ([`DUAL_TOLERANCE`]) and the duality gap ([`TOLERANCE`]) are all met; otherwise (an
//! iteration cap, a factorisation that fails, a program it does not take) it returns `None`
//! and the caller asks clarabel. Its answers certify nothing by themselves: the exact stage's
//! bounds are checked against the original unknowns ([`crate::certify`]).

#[cfg(test)]
use crate::conic::ConicProgram;
use crate::conic::{ConicSolution, ConicStatus};

/// The duality gap (absolute plus relative) at which a solve stops.
pub(crate) const TOLERANCE: f64 = 1e-9;

/// Relative dual feasibility at which a solve stops (clarabel's default): near the optimum
/// the large scaling lets it grow back by rounding, and the bounds the exact stage claims
/// are checked with their own multipliers (`crate::certify`), not with this residual.
const DUAL_TOLERANCE: f64 = 1e-8;

/// Relative primal feasibility, row by row, at which a solve stops: at the exact stage's
/// validity test (`VALID_TOLERANCE`, 1e-12 of a constraint's scale), so that the point
/// answered keeps the constraints nearly as a vertex from the dense LP does (a point 1e-9 out
/// could not be used where the start sits on a torque limit).
const PRIMAL_TOLERANCE: f64 = 1e-12;

/// Iteration cap: a solve takes 10-25 iterations; more means trouble (the caller falls back).
const MAX_ITERATIONS: usize = 60;

/// Refinement steps of the corrector's Newton direction (the predictor's only sets the
/// centring and the second-order term, and is not refined).
const REFINEMENTS: usize = 2;

/// Relative residual of a Newton direction below which it is not refined further.
const REFINED: f64 = 1e-14;

/// Fraction of the step to the cone's boundary that is taken.
const STEP_FRACTION: f64 = 0.99;

/// The solver and its buffers (kept from program to program).
#[derive(Debug, Default)]
pub(crate) struct ConeIpm {
    n: usize,
    /// False when a row given since [`ConeIpm::begin`] was zero, non-finite or out of order.
    valid: bool,
    /// Linear rows, then three rows per cone.
    ml: usize,
    nc: usize,
    /// Rows scaled to unit length (row-major, `m x n`), their right-hand sides, the factors.
    g: Vec<f64>,
    h: Vec<f64>,
    scale: Vec<f64>,
    c: Vec<f64>,
    x: Vec<f64>,
    s: Vec<f64>,
    z: Vec<f64>,
    rx: Vec<f64>,
    rz: Vec<f64>,
    lambda: Vec<f64>,
    /// Orthant: `w_i`; cones: `W` (9 entries), then `W^-1` (9) per cone.
    w: Vec<f64>,
    cone_w: Vec<[f64; 18]>,
    /// `W^-1 G` (column-major), its QR factor's `R` in the upper triangle, and buffers of
    /// the refinement.
    scaled: Vec<f64>,
    qr: Vec<f64>,
    refine: Vec<f64>,
    ax: Vec<f64>,
    dir: Direction,
    affine: Direction,
    rc: Vec<f64>,
    t: Vec<f64>,
    u: Vec<f64>,
    b1: Vec<f64>,
    b2: Vec<f64>,
    cx: Vec<f64>,
    cz: Vec<f64>,
    e1: Vec<f64>,
    e2: Vec<f64>,
    /// Iterations of the last solve.
    pub(crate) iterations: usize,
    /// The dual objective of the last solve's answer (within the gap of its objective).
    pub(crate) dual_objective: f64,
}

#[derive(Debug, Default, Clone)]
struct Direction {
    dx: Vec<f64>,
    ds: Vec<f64>,
    dz: Vec<f64>,
}

impl Direction {
    fn resize(&mut self, n: usize, m: usize) {
        self.dx.resize(n, 0.0);
        self.ds.resize(m, 0.0);
        self.dz.resize(m, 0.0);
    }
}

impl ConeIpm {
    /// Solves `program` (no equalities, no quadratic term) from `start` (any point; a valid
    /// one helps); `None` when the solve does not reach [`TOLERANCE`] or the program is not of
    /// this solver's kind (the tests' entry; the exact stage fills the rows in place).
    #[cfg(test)]
    pub(crate) fn solve(
        &mut self,
        program: &ConicProgram,
        start: Option<&[f64]>,
    ) -> Option<ConicSolution> {
        self.iterations = 0;
        if !program.equalities.is_empty() || program.p.is_some() {
            return None;
        }
        self.begin(program.n, |j| program.q.get(j).copied().unwrap_or(0.0));
        for (a, b) in &program.inequalities {
            self.push_linear(*b, |j| a.get(j).copied().unwrap_or(0.0));
        }
        for [(a0, b0), (a1, b1), (a2, b2)] in &program.cones {
            let e0 = |j: usize| a0.get(j).copied().unwrap_or(0.0);
            let e1 = |j: usize| a1.get(j).copied().unwrap_or(0.0);
            let e2 = |j: usize| a2.get(j).copied().unwrap_or(0.0);
            self.push_cone([*b0, *b1, *b2], [&e0, &e1, &e2]);
        }
        self.solve_loaded(start)
    }

    /// Starts a program over `n` variables minimising `c · x` (`c(j)` its entries); its rows
    /// follow, the linear ones first ([`ConeIpm::push_linear`], [`ConeIpm::push_cone`]).
    pub(crate) fn begin(&mut self, n: usize, c: impl Fn(usize) -> f64) {
        self.n = n;
        self.ml = 0;
        self.nc = 0;
        self.valid = n > 0;
        self.g.clear();
        self.h.clear();
        self.scale.clear();
        self.c.clear();
        self.c.extend((0..n).map(c));
    }

    /// Adds the row `a · x <= b` (`a(j)` its entries), scaled to unit length.
    pub(crate) fn push_linear(&mut self, b: f64, a: impl Fn(usize) -> f64) {
        if self.nc > 0 {
            // Rows in the wrong order: refused at the solve.
            self.valid = false;
        }
        let start = self.g.len();
        self.g.extend((0..self.n).map(a));
        let f = norm(&self.g[start..]);
        if !(f > 0.0 && f.is_finite() && b.is_finite()) {
            self.valid = false;
        }
        self.g[start..].iter_mut().for_each(|v| *v /= f);
        self.h.push(b / f);
        self.scale.push(f);
        self.ml += 1;
    }

    /// Adds the cone `||(b1 - a1 x, b2 - a2 x)|| <= b0 - a0 x`, its three rows scaled by one
    /// factor.
    pub(crate) fn push_cone(&mut self, b: [f64; 3], a: [&dyn Fn(usize) -> f64; 3]) {
        let start = self.g.len();
        for row in a {
            self.g.extend((0..self.n).map(row));
        }
        let n = self.n;
        let f = (0..3)
            .map(|k| norm(&self.g[start + k * n..start + (k + 1) * n]))
            .fold(0.0, f64::max);
        if !(f > 0.0 && f.is_finite() && b.iter().all(|v| v.is_finite())) {
            self.valid = false;
        }
        self.g[start..].iter_mut().for_each(|v| *v /= f);
        for bk in b {
            self.h.push(bk / f);
            self.scale.push(f);
        }
        self.nc += 1;
    }

    /// The least value of the variable `k` at which `x` (with that entry replaced) satisfies
    /// every row, the others held: where a row bounds it below at all, else `floor`.
    pub(crate) fn least_entry(&self, x: &[f64], k: usize, floor: f64) -> f64 {
        let n = self.n;
        let at = |i: usize| -> f64 {
            self.g[i * n..(i + 1) * n]
                .iter()
                .zip(x)
                .enumerate()
                .map(|(j, (a, v))| if j == k { 0.0 } else { a * v })
                .sum()
        };
        let mut least = floor;
        for i in 0..self.ml {
            let ak = self.g[i * n + k];
            if ak < 0.0 {
                least = least.max((at(i) - self.h[i]) / -ak);
            }
        }
        for c in 0..self.nc {
            let o = self.ml + 3 * c;
            let ak = self.g[o * n + k];
            if ak < 0.0 && self.g[(o + 1) * n + k] == 0.0 && self.g[(o + 2) * n + k] == 0.0 {
                let need = (self.h[o + 1] - at(o + 1)).hypot(self.h[o + 2] - at(o + 2));
                least = least.max((need - (self.h[o] - at(o))) / -ak);
            }
        }
        least
    }

    /// Solves the program given by [`ConeIpm::begin`] and its rows, from `start`.
    pub(crate) fn solve_loaded(&mut self, start: Option<&[f64]>) -> Option<ConicSolution> {
        self.iterations = 0;
        if !self.valid || !self.c.iter().all(|v| v.is_finite()) {
            return None;
        }
        self.size_buffers();
        let (n, m) = (self.n, self.m());
        self.x.clear();
        match start {
            Some(x0) if x0.len() == n && x0.iter().all(|v| v.is_finite()) => {
                self.x.extend_from_slice(x0)
            }
            _ => self.x.resize(n, 0.0),
        }
        self.s.resize(m, 0.0);
        self.z.resize(m, 0.0);
        for i in 0..m {
            self.s[i] = self.h[i] - dot(self.row(i), &self.x);
        }
        shift_inside(&mut self.s, self.ml, self.nc);
        self.z.iter_mut().for_each(|v| *v = 0.0);
        shift_inside(&mut self.z, self.ml, self.nc);
        let degree = (self.ml + self.nc) as f64;
        let cnorm = 1.0 + self.c.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for iteration in 0..MAX_ITERATIONS {
            self.iterations = iteration;
            self.residuals();
            let gap = dot(&self.s, &self.z);
            let pcost = dot(&self.c, &self.x);
            let dcost = -dot(&self.h, &self.z);
            // Row by row: a far bound (the artificial box's 1e6) must not loosen the others.
            let pres = self
                .rz
                .iter()
                .zip(&self.h)
                .fold(0.0f64, |a, (r, h)| a.max(r.abs() / (1.0 + h.abs())));
            let dres = self.rx.iter().fold(0.0f64, |a, v| a.max(v.abs())) / cnorm;
            if !(gap.is_finite() && pres.is_finite() && dres.is_finite()) {
                return None;
            }
            if pres <= PRIMAL_TOLERANCE
                && dres <= DUAL_TOLERANCE
                && gap <= TOLERANCE * (1.0 + pcost.abs().min(dcost.abs()))
            {
                self.dual_objective = dcost;
                return Some(self.solution(pcost));
            }
            let mu = gap / degree;
            self.scaling()?;
            self.factor()?;
            // The predictor: rc = -lambda o lambda.
            self.rc.resize(m, 0.0);
            self.jordan_square();
            let mut affine = std::mem::take(&mut self.affine);
            self.direction(&mut affine, 0);
            let alpha_a = step_to_boundary(&self.s, &affine.ds, self.ml, self.nc)
                .min(step_to_boundary(&self.z, &affine.dz, self.ml, self.nc))
                .min(1.0);
            let mut after = 0.0;
            for i in 0..m {
                after +=
                    (self.s[i] + alpha_a * affine.ds[i]) * (self.z[i] + alpha_a * affine.dz[i]);
            }
            let sigma = (after / gap).clamp(0.0, 1.0).powi(3);
            // The corrector: rc = sigma mu e - lambda o lambda - (W^-1 ds_a) o (W dz_a).
            self.jordan_square();
            self.subtract_correction(&affine);
            for i in 0..self.ml {
                self.rc[i] += sigma * mu;
            }
            for k in 0..self.nc {
                self.rc[self.ml + 3 * k] += sigma * mu;
            }
            self.affine = affine;
            let mut dir = std::mem::take(&mut self.dir);
            self.direction(&mut dir, REFINEMENTS);
            let alpha = (STEP_FRACTION
                * step_to_boundary(&self.s, &dir.ds, self.ml, self.nc)
                    .min(step_to_boundary(&self.z, &dir.dz, self.ml, self.nc)))
            .min(1.0);
            for (x, d) in self.x.iter_mut().zip(&dir.dx) {
                *x += alpha * d;
            }
            for i in 0..m {
                self.s[i] += alpha * dir.ds[i];
                self.z[i] += alpha * dir.dz[i];
            }
            self.dir = dir;
            if !(alpha > 1e-12) {
                return None;
            }
        }
        self.iterations = MAX_ITERATIONS;
        None
    }

    fn m(&self) -> usize {
        self.ml + 3 * self.nc
    }

    fn row(&self, i: usize) -> &[f64] {
        &self.g[i * self.n..(i + 1) * self.n]
    }

    /// The buffers sized for the program loaded.
    fn size_buffers(&mut self) {
        let (n, m) = (self.n, self.m());
        self.rx.resize(n, 0.0);
        self.rz.resize(m, 0.0);
        self.lambda.resize(m, 0.0);
        self.w.resize(self.ml, 0.0);
        self.cone_w.resize(self.nc, [0.0; 18]);
        self.dir.resize(n, m);
        self.affine.resize(n, m);
        self.t.resize(m, 0.0);
        self.u.resize(m, 0.0);
    }

    /// `rx = G'z + c`, `rz = Gx + s - h`.
    fn residuals(&mut self) {
        let (n, m) = (self.n, self.m());
        self.rx.copy_from_slice(&self.c);
        for (i, row) in self.g.chunks_exact(n).enumerate().take(m) {
            axpy(&mut self.rx, self.z[i], row);
            self.rz[i] = dot(row, &self.x) + self.s[i] - self.h[i];
        }
    }

    /// The Nesterov-Todd scaling at `(s, z)`: `W z = W^-1 s = lambda`.
    fn scaling(&mut self) -> Option<()> {
        for i in 0..self.ml {
            let (s, z) = (self.s[i], self.z[i]);
            if !(s > 0.0 && z > 0.0) {
                return None;
            }
            self.w[i] = (s / z).sqrt();
            self.lambda[i] = (s * z).sqrt();
        }
        for k in 0..self.nc {
            let o = self.ml + 3 * k;
            let s: [f64; 3] = [self.s[o], self.s[o + 1], self.s[o + 2]];
            let z: [f64; 3] = [self.z[o], self.z[o + 1], self.z[o + 2]];
            let (w, winv) = nt_scaling(&s, &z)?;
            let l = mat3_vec(&w, &z);
            self.lambda[o..o + 3].copy_from_slice(&l);
            self.cone_w[k][..9].copy_from_slice(&w);
            self.cone_w[k][9..].copy_from_slice(&winv);
        }
        Some(())
    }

    /// The factor `R` of `W^-1 G = Q R` (Householder, the upper triangle of `self.qr`,
    /// column-major), so that `H = G' W^-2 G = R'R` without squaring the condition of
    /// `W^-1 G` (the normal equations lost the dual residual near the optimum); `None` when
    /// `R` is singular to working precision. `self.scaled` keeps `W^-1 G` for refinement.
    fn factor(&mut self) -> Option<()> {
        let (n, m) = (self.n, self.m());
        self.scaled.resize(m * n, 0.0);
        for i in 0..self.ml {
            let f = 1.0 / self.w[i];
            for j in 0..n {
                self.scaled[j * m + i] = f * self.g[i * n + j];
            }
        }
        for k in 0..self.nc {
            let o = self.ml + 3 * k;
            let winv: &[f64; 9] = self.cone_w[k][9..].try_into().ok()?;
            for j in 0..n {
                let col = [
                    self.g[o * n + j],
                    self.g[(o + 1) * n + j],
                    self.g[(o + 2) * n + j],
                ];
                let v = mat3_vec(winv, &col);
                self.scaled[j * m + o..j * m + o + 3].copy_from_slice(&v);
            }
        }
        self.qr.clear();
        self.qr.extend_from_slice(&self.scaled);
        householder_r(&mut self.qr, m, n)
    }

    /// Solves `H x = b` in place (`H = R'R`), with one step of refinement against
    /// `(W^-1 G)'(W^-1 G)`.
    fn solve_normal(&mut self, b: &mut [f64]) {
        let (n, m) = (self.n, self.m());
        self.refine.clear();
        self.refine.extend_from_slice(b);
        r_solve(&self.qr, m, n, b);
        // residual = b0 - A'(A x).
        self.ax.clear();
        self.ax.resize(m, 0.0);
        for (col, &x) in self.scaled.chunks_exact(m).zip(b.iter()) {
            axpy(&mut self.ax, x, col);
        }
        for (r, col) in self.refine.iter_mut().zip(self.scaled.chunks_exact(m)) {
            *r -= dot(col, &self.ax);
        }
        let mut correction = std::mem::take(&mut self.refine);
        r_solve(&self.qr, m, n, &mut correction);
        for (x, d) in b.iter_mut().zip(&correction) {
            *x += d;
        }
        self.refine = correction;
    }

    /// `rc = -lambda o lambda`.
    fn jordan_square(&mut self) {
        for i in 0..self.ml {
            self.rc[i] = -self.lambda[i] * self.lambda[i];
        }
        for k in 0..self.nc {
            let o = self.ml + 3 * k;
            let l = &self.lambda[o..o + 3];
            self.rc[o] = -(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
            self.rc[o + 1] = -2.0 * l[0] * l[1];
            self.rc[o + 2] = -2.0 * l[0] * l[2];
        }
    }

    /// `rc -= (W^-1 ds) o (W dz)` for the predictor's direction `d`.
    fn subtract_correction(&mut self, d: &Direction) {
        for i in 0..self.ml {
            self.rc[i] -= (d.ds[i] / self.w[i]) * (d.dz[i] * self.w[i]);
        }
        for k in 0..self.nc {
            let o = self.ml + 3 * k;
            let (w, winv) = self.cone_w[k].split_at(9);
            let (Ok(w), Ok(winv)) = (<&[f64; 9]>::try_from(w), <&[f64; 9]>::try_from(winv)) else {
                continue;
            };
            let a = mat3_vec(winv, &[d.ds[o], d.ds[o + 1], d.ds[o + 2]]);
            let b = mat3_vec(w, &[d.dz[o], d.dz[o + 1], d.dz[o + 2]]);
            self.rc[o] -= a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            self.rc[o + 1] -= a[0] * b[1] + b[0] * a[1];
            self.rc[o + 2] -= a[0] * b[2] + b[0] * a[2];
        }
    }

    /// The Newton direction for the complementarity right-hand side `rc`:
    /// `lambda o (W dz + W^-1 ds) = rc`, `G dx + ds = -rz`, `G' dz = -rx`. With `q = lambda \ rc`
    /// that is the system `G' dz = -rx`, `G dx - W^2 dz = -(rz + W q)`, solved and then refined
    /// once against both its rows (near the optimum `W^-2` is large, and an unrefined `dz`
    /// lets the dual residual grow back).
    fn direction(&mut self, d: &mut Direction, refinements: usize) {
        let (n, m) = (self.n, self.m());
        // b2 = -(rz + W q).
        self.b2.resize(m, 0.0);
        for i in 0..self.ml {
            self.b2[i] = -(self.rz[i] + self.w[i] * (self.rc[i] / self.lambda[i]));
        }
        for k in 0..self.nc {
            let o = self.ml + 3 * k;
            let q = jordan_divide(
                &[self.lambda[o], self.lambda[o + 1], self.lambda[o + 2]],
                &[self.rc[o], self.rc[o + 1], self.rc[o + 2]],
            );
            let wq = mat3_vec(self.cone_matrix(k, false), &q);
            for l in 0..3 {
                self.b2[o + l] = -(self.rz[o + l] + wq[l]);
            }
        }
        self.b1.clear();
        self.b1.extend(self.rx.iter().map(|r| -r));
        let (b1, b2) = (std::mem::take(&mut self.b1), std::mem::take(&mut self.b2));
        self.kkt(&b1, &b2, &mut d.dx, &mut d.dz);
        // Refinement (twice): the residuals of both rows against the original right-hand
        // sides, solved for a correction.
        let (mut cx, mut cz) = (std::mem::take(&mut self.cx), std::mem::take(&mut self.cz));
        let (mut e1, mut e2) = (std::mem::take(&mut self.e1), std::mem::take(&mut self.e2));
        let mut t = std::mem::take(&mut self.t);
        for _ in 0..refinements {
            e1.clear();
            e1.extend_from_slice(&b1);
            for (row, &z) in self.g.chunks_exact(n).zip(&d.dz) {
                axpy(&mut e1, -z, row);
            }
            self.power(true, &d.dz, &mut t);
            e2.clear();
            e2.extend_from_slice(&b2);
            for ((e, row), ti) in e2.iter_mut().zip(self.g.chunks_exact(n)).zip(&t) {
                *e -= dot(row, &d.dx) - ti;
            }
            // Residuals at rounding level already: nothing left to refine.
            let small = |e: &[f64], b: &[f64]| {
                let size = b.iter().fold(1.0f64, |a, v| a.max(v.abs()));
                e.iter().all(|v| v.abs() <= REFINED * size)
            };
            if small(&e1, &b1) && small(&e2, &b2) {
                break;
            }
            self.t = std::mem::take(&mut t);
            self.kkt(&e1, &e2, &mut cx, &mut cz);
            t = std::mem::take(&mut self.t);
            for (x, c) in d.dx.iter_mut().zip(&cx) {
                *x += c;
            }
            for (z, c) in d.dz.iter_mut().zip(&cz) {
                *z += c;
            }
        }
        self.t = t;
        (self.e1, self.e2) = (e1, e2);
        (self.cx, self.cz, self.b1, self.b2) = (cx, cz, b1, b2);
        for ((ds, row), rz) in d.ds.iter_mut().zip(self.g.chunks_exact(n)).zip(&self.rz) {
            *ds = -rz - dot(row, &d.dx);
        }
    }

    /// Solves `G' dz = b1`, `G dx - W^2 dz = b2`: `H dx = b1 + G' W^-2 b2`, then
    /// `dz = W^-2 (G dx - b2)`.
    fn kkt(&mut self, b1: &[f64], b2: &[f64], dx: &mut Vec<f64>, dz: &mut Vec<f64>) {
        let (n, m) = (self.n, self.m());
        let mut u = std::mem::take(&mut self.u);
        self.power(false, b2, &mut u);
        dx.clear();
        dx.extend_from_slice(b1);
        for (row, &ui) in self.g.chunks_exact(n).zip(&u) {
            axpy(dx, ui, row);
        }
        self.u = u;
        self.solve_normal(dx);
        self.t.resize(m, 0.0);
        for ((t, row), b) in self.t.iter_mut().zip(self.g.chunks_exact(n)).zip(b2) {
            *t = dot(row, dx) - b;
        }
        dz.resize(m, 0.0);
        let t = std::mem::take(&mut self.t);
        self.power(false, &t, dz);
        self.t = t;
    }

    /// `out = W^2 v` (`square`) or `W^-2 v`, block by block.
    fn power(&self, square: bool, v: &[f64], out: &mut Vec<f64>) {
        out.resize(v.len(), 0.0);
        for i in 0..self.ml {
            let w2 = self.w[i] * self.w[i];
            out[i] = if square { w2 * v[i] } else { v[i] / w2 };
        }
        for k in 0..self.nc {
            let o = self.ml + 3 * k;
            let mat = self.cone_matrix(k, !square);
            let r = mat3_vec(mat, &mat3_vec(mat, &[v[o], v[o + 1], v[o + 2]]));
            out[o..o + 3].copy_from_slice(&r);
        }
    }

    /// A cone's `W` or (`inverse`) `W^-1`.
    fn cone_matrix(&self, k: usize, inverse: bool) -> &[f64; 9] {
        let (w, winv) = self.cone_w[k].split_at(9);
        let m = if inverse { winv } else { w };
        // Both halves have nine entries by construction.
        m.try_into().unwrap_or(&[0.0; 9])
    }

    /// The answer in the program's own rows (the scaling undone on the multipliers).
    fn solution(&self, objective: f64) -> ConicSolution {
        let y: Vec<f64> = self.z.iter().zip(&self.scale).map(|(z, f)| z / f).collect();
        ConicSolution {
            status: ConicStatus::Solved,
            x: self.x.clone(),
            objective,
            inequality_duals: y[..self.ml].to_vec(),
            cone_duals: y[self.ml..].to_vec(),
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `y += a x`.
fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += a * x;
    }
}

fn norm(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// `v += (1 + alpha) e` where `alpha` is the least shift that puts `v` in the cone: a point
/// inside by at least one unit.
fn shift_inside(v: &mut [f64], ml: usize, nc: usize) {
    let mut alpha = f64::NEG_INFINITY;
    for &x in &v[..ml] {
        alpha = alpha.max(-x);
    }
    for k in 0..nc {
        let o = ml + 3 * k;
        alpha = alpha.max(v[o + 1].hypot(v[o + 2]) - v[o]);
    }
    if alpha > -1.0 {
        let shift = 1.0 + alpha.max(0.0);
        for x in &mut v[..ml] {
            *x += shift;
        }
        for k in 0..nc {
            v[ml + 3 * k] += shift;
        }
    }
}

/// The largest `alpha` with `v + alpha d` in the cone (`v` inside it), infinite when there is
/// no limit.
fn step_to_boundary(v: &[f64], d: &[f64], ml: usize, nc: usize) -> f64 {
    let mut alpha = f64::INFINITY;
    for i in 0..ml {
        if d[i] < 0.0 {
            alpha = alpha.min(-v[i] / d[i]);
        }
    }
    for k in 0..nc {
        let o = ml + 3 * k;
        // f(a) = (v0 + a d0)^2 - |v1 + a d1|^2 = qa a^2 + 2 qb a + qc, qc > 0.
        let qa = d[o] * d[o] - d[o + 1] * d[o + 1] - d[o + 2] * d[o + 2];
        let qb = v[o] * d[o] - v[o + 1] * d[o + 1] - v[o + 2] * d[o + 2];
        let qc = v[o] * v[o] - v[o + 1] * v[o + 1] - v[o + 2] * v[o + 2];
        let root = smallest_positive_root(qa, qb, qc);
        alpha = alpha.min(root);
        if d[o] < 0.0 {
            alpha = alpha.min(-v[o] / d[o]);
        }
    }
    alpha
}

/// The smallest positive root of `qa a^2 + 2 qb a + qc` (with `qc > 0`), infinite when none.
fn smallest_positive_root(qa: f64, qb: f64, qc: f64) -> f64 {
    if qa == 0.0 {
        return if qb < 0.0 {
            -qc / (2.0 * qb)
        } else {
            f64::INFINITY
        };
    }
    let disc = qb * qb - qa * qc;
    if disc < 0.0 {
        return f64::INFINITY;
    }
    let q = -(qb + qb.signum() * disc.sqrt());
    let mut best = f64::INFINITY;
    for r in [q / qa, if q != 0.0 { qc / q } else { f64::INFINITY }] {
        if r > 0.0 && r < best {
            best = r;
        }
    }
    best
}

/// The Nesterov-Todd scaling of a 3-dimensional second-order cone at interior `(s, z)`:
/// the symmetric `W` with `W z = W^-1 s`, and `W^-1`, row-major.
fn nt_scaling(s: &[f64; 3], z: &[f64; 3]) -> Option<([f64; 9], [f64; 9])> {
    let sj = s[0] * s[0] - s[1] * s[1] - s[2] * s[2];
    let zj = z[0] * z[0] - z[1] * z[1] - z[2] * z[2];
    if !(sj > 0.0 && zj > 0.0 && s[0] > 0.0 && z[0] > 0.0) {
        return None;
    }
    let (a, b) = (sj.sqrt(), zj.sqrt());
    let sb = [s[0] / a, s[1] / a, s[2] / a];
    let zb = [z[0] / b, z[1] / b, z[2] / b];
    let gamma = ((1.0 + sb[0] * zb[0] + sb[1] * zb[1] + sb[2] * zb[2]) / 2.0).sqrt();
    // The scaling point: w = (s_bar + J z_bar) / (2 gamma), w'Jw = 1.
    let w = [
        (sb[0] + zb[0]) / (2.0 * gamma),
        (sb[1] - zb[1]) / (2.0 * gamma),
        (sb[2] - zb[2]) / (2.0 * gamma),
    ];
    let beta = (a / b).sqrt();
    let d = 1.0 + w[0];
    let mut wm = [0.0; 9];
    let mut wi = [0.0; 9];
    wm[0] = w[0];
    wi[0] = w[0];
    for j in 1..3 {
        wm[j] = w[j];
        wm[3 * j] = w[j];
        wi[j] = -w[j];
        wi[3 * j] = -w[j];
        for l in 1..3 {
            let e = if j == l { 1.0 } else { 0.0 } + w[j] * w[l] / d;
            wm[3 * j + l] = e;
            wi[3 * j + l] = e;
        }
    }
    for v in &mut wm {
        *v *= beta;
    }
    for v in &mut wi {
        *v /= beta;
    }
    Some((wm, wi))
}

fn mat3_vec(m: &[f64; 9], v: &[f64; 3]) -> [f64; 3] {
    [
        m[0] * v[0] + m[1] * v[1] + m[2] * v[2],
        m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
        m[6] * v[0] + m[7] * v[1] + m[8] * v[2],
    ]
}

/// `x` with `l o x = r` in the second-order cone's Jordan algebra (`l` inside the cone).
fn jordan_divide(l: &[f64; 3], r: &[f64; 3]) -> [f64; 3] {
    let det = l[0] * l[0] - l[1] * l[1] - l[2] * l[2];
    let x0 = (l[0] * r[0] - l[1] * r[1] - l[2] * r[2]) / det;
    [x0, (r[1] - x0 * l[1]) / l[0], (r[2] - x0 * l[2]) / l[0]]
}

/// Householder triangularisation of the `m x n` column-major `a` (`m >= n`) in place: `R`
/// in its upper triangle (the reflections are not kept). `None` when a diagonal entry of `R`
/// is negligible against its column (a rank-deficient `a`).
fn householder_r(a: &mut [f64], m: usize, n: usize) -> Option<()> {
    if m < n {
        return None;
    }
    for j in 0..n {
        let (head, tail) = a.split_at_mut((j + 1) * m);
        let col = &mut head[j * m..];
        let size = norm(col);
        let norm_j = norm(&col[j..]);
        if !(norm_j > 1e-13 * size.max(f64::MIN_POSITIVE)) {
            return None;
        }
        let alpha = if col[j] > 0.0 { -norm_j } else { norm_j };
        // v = x - alpha e_j, stored in col[j..]; R_jj = alpha.
        col[j] -= alpha;
        let vv = dot(&col[j..], &col[j..]);
        for c in 0..n - j - 1 {
            let other = &mut tail[c * m..(c + 1) * m];
            let t = 2.0 * dot(&col[j..], &other[j..]) / vv;
            for (o, v) in other[j..].iter_mut().zip(&col[j..]) {
                *o -= t * v;
            }
        }
        col[j] = alpha;
    }
    Some(())
}

/// Solves `R'R x = b` in place with the `R` of [`householder_r`].
fn r_solve(r: &[f64], m: usize, n: usize, b: &mut [f64]) {
    let at = |i: usize, j: usize| r[j * m + i];
    for i in 0..n {
        let mut v = b[i];
        for k in 0..i {
            v -= at(k, i) * b[k];
        }
        b[i] = v / at(i, i);
    }
    for i in (0..n).rev() {
        let mut v = b[i];
        for k in i + 1..n {
            v -= at(i, k) * b[k];
        }
        b[i] = v / at(i, i);
    }
}

#[cfg(test)]
#[path = "cone_ipm_tests.rs"]
mod tests;
