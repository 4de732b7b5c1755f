//! The solution space of `M U = R`: every unknown of interest as an affine function of the
//! free ones, chosen as the desktop does (the motor torques last, so that they are the free
//! unknowns where they span the space), by Gauss-Jordan elimination with partial pivoting.

/// The solution space's buffers and result.
pub struct Space<'m> {
    /// `[M | R]` row-major, the columns in pivoting order.
    pub a: &'m mut [f64],
    /// The columns in pivoting order, and each column's place in it (small integers as `f64`).
    pub order: &'m mut [f64],
    /// Each column's place in `order`.
    pub position: &'m mut [f64],
    /// Places passed over for want of a pivot.
    pub skipped: &'m mut [f64],
    /// Per column, its pivot row, or -1 for a free unknown.
    pub pivot: &'m mut [f64],
    /// Per column, `interest + 1` values: the offset, then one coefficient per free unknown.
    pub affine: &'m mut [f64],
    /// The free unknowns' columns.
    pub free: &'m mut [f64],
}

/// What the elimination found.
#[derive(Debug, Clone, Copy)]
pub struct Found {
    /// Dimension of the solution space.
    pub dimension: usize,
    /// True when `M U = R` has a solution (residual within 1e-8 of `R`'s scale).
    pub consistent: bool,
}

/// Builds the solution space of the `rows x n` system `m u = r` (`m` row-major); `torque[c]`
/// marks the motor columns.
pub fn solve(
    m: &[f64],
    r: &[f64],
    rows: usize,
    n: usize,
    torque: impl Fn(usize) -> bool,
    sp: &mut Space,
) -> Found {
    let mut k = 0;
    for pass in [false, true] {
        for c in (0..n).filter(|&c| torque(c) == pass) {
            sp.order[k] = c as f64;
            sp.position[c] = k as f64;
            k += 1;
        }
    }
    let w = n + 1;
    let a = &mut sp.a[..rows * w];
    let mut scale = 0.0f64;
    for i in 0..rows {
        for c in 0..n {
            let x = m[i * n + c];
            a[i * w + sp.position[c] as usize] = x;
            scale = scale.max(libm::fabs(x));
        }
        a[i * w + n] = r[i];
    }
    let tol = 1e-10 * scale.max(f64::MIN_POSITIVE);
    for p in sp.pivot[..n].iter_mut() {
        *p = -1.0;
    }
    let (mut row, mut skipped) = (0, 0);
    for j in 0..n {
        if row == rows {
            break;
        }
        let (mut p, mut best) = (row, -1.0);
        for i in row..rows {
            let x = libm::fabs(a[i * w + j]);
            if x > best {
                (p, best) = (i, x);
            }
        }
        if best <= tol {
            sp.skipped[skipped] = j as f64;
            skipped += 1;
            continue;
        }
        if p != row {
            for c in 0..w {
                a.swap(row * w + c, p * w + c);
            }
        }
        // Over row slices split around the pivot row (no bounds check per entry).
        let (before, rest) = a.split_at_mut(row * w);
        let (prow, after) = rest.split_at_mut(w);
        let inv = 1.0 / prow[j];
        for x in prow[j + 1..].iter_mut() {
            *x *= inv;
        }
        for s in &sp.skipped[..skipped] {
            prow[*s as usize] *= inv;
        }
        prow[j] = 1.0;
        for other in before.chunks_exact_mut(w).chain(after.chunks_exact_mut(w)) {
            let f = other[j];
            if f == 0.0 {
                continue;
            }
            other[j] = 0.0;
            for (x, p) in other[j + 1..].iter_mut().zip(&prow[j + 1..]) {
                *x -= f * p;
            }
            for s in &sp.skipped[..skipped] {
                let s = *s as usize;
                other[s] -= f * prow[s];
            }
        }
        sp.pivot[sp.order[j] as usize] = row as f64;
        row += 1;
    }
    let rank = row;
    let residual: f64 = (rank..rows).map(|i| a[i * w + n] * a[i * w + n]).sum();
    let r_scale = r[..rows].iter().fold(1.0f64, |s, x| s.max(libm::fabs(*x)));
    let mut d = 0;
    for c in 0..n {
        if sp.pivot[c] < 0.0 {
            sp.free[d] = c as f64;
            d += 1;
        }
    }
    for c in 0..n {
        let form = &mut sp.affine[c * w..(c + 1) * w];
        form.fill(0.0);
        if sp.pivot[c] >= 0.0 {
            let i = sp.pivot[c] as usize;
            form[0] = a[i * w + n];
            for (k, f) in sp.free[..d].iter().enumerate() {
                form[1 + k] = -a[i * w + sp.position[*f as usize] as usize];
            }
        } else {
            for (k, f) in sp.free[..d].iter().enumerate() {
                if *f as usize == c {
                    form[1 + k] = 1.0;
                }
            }
        }
    }
    Found {
        dimension: d,
        consistent: libm::sqrt(residual) <= 1e-8 * r_scale,
    }
}
