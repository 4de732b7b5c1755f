//! A small dense LP, `min x[n-1]` subject to `A x <= b` (`x` free, `A` of `rows x n`), solved
//! through its dual in standard form, `min b·y` subject to `Aᵀ y = -e_{n-1}`, `y >= 0`, by a
//! two-phase tableau simplex: the dual's basic solution is the multiplier vector that
//! certifies a bound, and the primal point is read from the tableau's artificial columns.
//! Dantzig's rule, Bland's after a run of degenerate pivots (no cycling), and a pivot cap
//! derived from the size: the time is bounded whatever the data. Hand-written because the
//! allocator must run without a heap and in bounded time; clarabel (the desktop's backend)
//! needs both.

/// How an LP ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LpStatus {
    /// Solved: `x`, `y` and the objective are set.
    Optimal,
    /// No `x` satisfies `A x <= b` (the dual is unbounded).
    Infeasible,
    /// The objective is unbounded below, or the dual could not be made feasible.
    Unbounded,
    /// The pivot cap was reached.
    IterationLimit,
}

/// The LP's buffers.
pub struct Lp<'m> {
    /// `A`, row-major, and `b`.
    pub a: &'m mut [f64],
    /// `b`.
    pub b: &'m mut [f64],
    /// The tableau.
    pub t: &'m mut [f64],
    /// The basis (column indices as `f64`), and the row signs.
    pub basis: &'m mut [f64],
    /// Row signs of the dual's equalities.
    pub sign: &'m mut [f64],
    /// The primal point.
    pub x: &'m mut [f64],
    /// The dual multipliers, one per row of `A`.
    pub y: &'m mut [f64],
    /// Pivots left to the caller's budget (a step's, see `Allocator::set_pivot_budget`): every
    /// pivot of every solve spends from it, and a solve stops when it or its own size's cap is
    /// out.
    pub pivots: usize,
}

const TOL: f64 = 1e-11;

/// Pivots the tableau (`n + 1` rows of width `w`, the objective last) on `(r, c)`. Over row
/// slices, split around the pivot row (no bounds check per entry: a third of a step's
/// instructions were this loop's index arithmetic).
fn pivot(t: &mut [f64], n: usize, w: usize, r: usize, c: usize) {
    let (before, rest) = t[..(n + 1) * w].split_at_mut(r * w);
    let (prow, after) = rest.split_at_mut(w);
    let inv = 1.0 / prow[c];
    for x in prow.iter_mut() {
        *x *= inv;
    }
    prow[c] = 1.0;
    for row in before.chunks_exact_mut(w).chain(after.chunks_exact_mut(w)) {
        let f = row[c];
        if f != 0.0 {
            for (x, p) in row.iter_mut().zip(prow.iter()) {
                *x -= f * p;
            }
            row[c] = 0.0;
        }
    }
}

/// How a run of pivots ended.
enum Run {
    /// No entering column: optimal for the current objective row.
    Optimal,
    /// Column `c` enters without a leaving row: a ray.
    Ray(usize),
    /// The pivot cap.
    Cap,
}

/// Pivots are taken above this fraction of the entering column's largest entry: a pivot of
/// 1e-11 against entries of 1 (a degenerate vertex's rounding) once turned a feasible LP's
/// tableau into a false ray.
const RELATIVE_PIVOT: f64 = 1e-9;

