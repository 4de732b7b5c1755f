//! Small dense Householder kernels: the in-place column-pivoted elimination of the loop
//! (chord) columns and least squares. Hand-written on purpose: the blocks are a few rows wide
//! and eliminated in place, column-major, inside the per-state loop, where a general
//! factorisation's allocation and setup cost more than the work (measured in the reduction
//! benchmark).

/// Column-pivoted Householder elimination of the first `nc` columns of the column-major
/// `m x width` block `data` (applied to every column); returns the numerical rank. Afterwards
/// rows `rank..` have (numerically) zero entries in the first `nc` columns.
///
/// The column permutation and the reflector live in caller-owned buffers (the per-state path
/// allocates nothing); returns the rank, `perm` the pivot order.
pub(crate) fn householder_eliminate_in(
    data: &mut [f64],
    m: usize,
    width: usize,
    nc: usize,
    perm: &mut Vec<usize>,
    v: &mut Vec<f64>,
) -> usize {
    eliminate(data, m, width, nc, perm, v, |_, _, _| {})
}

/// [`householder_eliminate_in`], with the reflectors applied to the `cols` more column-major
/// `m`-row columns of `extra` too (columns eliminated along with the block's, kept apart).
#[allow(clippy::too_many_arguments)]
pub(crate) fn householder_eliminate_with(
    data: &mut [f64],
    m: usize,
    width: usize,
    nc: usize,
    perm: &mut Vec<usize>,
    v: &mut Vec<f64>,
    extra: &mut [f64],
    cols: usize,
) -> usize {
    eliminate(data, m, width, nc, perm, v, |k, v, vnorm2| {
        for j in 0..cols {
            reflect(&mut extra[j * m + k..(j + 1) * m], v, vnorm2);
        }
    })
}

