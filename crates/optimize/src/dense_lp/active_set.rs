//! The primal active-set iteration of the dense LP solver, on unit-scaled rows, with the
//! working set refactorised by Householder QR at every step.

use super::{DenseLp, Undecided};

/// Consecutive degenerate (zero-length) steps after which Bland's rule takes over.
const BLAND_AFTER: usize = 8;

/// How an iteration ended (before the caller's checks).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Ended {
    /// The projected direction vanished and every multiplier is non-negative.
    Optimal,
    /// No row blocks the descent direction `d`.
    Unbounded,
}

/// The iteration's state and buffers.
#[derive(Debug, Clone, Default)]
pub(super) struct Core {
    /// Current point.
    pub(super) x: Vec<f64>,
    /// Working set (row indices).
    pub(super) working: Vec<usize>,
    /// Multipliers of the working set on unit rows (valid after `Optimal`).
    pub(super) y: Vec<f64>,
    /// Last direction (the ray after `Unbounded`).
    pub(super) d: Vec<f64>,
    /// Row norms of the program run last.
    pub(super) norms: Vec<f64>,
    /// Steps taken in the last run.
    pub(super) iterations: usize,
    /// Householder factors of the working rows as columns, column-major `n x k`; the first
    /// `factored` columns are current (adding a row keeps them, removing row `j` keeps `j`).
    qr: Vec<f64>,
    factored: usize,
    /// Per row: in the working set.
    in_working: Vec<bool>,
    tau: Vec<f64>,
    g: Vec<f64>,
}

/// The relative size of rounding in a slack, for the rows a warm start takes as active.
const ROUNDING: f64 = 1e-13;

impl Core {
    /// Runs from `start` (feasible to the tolerance) with the rows of `hint` that are active
    /// there as the initial working set; `norms` are the rows' lengths as
    /// [`row_norms`] gives them, when the caller has them.
    pub(super) fn run(
        &mut self,
        lp: &DenseLp,
        norms: Option<&[f64]>,
        start: &[f64],
        hint: &[usize],
        (max_iter, tol): (usize, f64),
    ) -> Result<Ended, Undecided> {
        let (n, m) = (lp.n, lp.rows());
        self.iterations = 0;
        self.x.clear();
        self.x.extend_from_slice(&start[..n]);
        match norms {
            Some(norms) => {
                self.norms.clear();
                self.norms.extend_from_slice(norms);
            }
            None => row_norms(lp, &mut self.norms),
        }
        self.d.clear();
        self.d.resize(n, 0.0);
        self.g.clear();
        self.g.resize(n, 0.0);
        let c_norm = super::norm(&lp.c);
        if c_norm == 0.0 {
            // Every feasible point is optimal.
            self.working.clear();
            self.y.clear();
            return Ok(Ended::Optimal);
        }
        self.working.clear();
        self.factored = 0;
        self.in_working.clear();
        self.in_working.resize(m, false);
        let at_vertex = self.vertex_start(lp, hint, tol);
        if at_vertex {
            for &i in &self.working {
                self.in_working[i] = true;
            }
        }
        // Else the hint's rows active at the start, as long as they stay independent.
        let x_scale = super::scale_of(&self.x);
        let from_start = if at_vertex { &[][..] } else { hint };
        for &i in from_start {
            if i >= m
                || self.norms[i] == 0.0
                || self.working.contains(&i)
                || self.working.len() == n
            {
                continue;
            }
            // Only rows active to rounding: a row merely near the start would leave a gap
            // (its multiplier times its slack); the ratio test steps onto it exactly instead.
            // Rounding is relative to the terms of the slack, `|b_i|` and `|a_i| |x|`: the
            // LP's tolerance let in a row 1e-9 away, whose gap then failed the certificate
            // (a rolling-resistance linearisation warm-started from the one before).
            let rounding = ROUNDING * (x_scale + lp.row(i).1.abs() / self.norms[i]);
            if self.slack(lp, i).abs() > rounding.min(tol * x_scale) {
                continue;
            }
            self.working.push(i);
            if self.factor(lp) {
                self.in_working[i] = true;
            } else {
                self.working.pop();
                self.factored = self.working.len();
            }
        }
        let mut degenerate = 0;
        loop {
            self.iterations += 1;
            if self.iterations > max_iter {
                return Err(Undecided::IterationLimit);
            }
            if !self.factor(lp) {
                return Err(Undecided::Singular);
            }
            let k = self.working.len();
            // g = Q' c; the direction is -Q [0; g_k..] (the steepest descent in the working
            // set's null space).
            self.g.copy_from_slice(&lp.c);
            self.apply_qt();
            let projected = self.g[k..].iter().map(|v| v * v).sum::<f64>().sqrt();
            if k < n && projected > 1e-12 * c_norm {
                for v in &mut self.g[..k] {
                    *v = 0.0;
                }
                self.apply_q();
                for (dk, gk) in self.d.iter_mut().zip(&self.g) {
                    *dk = -gk;
                }
                match self.ratio_test(lp, degenerate >= BLAND_AFTER) {
                    None => return Ok(Ended::Unbounded),
                    Some((i, t)) => {
                        for (xk, dk) in self.x.iter_mut().zip(&self.d) {
                            *xk += t * dk;
                        }
                        self.working.push(i);
                        self.in_working[i] = true;
                        degenerate = if t * super::norm(&self.d) <= 1e-14 * x_scale {
                            degenerate + 1
                        } else {
                            0
                        };
                    }
                }
                continue;
            }
            // Multipliers: R y = -g[..k].
            self.y.clear();
            self.y.resize(k, 0.0);
            for j in (0..k).rev() {
                let mut s = -self.g[j];
                for l in j + 1..k {
                    s -= self.qr[l * n + j] * self.y[l];
                }
                self.y[j] = s / self.qr[j * n + j];
            }
            let y_tol = 1e-12 * c_norm;
            let leaving = if degenerate >= BLAND_AFTER {
                (0..k)
                    .filter(|&j| self.y[j] < -y_tol)
                    .min_by_key(|&j| self.working[j])
            } else {
                (0..k)
                    .filter(|&j| self.y[j] < -y_tol)
                    .min_by(|&a, &b| self.y[a].total_cmp(&self.y[b]))
            };
            match leaving {
                None => return Ok(Ended::Optimal),
                Some(j) => {
                    let i = self.working.remove(j);
                    self.in_working[i] = false;
                    self.factored = self.factored.min(j);
                }
            }
        }
    }

