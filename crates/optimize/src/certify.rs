//! Lower bounds that are proofs: the dual solution behind an exact-stage certificate, checked
//! against the reduced system `M U = R` in the original unknowns (contact forces and torques),
//! with the true torque limits and `n_min`, not against the solution-space program the stage
//! solved.
//!
//! The exact stage's level program at a level `mu` is, over `(U, s)`,
//! `min s` subject to `M U = R`, `sign U_j <= bound` (the limits and `N_i >= n_min`), a box on the
//! free unknowns where the limits do not bound them, `s >= s_lower`, and per wheel either
//! `±T_i - mu N_i - w_i s <= 0` or `(mu N_i + w_i s, T_i, L_i)` in the second-order cone. For any
//! multipliers `y >= 0` of the inequalities, `u` in the cone for the cones' rows and any `λ` for
//! the equalities, weak duality gives at every feasible point
//!
//! `c · x >= ρ · x - y · b - λ · R`, with `ρ = c + A' y + M' λ`,
//!
//! so `c · x >= -y · b - λ · R - Σ_j |ρ_j| X_j` wherever `|x_j| <= X_j`. The solver's `y` are
//! taken as they are (projected onto their cones), `λ` is the least-squares solution of
//! `M' λ = -(c + A' y)` in the `U` columns, and the bounds `X_j` come from the torque box (the
//! limits, or the box the program itself imposes). Rounding in the sums is bounded and
//! subtracted, so a bound that survives is a bound.

use crate::problem::Problem;
use crate::stages::Certificate;
use crate::stages::Z_BOX;
use quasistatic_statics::{LeastSquares, ReducedSystem};

pub use crate::dual::{BoundKind, LevelDual};

/// The lower bound on `min f` that `dual` proves for the problem whose original unknowns are
/// those of `reduced`; `None` when it proves nothing (a multiplier list of the wrong length, a
/// bound that the residual of `λ` or the artificial `s >= s_lower` swallows).
///
/// Complexity: one least-squares solve with `M'` (`cols x rows`) and a pass over the rows.
pub fn proven_lower_bound(
    reduced: &ReducedSystem,
    problem: &Problem,
    dual: &LevelDual,
) -> Option<f64> {
    bound_with(reduced, problem, dual, &mut Transpose::default())
}

/// `M'` as columns and its least-squares factorisation, made on first use and shared by the
/// checks of one certificate's duals.
#[derive(Default)]
struct Transpose {
    factored: Option<(Vec<Vec<f64>>, LeastSquares)>,
}

impl Transpose {
    fn get(&mut self, reduced: &ReducedSystem) -> &mut (Vec<Vec<f64>>, LeastSquares) {
        self.factored.get_or_insert_with(|| {
            let mut columns = vec![vec![0.0; reduced.rows()]; reduced.cols()];
            for i in 0..reduced.rows() {
                for &(c, a) in reduced.row(i) {
                    columns[c][i] = a;
                }
            }
            let ls = LeastSquares::factor(&columns, reduced.rows());
            (columns, ls)
        })
    }
}

fn bound_with(
    reduced: &ReducedSystem,
    problem: &Problem,
    dual: &LevelDual,
    transpose: &mut Transpose,
) -> Option<f64> {
    let cols = reduced.cols();
    let nw = problem.wheels.len();
    if dual.weights.len() != nw || !dual.mu.is_finite() || !(dual.mu >= 0.0) {
        return None;
    }
    let cone = |i: usize| problem.uses_cone(i);
    let boxed = !problem.coordinates_bounded;
    let expected = problem.constraints.len()
        + if boxed { 2 * problem.dim } else { 0 }
        + 1
        + 2 * (0..nw).filter(|&i| !cone(i)).count();
    let cones = (0..nw).filter(|&i| cone(i)).count();
    if dual.inequalities.len() != expected || dual.cones.len() != 3 * cones {
        return None;
    }
    // q = c + A' y over the U columns, and its s entry; `t` the magnitudes summed, for the
    // rounding bound; `value` = -y . b.
    let mut q = vec![0.0; cols];
    let mut t = vec![0.0; cols];
    let objective = dual.kind != BoundKind::Farkas;
    let mut qs = if objective { 1.0 } else { 0.0 };
    let mut ts = qs;
    let mut value = 0.0;
    let mut value_magnitude = 0.0;
    let add = |q: &mut [f64], t: &mut [f64], col: usize, v: f64| {
        q[col] += v;
        t[col] += v.abs();
    };
    let mut y = dual.inequalities.iter().map(|&v| v.max(0.0));
    for c in &problem.constraints {
        let yi = y.next()?;
        add(&mut q, &mut t, c.column, yi * c.sign);
        value -= yi * c.bound;
        value_magnitude += (yi * c.bound).abs();
    }
    if boxed {
        for k in 0..problem.dim {
            let col = *problem.space.free.get(k)?;
            for sign in [1.0, -1.0] {
                let yi = y.next()?;
                add(&mut q, &mut t, col, yi * sign);
                value -= yi * Z_BOX;
                value_magnitude += yi * Z_BOX;
            }
        }
    }
    // -s <= -s_lower.
    let beta = y.next()?;
    qs -= beta;
    ts += beta;
    value += beta * dual.s_lower;
    value_magnitude += (beta * dual.s_lower).abs();
    let mut u = dual.cones.chunks_exact(3);
    for (i, w) in problem.wheels.iter().enumerate() {
        let wi = dual.weights[i];
        if cone(i) {
            let c = u.next()?;
            let (u1, u2) = (c[1], c[2]);
            let u0 = c[0].max(u1.hypot(u2));
            // Rows (-mu e_N, -w s), -e_T, -e_L with b = 0.
            add(&mut q, &mut t, w.normal_col, -dual.mu * u0);
            qs -= wi * u0;
            ts += (wi * u0).abs();
            add(&mut q, &mut t, w.tangential_col, -u1);
            add(&mut q, &mut t, w.lateral_col?, -u2);
        } else {
            for sign in [1.0, -1.0] {
                let yi = y.next()?;
                add(&mut q, &mut t, w.tangential_col, sign * yi);
                add(&mut q, &mut t, w.normal_col, -dual.mu * yi);
                qs -= wi * yi;
                ts += (wi * yi).abs();
            }
        }
    }
    // λ: M' λ = -q in the least-squares sense (any λ gives a valid bound; a good one a tight
    // bound).
    let (columns, ls) = transpose.get(reduced);
    let mut lambda = vec![0.0; reduced.rows()];
    let minus_q: Vec<f64> = q.iter().map(|v| -v).collect();
    ls.solve(&minus_q, &mut lambda);
    if lambda.iter().any(|v| !v.is_finite()) {
        return None;
    }
    for (c, column) in columns.iter().enumerate() {
        for (a, l) in column.iter().zip(&lambda) {
            q[c] += a * l;
            t[c] += (a * l).abs();
        }
    }
    for (l, r) in lambda.iter().zip(reduced.r()) {
        value -= l * r;
        value_magnitude += (l * r).abs();
    }
    let slack = slack(problem, dual, (&q, &t), (qs, ts), value_magnitude);
    let bound = value - slack;
    if !bound.is_finite() {
        return None;
    }
    match dual.kind {
        BoundKind::Descent => {
            // Above the artificial bound on s, the bound is one of the true program.
            if !(bound > dual.s_lower * (1.0 - 1e-9)) {
                return None;
            }
            let wmax = dual.weights.iter().copied().fold(0.0, f64::max);
            let n_min = problem.n_min.max(1e-12);
            Some((dual.mu + bound.min(0.0) * wmax / n_min).max(0.0))
        }
        BoundKind::Separation | BoundKind::Farkas => (bound > 0.0).then_some(dual.mu),
    }
}