/// Runs simplex pivots on the objective row over columns `0..enter` until optimal, each
/// spent from both the LP's own `cap` and the caller's `budget` (`Run::Cap` when either is
/// out).
fn iterate(
    t: &mut [f64],
    basis: &mut [f64],
    (n, w, enter): (usize, usize, usize),
    cap: &mut usize,
    budget: &mut usize,
) -> Run {
    let obj = n * w;
    let mut degenerate = 0;
    loop {
        let bland = degenerate > 2 * n;
        let mut col = None;
        let mut best = -TOL;
        for j in 0..enter {
            let d = t[obj + j];
            if d < best {
                col = Some(j);
                if bland {
                    break;
                }
                best = d;
            }
        }
        let Some(c) = col else { return Run::Optimal };
        let largest = (0..n).fold(0.0f64, |m, i| m.max(libm::fabs(t[i * w + c])));
        // The least ratio, then among the rows within rounding of it the largest pivot (the
        // most accurate), ties to the lowest basic index (Bland). Pivots relative to the
        // column first; only where none is, any above the absolute tolerance.
        let least = |threshold: f64| {
            (0..n)
                .filter(|&i| t[i * w + c] > threshold)
                .map(|i| t[i * w + w - 1] / t[i * w + c])
                .fold(f64::INFINITY, f64::min)
        };
        let mut threshold = TOL.max(RELATIVE_PIVOT * largest);
        let mut ratio = least(threshold);
        if !ratio.is_finite() {
            threshold = TOL;
            ratio = least(threshold);
        }
        if !ratio.is_finite() {
            return Run::Ray(c);
        }
        let slack = 1e-12 * (1.0 + libm::fabs(ratio));
        let mut row: Option<usize> = None;
        for i in 0..n {
            let a = t[i * w + c];
            if a > threshold && t[i * w + w - 1] / a <= ratio + slack {
                let better = match row {
                    None => true,
                    Some(r) => {
                        let b = t[r * w + c];
                        if bland { basis[i] < basis[r] } else { a > b }
                    }
                };
                if better {
                    row = Some(i);
                }
            }
        }
        let Some(r) = row else { return Run::Ray(c) };
        if *cap == 0 || *budget == 0 {
            return Run::Cap;
        }
        *cap -= 1;
        *budget -= 1;
        degenerate = if ratio <= TOL { degenerate + 1 } else { 0 };
        pivot(t, n, w, r, c);
        basis[r] = c as f64;
    }
}

/// True when the ray of entering column `c` (with the basic columns' changes) is a Farkas
/// certificate of the primal's infeasibility: `r >= 0`, `Aᵀ r = 0` and `b·r < 0`, checked
/// against the LP's own data, so that a tableau spoiled by rounding is not believed.
fn is_ray(lp: &Lp, rows: usize, n: usize, c: usize) -> bool {
    let w = rows + n + 1;
    let weight = |j: usize| -> f64 {
        if j == c {
            return 1.0;
        }
        (0..n)
            .find(|&k| lp.basis[k] as usize == j)
            .map_or(0.0, |k| -lp.t[k * w + c])
    };
    let (mut br, mut scale) = (0.0, 0.0f64);
    for j in 0..rows {
        let r = weight(j);
        if r < -1e-12 {
            return false;
        }
        br += lp.b[j] * r;
        scale = scale.max(libm::fabs(r));
    }
    // An artificial in the ray would leave the equalities.
    if (0..n).any(|k| lp.basis[k] as usize >= rows && libm::fabs(lp.t[k * w + c]) > 1e-12) {
        return false;
    }
    let balanced = (0..n).all(|k| {
        let s: f64 = (0..rows).map(|j| lp.a[j * n + k] * weight(j)).sum();
        libm::fabs(s) <= 1e-9 * scale.max(1.0)
    });
    balanced && br < 0.0
}

/// Solves the LP over the first `rows` rows of `lp.a` (`n` columns); with `warm`, starting
/// from the basis the last optimal solve left in `lp.basis` (the same rows and columns, other
/// numbers: a Dinkelbach step's next level), which usually needs no phase 1 and a pivot or two
/// in phase 2 instead of a dozen. A start that is singular or not feasible here falls back to
/// the cold start.
pub fn solve(lp: &mut Lp, rows: usize, n: usize, warm: bool) -> LpStatus {
    if warm && warm_start(lp, rows, n) {
        let status = finish(lp, rows, n, 50 * (rows + n));
        // A warm start that went wrong numerically is tried once more from scratch.
        if status != LpStatus::IterationLimit {
            return status;
        }
    }
    cold(lp, rows, n)
}

/// Writes the dual's equalities into the tableau with the artificial basis; the signs make
/// the right-hand sides non-negative.
fn setup(lp: &mut Lp, rows: usize, n: usize) {
    let w = rows + n + 1;
    let (t, a) = (&mut lp.t[..(n + 1) * w], &lp.a[..rows * n]);
    for (k, row) in t.chunks_exact_mut(w).enumerate() {
        if k == n {
            // The objective row, written by each phase.
            row.fill(0.0);
            break;
        }
        let f = if k == n - 1 { -1.0 } else { 0.0 };
        let sign = if f < 0.0 { -1.0 } else { 1.0 };
        lp.sign[k] = sign;
        for (x, ak) in row[..rows].iter_mut().zip(a.iter().skip(k).step_by(n)) {
            *x = sign * ak;
        }
        row[rows..].fill(0.0);
        row[rows + k] = 1.0;
        row[w - 1] = sign * f;
    }
}