    /// Moves the start to the vertex of the hint, with the hint as the working set, when the
    /// hint is `n` independent rows whose vertex keeps every row (to a hundredth of the
    /// tolerance) and is no worse than the start: a program whose data moved a little from the
    /// one the hint came from (the next Dinkelbach level, a re-linearisation) is then decided
    /// from the old optimal vertex, usually without a step. False (and nothing changed)
    /// otherwise.
    fn vertex_start(&mut self, lp: &DenseLp, hint: &[usize], tol: f64) -> bool {
        let n = lp.n;
        if hint.len() != n || n == 0 {
            return false;
        }
        for (j, &i) in hint.iter().enumerate() {
            if i >= lp.rows() || self.norms[i] == 0.0 || hint[..j].contains(&i) {
                return false;
            }
        }
        self.working.extend_from_slice(hint);
        if !self.factor(lp) {
            self.working.clear();
            self.factored = 0;
            return false;
        }
        // The rows as columns: A_W' = Q R, so A_W x = b_W is R' w = b_W and x = Q w.
        for j in 0..n {
            let i = self.working[j];
            let mut s = lp.row(i).1 / self.norms[i];
            for l in 0..j {
                s -= self.qr[j * n + l] * self.g[l];
            }
            self.g[j] = s / self.qr[j * n + j];
        }
        self.apply_q();
        let vertex_scale = super::scale_of(&self.g);
        let keeps = (0..lp.rows()).filter(|&i| self.norms[i] > 0.0).all(|i| {
            let (a, b) = lp.row(i);
            (super::dot(a, &self.g) - b) / self.norms[i] <= 1e-2 * tol * vertex_scale
        });
        let before = super::dot(&lp.c, &self.x);
        let after = super::dot(&lp.c, &self.g);
        if keeps && after.is_finite() && after <= before + tol * (1.0 + before.abs()) {
            self.x.copy_from_slice(&self.g);
            return true;
        }
        self.working.clear();
        self.factored = 0;
        self.qr.clear();
        self.tau.clear();
        false
    }

    /// `(b_i - a_i x) / |a_i|`.
    fn slack(&self, lp: &DenseLp, i: usize) -> f64 {
        let (a, b) = lp.row(i);
        (b - super::dot(a, &self.x)) / self.norms[i]
    }