/// What rounding and the unknowns' range can move the weak-duality bound by: the residual
/// `q` of the dual's equality (with the magnitudes `t` summed into it) times the bounds of the
/// unknowns over the torque box, the same for the `s` column (`qs`, `ts`), and a few ulps of
/// the magnitudes summed into the bound's value.
fn slack(
    problem: &Problem,
    dual: &LevelDual,
    (q, t): (&[f64], &[f64]),
    (qs, ts): (f64, f64),
    value_magnitude: f64,
) -> f64 {
    // The bounds X_j of the unknowns over the torque box, from the solution space
    // `U = particular + basis z`.
    let space = &problem.space;
    let z_bound: Vec<f64> = space
        .free
        .iter()
        .map(|&col| {
            problem
                .motors
                .iter()
                .find(|m| m.col == col && m.limit.is_finite())
                .map_or(Z_BOX, |m| m.limit)
        })
        .collect();
    let x_bound = |j: usize| -> f64 {
        space.particular.get(j).map_or(f64::INFINITY, |p| p.abs())
            + space
                .basis
                .iter()
                .zip(&z_bound)
                .map(|(b, zb)| b.get(j).map_or(f64::INFINITY, |v| v.abs()) * zb)
                .sum::<f64>()
    };
    // The points that matter have s in [s_lower, 0] (descent) or s = 0 (separation, Farkas).
    let s_bound = if dual.kind == BoundKind::Descent {
        dual.s_lower.abs()
    } else {
        0.0
    };
    // Rounding: each sum is off by at most a few ulps of the magnitudes summed.
    const ROUNDING: f64 = 64.0 * f64::EPSILON;
    let mut slack = ROUNDING * value_magnitude;
    for j in 0..q.len() {
        let xj = x_bound(j);
        if q[j] != 0.0 || t[j] != 0.0 {
            slack += (q[j].abs() + ROUNDING * t[j]) * xj;
        }
    }
    slack += (qs.abs() + ROUNDING * ts) * s_bound;
    slack
}

/// Replaces a certificate's lower bound by the one its dual solution proves against
/// `reduced`, and withdraws `certified` when the proven bound no longer meets the stage's
/// tolerance or no dual solution comes with a positive lower bound.
pub(crate) fn confirm(reduced: &ReducedSystem, problem: &Problem, c: &mut Certificate) {
    if !(c.lower > 0.0) {
        // Every ratio is non-negative: zero needs no proof.
        return;
    }
    // The separation's dual (last) first: its bound is `mu_lo` itself and usually enough; the
    // others only while the bound proven so far leaves the gap open.
    let mut transpose = Transpose::default();
    let mut proven: Option<(f64, &LevelDual)> = None;
    for d in c.duals.iter().rev() {
        if let Some(l) = bound_with(reduced, problem, d, &mut transpose)
            && proven.is_none_or(|(best, _)| l > best)
        {
            proven = Some((l, d));
        }
        if let Some((l, d)) = proven
            && c.upper - l.min(c.upper) <= d.tolerance * c.upper + d.absolute_tolerance
        {
            break;
        }
    }
    match proven {
        Some((lower, dual)) => {
            let lower = lower.min(c.upper);
            if lower < c.lower {
                c.lower = lower;
            }
            let gap = c.upper - c.lower;
            if c.certified && gap > dual.tolerance * c.upper + dual.absolute_tolerance {
                c.certified = false;
                c.note = format!(
                    "the lower bound checked against M U = R ({lower:.9}) is below the solver's ({:.9})",
                    dual.claimed
                );
            }
        }
        None => {
            c.lower = 0.0;
            if c.certified {
                c.certified = false;
                c.note = "no dual solution proves the lower bound against M U = R".into();
            }
        }
    }
}