/// [`householder_eliminate_in`], handing each reflector to `keep(k, v[k..m], |v|²)` as it is
/// applied.
fn eliminate(
    data: &mut [f64],
    m: usize,
    width: usize,
    nc: usize,
    perm: &mut Vec<usize>,
    v: &mut Vec<f64>,
    mut keep: impl FnMut(usize, &[f64], f64),
) -> usize {
    perm.clear();
    perm.extend(0..nc);
    if m == 0 || nc == 0 {
        return 0;
    }
    let col_norm2 = |data: &[f64], c: usize, from: usize| {
        data[c * m + from..(c + 1) * m]
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
    };
    let scale = (0..nc)
        .map(|c| col_norm2(data, c, 0))
        .fold(0.0f64, f64::max)
        .sqrt();
    let tol = 1e-10 * scale.max(f64::MIN_POSITIVE);
    v.clear();
    v.resize(m, 0.0);
    let mut rank = 0;
    for k in 0..nc.min(m) {
        let (best, norm2) = (k..nc)
            .map(|c| (c, col_norm2(data, perm[c], k)))
            .fold((k, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        let norm = norm2.max(0.0).sqrt();
        if norm <= tol {
            break;
        }
        perm.swap(k, best);
        let c = perm[k];
        let head = data[c * m + k];
        let alpha = if head > 0.0 { -norm } else { norm };
        v[k..m].copy_from_slice(&data[c * m + k..(c + 1) * m]);
        v[k] -= alpha;
        let vnorm2: f64 = v[k..m].iter().map(|x| x * x).sum();
        if vnorm2 > 0.0 {
            for j in 0..width {
                reflect(&mut data[j * m + k..(j + 1) * m], &v[k..m], vnorm2);
            }
        }
        keep(k, &v[k..m], vnorm2);
        rank += 1;
    }
    rank
}

/// Applies the reflector `I - 2 v vᵀ / |v|²` to `col`.
fn reflect(col: &mut [f64], v: &[f64], vnorm2: f64) {
    if vnorm2 > 0.0 {
        let dot: f64 = col.iter().zip(v).map(|(a, b)| a * b).sum();
        let f = 2.0 * dot / vnorm2;
        if f != 0.0 {
            for (a, b) in col.iter_mut().zip(v) {
                *a -= f * b;
            }
        }
    }
}

/// Back substitution on the eliminated column-major block: `x[perm[k]]` for `k < rank` from
/// the right-hand side `b` (already reflected), the other entries zero.
pub(crate) fn back_substitute(
    data: &[f64],
    m: usize,
    perm: &[usize],
    rank: usize,
    b: &[f64],
    x: &mut [f64],
) {
    for xi in x.iter_mut() {
        *xi = 0.0;
    }
    for k in (0..rank).rev() {
        let c = perm[k];
        let mut s = b[k];
        for &cc in &perm[k + 1..rank] {
            s -= data[cc * m + k] * x[cc];
        }
        x[c] = s / data[c * m + k];
    }
}

/// Least squares `min |A x - b|` for a small dense `A` (rows x n, row-major) by
/// column-pivoted Householder QR; rank-deficient directions are set to zero (a basic solution).
///
/// Complexity: O(rows n²).
pub fn least_squares(a: &[Vec<f64>], b: &[f64], n: usize) -> Vec<f64> {
    let mut x = vec![0.0; n];
    if n > 0 {
        LeastSquares::factor(a, n).solve(b, &mut x);
    }
    x
}

/// [`least_squares`] on the column-major `m x (n + 1)` block `[A | b]` in `data` (overwritten),
/// the solution into `x`, with caller-owned buffers for the pivot order and the reflector.
pub(crate) fn least_squares_in(
    data: &mut [f64],
    m: usize,
    n: usize,
    x: &mut [f64],
    perm: &mut Vec<usize>,
    v: &mut Vec<f64>,
) {
    let rank = householder_eliminate_in(data, m, n + 1, n, perm, v);
    back_substitute(data, m, perm, rank, &data[n * m..], x);
}

/// A column-pivoted Householder factorisation of a small dense matrix `A`, kept to solve
/// [`least_squares`] problems with the same `A` and several right-hand sides (an iteration
/// whose matrix stays and whose targets move). Each solve gives what [`least_squares`] gives.
/// [`LeastSquares::refactor`] factors another matrix in the same buffers.
#[derive(Debug, Clone, Default)]
pub struct LeastSquares {
    rows: usize,
    cols: usize,
    rank: usize,
    /// The eliminated `A`, column-major.
    data: Vec<f64>,
    perm: Vec<usize>,
    /// Reflector `k` in `reflectors[k * rows..]`, zero before row `k`; its squared norm.
    reflectors: Vec<f64>,
    norms2: Vec<f64>,
    /// The right-hand side being reflected; the reflector being built.
    work: Vec<f64>,
    v: Vec<f64>,
}

impl LeastSquares {
    /// Factors `A` (`a.len()` rows of at least `n` entries, row-major; entries past `n` are
    /// ignored).
    pub fn factor(a: &[Vec<f64>], n: usize) -> LeastSquares {
        let mut ls = LeastSquares::default();
        ls.refactor(a.iter().map(Vec::as_slice), n);
        ls
    }

    /// Factors the matrix whose rows are `rows` (each at least `n` entries; entries past `n`
    /// are ignored) in this factorisation's buffers: no allocation once they have grown to
    /// its size.
    pub fn refactor<'a, I>(&mut self, rows: I, n: usize)
    where
        I: IntoIterator<Item = &'a [f64]>,
        I::IntoIter: ExactSizeIterator,
    {
        let rows = rows.into_iter();
        let m = rows.len();
        self.data.clear();
        self.data.resize(m * n, 0.0);
        for (i, row) in rows.enumerate() {
            for (j, &x) in row.iter().take(n).enumerate() {
                self.data[j * m + i] = x;
            }
        }
        let k = n.min(m);
        self.reflectors.clear();
        self.reflectors.resize(m * k, 0.0);
        self.norms2.clear();
        self.norms2.resize(k, 0.0);
        let (reflectors, norms2) = (&mut self.reflectors, &mut self.norms2);
        self.rank = eliminate(
            &mut self.data,
            m,
            n,
            n,
            &mut self.perm,
            &mut self.v,
            |k, vk, n2| {
                reflectors[k * m + k..(k + 1) * m].copy_from_slice(vk);
                norms2[k] = n2;
            },
        );
        self.rows = m;
        self.cols = n;
        self.work.clear();
        self.work.resize(m, 0.0);
    }

    /// The numerical rank of `A`.
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// The least-squares solution for the right-hand side `b` (`rows` entries) into `x`
    /// (`cols` entries); rank-deficient directions are zero. Mismatched lengths give NaN.
    pub fn solve(&mut self, b: &[f64], x: &mut [f64]) {
        let m = self.rows;
        if b.len() != m || x.len() != self.cols {
            x.fill(f64::NAN);
            return;
        }
        self.work.copy_from_slice(b);
        for k in 0..self.rank {
            let v = &self.reflectors[k * m + k..(k + 1) * m];
            reflect(&mut self.work[k..], v, self.norms2[k]);
        }
        back_substitute(&self.data, m, &self.perm, self.rank, &self.work, x);
    }
}

/// Solves the small full-column-rank system `W x = b` (`n <= 6` columns of at most 6 rows, the
/// rows past `W`'s own zero in both `cols` and `b`) in the least-squares sense through the
/// normal equations and an L D L^T factorisation on the stack; `None` when `W` is not clearly
/// of full column rank (a pivot below `1e-8` of the largest diagonal), for the caller to fall
/// back to [`least_squares_in`].
///
/// For the recovery of tree-joint reactions, whose columns are a joint's unit constraint
/// wrenches moved to a point (condition number a few units): this is about five times fewer
/// instructions than the pivoted Householder on these 6 x 5 blocks (callgrind on the Shrimp's
/// chain), and the solution is re-checked by the per-part residual either way.
pub(crate) fn normal_solve_small(cols: &[[f64; 6]; 6], n: usize, b: &[f64; 6]) -> Option<[f64; 6]> {
    // One copy per column count: constant loop bounds, unrolled without bounds checks.
    match n {
        1 => normal_solve_fixed::<1>(cols, b),
        2 => normal_solve_fixed::<2>(cols, b),
        3 => normal_solve_fixed::<3>(cols, b),
        4 => normal_solve_fixed::<4>(cols, b),
        5 => normal_solve_fixed::<5>(cols, b),
        6 => normal_solve_fixed::<6>(cols, b),
        _ => None,
    }
}

/// [`normal_solve_small`] for `N` columns.
fn normal_solve_fixed<const N: usize>(cols: &[[f64; 6]; 6], b: &[f64; 6]) -> Option<[f64; 6]> {
    let dot6 = |a: &[f64; 6], c: &[f64; 6]| {
        a[0] * c[0] + a[1] * c[1] + a[2] * c[2] + a[3] * c[3] + a[4] * c[4] + a[5] * c[5]
    };
    let mut g = [[0.0f64; N]; N];
    let mut x = [0.0f64; 6];
    let mut largest = 0.0f64;
    for i in 0..N {
        for j in 0..=i {
            g[i][j] = dot6(&cols[i], &cols[j]);
        }
        x[i] = dot6(&cols[i], b);
        largest = largest.max(g[i][i]);
    }
    if !(largest.is_finite() && largest > 0.0) {
        return None;
    }
    // g = L D L^T in place (unit lower L below the diagonal, D on it): Cholesky's pivots
    // without its square roots, whose latency chains the columns (measured: the 17 solves of
    // a Shrimp verification took about 0.7 µs with them).
    let mut inv = [0.0f64; N];
    for j in 0..N {
        let mut w = [0.0f64; N];
        let mut d = g[j][j];
        for k in 0..j {
            w[k] = g[j][k] * g[k][k];
            d -= g[j][k] * w[k];
        }
        // Pivots are squared singular values: 1e-8 keeps the condition number below 1e4, where
        // squaring it still leaves the solution far inside the verification's tolerance.
        if !(d > 1e-8 * largest) {
            return None;
        }
        g[j][j] = d;
        let r = 1.0 / d;
        inv[j] = r;
        for i in j + 1..N {
            let mut s = g[i][j];
            for k in 0..j {
                s -= g[i][k] * w[k];
            }
            g[i][j] = s * r;
        }
    }
    for i in 0..N {
        let mut s = x[i];
        for k in 0..i {
            s -= g[i][k] * x[k];
        }
        x[i] = s;
    }
    for i in 0..N {
        x[i] *= inv[i];
    }
    for i in (0..N).rev() {
        let mut s = x[i];
        for k in i + 1..N {
            s -= g[k][i] * x[k];
        }
        x[i] = s;
    }
    Some(x)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    /// A well-conditioned test matrix of full rank, `rows x cols`, row-major: Chebyshev
    /// polynomials `T_j` at distinct nodes (shifted by `seed`).
    fn matrix(rows: usize, cols: usize, seed: usize) -> Vec<Vec<f64>> {
        (0..rows)
            .map(|i| {
                let node = std::f64::consts::PI * (i as f64 + 0.5) / rows as f64;
                let t = (node + 0.1 * seed as f64).cos().clamp(-1.0, 1.0);
                (0..cols).map(|j| (j as f64 * t.acos()).cos()).collect()
            })
            .collect()
    }

    #[test]
    fn a_refactored_least_squares_solves_as_a_fresh_one() {
        // One solver through shapes of every kind (tall, square, wide, then tall again):
        // its reused buffers must not carry anything from the previous matrix.
        let mut reused = LeastSquares::default();
        for (k, (m, n)) in [(6, 5), (3, 3), (2, 4), (7, 2), (6, 5)]
            .into_iter()
            .enumerate()
        {
            let a = matrix(m, n, k);
            let b: Vec<f64> = (0..m).map(|i| i as f64 - 1.5).collect();
            reused.refactor(a.iter().map(Vec::as_slice), n);
            let (mut x, mut y) = (vec![0.0; n], vec![0.0; n]);
            reused.solve(&b, &mut x);
            LeastSquares::factor(&a, n).solve(&b, &mut y);
            assert_eq!(x, y, "{m} x {n}");
            assert_eq!(reused.rank(), m.min(n), "{m} x {n}");
        }
    }

    #[test]
    fn the_normal_solve_agrees_with_householder_for_every_column_count() {
        for n in 1..=6 {
            let w = matrix(6, n, n);
            let mut cols = [[0.0; 6]; 6];
            let mut data = Vec::new();
            for (j, col) in cols.iter_mut().take(n).enumerate() {
                for (i, c) in col.iter_mut().enumerate() {
                    *c = w[i][j];
                }
                data.extend_from_slice(col);
            }
            let b: [f64; 6] = std::array::from_fn(|i| 0.5 * i as f64 - 1.0);
            data.extend_from_slice(&b);
            let mut reference = vec![0.0; n];
            least_squares_in(
                &mut data,
                6,
                n,
                &mut reference,
                &mut Vec::new(),
                &mut Vec::new(),
            );
            let x = normal_solve_small(&cols, n, &b).expect("full rank");
            for k in 0..n {
                assert!(
                    (x[k] - reference[k]).abs() < 1e-9,
                    "n = {n}: {x:?} {reference:?}"
                );
            }
        }
        assert!(normal_solve_small(&[[0.0; 6]; 6], 0, &[0.0; 6]).is_none());
        assert!(normal_solve_small(&[[0.0; 6]; 6], 7, &[0.0; 6]).is_none());
    }

    #[test]
    fn least_squares_solves_square_and_tall_systems() {
        let a = vec![vec![2.0, 1.0], vec![1.0, 3.0], vec![0.0, 0.0]];
        let b = vec![3.0, 5.0, 0.0];
        let x = least_squares(&a, &b, 2);
        assert!(
            (x[0] - 0.8).abs() < 1e-12 && (x[1] - 1.4).abs() < 1e-12,
            "{x:?}"
        );
    }

    #[test]
    fn the_normal_solve_agrees_with_householder_and_refuses_dependent_columns() {
        // Column-major 6 x 3, full column rank.
        let w: Vec<f64> = (0..18).map(|k| ((k * 7 + 3) % 11) as f64 - 5.0).collect();
        let b: Vec<f64> = (0..6).map(|k| k as f64 - 2.5).collect();
        let fixed = |w: &[f64]| {
            let mut cols = [[0.0; 6]; 6];
            for (j, col) in cols.iter_mut().take(3).enumerate() {
                col.copy_from_slice(&w[6 * j..6 * j + 6]);
            }
            cols
        };
        let rhs: [f64; 6] = std::array::from_fn(|k| b[k]);
        let x = normal_solve_small(&fixed(&w), 3, &rhs).expect("full rank");
        let mut data = w.clone();
        data.extend_from_slice(&b);
        let mut reference = vec![0.0; 3];
        least_squares_in(
            &mut data,
            6,
            3,
            &mut reference,
            &mut Vec::new(),
            &mut Vec::new(),
        );
        for k in 0..3 {
            assert!((x[k] - reference[k]).abs() < 1e-12, "{x:?} {reference:?}");
        }
        // The third column the sum of the first two.
        let mut dependent = w.clone();
        for i in 0..6 {
            dependent[12 + i] = w[i] + w[6 + i];
        }
        assert!(normal_solve_small(&fixed(&dependent), 3, &rhs).is_none());
        assert!(normal_solve_small(&fixed(&w), 3, &[f64::NAN; 6]).is_some_and(|x| x[0].is_nan()));
    }

    #[test]
    fn householder_reports_rank_of_dependent_columns() {
        // Column-major 3x3: columns (1,2,3), (2,4,6), (5,1,0).
        let mut data = vec![1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 5.0, 1.0, 0.0];
        assert_eq!(
            householder_eliminate_in(&mut data, 3, 3, 2, &mut Vec::new(), &mut Vec::new()),
            1
        );
    }
}
