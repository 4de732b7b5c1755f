//! The gradient stage: steepest descent of the slip measure from a valid start, inside the
//! constraints, with the exact descent direction at kinks.

use super::{
    ChainState, SettingError, Stage, StageError, StageReport, StageScratch, StageSettings,
    StageStatus,
};
use crate::problem::Problem;
use serde::{Deserialize, Serialize};

/// Settings of the gradient stage.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct GradientSettings {
    /// Largest number of descent steps.
    pub iterations: usize,
    /// Ratios within this (relative) of the maximum count as active at a kink.
    pub active_tolerance: f64,
    /// Stop when the steepest-descent direction is shorter than this.
    pub tolerance: f64,
}

impl Default for GradientSettings {
    fn default() -> Self {
        GradientSettings {
            iterations: 200,
            active_tolerance: 1e-3,
            tolerance: 1e-10,
        }
    }
}

impl StageSettings for GradientSettings {
    /// Checks the settings: at least one iteration, positive tolerances.
    fn validate(&self) -> Result<(), SettingError> {
        SettingError::at_least_one("iterations", self.iterations)?;
        SettingError::positive("active_tolerance", self.active_tolerance)?;
        SettingError::positive("tolerance", self.tolerance)
    }
}

/// Gradient stage: steepest descent of `f = max_i ratio_i` from a valid start, inside the
/// constraints. At a kink the direction is minus the shortest vector in the convex hull of the
/// active ratios' gradients, projected on the active constraints; steps stop at the
/// constraint boundary and are accepted only when `f` decreases.
#[derive(Debug, Clone, Default)]
pub struct Gradient(pub GradientSettings);

impl Stage for Gradient {
    fn name(&self) -> &str {
        "gradient"
    }

    fn run(
        &self,
        problem: &Problem,
        state: &ChainState,
        scratch: &mut StageScratch,
    ) -> Result<StageReport, StageError> {
        let s = &self.0;
        s.check(self.name())?;
        let Some(z0) = state.valid_point().map(<[f64]>::to_vec) else {
            return Ok(StageReport::new(
                self.name(),
                StageStatus::Skipped,
                "no valid start point",
            ));
        };
        let mut z = z0;
        let f = problem.objective(&z);
        if problem.dim == 0 || f == 0.0 {
            let mut r = StageReport::with_point(self.name(), problem, z, 0, "already optimal");
            r.status = StageStatus::Solved;
            return Ok(r);
        }
        let descent = self.descend(problem, &mut z, f, &mut scratch.gradient);
        let mut r =
            StageReport::with_point(self.name(), problem, z, descent.iterations, descent.note);
        if r.status == StageStatus::Solved {
            r.status = descent.status;
        }
        Ok(r)
    }
}

/// The gradient stage's buffers: the active gradients and the constraint normals (flat, `d`
/// entries each), the direction, the trial point, the hull's.
#[derive(Debug, Default)]
pub(crate) struct Buffers {
    grads: Vec<f64>,
    cone: Vec<f64>,
    h: Vec<f64>,
    trial: Vec<f64>,
    hull: HullScratch,
}