    /// The blocking row along `d` and the step to it; with `bland`, the lowest index among the
    /// nearest rows, else the one most aligned with `d` (the better-conditioned pivot).
    fn ratio_test(&self, lp: &DenseLp, bland: bool) -> Option<(usize, f64)> {
        if lp.n == 0 {
            return None;
        }
        let d_norm = super::norm(&self.d);
        let mut best: Option<(usize, f64, f64)> = None;
        // Rows in one pass over the matrix: `a_i d` and `a_i x` together.
        let rows = lp.a.chunks_exact(lp.n).zip(&lp.b).zip(&self.norms);
        for (i, ((a, &b), &norm)) in rows.enumerate() {
            if norm == 0.0 || self.in_working[i] {
                continue;
            }
            let (mut ad, mut ax) = (0.0, 0.0);
            for ((ak, dk), xk) in a.iter().zip(&self.d).zip(&self.x) {
                ad += ak * dk;
                ax += ak * xk;
            }
            let ad = ad / norm;
            // Rows nearly parallel to the direction's null space cannot block (and would make
            // the working set dependent).
            if ad <= 1e-9 * d_norm {
                continue;
            }
            let t = ((b - ax) / norm).max(0.0) / ad;
            best = match best {
                None => Some((i, t, ad)),
                Some((bi, bt, bad)) => {
                    let tie = (t - bt).abs() <= 1e-12 * bt.max(1e-300) || t == bt;
                    let better = if tie {
                        if bland { i < bi } else { ad > bad }
                    } else {
                        t < bt
                    };
                    if better {
                        Some((i, t, ad))
                    } else {
                        Some((bi, bt, bad))
                    }
                }
            };
        }
        best.map(|(i, t, _)| (i, t))
    }

    /// Householder QR of the working rows (unit-scaled) as the columns of an `n x k` matrix;
    /// false when they are numerically dependent.
    fn factor(&mut self, lp: &DenseLp) -> bool {
        let n = lp.n;
        let k = self.working.len();
        // Columns before `factored` are unchanged: only the rows added since are factorised.
        let from = self.factored.min(k);
        self.qr.truncate(from * n);
        self.tau.truncate(from);
        for &i in &self.working[from..] {
            let s = 1.0 / self.norms[i];
            self.qr.extend(lp.row(i).0.iter().map(|v| v * s));
        }
        self.factored = k;
        for j in from..k {
            let (done, rest) = self.qr.split_at_mut(j * n);
            let col = &mut rest[..n];
            // Apply the previous reflectors to column j.
            for (l, &tau) in self.tau[..j].iter().enumerate() {
                apply_reflector(&done[l * n..(l + 1) * n], tau, l, col);
            }
            let norm = col[j..].iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(norm > 1e-10) {
                self.factored = j;
                self.qr.truncate(j * n);
                self.tau.truncate(j);
                return false;
            }
            let alpha = if col[j] > 0.0 { -norm } else { norm };
            let v0 = col[j] - alpha;
            // v = [1, col[j+1..] / v0], tau = -v0 / alpha; R_jj = alpha.
            for v in &mut col[j + 1..] {
                *v /= v0;
            }
            self.tau.push(-v0 / alpha);
            col[j] = alpha;
        }
        true
    }

    /// `g <- Q' g`.
    fn apply_qt(&mut self) {
        let n = self.g.len();
        for (l, &tau) in self.tau.iter().enumerate() {
            apply_reflector(&self.qr[l * n..(l + 1) * n], tau, l, &mut self.g);
        }
    }

    /// `g <- Q g`.
    fn apply_q(&mut self) {
        let n = self.g.len();
        for (l, &tau) in self.tau.iter().enumerate().rev() {
            apply_reflector(&self.qr[l * n..(l + 1) * n], tau, l, &mut self.g);
        }
    }
}

/// The length of every row of `lp` into `out`, zero for a row without a direction (shorter
/// than 1e-14 of the longest): such a row never binds.
pub(super) fn row_norms(lp: &DenseLp, out: &mut Vec<f64>) {
    out.clear();
    if lp.n == 0 {
        out.resize(lp.rows(), 0.0);
        return;
    }
    out.extend(lp.a.chunks_exact(lp.n).map(super::norm));
    let longest = out.iter().copied().fold(0.0f64, f64::max);
    for length in out.iter_mut() {
        if !(*length > 1e-14 * longest) {
            *length = 0.0;
        }
    }
}

/// Applies `I - tau v v'` to `x`, with `v = [0..l: 0, l: 1, l+1..: stored[l+1..]]`.
#[inline]
fn apply_reflector(stored: &[f64], tau: f64, l: usize, x: &mut [f64]) {
    let mut s = x[l];
    for (a, b) in stored[l + 1..].iter().zip(&x[l + 1..]) {
        s += a * b;
    }
    let f = tau * s;
    x[l] -= f;
    for (xi, a) in x[l + 1..].iter_mut().zip(&stored[l + 1..]) {
        *xi -= f * a;
    }
}
