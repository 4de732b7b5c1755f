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
                let col = &mut data[j * m + k..(j + 1) * m];
                let dot: f64 = col.iter().zip(&v[k..m]).map(|(a, b)| a * b).sum();
                let f = 2.0 * dot / vnorm2;
                if f != 0.0 {
                    for (a, b) in col.iter_mut().zip(&v[k..m]) {
                        *a -= f * b;
                    }
                }
            }
        }
        rank += 1;
    }
    rank
}

/// Least squares `min |A x - b|` for a small dense `A` (rows x n, row-major) by
/// column-pivoted Householder QR; rank-deficient directions are set to zero (a basic solution).
///
/// Complexity: O(rows n²).
pub fn least_squares(a: &[Vec<f64>], b: &[f64], n: usize) -> Vec<f64> {
    if n == 0 {
        return Vec::new();
    }
    let m = a.len();
    // Column-major [A | b].
    let mut data = vec![0.0; m * (n + 1)];
    for (i, (row, &bi)) in a.iter().zip(b).enumerate() {
        for (j, &x) in row.iter().take(n).enumerate() {
            data[j * m + i] = x;
        }
        data[n * m + i] = bi;
    }
    let mut x = vec![0.0; n];
    least_squares_in(&mut data, m, n, &mut x, &mut Vec::new(), &mut Vec::new());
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
    for xi in x.iter_mut() {
        *xi = 0.0;
    }
    let rank = householder_eliminate_in(data, m, n + 1, n, perm, v);
    for k in (0..rank).rev() {
        let c = perm[k];
        let mut s = data[n * m + k];
        for &cc in &perm[k + 1..rank] {
            s -= data[cc * m + k] * x[cc];
        }
        x[c] = s / data[c * m + k];
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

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
    fn householder_reports_rank_of_dependent_columns() {
        // Column-major 3x3: columns (1,2,3), (2,4,6), (5,1,0).
        let mut data = vec![1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 5.0, 1.0, 0.0];
        assert_eq!(
            householder_eliminate_in(&mut data, 3, 3, 2, &mut Vec::new(), &mut Vec::new()),
            1
        );
    }
}