/// Pivots the previous basis (in `lp.basis`) into a fresh tableau; false when a column has no
/// usable pivot or the basic solution is not feasible.
fn warm_start(lp: &mut Lp, rows: usize, n: usize) -> bool {
    let mut previous = [0usize; MAX_WARM];
    if n > MAX_WARM {
        return false;
    }
    for k in 0..n {
        previous[k] = lp.basis[k] as usize;
        if previous[k] >= rows {
            return false;
        }
    }
    setup(lp, rows, n);
    let w = rows + n + 1;
    // Each row starts with its artificial; each previous column replaces one of them.
    for k in 0..n {
        lp.basis[k] = (rows + k) as f64;
    }
    for &c in &previous[..n] {
        let mut best = (None, 1e-9);
        for k in 0..n {
            let v = libm::fabs(lp.t[k * w + c]);
            if lp.basis[k] as usize >= rows && v > best.1 {
                best = (Some(k), v);
            }
        }
        let Some(r) = best.0 else { return false };
        pivot(lp.t, n, w, r, c);
        lp.basis[r] = c as f64;
    }
    (0..n).all(|k| lp.t[k * w + w - 1] >= -1e-12)
}

/// Largest LP width (variables) a warm start handles (its basis is copied to the stack).
pub const MAX_WARM: usize = 64;

/// The cold start: phase 1 on the artificials, then phase 2.
fn cold(lp: &mut Lp, rows: usize, n: usize) -> LpStatus {
    let w = rows + n + 1;
    setup(lp, rows, n);
    let t = &mut lp.t[..(n + 1) * w];
    for k in 0..n {
        lp.basis[k] = (rows + k) as f64;
    }
    // Phase 1: the artificials' sum.
    let obj = n * w;
    for k in 0..n {
        for j in 0..rows {
            t[obj + j] -= t[k * w + j];
        }
        t[obj + w - 1] -= t[k * w + w - 1];
    }
    let mut cap = 50 * (rows + n);
    match iterate(t, lp.basis, (n, w, rows), &mut cap, &mut lp.pivots) {
        Run::Cap => return LpStatus::IterationLimit,
        // Phase 1 is bounded below by 0: a ray here is a reduced cost of rounding size with
        // no pivot, the end of phase 1 (whose objective then says whether it succeeded).
        Run::Ray(_) | Run::Optimal => {}
    }
    if t[obj + w - 1] < -1e-9 {
        return LpStatus::Unbounded;
    }
    // Artificials left in the basis at zero: pivot them out where a row allows.
    for k in 0..n {
        if (lp.basis[k] as usize) < rows {
            continue;
        }
        if let Some(c) = (0..rows).find(|&j| libm::fabs(t[k * w + j]) > 1e-9) {
            pivot(t, n, w, k, c);
            lp.basis[k] = c as f64;
        }
    }
    finish(lp, rows, n, cap)
}

