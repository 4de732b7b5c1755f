//! The body's displacement between two samples from the wheels' rolling conditions: a
//! Gauss-Newton solve on its three components, leaving out the wheels that miss or whose
//! angles break rolling's bounds.

use super::{
    ATTITUDE_OUTPUTS, DETERMINED, ITERATIONS, MAX_EXCLUDED, MIN_KEPT, Odometry, PRIOR, SIDE,
    SINGULAR, V3, WHEEL_OUTPUTS, WHEEL_WORDS, cross, dot, norm, plane, reject, scale, sub,
};
use crate::blob::{Blob, NONE, Tag};

impl Odometry<'_> {
    /// The body's displacement from the wheels' conditions (Gauss-Newton on three unknowns),
    /// leaving out up to [`MAX_EXCLUDED`] wheels whose conditions miss (their scratch flag set
    /// to 0) while at least [`MIN_KEPT`] remain (a rover of fewer wheels leaves none out);
    /// `None` when the wheels taking part do not determine it, or still disagree.
    pub(super) fn solve(
        &mut self,
        blob: &Blob,
        n: usize,
        travel: f64,
        min_travel: f64,
    ) -> Option<V3> {
        // Misses are measured against the largest travel: a wheel that stands while the others
        // roll misses as much as one that rolls while they stand.
        let tolerance = blob.f(Tag::OdoReals, 1) * travel;
        let mut excluded = 0;
        loop {
            let x = self.gauss_newton(n)?;
            let x = self.settle_weak(n, x);
            let mut worst = (0.0, n);
            for i in 0..n {
                if self.scratch[8 * i + 7] == 0.0 {
                    continue;
                }
                let (_, roll, _) = self.residuals(i, x);
                let miss = roll.map_or(0.0, libm::fabs);
                if miss > worst.0 {
                    worst = (miss, i);
                }
            }
            if worst.0 <= tolerance {
                // The lengths agree; the angles must also be rolling's: a wheel whose angle
                // breaks its bounds is left out like one that misses (it pulled `x`).
                let mut breach = (0.0, n);
                for i in 0..n {
                    if self.scratch[8 * i + 7] == 0.0
                        || blob.u(Tag::OdoWheels, WHEEL_WORDS * i) == NONE
                    {
                        continue;
                    }
                    if let Some(theta) = self.direction(i, x, min_travel) {
                        let b = if libm::fabs(theta) >= core::f64::consts::FRAC_PI_2 {
                            f64::INFINITY
                        } else {
                            self.fall(i, theta) - self.bound(i)
                        };
                        if b > breach.0 {
                            breach = (b, i);
                        }
                    }
                }
                if breach.1 == n {
                    return Some(x);
                }
                worst = breach;
            }
            // Wheels that disagree this much (an impact, every wheel slipping) tell nothing.
            if excluded == MAX_EXCLUDED.min(n.saturating_sub(MIN_KEPT)) {
                return None;
            }
            self.scratch[8 * worst.1 + 7] = 0.0;
            excluded += 1;
        }
    }

    /// Wheel `i`'s conditions at the displacement `x`: along its axle, its in-plane length
    /// against `r |psi|` (`None` without an encoder), and its travel `r |psi|` (0 without).
    fn residuals(&self, i: usize, x: V3) -> (f64, Option<f64>, f64) {
        let sc = &self.scratch[8 * i..8 * i + 8];
        let d = [x[0] + sc[0], x[1] + sc[1], x[2] + sc[2]];
        let a = [sc[3], sc[4], sc[5]];
        let t = self.travel(i);
        let roll = t.map(|t| norm(reject(d, a)) - t);
        (dot(d, a), roll, t.unwrap_or(0.0))
    }

    /// The sum of the rolling misses at `x` (the start's merit).
    fn misses(&self, n: usize, x: V3) -> f64 {
        (0..n)
            .filter(|&i| self.scratch[8 * i + 7] != 0.0)
            .filter_map(|i| self.residuals(i, x).1)
            .map(libm::fabs)
            .sum()
    }

    /// `x` with its components along the directions its wheels' lengths decide no better than
    /// the motion's own change over a sample taken from the prior instead (each centre
    /// moving along its last angle's tangent). The lengths' noise is their misfit at `x` (over
    /// the rows left after the three unknowns); a direction's uncertainty is that noise over
    /// the root of its eigenvalue of the lengths' information, against the typical travel
    /// times the typical wheel turn (rolling changes an angle by up to the turn). Exact
    /// lengths (a misfit of rounding) keep every direction; a lunge's or an impact's, a few
    /// per cent, cannot tell directions a degree apart, and then chose them at random.
    fn settle_weak(&self, n: usize, x: V3) -> V3 {
        let mut info = [[0.0; 3]; 3];
        let (mut misfit, mut rows) = (0.0, 0usize);
        let (mut travels, mut kept) = ([0.0f64; 2], 0usize);
        for i in 0..n {
            let sc = &self.scratch[8 * i..8 * i + 8];
            if sc[7] == 0.0 {
                continue;
            }
            let a = [sc[3], sc[4], sc[5]];
            let (_, roll, t) = self.residuals(i, x);
            let Some(roll) = roll else { continue };
            let d = [x[0] + sc[0], x[1] + sc[1], x[2] + sc[2]];
            let p = reject(d, a);
            let np = norm(p);
            if !(np > 0.0) {
                continue;
            }
            let u = scale(1.0 / np, p);
            for r in 0..3 {
                for q in 0..3 {
                    info[r][q] += u[r] * u[q];
                }
            }
            misfit += roll * roll;
            rows += 1;
            travels[0] += t;
            travels[1] += libm::fabs(sc[6]);
            kept += 1;
        }
        if rows <= 3 || kept == 0 {
            return x;
        }
        let noise = libm::sqrt(misfit / (rows - 3) as f64);
        let (travel, turn) = (travels[0] / kept as f64, travels[1] / kept as f64);
        let (lambda, v) = eigen3(info);
        let mut x = x;
        for k in 0..3 {
            if !(noise > turn * travel * libm::sqrt(lambda[k].max(0.0))) {
                continue;
            }
            // The prior's best component along v[k]: each centre's motion along its last
            // radial, least squares.
            let (mut num, mut den) = (0.0, 0.0);
            for i in 0..n {
                let sc = &self.scratch[8 * i..8 * i + 8];
                if sc[7] == 0.0 {
                    continue;
                }
                let Some(radial) = self.last_radial(i, [sc[3], sc[4], sc[5]]) else {
                    continue;
                };
                let d = [x[0] + sc[0], x[1] + sc[1], x[2] + sc[2]];
                let vr = dot(v[k], radial);
                num += dot(d, radial) * vr;
                den += vr * vr;
            }
            if den > 1e-6 * kept as f64 {
                x = sub(x, scale(num / den, v[k]));
            }
        }
        x
    }

    fn gauss_newton(&self, n: usize) -> Option<V3> {
        // Start: of the displacements that move one wheel's centre along its last angle's
        // tangent by its travel, the one the others agree with best (a wheel that jumped onto
        // an edge does not pull the start away, as it would an average).
        let mut best: Option<(f64, V3)> = None;
        for j in 0..n {
            let sc = &self.scratch[8 * j..8 * j + 8];
            if sc[7] == 0.0 || !sc[6].is_finite() {
                continue;
            }
            let a = [sc[3], sc[4], sc[5]];
            let Some((down, fwd)) = plane(a) else {
                continue;
            };
            let th = self.angle[j];
            let tangent = sub(scale(libm::cos(th), fwd), scale(libm::sin(th), down));
            let r = self.out[ATTITUDE_OUTPUTS + WHEEL_OUTPUTS * j + 9];
            let x = sub(scale(r * sc[6], tangent), [sc[0], sc[1], sc[2]]);
            let merit = self.misses(n, x);
            if best.is_none_or(|(m, _)| merit < m) {
                best = Some((merit, x));
            }
        }
        let (_, mut x) = best?;
        for _ in 0..ITERATIONS {
            // `h`, `g`: the normal equations; `info`: their part that carries information
            // on the motion (the lengths' rows, not the variable projection's across rows,
            // which a misfit alone makes).
            let (mut h, mut g) = ([[0.0; 3]; 3], [0.0; 3]);
            let mut info = [[0.0; 3]; 3];
            let (mut hp, mut gp) = ([[0.0; 3]; 3], [0.0; 3]);
            let mut scale_sq = 0.0f64;
            for i in 0..n {
                let sc = &self.scratch[8 * i..8 * i + 8];
                if sc[7] == 0.0 {
                    continue;
                }
                let a = [sc[3], sc[4], sc[5]];
                let (side, roll, t) = self.residuals(i, x);
                scale_sq = scale_sq.max(t * t);
                let mut row = |j: V3, res: f64, informs: bool| {
                    for p in 0..3 {
                        g[p] += j[p] * res;
                        for q in 0..3 {
                            h[p][q] += j[p] * j[q];
                            if informs {
                                info[p][q] += j[p] * j[q];
                            }
                        }
                    }
                };
                row(scale(SIDE, a), SIDE * side, true);
                let d = [x[0] + sc[0], x[1] + sc[1], x[2] + sc[2]];
                // The prior: the centre keeps moving along its last angle's tangent (nothing
                // along the last radial); used only where the wheels leave the motion open.
                if let Some(radial) = self.last_radial(i, a) {
                    let res = dot(d, radial);
                    for p in 0..3 {
                        gp[p] += PRIOR * PRIOR * radial[p] * res;
                        for q in 0..3 {
                            hp[p][q] += PRIOR * PRIOR * radial[p] * radial[q];
                        }
                    }
                }
                let Some(roll) = roll else {
                    continue;
                };
                // The in-plane miss `(|p| - t) p/|p|` with the wheel's direction at its best
                // (variable projection): along `p` its length's miss, across it a row weighted
                // by `(|p| - t)/|p|`, so that a wheel that stands (`t = 0`) holds its centre in
                // both directions and the rows stay smooth where `p` vanishes.
                let p = reject(d, a);
                let np = norm(p);
                if np > 1e-300 {
                    let u = scale(1.0 / np, p);
                    row(u, roll, true);
                    row(scale(roll / np, cross(a, u)), 0.0, false);
                } else {
                    let (down, fwd) = plane(a).unwrap_or(([0.0; 3], [0.0; 3]));
                    row(down, 0.0, true);
                    row(fwd, 0.0, true);
                }
            }
            if solve3(info, [0.0; 3], DETERMINED).is_none() {
                for p in 0..3 {
                    g[p] += gp[p];
                    for q in 0..3 {
                        h[p][q] += hp[p][q];
                    }
                }
            }
            let step = solve3(h, [-g[0], -g[1], -g[2]], SINGULAR)?;
            x = [x[0] + step[0], x[1] + step[1], x[2] + step[2]];
            if norm(step) <= 1e-12 * libm::sqrt(scale_sq).max(1e-9) {
                break;
            }
        }
        x.iter().all(|v| v.is_finite()).then_some(x)
    }
}

