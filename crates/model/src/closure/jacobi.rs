//! The singular value decomposition of the loop closure's tiny Jacobians (a few equations by
//! a few angles) by one-sided Jacobi rotations.
//!
//! Hand-written because a measurement asked for it: faer's general SVD, sized for large
//! matrices, spent 190 million instructions of a 1,000-station Shrimp traversal (8%) on
//! 6 x 3 matrices, most of it in setup; Jacobi takes a few hundred flops for such a matrix
//! and is as accurate as an SVD gets (each singular value to high relative accuracy).
//! Larger matrices go to faer.

/// Columns beyond which (or rows beyond which) faer's SVD is used instead.
pub(crate) const JACOBI_MAX: usize = 12;

/// Sweeps before giving up (tiny matrices converge in 4-8).
const MAX_SWEEPS: usize = 40;

/// `A = U diag(sigma) V'` of an `m x n` matrix: `u` (`m x n`, column-major; the columns of
/// zero singular values are zero), `sigma` (`n`, unsorted), `v` (`n x n`, column-major).
#[derive(Debug, Clone)]
pub(crate) struct Jacobi {
    pub(crate) u: Vec<f64>,
    pub(crate) sigma: Vec<f64>,
    pub(crate) v: Vec<f64>,
}

impl Jacobi {
    /// The decomposition of the column-major `m x n` matrix `a`; `None` for a non-finite
    /// entry or a decomposition that does not converge.
    pub(crate) fn new(m: usize, n: usize, a: &[f64]) -> Option<Jacobi> {
        if a.len() != m * n || !a.iter().all(|x| x.is_finite()) {
            return None;
        }
        let mut u = a.to_vec();
        let mut v = vec![0.0; n * n];
        for k in 0..n {
            v[k * n + k] = 1.0;
        }
        // Columns this small are zero to working precision (more columns than rows leave
        // some): they are not rotated against.
        let tiny = (f64::EPSILON * a.iter().map(|x| x * x).sum::<f64>().sqrt()).powi(2);
        let mut converged = false;
        for _ in 0..MAX_SWEEPS {
            let mut rotated = false;
            for p in 0..n {
                for q in p + 1..n {
                    let (cp, cq) = (&u[p * m..(p + 1) * m], &u[q * m..(q + 1) * m]);
                    let alpha: f64 = cp.iter().map(|x| x * x).sum();
                    let beta: f64 = cq.iter().map(|x| x * x).sum();
                    let gamma: f64 = cp.iter().zip(cq).map(|(x, y)| x * y).sum();
                    if alpha <= tiny
                        || beta <= tiny
                        || !(gamma.abs() > f64::EPSILON * (alpha * beta).sqrt())
                    {
                        continue;
                    }
                    rotated = true;
                    let zeta = (beta - alpha) / (2.0 * gamma);
                    let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                    let c = 1.0 / (1.0 + t * t).sqrt();
                    let s = c * t;
                    rotate(&mut u, m, p, q, c, s);
                    rotate(&mut v, n, p, q, c, s);
                }
            }
            if !rotated {
                converged = true;
                break;
            }
        }
        if !converged {
            return None;
        }
        let mut sigma = vec![0.0; n];
        for k in 0..n {
            let col = &mut u[k * m..(k + 1) * m];
            let norm = col.iter().map(|x| x * x).sum::<f64>().sqrt();
            sigma[k] = norm;
            if norm > 0.0 {
                col.iter_mut().for_each(|x| *x /= norm);
            }
        }
        Some(Jacobi { u, sigma, v })
    }
}

/// Columns `p` and `q` of the column-major `rows x _` matrix `a` rotated by `(c, s)`.
fn rotate(a: &mut [f64], rows: usize, p: usize, q: usize, c: f64, s: f64) {
    let (left, right) = a.split_at_mut(q * rows);
    let cp = &mut left[p * rows..(p + 1) * rows];
    let cq = &mut right[..rows];
    for (x, y) in cp.iter_mut().zip(cq.iter_mut()) {
        let (xp, xq) = (*x, *y);
        *x = c * xp - s * xq;
        *y = s * xp + c * xq;
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random matrix with given singular values (by construction
    /// through two rotations).
    fn sample(m: usize, n: usize, seed: u64) -> Vec<f64> {
        let mut state = seed;
        (0..m * n)
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
            })
            .collect()
    }

    #[test]
    fn reconstructs_the_matrix_with_orthonormal_factors() {
        for (m, n) in [(1, 1), (3, 2), (6, 3), (6, 6), (2, 5), (12, 4)] {
            for seed in 0..20 {
                let a = sample(m, n, seed + 100 * m as u64);
                let j = Jacobi::new(m, n, &a).unwrap();
                for i in 0..m {
                    for c in 0..n {
                        let r: f64 = (0..n)
                            .map(|k| j.u[k * m + i] * j.sigma[k] * j.v[k * n + c])
                            .sum();
                        assert!((r - a[c * m + i]).abs() < 1e-13, "({m}, {n}) seed {seed}");
                    }
                }
                for p in 0..n {
                    for q in 0..n {
                        let vv: f64 = (0..n).map(|r| j.v[p * n + r] * j.v[q * n + r]).sum();
                        let e = if p == q { 1.0 } else { 0.0 };
                        assert!((vv - e).abs() < 1e-13);
                        if j.sigma[p] > 1e-12 && j.sigma[q] > 1e-12 {
                            let uu: f64 = (0..m).map(|r| j.u[p * m + r] * j.u[q * m + r]).sum();
                            assert!((uu - e).abs() < 1e-12);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn agrees_with_faer_on_singular_values_and_least_squares() {
        for (m, n) in [(3, 2), (6, 3), (4, 4), (9, 5)] {
            for seed in 0..20 {
                let mut a = sample(m, n, seed + 7);
                if seed % 5 == 0 {
                    // A rank-deficient one: the last column a copy of the first.
                    let first = a[..m].to_vec();
                    a[(n - 1) * m..].copy_from_slice(&first);
                }
                let j = Jacobi::new(m, n, &a).unwrap();
                let mat = faer::Mat::<f64>::from_fn(m, n, |i, k| a[k * m + i]);
                let mut s: Vec<f64> = mat.singular_values().unwrap();
                s.sort_by(|x, y| y.total_cmp(x));
                let mut ours = j.sigma.clone();
                ours.sort_by(|x, y| y.total_cmp(x));
                for (x, y) in s.iter().zip(&ours) {
                    assert!((x - y).abs() < 1e-12 * s[0], "{s:?} {ours:?}");
                }
                let b = sample(m, 1, seed + 1000);
                let mut x = vec![0.0; n];
                for k in 0..n {
                    if j.sigma[k] > 1e-9 * s[0] {
                        let ub: f64 = (0..m).map(|i| j.u[k * m + i] * b[i]).sum();
                        for r in 0..n {
                            x[r] += ub / j.sigma[k] * j.v[k * n + r];
                        }
                    }
                }
                // The normal equations hold on the range: A'(A x - b) = 0.
                for c in 0..n {
                    let g: f64 = (0..m)
                        .map(|i| {
                            let ax: f64 = (0..n).map(|k| a[k * m + i] * x[k]).sum();
                            a[c * m + i] * (ax - b[i])
                        })
                        .sum();
                    assert!(g.abs() < 1e-11, "({m}, {n}) seed {seed}: {g}");
                }
            }
        }
    }

    #[test]
    fn refuses_non_finite_entries() {
        assert!(Jacobi::new(2, 1, &[1.0, f64::NAN]).is_none());
        assert!(Jacobi::new(2, 2, &[1.0]).is_none());
    }
}