impl Gradient {
    /// The descent from `z` (at `f`, positive), in `buffers`; `z` ends at the last point.
    fn descend(
        &self,
        problem: &Problem,
        z: &mut Vec<f64>,
        mut f: f64,
        buffers: &mut Buffers,
    ) -> Descent {
        let mut descent = Descent {
            iterations: 0,
            status: StageStatus::IterationLimit,
            note: "",
        };
        let s = &self.0;
        let d = problem.dim;
        let wheels = problem.wheels.len();
        let Buffers {
            grads,
            cone,
            h,
            trial,
            hull,
        } = buffers;
        for _ in 0..s.iterations {
            descent.iterations += 1;
            grads.clear();
            for i in 0..wheels {
                if problem.ratio(i, z) >= f * (1.0 - s.active_tolerance) {
                    problem.ratio_gradient_into(i, z, grads);
                }
            }
            // Active constraints (within a small relative slack) bound the direction: the
            // steepest descent direction of a max of functions inside a polyhedral cone is
            // minus the shortest vector of conv(active gradients) + cone(active normals).
            cone.clear();
            for c in &problem.constraints {
                if -c.excess(z) <= 1e-9 * c.scale.max(1.0) {
                    let n = norm(&c.a).max(1e-300);
                    cone.extend(c.a.iter().map(|x| x / n));
                }
            }
            min_norm_hull_plus_cone(grads, cone, d, h, hull);
            let hn = norm(h);
            if hn <= s.tolerance * f.max(1e-12) {
                descent.status = StageStatus::Solved;
                descent.note = "stationary: no descent direction inside the constraints";
                break;
            }
            // The direction -h / |h|, in place.
            for x in h.iter_mut() {
                *x = -*x / hn;
            }
            let dir = &*h;
            // Largest feasible step.
            let mut alpha_max = f64::INFINITY;
            for c in &problem.constraints {
                let rate = dot(&c.a, dir);
                if rate > 1e-15 {
                    alpha_max = alpha_max.min((-c.excess(z) / rate).max(0.0));
                }
            }
            let scale = z.iter().map(|x| x.abs()).fold(1.0, f64::max);
            let mut alpha = alpha_max.min(scale);
            let mut moved = false;
            for _ in 0..60 {
                trial.clear();
                trial.extend(z.iter().zip(dir).map(|(a, b)| a + alpha * b));
                let ft = problem.objective(trial);
                if ft < f - 1e-4 * alpha * hn && problem.is_valid(trial) {
                    std::mem::swap(z, trial);
                    f = ft;
                    moved = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !moved {
                descent.status = StageStatus::Solved;
                descent.note = "no decrease along the steepest-descent direction";
                break;
            }
        }
        descent
    }
}

/// How a descent ended.
struct Descent {
    iterations: usize,
    status: StageStatus,
    note: &'static str,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// Buffers of [`min_norm_hull_plus_cone`]: the unit vectors (flat), their Gram matrix, a
/// support's members, its KKT system and solution.
#[derive(Debug, Default)]
struct HullScratch {
    vs: Vec<f64>,
    gram: Vec<f64>,
    idx: Vec<usize>,
    kkt: Vec<f64>,
    sol: Vec<f64>,
}

/// The shortest vector `sum_i w_i g_i + sum_c u_c a_c` with `w` on the unit simplex and
/// `u >= 0`, into `h` (empty without gradients). `gs` and `cone` hold vectors of `d` entries
/// one after the other. Exact on small sets ([`min_norm_by_supports`]), else by accelerated
/// projected gradient on the weights.
fn min_norm_hull_plus_cone(
    gs: &[f64],
    cone: &[f64],
    d: usize,
    h: &mut Vec<f64>,
    scratch: &mut HullScratch,
) {
    h.clear();
    if d == 0 || gs.is_empty() {
        return;
    }
    let k = gs.len() / d;
    // Unit vectors: the cone is scale-free, and unit gradients keep the problem well
    // conditioned when one ratio is much steeper than another (near N_i = N_min); the result
    // still decreases every active ratio.
    let vs = &mut scratch.vs;
    vs.clear();
    for v in gs.chunks_exact(d).chain(cone.chunks_exact(d)) {
        let n = norm(v);
        let inv = if n > 0.0 { 1.0 / n } else { 1.0 };
        vs.extend(v.iter().map(|x| x * inv));
    }
    let m = vs.len() / d;
    let gram = &mut scratch.gram;
    gram.clear();
    for i in 0..m {
        for j in 0..m {
            gram.push(dot(&vs[i * d..(i + 1) * d], &vs[j * d..(j + 1) * d]));
        }
    }
    if min_norm_by_supports(m, k, d, h, scratch) {
        return;
    }
    let (vs, gram) = (&scratch.vs, &scratch.gram);
    let lip = (0..m)
        .map(|i| {
            gram[i * m..(i + 1) * m]
                .iter()
                .map(|x| x.abs())
                .sum::<f64>()
        })
        .fold(1e-300, f64::max);
    let project = |w: &mut Vec<f64>| {
        let simplex = project_simplex(&w[..k]);
        w[..k].copy_from_slice(&simplex);
        for x in &mut w[k..] {
            *x = x.max(0.0);
        }
    };
    let mut w = vec![0.0; m];
    for x in &mut w[..k] {
        *x = 1.0 / k as f64;
    }
    let mut y = w.clone();
    let mut t = 1.0f64;
    for _ in 0..2000 {
        let grad: Vec<f64> = (0..m).map(|i| dot(&gram[i * m..(i + 1) * m], &y)).collect();
        let mut next: Vec<f64> = y.iter().zip(&grad).map(|(yi, gi)| yi - gi / lip).collect();
        project(&mut next);
        let t_next = 0.5 * (1.0 + (1.0 + 4.0 * t * t).sqrt());
        let change = next
            .iter()
            .zip(&w)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        y = next
            .iter()
            .zip(&w)
            .map(|(a, b)| a + (t - 1.0) / t_next * (a - b))
            .collect();
        w = next;
        t = t_next;
        if change <= 1e-12 {
            break;
        }
    }
    h.extend((0..d).map(|j| (0..m).map(|i| w[i] * vs[i * d + j]).sum::<f64>()));
}

/// The exact shortest vector of conv(v_0..v_k) + cone(v_k..v_m) for small sets (the unit
/// vectors and their Gram matrix in `scratch`), into `h`: tries supports by increasing size,
/// solves the equality-constrained least-norm problem on each, and keeps the first
/// non-negative solution that meets the optimality conditions (`v_j · h >= |h|²` for the hull,
/// `v_j · h >= 0` for the cone). False for large sets, or when no support qualifies.
fn min_norm_by_supports(
    m: usize,
    k: usize,
    d: usize,
    h: &mut Vec<f64>,
    scratch: &mut HullScratch,
) -> bool {
    if m > 10 || k == 0 {
        return false;
    }
    let HullScratch {
        vs,
        gram,
        idx,
        kkt,
        sol,
    } = scratch;
    let v = |j: usize| &vs[j * d..(j + 1) * d];
    let hull_mask = (1u32 << k) - 1;
    for support in supports(m, hull_mask) {
        idx.clear();
        idx.extend((0..m).filter(|j| support >> j & 1 == 1));
        let n = idx.len();
        // KKT system [G e; e' 0] [w; lambda] = [0; 1], e = 1 on hull members; rows of n + 2.
        let w = n + 2;
        kkt.clear();
        kkt.resize((n + 1) * w, 0.0);
        for (r, &i) in idx.iter().enumerate() {
            for (c, &j) in idx.iter().enumerate() {
                kkt[r * w + c] = gram[i * m + j];
            }
            let e = if i < k { 1.0 } else { 0.0 };
            kkt[r * w + n] = e;
            kkt[n * w + r] = e;
        }
        kkt[n * w + n + 1] = 1.0;
        if !solve_dense(kkt, n + 1, sol) {
            continue;
        }
        let weights = &sol[..n];
        if weights.iter().any(|x| *x < -1e-12) {
            continue;
        }
        h.clear();
        h.extend((0..d).map(|c| {
            idx.iter()
                .zip(weights)
                .map(|(&j, wj)| wj * v(j)[c])
                .sum::<f64>()
        }));
        let hh = dot(h, h);
        let slack = 1e-10 * (1.0 + hh);
        let optimal = (0..m).all(|j| {
            let vh = dot(v(j), h);
            if j < k {
                vh >= hh - slack
            } else {
                vh >= -slack
            }
        });
        if optimal {
            return true;
        }
    }
    h.clear();
    false
}

/// The candidate supports over `m` vectors that meet `hull_mask`, in the order they are tried:
/// the full set first (at a stationary point every vector is in the support), then by size,
/// each size in increasing order (Gosper's successor of a set of the same size).
fn supports(m: usize, hull_mask: u32) -> impl Iterator<Item = u32> {
    let full = (1u32 << m) - 1;
    let same_size = move |size: u32| {
        let first = (1u32 << size) - 1;
        std::iter::successors(Some(first), move |&s| {
            let low = s & s.wrapping_neg();
            let ripple = s + low;
            let next = (((ripple ^ s) >> 2) / low) | ripple;
            (next <= full).then_some(next)
        })
    };
    std::iter::once(full)
        .chain(
            (1..=m as u32)
                .flat_map(same_size)
                .filter(move |&s| s != full),
        )
        .filter(move |&s| s & hull_mask != 0)
}

/// Solves the square system given as the `n` rows `[A | b]` of `a` (row-major, `n + 1`
/// entries each, overwritten) by Gaussian elimination with partial pivoting, the solution into
/// `x`; false when a pivot is (numerically) zero, below `1e-12` of the largest entry of `A`.
/// Hand-written rather than faer's LU, which these KKT systems (at most 12 rows) called once or
/// more per iteration: faer's matrix set-up and factorisation cost about ten times the
/// arithmetic here (callgrind on the paper's chain), and the pivots are the same.
fn solve_dense(a: &mut [f64], n: usize, x: &mut Vec<f64>) -> bool {
    let w = n + 1;
    let scale = a
        .chunks_exact(w)
        .flat_map(|r| &r[..n])
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    for k in 0..n {
        let p = (k..n).fold(k, |best, i| {
            if a[i * w + k].abs() > a[best * w + k].abs() {
                i
            } else {
                best
            }
        });
        if !(a[p * w + k].abs() > 1e-12 * scale) {
            return false;
        }
        if p != k {
            for c in 0..w {
                a.swap(k * w + c, p * w + c);
            }
        }
        let (top, rest) = a.split_at_mut((k + 1) * w);
        let pivot_row = &top[k * w..];
        for row in rest.chunks_exact_mut(w) {
            let f = row[k] / pivot_row[k];
            if f != 0.0 {
                for (x, y) in row[k..].iter_mut().zip(&pivot_row[k..]) {
                    *x -= f * y;
                }
            }
        }
    }
    x.clear();
    x.resize(n, 0.0);
    for k in (0..n).rev() {
        let s: f64 = (k + 1..n).map(|j| a[k * w + j] * x[j]).sum();
        x[k] = (a[k * w + n] - s) / a[k * w + k];
    }
    x.iter().all(|v| v.is_finite())
}

fn project_simplex(v: &[f64]) -> Vec<f64> {
    let mut u = v.to_vec();
    u.sort_by(|a, b| b.partial_cmp(a).unwrap_or(std::cmp::Ordering::Equal));
    let mut css = 0.0;
    let mut theta = 0.0;
    for (i, ui) in u.iter().enumerate() {
        css += ui;
        let t = (css - 1.0) / (i + 1) as f64;
        if ui - t > 0.0 {
            theta = t;
        }
    }
    v.iter().map(|x| (x - theta).max(0.0)).collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::supports;

    #[test]
    fn supports_come_full_set_first_then_by_size_in_increasing_order() {
        for m in 1..=10usize {
            for k in 1..=m {
                let hull_mask = (1u32 << k) - 1;
                let mut expected: Vec<u32> =
                    (1..(1u32 << m)).filter(|s| s & hull_mask != 0).collect();
                expected.sort_by_key(|s| (*s != (1u32 << m) - 1, s.count_ones()));
                let got: Vec<u32> = supports(m, hull_mask).collect();
                assert_eq!(got, expected, "m = {m}, k = {k}");
            }
        }
    }

    #[test]
    fn the_dense_solve_solves_square_systems_and_refuses_singular_ones() {
        let mut x = Vec::new();
        // 2x + y = 3, x + 3y = 5 -> (0.8, 1.4), rows [A | b], with a row swap needed first.
        assert!(super::solve_dense(
            &mut [0.0, 1.0, 1.4, 2.0, 1.0, 3.0],
            2,
            &mut x
        ));
        assert!(
            (x[0] - 0.8).abs() < 1e-12 && (x[1] - 1.4).abs() < 1e-12,
            "{x:?}"
        );
        let kkt = [
            2.0, 1.0, 1.0, 0.0, //
            1.0, 3.0, 1.0, 0.0, //
            1.0, 1.0, 0.0, 1.0,
        ];
        assert!(super::solve_dense(&mut kkt.clone(), 3, &mut x));
        for r in 0..3 {
            let lhs: f64 = (0..3).map(|j| kkt[r * 4 + j] * x[j]).sum();
            assert!((lhs - kkt[r * 4 + 3]).abs() < 1e-12, "row {r}");
        }
        assert!(!super::solve_dense(
            &mut [1.0, 2.0, 1.0, 2.0, 4.0, 2.0],
            2,
            &mut x
        ));
    }
}