/// `a x` for a 3x3 `a`.
#[cfg(test)]
fn apply3(a: [[f64; 3]; 3], x: V3) -> V3 {
    [0, 1, 2].map(|i| (0..3).map(|k| a[i][k] * x[k]).sum())
}

/// The eigenvalues of a symmetric 3x3 `h` and its unit eigenvectors (`v[k]` for `lambda[k]`),
/// by cyclic Jacobi rotations (hand-written: the crate has no linear algebra library, and a
/// 3x3 needs a few sweeps).
fn eigen3(mut h: [[f64; 3]; 3]) -> (V3, [V3; 3]) {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..JACOBI_SWEEPS {
        let off = h[0][1] * h[0][1] + h[0][2] * h[0][2] + h[1][2] * h[1][2];
        let diag = h[0][0] * h[0][0] + h[1][1] * h[1][1] + h[2][2] * h[2][2];
        if !(off > 1e-30 * diag) {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if h[p][q] == 0.0 {
                continue;
            }
            // The rotation in the (p, q) plane that zeroes h[p][q].
            let theta = 0.5 * libm::atan2(2.0 * h[p][q], h[q][q] - h[p][p]);
            let (c, s) = (libm::cos(theta), libm::sin(theta));
            for row in h.iter_mut() {
                let (hp, hq) = (row[p], row[q]);
                row[p] = c * hp - s * hq;
                row[q] = s * hp + c * hq;
            }
            for k in 0..3 {
                let (hp, hq) = (h[p][k], h[q][k]);
                h[p][k] = c * hp - s * hq;
                h[q][k] = s * hp + c * hq;
            }
            for row in v.iter_mut() {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    // The accumulated rotation's columns are the eigenvectors.
    let vectors = [0, 1, 2].map(|k| [v[0][k], v[1][k], v[2][k]]);
    ([h[0][0], h[1][1], h[2][2]], vectors)
}

/// Jacobi sweeps of [`eigen3`], at most (a 3x3 converges to rounding in 4-6).
const JACOBI_SWEEPS: usize = 12;

/// `h x = g` for a symmetric positive semi-definite 3x3 `h` by Cholesky; `None` when a pivot
/// is below `floor` times the largest diagonal.
fn solve3(h: [[f64; 3]; 3], g: V3, floor: f64) -> Option<V3> {
    let big = h[0][0].max(h[1][1]).max(h[2][2]);
    if !(big > 0.0) {
        return None;
    }
    let mut l = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..=i {
            let s: f64 = h[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            if i == j {
                if !(s > floor * big) {
                    return None;
                }
                l[i][i] = libm::sqrt(s);
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    let mut y = [0.0; 3];
    for i in 0..3 {
        y[i] = (g[i] - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>()) / l[i][i];
    }
    let mut x = [0.0; 3];
    for i in (0..3).rev() {
        x[i] = (y[i] - (i + 1..3).map(|k| l[k][i] * x[k]).sum::<f64>()) / l[i][i];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobi_eigenvectors_diagonalise_a_symmetric_matrix() {
        let h = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 1e-9]];
        let (lambda, v) = eigen3(h);
        for k in 0..3 {
            let hv = apply3(h, v[k]);
            for p in 0..3 {
                assert!((hv[p] - lambda[k] * v[k][p]).abs() < 1e-12, "{k}");
            }
            for j in 0..3 {
                let d: f64 = (0..3).map(|p| v[k][p] * v[j][p]).sum();
                assert!((d - f64::from(u8::from(j == k))).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn a_cholesky_solve_recovers_its_right_hand_side_and_refuses_a_singular_matrix() {
        let h = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let x = [0.3, -1.2, 2.0];
        let g = [0, 1, 2].map(|i| (0..3).map(|j| h[i][j] * x[j]).sum::<f64>());
        let Some(got) = solve3(h, g, SINGULAR) else {
            panic!("a regular matrix refused");
        };
        for k in 0..3 {
            assert!((got[k] - x[k]).abs() < 1e-12);
        }
        assert!(
            solve3(
                [[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                g,
                SINGULAR
            )
            .is_none()
        );
    }
}