/// Phase 2 from a feasible basis of the tableau, and the solution.
fn finish(lp: &mut Lp, rows: usize, n: usize, mut cap: usize) -> LpStatus {
    let w = rows + n + 1;
    let obj = n * w;
    let t = &mut lp.t[..(n + 1) * w];
    // Phase 2: the costs b.
    for j in 0..w {
        t[obj + j] = if j < rows { lp.b[j] } else { 0.0 };
    }
    for k in 0..n {
        let bk = lp.basis[k] as usize;
        let cost = if bk < rows { lp.b[bk] } else { 0.0 };
        if cost != 0.0 {
            for j in 0..w {
                t[obj + j] -= cost * t[k * w + j];
            }
        }
    }
    match iterate(t, lp.basis, (n, w, rows), &mut cap, &mut lp.pivots) {
        Run::Cap => return LpStatus::IterationLimit,
        // Infeasible only with its proof; a ray the data refutes is a numerical failure.
        Run::Ray(c) => {
            return if is_ray(lp, rows, n, c) {
                LpStatus::Infeasible
            } else {
                LpStatus::IterationLimit
            };
        }
        Run::Optimal => {}
    }
    let t = &lp.t[..(n + 1) * w];
    lp.y[..rows].fill(0.0);
    for k in 0..n {
        let bk = lp.basis[k] as usize;
        if bk < rows {
            lp.y[bk] = t[k * w + w - 1].max(0.0);
        }
    }
    // The primal point: the simplex multipliers, minus the artificials' reduced costs.
    for k in 0..n {
        lp.x[k] = -lp.sign[k] * t[obj + rows + k];
    }
    LpStatus::Optimal
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Solves `min x[n-1]` s.t. `A x <= b` for small data, in fixed buffers.
    fn run(
        a: &[f64],
        b: &[f64],
        n: usize,
        warm_from: Option<&[f64]>,
    ) -> (LpStatus, [f64; 4], [f64; 8]) {
        let rows = b.len();
        let (mut am, mut bm) = ([0.0; 32], [0.0; 8]);
        am[..a.len()].copy_from_slice(a);
        bm[..rows].copy_from_slice(b);
        let (mut t, mut basis, mut sign, mut x, mut y) =
            ([0.0; 128], [0.0; 4], [0.0; 4], [0.0; 4], [0.0; 8]);
        if let Some(start) = warm_from {
            basis[..n].copy_from_slice(start);
        }
        let mut lp = Lp {
            pivots: usize::MAX,
            a: &mut am,
            b: &mut bm,
            t: &mut t,
            basis: &mut basis,
            sign: &mut sign,
            x: &mut x,
            y: &mut y,
        };
        let status = solve(&mut lp, rows, n, warm_from.is_some());
        (status, x, y)
    }

    #[test]
    fn the_least_largest_distance_is_found_with_its_proof() {
        // min s subject to |x - 1| <= s and |x + 1| <= s: x = 0, s = 1.
        let a = [1.0, -1.0, -1.0, -1.0, 1.0, -1.0, -1.0, -1.0];
        let b = [1.0, -1.0, -1.0, 1.0];
        let (status, x, y) = run(&a, &b, 2, None);
        assert_eq!(status, LpStatus::Optimal);
        assert!((x[0]).abs() < 1e-12 && (x[1] - 1.0).abs() < 1e-12, "{x:?}");
        // The multipliers prove s >= 1: -b·y = 1 with Aᵀ y = -e_s.
        let bound: f64 = -(0..4).map(|i| b[i] * y[i]).sum::<f64>();
        assert!((bound - 1.0).abs() < 1e-12, "{bound}");
        for k in 0..2 {
            let s: f64 = (0..4).map(|i| a[i * 2 + k] * y[i]).sum();
            assert!((s + if k == 1 { 1.0 } else { 0.0 }).abs() < 1e-12);
        }
    }

    #[test]
    fn an_empty_feasible_set_is_infeasible_with_a_checked_ray() {
        // x <= -1 and x >= 1, and s >= -10.
        let a = [1.0, 0.0, -1.0, 0.0, 0.0, -1.0];
        let b = [-1.0, -1.0, 10.0];
        assert_eq!(run(&a, &b, 2, None).0, LpStatus::Infeasible);
    }

    #[test]
    fn a_warm_start_from_the_optimal_basis_gives_the_same_optimum() {
        let a = [1.0, -1.0, -1.0, -1.0, 1.0, -1.0, -1.0, -1.0];
        let b = [1.0, -1.0, -1.0, 1.0];
        let (_, cold, y) = run(&a, &b, 2, None);
        // The basis of the cold solve: the rows with positive multipliers.
        let basic: [f64; 2] = {
            let mut k = (0..4).filter(|&i| y[i] > 0.0).map(|i| i as f64);
            [k.next().unwrap_or(0.0), k.next().unwrap_or(1.0)]
        };
        let (status, warm, _) = run(&a, &b, 2, Some(&basic));
        assert_eq!(status, LpStatus::Optimal);
        assert!((warm[1] - cold[1]).abs() < 1e-12, "{warm:?} {cold:?}");
    }
}
